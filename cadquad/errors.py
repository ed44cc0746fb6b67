"""The one exception tree of cadquad (and its one warning of a fallback).

Every error the library raises on purpose derives from :class:`CadquadError`.
Errors about bad input also derive from :class:`ValueError`, so code that
already catches ``ValueError`` keeps working. Messages name the problem and
carry the numbers (vertex index, coordinates, angles, sizes).
"""

from __future__ import annotations

__all__ = [
    "CadquadError",
    "DomainError",
    "NonConvexError",
    "SelfIntersectionError",
    "DegenerateDomainError",
    "ParameterError",
    "InteriorPointError",
    "MeshTooLargeError",
    "InvalidMeshError",
    "FormatError",
    "MissingDependencyError",
    "FallbackWarning",
]


class CadquadError(Exception):
    """Base class of every error raised by cadquad."""


class DomainError(CadquadError, ValueError):
    """The domain (polygon, file or shape) cannot be meshed as given."""


class NonConvexError(DomainError):
    """The polygon has a reflex vertex; the core schemes need a convex polygon."""


class SelfIntersectionError(DomainError):
    """The polygon's boundary crosses or touches itself."""


class DegenerateDomainError(DomainError):
    """Too few distinct vertices, zero area, coincident vertices or non-finite values."""


class ParameterError(CadquadError, ValueError):
    """A meshing option (divisions, size, scheme, numbering, ...) is invalid."""


class InteriorPointError(ParameterError):
    """The requested interior point does not lie strictly inside the polygon."""


class MeshTooLargeError(CadquadError, MemoryError):
    """The requested mesh would not fit in memory; raised before allocating."""


class InvalidMeshError(CadquadError):
    """A mesh failed :meth:`cadquad.QuadMesh.validate`; the message lists each failure."""


class FormatError(CadquadError, ValueError):
    """Unknown file format, or a file that cannot be read or written."""


class MissingDependencyError(CadquadError, ImportError):
    """An optional dependency is not installed; the message names the extra."""


class FallbackWarning(UserWarning):
    """A scheme asked for explicitly could not mesh the domain and another did: the mesh's
    ``info.fallbacks`` says which and why (see :data:`cadquad.api.FALLBACKS`)."""
