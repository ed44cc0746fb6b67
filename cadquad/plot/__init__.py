"""Pictures of meshes in the style of the paper's figures.

Element numbers at the quads' centres and node numbers at the nodes on small
meshes (the paper labels its meshes up to n = 4), the counts in the title, and
the subregions of the decomposition drawn bold (the paper's Fig. 8). Pictures of
element quality are in :mod:`cadquad.plot.quality`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from cadquad._base.optional import require
from cadquad._base.tolerance import TOL

if TYPE_CHECKING:
    from cadquad.quadmesh import QuadMesh

__all__ = ["plot", "figure", "view_coordinates", "LABEL_LIMIT"]

#: Meshes with at most this many quads get element and node numbers by default.
LABEL_LIMIT = 150


def plot(
    mesh: QuadMesh,
    ax: Any = None,
    *,
    numbers: bool | None = None,
    base: int | None = None,
    subregions: bool = True,
    title: bool | str = True,
    **_: Any,
) -> Any:
    """Draw ``mesh`` on matplotlib axes ``ax`` (a new figure if None); return the axes.

    Parameters
    ----------
    numbers : bool, optional
        Label elements and nodes; default: when the mesh has at most
        :data:`LABEL_LIMIT` quads.
    base : {0, 1}, optional
        First label number: 1 for the paper's numbering (as in its figures),
        0 otherwise (matching the arrays' indices).
    subregions : bool
        Draw the decomposition's subregions bold and mark the interior point.
    title : bool or str
        The paper's title line with the counts, or your own text.
    """
    require("matplotlib", "drawing a mesh")
    from matplotlib.collections import LineCollection

    if ax is None:
        ax = figure(mesh, numbers=numbers, base=base, subregions=subregions, title=title).axes[0]
        return ax
    p = view_coordinates(np.asarray(mesh.points))
    m = len(mesh.quads)
    if numbers is None:
        numbers = m <= LABEL_LIMIT
    if base is None:
        base = 1 if mesh.numbering == "paper" else 0
    lw = 0.8 if m <= 2000 else max(0.05, 0.8 * (2000 / m) ** 0.5)
    ax.add_collection(LineCollection(p[mesh.edges], colors="#1f4e9c", linewidths=lw))  # type: ignore[arg-type]
    if mesh.polygon is not None and mesh.points.shape[1] == 2:
        ring = np.vstack([mesh.polygon, mesh.polygon[:1]])[:, :2]
        ax.plot(ring[:, 0], ring[:, 1], color="black", lw=1.6)
    if subregions and mesh.subregions and mesh.points.shape[1] == 2:
        for s in mesh.subregions:
            r = np.vstack([s, s[:1]])[:, :2]
            ax.plot(r[:, 0], r[:, 1], color="#c0392b", lw=1.4, alpha=0.8)
        if mesh.interior_point is not None:
            ax.plot(*mesh.interior_point[:2], marker="o", color="#c0392b", ms=5)
    if numbers:
        fs = 7 if m <= 60 else 5
        centres = p[mesh.quads].mean(axis=1)
        for i, (x, y) in enumerate(centres):
            ax.text(x, y, str(i + base), ha="center", va="center", fontsize=fs, color="#333333")
        for i, (x, y) in enumerate(p):
            ax.text(x, y, f"o{i + base}", ha="left", va="bottom", fontsize=fs - 1, color="#1e8449")
    lo, hi = p.min(axis=0), p.max(axis=0)
    pad = 0.04 * float((hi - lo).max() or 1.0)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    flat = mesh.points.shape[1] == 2
    ax.set_xlabel("x axis" if flat else "projected")
    ax.set_ylabel("y axis" if flat else "projected")
    if title:
        if isinstance(title, str):
            text = title
        else:
            kind = {
                "quad": "four-noded quadrilateral",
                "quad8": "eight-noded quadrilateral",
                "quad9": "nine-noded quadrilateral",
                "triangle6": "six-noded triangular",
            }[mesh.element_type]
            count = m if mesh.element_type == "quad" else len(mesh.cells[1])
            text = f"Mesh with {count} {kind} elements & nodes = {len(p)}"
            bits = []
            if mesh.scheme:
                bits.append(f"scheme '{mesh.scheme}'")
            if mesh.divisions:
                bits.append(f"n = {mesh.divisions}")
            if mesh.subregions:
                bits.append(f"{len(mesh.subregions)} subregion{'s' if len(mesh.subregions) != 1 else ''}")
            if numbers:
                bits.append(f"numbers from {base}")
            if bits:
                text += "\n" + ", ".join(bits)
        ax.set_title(text, fontsize=9)
    return ax


def view_coordinates(points: np.ndarray) -> np.ndarray:
    """2-D drawing coordinates: ``(x, y)`` of a 2-D mesh; a 3-D mesh projected onto its
    own plane when it is (nearly) flat, else an isometric view.

    Examples
    --------
    >>> view_coordinates(np.array([[0.0, 0, 5], [1, 0, 5], [0, 1, 5]])).shape
    (3, 2)
    """
    if points.shape[1] == 2:
        return points
    c = points - points.mean(axis=0)
    _, sv, vt = np.linalg.svd(c, full_matrices=False)
    if sv[-1] <= TOL.planar * max(sv[0], TOL.divisor):  # planar: the plane's own axes
        return c @ vt[:2].T
    a, b = np.radians(45.0), np.arctan(1 / np.sqrt(2))  # isometric: turn 45 deg about z, tilt 35.26 deg
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    return (c @ (rx @ rz).T)[:, [0, 2]]


def figure(mesh: QuadMesh, *, figsize: tuple[float, float] | None = None, **options: Any) -> Any:
    """A new matplotlib ``Figure`` (no pyplot, so it works headless) with the mesh drawn."""
    require("matplotlib", "drawing a mesh")
    from matplotlib.figure import Figure

    options.pop("dpi", None)
    if figsize is None:
        figsize = (9.0, 9.0) if len(mesh.quads) <= LABEL_LIMIT else (7.0, 7.0)
    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.add_subplot()
    plot(mesh, ax, **options)
    return fig
