"""The bundled sample models: every domain of the paper's programs, with provenance.

The files live in the repository's ``models/`` folder (installed into the wheel
as ``cadquad/_models``). Each is a cadquad polygon file (see
:mod:`cadquad.domains.files`) with the paper's vertices, the paper's interior
point where it has one, and notes on how a garbled listing was read.

Examples
--------
>>> from cadquad import models
>>> m = models.load("eight_sided")
>>> m.name, len(m.vertices), m.interior_point
('p5_case09_eight_sided', 8, (0.5, 0.5))

The sample CAD parts (STEP files built by the build123d scripts beside them in
``models/cad``) are reachable by name too, wherever cadquad is installed:

>>> "l_bracket" in models.cad_names() and models.cad_path("l_bracket").suffix
'.step'
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

from cadquad.errors import FormatError

__all__ = [
    "Model",
    "names",
    "load",
    "DEFAULT",
    "ALIASES",
    "models_dir",
    "cad_names",
    "cad_path",
    "cad_description",
]

#: The model ``cadquad mesh`` meshes when given no input: the paper's eight-sided polygon.
DEFAULT = "p5_case09_eight_sided"

#: Short names for the models people ask for most.
ALIASES = {
    "eight_sided": "p5_case09_eight_sided",
    "seven_sided": "p5_case08_seven_sided",
    "six_sided": "p5_case05_six_sided",
    "moin": "p5_case01_moin",
    "quadrilateral": "p1_quadrilateral",
    "unit_square": "p1_unit_square",
    "triangle": "p5_case06_standard_triangle",
    "equilateral_triangle": "p5_case07_equilateral_triangle",
}


@dataclass(frozen=True)
class Model:
    """A bundled polygon: ``vertices`` as given in the paper, and its metadata."""

    name: str
    vertices: tuple[tuple[float, float], ...]
    description: str
    source: dict[str, Any]
    interior_point: tuple[float, float] | None = None
    metadata: dict[str, Any] = field(default_factory=dict, repr=False)


def models_dir() -> Path:
    """The folder holding the model files (installed copy first, then the source tree)."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "_models", here.parent / "models"):
        if candidate.is_dir():
            return candidate
    raise FormatError(f"cadquad's bundled models are missing (looked in {here / '_models'})")


@lru_cache(maxsize=1)
def _index() -> dict[str, Path]:
    return {p.stem: p for p in sorted(models_dir().glob("*.json"))}


def names() -> list[str]:
    """Names of the bundled models, then their aliases."""
    return [*_index(), *ALIASES]


def load(name: str) -> Model:
    """Load the bundled model ``name`` (a file stem or an alias from :data:`ALIASES`)."""
    key = ALIASES.get(name, name)
    path = _index().get(key)
    if path is None:
        raise FormatError(f"unknown model {name!r}; bundled models: {', '.join(names())}")
    data = json.loads(path.read_text(encoding="utf-8"))
    ip = data.get("interior_point")
    return Model(
        name=data["name"],
        vertices=tuple((float(x), float(y)) for x, y in data["vertices"]),
        description=data.get("description", ""),
        source=data.get("source", {}),
        interior_point=None if ip is None else (float(ip[0]), float(ip[1])),
        metadata={k: v for k, v in data.items() if k != "vertices"},
    )


@lru_cache(maxsize=1)
def _cad_index() -> dict[str, Path]:
    return {p.stem: p for p in sorted((models_dir() / "cad").glob("*.step"))}


def cad_names() -> list[str]:
    """Names of the bundled sample CAD parts (``cadquad.mesh("l_bracket", size=2)``)."""
    return list(_cad_index())


def cad_path(name: str) -> Path | None:
    """The STEP file of the bundled CAD part ``name``, or None if there is none by that name."""
    return _cad_index().get(name) if isinstance(name, str) else None


def cad_description(name: str) -> str:
    """The first line of the docstring of the build123d script that made part ``name``."""
    script = _cad_index()[name].with_suffix(".py")
    if not script.is_file():
        return ""
    text = script.read_text(encoding="utf-8").lstrip()
    return text.strip('"').splitlines()[0].strip('" ') if text.startswith('"""') else ""
