"""Element quality of quadrilateral meshes, with the Verdict library's definitions.

Every metric is computed for all quads at once (no loop over elements) from the
corner coordinates. The conventions and formulas are those of Verdict (Knupp,
Stimpson et al., "The Verdict Geometric Quality Library", SAND2007-1751, and
``V_QuadMetric.cpp`` of sandialabs/verdict):

* nodes ``P_0 .. P_3`` counter-clockwise, edges ``L_k = P_{k+1} - P_k``;
* corner normals ``N_k = L_{k-1} x L_k`` and signed corner areas
  ``alpha_k = n . N_k``;
* principal axes ``X_1 = (P_1 - P_0) + (P_2 - P_3)``,
  ``X_2 = (P_2 - P_1) + (P_3 - P_0)`` and cross derivative
  ``X_12 = (P_0 - P_1) + (P_2 - P_3)``;
* diagonals ``D_0 = P_2 - P_0``, ``D_1 = P_3 - P_1``.

The reference normal ``n`` is ``+z`` for a 2-D mesh, so a clockwise (inverted)
quad has negative corner areas and a negative scaled Jacobian. For a 3-D mesh it
is each quad's own centre normal ``X_1 x X_2`` (Verdict's ``signed_corner_areas``):
the metrics are then those of the quad in its own plane, and only a local
inversion (a reflex or crossed corner) shows as a negative corner area.

=================  ==========================================================  =========
metric             definition                                                  ideal
=================  ==========================================================  =========
scaled_jacobian    ``min_k alpha_k / (|L_{k-1}| |L_k|)``, in [-1, 1]           1
shape              ``min_k 2 alpha_k / (|L_{k-1}|^2 + |L_k|^2)``, clipped      1
                   to [0, 1] as in Verdict (Gmsh's SICN for straight quads)
aspect_ratio       ``max(|X_1| / |X_2|, |X_2| / |X_1|)``: CUBIT's "maximum     1
                   edge length ratio at quad centre" (Verdict's
                   ``quad_max_edge_ratio``)
skew               ``|X_1 . X_2| / (|X_1| |X_2|)``                             0
taper              ``|X_12| / min(|X_1|, |X_2|)``                              0
stretch            ``sqrt(2) min_k |L_k| / max(|D_0|, |D_1|)``                 1
min_angle          smallest corner angle theta_k (unsigned, 0..180 deg)        90
max_angle          largest corner angle, degrees; ``360 - max`` when any       90
                   corner area is negative (Verdict's reflex-corner rule)
eta                ``1 - max_k |90 - theta_k| / 90``, negative when any        1
                   corner area is negative (Gmsh's quad "eta"/"gamma")
=================  ==========================================================  =========

Gmsh measures a quad against its own normal in 2-D too, so for a clockwise quad
its SICN and eta are +1 where these are 0 and -1.

Degenerate quads get Verdict's fallbacks: a zero-length edge gives a scaled
Jacobian and shape of 0 (and a 0-degree corner); vanishing principal axes give
skew 0 and an infinite aspect ratio and taper; vanishing diagonals an infinite
stretch. Verdict's special case of a quad whose nodes 2 and 3 coincide exactly
(measured as a triangle) is not copied: it is not invariant under relabelling
the nodes, and such a quad is degenerate either way.

Examples
--------
>>> import cadquad
>>> q = quality(cadquad.mesh("six_sided", divisions=4, scheme="quads"))
>>> len(q), q.names[:3]
(72, ('scaled_jacobian', 'shape', 'aspect_ratio'))
>>> bool(q["scaled_jacobian"].min() > 0)
True
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cadquad._base.tolerance import TOL
from cadquad.errors import InvalidMeshError, ParameterError
from cadquad.kernels.quality import metrics

__all__ = [
    "quality",
    "summary",
    "format_summary",
    "QuadQuality",
    "MetricSummary",
    "METRICS",
    "ACCEPTABLE",
    "IDEAL",
    "PERCENTILES",
    "check_metric",
]

#: The metrics, in the order of :class:`QuadQuality`'s fields and of the summary table.
METRICS: tuple[str, ...] = (
    "scaled_jacobian",
    "shape",
    "aspect_ratio",
    "skew",
    "taper",
    "stretch",
    "min_angle",
    "max_angle",
    "eta",
)

#: Acceptable ranges ``(low, high)``, both ends included, from CUBIT's table of
#: quadrilateral metrics (Coreform Cubit manual, "Metrics for Quadrilateral
#: Elements"; the same ranges as Verdict's manual for these metrics). ``eta``
#: has no published range and is left out: its summary row counts nothing.
ACCEPTABLE: dict[str, tuple[float, float]] = {
    "scaled_jacobian": (0.5, 1.0),
    "shape": (0.3, 1.0),
    "aspect_ratio": (1.0, 4.0),
    "skew": (0.0, 0.5),
    "taper": (0.0, 0.7),
    "stretch": (0.25, 1.0),
    "min_angle": (45.0, 90.0),
    "max_angle": (90.0, 135.0),
}

#: Value of each metric for a square.
IDEAL: dict[str, float] = {
    "scaled_jacobian": 1.0,
    "shape": 1.0,
    "aspect_ratio": 1.0,
    "skew": 0.0,
    "taper": 0.0,
    "stretch": 1.0,
    "min_angle": 90.0,
    "max_angle": 90.0,
    "eta": 1.0,
}

#: Percentiles reported by :func:`summary`.
PERCENTILES: tuple[float, ...] = (1.0, 5.0, 50.0)


def check_metric(name: str) -> str:
    """Return ``name`` if it is a metric, else raise :class:`~cadquad.errors.ParameterError`.

    Examples
    --------
    >>> check_metric("skew")
    'skew'
    >>> check_metric("jacobian")
    Traceback (most recent call last):
    ...
    cadquad.errors.ParameterError: unknown metric 'jacobian'; choose one of: scaled_jacobian, shape, aspect_ratio, skew, taper, stretch, min_angle, max_angle, eta
    """
    if not isinstance(name, str) or name not in METRICS:
        raise ParameterError(f"unknown metric {name!r}; choose one of: {', '.join(METRICS)}")
    return name


@dataclass(frozen=True, eq=False)
class QuadQuality:
    """Per-element quality of a quad mesh: one read-only (M,) float64 array per metric.

    Attributes
    ----------
    scaled_jacobian, shape, aspect_ratio, skew, taper, stretch, min_angle, max_angle, eta : (M,) float64
        See :mod:`cadquad.quality` for the definitions; angles in degrees.

    Examples
    --------
    >>> q = quality([[0.0, 0], [2, 0], [2, 1], [0, 1]])  # one 2 x 1 rectangle
    >>> q["aspect_ratio"].tolist(), q.shape.tolist()
    ([2.0], [0.8])
    >>> "skew" in q.names
    True
    """

    scaled_jacobian: NDArray[np.float64]
    shape: NDArray[np.float64]
    aspect_ratio: NDArray[np.float64]
    skew: NDArray[np.float64]
    taper: NDArray[np.float64]
    stretch: NDArray[np.float64]
    min_angle: NDArray[np.float64]
    max_angle: NDArray[np.float64]
    eta: NDArray[np.float64]

    #: The metric names, in field order (the same as :data:`METRICS`).
    names: ClassVar[tuple[str, ...]] = METRICS

    def __post_init__(self) -> None:
        size = None
        for f in fields(self):
            a = np.array(getattr(self, f.name), dtype=np.float64)  # a private copy, then frozen
            if a.ndim != 1 or (size is not None and len(a) != size):
                raise InvalidMeshError(
                    f"quality array {f.name!r} must have shape ({size or 'M'},), got {a.shape}"
                )
            size = len(a)
            a.flags.writeable = False
            object.__setattr__(self, f.name, a)

    def __len__(self) -> int:
        return len(self.scaled_jacobian)

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return getattr(self, check_metric(name))

    def __repr__(self) -> str:
        sj = self.scaled_jacobian
        low = f", min scaled_jacobian {sj.min():.4g}" if len(sj) else ""
        return f"QuadQuality({len(sj)} quads{low})"

    def outside(self, name: str) -> NDArray[np.bool_]:
        """Mask of the quads outside the acceptable range of metric ``name``
        (:data:`ACCEPTABLE`; all False for a metric without a range). NaN is outside.

        Examples
        --------
        >>> q = quality([[[0.0, 0], [1, 0], [1, 1], [0, 1]], [[0.0, 0], [5, 0], [5, 1], [0, 1]]])
        >>> q.outside("aspect_ratio").tolist()
        [False, True]
        """
        values = self[name]
        if name not in ACCEPTABLE:
            return np.zeros(len(values), dtype=bool)
        lo, hi = ACCEPTABLE[name]
        inside = (values >= lo - TOL.quality_range * max(1.0, abs(lo))) & (
            values <= hi + TOL.quality_range * max(1.0, abs(hi))
        )
        return ~inside

    def outside_any(self, metrics: tuple[str, ...] | list[str] | None = None) -> NDArray[np.bool_]:
        """Mask of the quads outside the acceptable range of any of ``metrics``
        (default: every metric of :data:`ACCEPTABLE`).

        Examples
        --------
        >>> q = quality([[[0.0, 0], [1, 0], [1, 1], [0, 1]], [[0.0, 0], [1, 0], [2, 1], [1, 1]]])  # square, 45 deg shear
        >>> q.outside_any().tolist(), q.outside_any(["aspect_ratio"]).tolist()
        ([False, True], [False, False])
        """
        names = tuple(ACCEPTABLE) if metrics is None else tuple(check_metric(m) for m in metrics)
        mask = np.zeros(len(self), dtype=bool)
        for name in names:  # a loop over metrics, not elements
            mask |= self.outside(name)
        return mask

    def summary(self, metrics: tuple[str, ...] | list[str] | None = None) -> list[MetricSummary]:
        """One :class:`MetricSummary` row per metric (all of :data:`METRICS` by default).

        Examples
        --------
        >>> row = quality([[0.0, 0], [1, 0], [1, 1], [0, 1]]).summary(["skew"])[0]
        >>> row.name, row.max, row.outside
        ('skew', 0.0, 0)
        """
        names = METRICS if metrics is None else tuple(check_metric(m) for m in metrics)
        return [self._row(name) for name in names]

    def _row(self, name: str) -> MetricSummary:
        v = self[name]
        n = len(v)
        out = int(self.outside(name).sum())
        share = out / n if n else 0.0
        if n == 0:
            nan = float("nan")
            return MetricSummary(name, 0, nan, nan, nan, nan, nan, nan, out, share, ACCEPTABLE.get(name))
        # NaN (non-finite input coordinates) propagates into min/mean/max on purpose.
        p1, p5, p50 = (float(x) for x in np.percentile(v, PERCENTILES))
        with np.errstate(invalid="ignore"):  # the mean of +inf and -inf
            mean = float(v.mean())
        return MetricSummary(
            name, n, float(v.min()), mean, p1, p5, p50, float(v.max()), out, share, ACCEPTABLE.get(name)
        )


@dataclass(frozen=True)
class MetricSummary:
    """Statistics of one metric over a mesh: a row of :func:`summary`.

    ``outside`` counts the quads outside ``acceptable`` (``None`` when the metric
    has no published range), ``share`` is that count over ``count``.
    """

    name: str
    count: int
    min: float
    mean: float
    p1: float
    p5: float
    median: float
    max: float
    outside: int
    share: float
    acceptable: tuple[float, float] | None


def quality(mesh: Any) -> QuadQuality:
    """Quality metrics of every quad of ``mesh``.

    Parameters
    ----------
    mesh : QuadMesh or array_like
        A mesh (anything with ``points`` (N, 2|3) and ``quads`` (M, 4)), or the
        corner coordinates of quads directly, (M, 4, 2|3) or (4, 2|3). For a
        second-order mesh the corner quads (``mesh.quads``) are measured.

    Returns
    -------
    QuadQuality
        One (M,) float64 array per metric.

    Examples
    --------
    >>> q = quality([[0.0, 0], [1, 0], [1.5, 0.8660254037844386], [0.5, 0.8660254037844386]])
    >>> round(float(q.scaled_jacobian[0]), 6), round(float(q.skew[0]), 6), round(float(q.eta[0]), 6)
    (0.866025, 0.5, 0.666667)
    >>> quality([[0.0, 0], [0, 1], [1, 1], [1, 0]]).scaled_jacobian.tolist()  # clockwise
    [-1.0]
    """
    return QuadQuality(**metrics(_corners(mesh)))


def summary(mesh_or_quality: Any, metrics: tuple[str, ...] | list[str] | None = None) -> list[MetricSummary]:
    """Summary rows (min, mean, percentiles, max, count outside range) of a mesh's quality.

    Parameters
    ----------
    mesh_or_quality : QuadMesh, QuadQuality or array_like
        What :func:`quality` accepts, or its result.
    metrics : sequence of str, optional
        The metrics to summarise (default: all of :data:`METRICS`).

    Examples
    --------
    >>> import cadquad
    >>> rows = summary(cadquad.mesh("unit_square", divisions=2, scheme="quads"))
    >>> [(r.name, round(r.min, 3), r.outside) for r in rows[:2]]
    [('scaled_jacobian', 0.6, 0), ('shape', 0.6, 0)]
    """
    q = mesh_or_quality if isinstance(mesh_or_quality, QuadQuality) else quality(mesh_or_quality)
    return q.summary(metrics)


def format_summary(rows: Any, *, digits: int = 4) -> str:
    """A plain-text table of summary rows, one line per metric.

    Parameters
    ----------
    rows : list of MetricSummary, QuadQuality, QuadMesh or array_like
        Summary rows, or anything :func:`summary` accepts.
    digits : int
        Significant digits of the numbers.

    Examples
    --------
    >>> print(format_summary(quality([[0.0, 0], [2, 0], [2, 1], [0, 1]]).summary(["aspect_ratio", "eta"])))
    metric          min    mean   p1     p5     median max    outside  %     acceptable
    aspect_ratio    2      2      2      2      2      2      0        0.0   1 .. 4
    eta             1      1      1      1      1      1      -        -     -
    """
    if not (isinstance(rows, list) and all(isinstance(r, MetricSummary) for r in rows)):
        rows = summary(rows)
    head = ["metric", "min", "mean", "p1", "p5", "median", "max", "outside", "%", "acceptable"]
    table = [head]
    for r in rows:
        nums = [f"{x:.{digits}g}" for x in (r.min, r.mean, r.p1, r.p5, r.median, r.max)]
        if r.acceptable is None:
            tail = ["-", "-", "-"]
        else:
            lo, hi = r.acceptable
            tail = [str(r.outside), f"{100 * r.share:.1f}", f"{lo:g} .. {hi:g}"]
        table.append([r.name, *nums, *tail])
    widths = [max(len(row[i]) for row in table) for i in range(len(head))]
    widths[0] = max(widths[0], 15)
    return "\n".join(
        " ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip() for row in table
    )


def _corners(mesh: Any) -> NDArray[np.float64]:
    """(M, 4, d) corner coordinates of a mesh or of quads given directly."""
    if hasattr(mesh, "points") and hasattr(mesh, "quads"):
        points = np.asarray(mesh.points, dtype=np.float64)
        quads = np.asarray(mesh.quads, dtype=np.int64)
        if points.ndim != 2 or points.shape[1] not in (2, 3):
            raise InvalidMeshError(f"points must have shape (N, 2) or (N, 3), got {points.shape}")
        if quads.ndim != 2 or quads.shape[1] != 4:
            raise InvalidMeshError(f"quads must have shape (M, 4), got {quads.shape}")
        if quads.size and (quads.min() < 0 or quads.max() >= len(points)):
            raise InvalidMeshError(
                f"quads refer to nodes {quads.min()}..{quads.max()}, but there are {len(points)} points"
            )
        return points[quads]
    xy = _as_float(mesh)
    if xy.ndim == 2:
        xy = xy[None]
    if xy.ndim != 3 or xy.shape[1] != 4 or xy.shape[2] not in (2, 3):
        raise InvalidMeshError(
            f"quality() needs a mesh, or quad corners of shape (M, 4, 2|3) or (4, 2|3); got shape {xy.shape}"
        )
    return xy


def _as_float(a: ArrayLike) -> NDArray[np.float64]:
    try:
        return np.asarray(a, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidMeshError(f"quality() needs a mesh or an array of quad corners ({exc})") from None
