"""cadquad: conforming all-quadrilateral meshes of planar domains.

The core is the scheme of Rathod et al., "A New Automated Scheme of
Quadrilateral Mesh Generation for Finite Element Analysis": decompose a convex
polygon into quadrilateral subregions around an interior point, divide every
side into ``n`` (even) parts, form six-node triangles from 2 x 2 blocks of the
node matrix ``rr`` and split each into three quads at its centroid and edge
midpoints.

>>> import cadquad
>>> m = cadquad.mesh("eight_sided", divisions=4, scheme="quads")
>>> len(m.quads), len(m.points)
(96, 113)
"""

from __future__ import annotations

from cadquad import errors, models
from cadquad._base import fork as _fork
from cadquad._base.version import __version__
from cadquad._batch import batch  # imports Dask only when called
from cadquad.api import (
    DEFAULT_DIVISIONS,
    DEFAULT_INTERIOR_POINT,
    DEFAULT_SCHEME,
    DEFAULT_SMOOTH,
    FALLBACKS,
    mesh,
)
from cadquad.domains.sizing import Refine, Sizing
from cadquad.errors import CadquadError, FallbackWarning
from cadquad.formats import read
from cadquad.quadmesh import MeshInfo, QuadMesh
from cadquad.quality import ACCEPTABLE, METRICS, QuadQuality, format_summary, quality, summary
from cadquad.schemes import SCHEMES

_fork.install()  # fork after OpenCascade started its threads must not hang (see cadquad._base.fork)

__all__ = [
    "mesh",
    "Refine",
    "Sizing",
    "batch",
    "read",
    "quality",
    "summary",
    "format_summary",
    "QuadQuality",
    "METRICS",
    "ACCEPTABLE",
    "QuadMesh",
    "MeshInfo",
    "SCHEMES",
    "FALLBACKS",
    "DEFAULT_DIVISIONS",
    "DEFAULT_SCHEME",
    "DEFAULT_SMOOTH",
    "DEFAULT_INTERIOR_POINT",
    "CadquadError",
    "FallbackWarning",
    "errors",
    "models",
    "__version__",
]
