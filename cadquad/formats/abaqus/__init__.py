"""Abaqus / CalculiX input decks (``.inp``): nodes, elements, sets and side surfaces.

Written natively and vectorized (one ``%``-format per block, no Python loop over
nodes or elements), with element names chosen per cell type rather than guessed.
The file holds the mesh only (no materials, steps or loads), so an analysis deck
can ``*INCLUDE`` it or be appended to it. Abaqus and CalculiX read the same deck
except for shells (element names and edge labels), hence ``dialect=`` (CalculiX
by default). Checked against real CalculiX runs in ``tests/test_formats_calculix.py``.

Set names get a prefix per kind, because a cadquad mesh has point, cell and edge
sets of one name (``edge_3``) and CalculiX applies a ``*DSLOAD`` on a surface that
shares its name with an element set as nothing, without an error: node sets are
``N_<name>``, element sets ``E_<name>``, surfaces ``S_<name>``, plus ``NALL`` (every
node) and ``EALL`` (every element). :func:`read_inp` reads a deck cadquad wrote
natively and gives the original names back; other decks go through meshio.

The package: :mod:`~cadquad.formats.abaqus.names` (element names, dialects, set
prefixes), :mod:`~cadquad.formats.abaqus.write` (:func:`write_inp`) and
:mod:`~cadquad.formats.abaqus.read` (:func:`read_inp`).
"""

from __future__ import annotations

from cadquad.formats import Format, register
from cadquad.formats.abaqus.names import (
    ALL_ELEMENTS_SET,
    ALL_NODES_SET,
    DEFAULT_DIALECT,
    DIALECTS,
    PLANE_ELEMENTS,
    SET_PREFIXES,
    SHELL_ELEMENTS,
)
from cadquad.formats.abaqus.read import read_inp
from cadquad.formats.abaqus.write import write_inp

__all__ = [
    "write_inp",
    "read_inp",
    "PLANE_ELEMENTS",
    "SHELL_ELEMENTS",
    "DIALECTS",
    "DEFAULT_DIALECT",
    "ALL_ELEMENTS_SET",
    "ALL_NODES_SET",
    "SET_PREFIXES",
]


register(
    Format(
        "abaqus",
        (".inp",),
        write_inp,
        read_inp,
        "CalculiX / Abaqus input deck: nodes, elements, node and element sets, side surfaces",
        max_order=2,
    )
)
