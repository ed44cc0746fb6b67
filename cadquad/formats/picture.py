"""Pictures (PNG, SVG, PDF) drawn with matplotlib, like the paper's figures."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

from cadquad.formats import Format, register

if TYPE_CHECKING:
    from cadquad.quadmesh import QuadMesh


def _writer(kind: str):
    def write_picture(mesh: QuadMesh, path: str | os.PathLike[str], **options: Any) -> None:
        from cadquad.plot import figure

        dpi = options.pop("dpi", 150)
        fig = figure(mesh, **options)
        fig.savefig(path, format=kind, dpi=dpi)

    return write_picture


def _options() -> tuple[str, ...]:
    return ("dpi", "figsize", "numbers", "base", "subregions", "title")  # savefig, figure and plot


for _kind, _what in (("png", "picture"), ("svg", "vector picture"), ("pdf", "vector picture")):
    register(
        Format(
            _kind,
            (f".{_kind}",),
            _writer(_kind),
            None,
            f"{_what} (matplotlib)",
            max_order=2,
            options=_options,
        )
    )
