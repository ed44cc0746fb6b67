"""Pictures of element quality: the mesh coloured by a metric, beside its histogram.

The quads are one ``PolyCollection`` coloured per element (no loop over quads),
so meshes of a million quads draw in seconds. The colour map runs from red
(poor) to blue (good) whichever way the metric improves; the colour bar and the
histogram mark the acceptable range of :data:`cadquad.quality.ACCEPTABLE`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from cadquad._base.optional import require
from cadquad.errors import ParameterError
from cadquad.plot import view_coordinates
from cadquad.quality import ACCEPTABLE, QuadQuality, check_metric, quality

if TYPE_CHECKING:
    from cadquad.quadmesh import QuadMesh

__all__ = ["quality_figure", "LOWER_IS_BETTER", "EDGE_LIMIT"]

#: Metrics whose ideal is their smallest value (the colour map is reversed for them).
LOWER_IS_BETTER = frozenset({"aspect_ratio", "skew", "taper", "max_angle"})

#: Meshes with at most this many quads get their element edges drawn.
EDGE_LIMIT = 20_000

_LABELS = {
    "scaled_jacobian": "scaled Jacobian",
    "shape": "shape",
    "aspect_ratio": "aspect ratio",
    "skew": "skew",
    "taper": "taper",
    "stretch": "stretch",
    "min_angle": "minimum angle (deg)",
    "max_angle": "maximum angle (deg)",
    "eta": "eta (angle quality)",
}


def quality_figure(
    mesh: QuadMesh,
    metric: str = "scaled_jacobian",
    *,
    quality_values: QuadQuality | None = None,
    figsize: tuple[float, float] = (12.0, 5.5),
    cmap: str | None = None,
    bins: int | None = None,
    edges: bool | None = None,
    title: bool | str = True,
) -> Any:
    """A matplotlib ``Figure`` (no pyplot) of ``mesh`` coloured by ``metric``, with a histogram.

    Parameters
    ----------
    mesh : QuadMesh
        The mesh (2-D, or 3-D drawn in its own plane / an isometric view).
    metric : str
        One of :data:`cadquad.quality.METRICS`.
    quality_values : QuadQuality, optional
        The mesh's quality when already computed.
    figsize : (float, float)
        Figure size in inches.
    cmap : str, optional
        A matplotlib colour map; default red (poor) to blue (good).
    bins : int, optional
        Histogram bins; default grows with the number of quads (10 to 80).
    edges : bool, optional
        Draw the element edges; default when the mesh has at most :data:`EDGE_LIMIT` quads.
    title : bool or str
        A title with the counts, the minimum and mean and the share outside the
        acceptable range, or your own text.

    Returns
    -------
    matplotlib.figure.Figure
        Axes: the mesh, the histogram, the colour bar.

    Examples
    --------
    >>> import cadquad
    >>> fig = quality_figure(cadquad.mesh("six_sided", divisions=2), "skew")
    >>> [ax.get_xlabel() for ax in fig.axes[:2]]
    ['x axis', 'skew']
    """
    require("matplotlib", "drawing element quality")
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import Normalize
    from matplotlib.figure import Figure

    metric = check_metric(metric)
    q = quality(mesh) if quality_values is None else quality_values
    values = np.asarray(q[metric])
    m = len(mesh.quads)
    if len(values) != m:
        raise ParameterError(f"quality_values has {len(values)} quads, the mesh has {m}")
    finite = np.isfinite(values)
    shown = values[finite]
    rng = ACCEPTABLE.get(metric)
    lo, hi = (float(shown.min()), float(shown.max())) if shown.size else (0.0, 1.0)
    if hi <= lo:  # one value: centre it in a small window
        pad = 0.05 * max(abs(lo), 1.0)
        lo, hi = lo - pad, hi + pad

    fig = Figure(figsize=figsize, layout="constrained")
    ax, hax = fig.subplots(1, 2, width_ratios=[1.35, 1.0])

    # The mesh, one coloured polygon per quad.
    p = view_coordinates(np.asarray(mesh.points, dtype=np.float64))
    draw_edges = m <= EDGE_LIMIT if edges is None else edges
    colours = cmap or ("RdYlBu_r" if metric in LOWER_IS_BETTER else "RdYlBu")
    coll = PolyCollection(
        p[mesh.quads],
        array=np.where(finite, values, hi),  # +-inf and NaN drawn at the top of the scale
        cmap=colours,
        norm=Normalize(vmin=lo, vmax=hi),
        edgecolors="#333333" if draw_edges else "face",
        linewidths=(0.4 if m <= 2000 else 0.15) if draw_edges else 0.0,
        antialiased=draw_edges,
    )
    ax.add_collection(coll)
    if m:
        xy_lo, xy_hi = p[mesh.quads].reshape(-1, 2).min(axis=0), p[mesh.quads].reshape(-1, 2).max(axis=0)
        pad = 0.03 * float((xy_hi - xy_lo).max() or 1.0)
        ax.set_xlim(xy_lo[0] - pad, xy_hi[0] + pad)
        ax.set_ylim(xy_lo[1] - pad, xy_hi[1] + pad)
    ax.set_aspect("equal")
    flat = np.asarray(mesh.points).shape[1] == 2
    ax.set_xlabel("x axis" if flat else "projected")
    ax.set_ylabel("y axis" if flat else "projected")
    bar = fig.colorbar(coll, ax=ax, shrink=0.85, label=_LABELS[metric])
    if rng is not None:
        for bound in rng:
            if lo <= bound <= hi:
                bar.ax.axhline(bound, color="black", lw=1.2, ls="--")

    # The histogram, bars in the mesh's colours, with the acceptable range shaded.
    nbins = bins or int(np.clip(np.sqrt(max(m, 1)), 10, 80))
    counts, bin_edges = np.histogram(shown, bins=nbins, range=(lo, hi))
    centres = 0.5 * (bin_edges[:-1] + bin_edges[1:])
    hax.bar(
        centres,
        counts,
        width=np.diff(bin_edges),
        color=coll.cmap(coll.norm(centres)),
        edgecolor="#555555",
        linewidth=0.3,
        zorder=2,
    )
    margin = 0.02 * (hi - lo)
    if rng is not None:
        span_lo, span_hi = max(rng[0], lo - margin), min(rng[1], hi + margin)
        if span_lo < span_hi:
            hax.axvspan(
                span_lo,
                span_hi,
                color="#2ca02c",
                alpha=0.15,
                lw=0,
                zorder=0,
                label=f"acceptable {rng[0]:g}..{rng[1]:g}",
            )
    if shown.size:
        worst, word = (shown.max(), "max") if metric in LOWER_IS_BETTER else (shown.min(), "min")
        hax.axvline(float(worst), color="#c0392b", lw=1.4, zorder=3, label=f"{word} {worst:.4g}")
        hax.axvline(
            float(shown.mean()), color="black", lw=1.2, ls=":", zorder=3, label=f"mean {shown.mean():.4g}"
        )
    hax.set_xlim(lo - margin, hi + margin)
    hax.set_xlabel(_LABELS[metric])
    hax.set_ylabel("quads")
    hax.legend(loc="best", fontsize=8, frameon=False)

    if title:
        if isinstance(title, str):
            text = title
        else:
            text = f"{_LABELS[metric]}: {m} quads, {len(mesh.points)} nodes"
            if shown.size:
                text += f"; min {shown.min():.4g}, mean {shown.mean():.4g}"
            if rng is not None:
                out = int(q.outside(metric).sum())
                text += f"; {out} outside {rng[0]:g}..{rng[1]:g} ({100 * out / max(m, 1):.1f}%)"
            if not finite.all():
                text += f"; {int((~finite).sum())} not finite (drawn at the top)"
        fig.suptitle(text, fontsize=10)
    return fig
