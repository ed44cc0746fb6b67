"""The Abaqus / CalculiX deck's vocabulary: element names, dialects, set names, markers.

Shared by :mod:`~cadquad.formats.abaqus.write` and :mod:`~cadquad.formats.abaqus.read`.
"""

from __future__ import annotations

#: In-plane elements (plane stress ``CPS``, plane strain ``CPE``, axisymmetric ``CAX``)
#: per cell type; they need the points in the x-y plane (``x = r >= 0`` for ``CAX``).
#: Abaqus and CalculiX have no nine-node plane element.
PLANE_ELEMENTS: dict[str, tuple[str, ...]] = {
    "quad": ("CPS4", "CPS4R", "CPE4", "CPE4R", "CAX4", "CAX4R"),
    "quad8": ("CPS8", "CPS8R", "CPE8", "CPE8R", "CAX8", "CAX8R"),
    "triangle6": ("CPS6", "CPE6", "CAX6"),
    "quad9": (),
}

#: Shell elements per dialect and cell type. Abaqus and CalculiX differ here:
#: Abaqus has ``S8R`` but no ``S8``, ``STRI65`` where CalculiX has ``S6``, and ``S9R5``,
#: which CalculiX lacks.
SHELL_ELEMENTS: dict[str, dict[str, tuple[str, ...]]] = {
    "abaqus": {
        "quad": ("S4", "S4R", "S4R5"),
        "quad8": ("S8R", "S8R5"),
        "triangle6": ("STRI65",),
        "quad9": ("S9R5",),
    },
    "calculix": {
        "quad": ("S4", "S4R"),
        "quad8": ("S8", "S8R"),
        "triangle6": ("S6",),
        "quad9": (),
    },
}

#: The dialects :func:`write_inp` knows.
DIALECTS = tuple(SHELL_ELEMENTS)

#: The dialect of a deck written without ``dialect=``: the solver the README uses.
DEFAULT_DIALECT = "calculix"

#: The element set holding every element, and the node set holding every node.
ALL_ELEMENTS_SET = "EALL"
ALL_NODES_SET = "NALL"

#: The prefix of each kind of set in the deck (names must be unique across node
#: sets, element sets and surfaces, ignoring case).
SET_PREFIXES = {"point": "N_", "cell": "E_", "edge": "S_"}


#: The first characters of every deck cadquad writes: how :func:`read_inp` knows one.
_SIGNATURE = "** cadquad:"
#: Comment lines carrying a six-node triangle mesh's quads (solvers skip ``**`` lines).
_QUADS_TAG = "**Q "


#: Every element name cadquad writes, and its cell type.
_CELL_TYPE = {
    name: kind
    for table in (PLANE_ELEMENTS, *SHELL_ELEMENTS.values())
    for kind, names in table.items()
    for name in names
}
