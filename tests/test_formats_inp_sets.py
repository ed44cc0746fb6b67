"""Sets without repeated members, unique deck names, and ``cadquad.read`` of every deck
cadquad writes (issue 11). The CalculiX runs on these decks are in ``test_formats_calculix.py``."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import cadquad
from cadquad import errors, models
from cadquad.cad import NonPlanarFaceWarning
from cadquad.cli import main

CAD = Path(__file__).resolve().parent.parent / "models" / "cad"
STEPS = sorted(p.stem for p in CAD.glob("*.step"))
POLYGONS = sorted(n for n in models.names() if n not in models.ALIASES)


def cad_mesh(name: str, size: float = 4.0) -> cadquad.QuadMesh:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPlanarFaceWarning)  # the cylinders of the solids
        return cadquad.mesh(CAD / f"{name}.step", size=size)


def lifted(p: np.ndarray) -> np.ndarray:
    return p if p.shape[1] == 3 else np.column_stack([p, np.zeros(len(p))])


def assert_no_repeats(m: cadquad.QuadMesh) -> None:
    """Independently of validate(): each set's members are distinct."""
    for kind, sets in (("point", m.point_sets), ("cell", m.cell_sets)):
        for name, members in sets.items():
            assert len(np.unique(members)) == len(members), (kind, name)
    for name, e in m.edge_sets.items():
        assert len(np.unique(np.sort(e, axis=1), axis=0)) == len(e), ("edge", name)


# -- no set lists a member twice --------------------------------------------------------


@pytest.mark.parametrize("name", STEPS)
@pytest.mark.parametrize("order", ["quad", "quad8"])
def test_cad_sets_list_each_member_once(name, order):
    m = cad_mesh(name)
    m = m if order == "quad" else m.second_order(order)
    assert_no_repeats(m)
    m.validate()


@pytest.mark.parametrize("name", POLYGONS)
@pytest.mark.parametrize("scheme", ["quads", "fan", "mapped"])
def test_model_sets_list_each_member_once(name, scheme):
    m = cadquad.mesh(name, divisions=4, scheme=scheme)
    for kind in ["quad", "quad8", "quad9"] + (["triangle6"] if m.triangles6 is not None else []):
        assert_no_repeats(m if kind == "quad" else m.second_order(kind))


def test_a_closed_edge_lists_its_seam_once_and_every_node_of_its_ring():
    m = cad_mesh("fillet_sketch", size=3.0)
    hole = m.point_sets["edge_10"]  # the Ø16 hole: one closed circular edge
    ring = np.unique(m.edge_sets["edge_10"])
    assert len(hole) == len(ring) == len(m.edge_sets["edge_10"])  # a ring: as many nodes as edges
    assert np.array_equal(np.sort(hole), ring)
    assert np.allclose(np.linalg.norm(m.points[hole, :2] - (-18.0, 6.0), axis=1), 8.0)
    q8 = m.second_order("quad8")
    ring8 = q8.point_sets["edge_10"]  # corner, mid-edge node, corner, ..., the closing mid-edge node
    assert len(ring8) == 2 * len(hole) and len(np.unique(ring8)) == len(ring8)
    assert np.array_equal(ring8[0::2], hole)
    assert np.allclose(np.linalg.norm(q8.points[ring8, :2] - (-18.0, 6.0), axis=1), 8.0)


def test_validate_reports_repeated_members():
    m = cadquad.mesh("unit_square", divisions=2, scheme="quads")
    bad = cadquad.QuadMesh(
        m.points,
        m.quads,
        point_sets={"ring": [0, 1, 2, 0]},
        cell_sets={"twice": [3, 1, 3]},
        edge_sets={"back": [[0, 1], [1, 0]]},
    )
    with pytest.raises(errors.InvalidMeshError) as info:
        bad.validate()
    text = str(info.value)
    assert "point set 'ring' lists 1 node(s) more than once (4 members, 3 distinct), first node 0" in text
    assert "cell set 'twice' lists 1 cell(s) more than once (3 members, 2 distinct), first cell 3" in text
    assert (
        "edge set 'back' lists 1 edge(s) more than once (2 members, 1 distinct), first edge (nodes 0, 1)"
        in text
    )


# -- names unique in the deck -------------------------------------------------------------


@pytest.mark.parametrize("name", STEPS)
def test_deck_names_are_unique_ignoring_case(name, tmp_path):
    m = cad_mesh(name)
    f = tmp_path / "m.inp"
    m.write(f)
    text = f.read_text()
    names = re.findall(r"^\*(?:NSET, NSET|ELSET, ELSET|SURFACE, TYPE=ELEMENT, NAME)=(\w+)", text, flags=re.M)
    names += re.findall(r"^\*ELEMENT, .*ELSET=(\w+)", text, flags=re.M)
    upper = [n.upper() for n in names]
    assert len(set(upper)) == len(upper)
    want = (
        ["NALL", "EALL"]
        + [f"N_{k}" for k in m.point_sets]
        + [f"E_{k}" for k in m.cell_sets]
        + [f"S_{k}" for k in m.edge_sets]
    )
    assert sorted(names) == sorted(want)
    assert {k for k in m.point_sets} & {k for k in m.cell_sets} & {k for k in m.edge_sets}  # why prefixes


# -- reading back ---------------------------------------------------------------------------


def written_numbers(f: Path) -> np.ndarray:
    """The *NODE block's coordinates as Python's float() reads them."""
    lines = f.read_text().splitlines()
    i = lines.index("*NODE") + 1
    j = next(k for k in range(i, len(lines)) if lines[k].startswith("*"))
    return np.array([[float(v) for v in ln.split(",")[1:]] for ln in lines[i:j]])


def assert_read_back(m: cadquad.QuadMesh, f: Path, *, shell: bool) -> cadquad.QuadMesh:
    back = cadquad.read(f)
    assert back.element_type == m.element_type
    assert np.array_equal(back.cells[1], m.cells[1])
    assert np.array_equal(back.quads, m.quads)
    # Points: exactly the numbers in the file, 2-D for plane elements, 3-D for shells.
    assert back.points.shape[1] == (3 if shell else 2)
    xyz = written_numbers(f)
    assert np.array_equal(back.points, xyz if shell else xyz[:, :2])
    # ... which hold the mesh's coordinates to the writer's 18 digits.
    assert np.abs(xyz - lifted(m.points)).max() <= 1e-16 * np.abs(m.points).max()
    for mine, theirs in ((m.point_sets, back.point_sets), (m.cell_sets, back.cell_sets)):
        assert list(theirs) == list(mine)  # the original names, in order
        for k, v in mine.items():
            assert np.array_equal(theirs[k], v), k
    assert list(back.edge_sets) == list(m.edge_sets)
    for k, e in m.edge_sets.items():
        assert np.array_equal(
            np.unique(np.sort(back.edge_sets[k], axis=1), axis=0), np.unique(np.sort(e, axis=1), axis=0)
        )
    return back


@pytest.mark.parametrize(
    ("kind", "options", "shell"),
    [
        ("quad", {}, False),
        ("quad", dict(element="S4"), True),
        ("quad", dict(element="S4", dialect="abaqus"), True),
        ("quad8", {}, False),  # CPS8: meshio's reader exits the process on it
        ("quad8", dict(element="S8"), True),
        ("quad8", dict(element="S8R", dialect="abaqus"), True),
        ("quad9", dict(element="S9R5", dialect="abaqus"), True),
        ("triangle6", {}, False),
        ("triangle6", dict(element="S6"), True),
        ("triangle6", dict(element="STRI65", dialect="abaqus"), True),
    ],
)
def test_read_every_deck_cadquad_writes(kind, options, shell, tmp_path):
    m = cadquad.mesh("six_sided", divisions=4, scheme="quads")
    m = m if kind == "quad" else m.second_order(kind)
    f = tmp_path / "m.inp"
    m.write(f, **options)
    back = assert_read_back(m, f, shell=shell)
    if kind == "triangle6":  # the paper's triangles, their centroids included
        assert np.array_equal(back.triangles6, m.triangles6)


@pytest.mark.parametrize("name", STEPS)
@pytest.mark.parametrize("order", ["quad", "quad8"])
def test_read_cad_decks(name, order, tmp_path):
    m = cad_mesh(name)
    m = m if order == "quad" else m.second_order(order)
    f = tmp_path / "m.inp"
    m.write(f)
    flat = bool(np.all(m.points[:, 2] == 0))
    back = assert_read_back(m, f, shell=not flat)
    assert back.points.shape[1] == (2 if flat else 3)


def test_read_a_mirrored_deck(tmp_path):
    import build123d as bd

    m = cadquad.mesh(bd.Plane.XY.reverse() * (bd.Rectangle(10, 4) - bd.Circle(1)), size=0.5)
    assert m.cad.normals[0][2] == -1.0 and np.all(m.points[:, 2] == 0)
    f = tmp_path / "m.inp"
    m.write(f)
    text = f.read_text()
    assert f"** {len(m.quads)} elements clockwise in x-y" in text and "TYPE=CPS4" in text
    back = cadquad.read(f)
    assert np.array_equal(back.quads, m.quads[:, [0, 3, 2, 1]])
    xy = back.points[back.quads]  # counter-clockwise in x-y, as plane elements must be
    nxt = np.roll(xy, -1, axis=1)
    assert np.all((xy[..., 0] * nxt[..., 1] - nxt[..., 0] * xy[..., 1]).sum(axis=1) > 0)
    for k, e in m.edge_sets.items():  # the surfaces still hold the mesh's side edges
        assert np.array_equal(
            np.unique(np.sort(back.edge_sets[k], axis=1), axis=0), np.unique(np.sort(e, axis=1), axis=0)
        )
    q8 = m.second_order("quad8")
    q8.write(f)
    assert np.array_equal(cadquad.read(f).cells[1], q8.cells[1][:, [0, 3, 2, 1, 7, 6, 5, 4]])


def test_read_errors_name_the_file(tmp_path):
    m = cadquad.mesh("six_sided", divisions=4, scheme="quads").second_order("quad8")
    f = tmp_path / "m.inp"
    m.write(f)
    foreign = tmp_path / "foreign.inp"  # not cadquad's: meshio's reader, which exits on CPS8
    foreign.write_text(f.read_text().split("\n", 1)[1])
    with pytest.raises(
        errors.FormatError, match=r"foreign\.inp.*through meshio.*Element type not available: CPS8"
    ):
        cadquad.read(foreign)
    cut = tmp_path / "cut.inp"  # cut short in the middle of the elements
    text = f.read_text()
    cut.write_text(text[: text.index("*ELEMENT") + 200])
    with pytest.raises(errors.FormatError, match=r"cut\.inp"):
        cadquad.read(cut)
    odd = tmp_path / "odd.inp"
    odd.write_text(text.replace("TYPE=CPS8", "TYPE=C3D20"))
    with pytest.raises(errors.FormatError, match=r"odd\.inp.*element type C3D20 is not one cadquad writes"):
        cadquad.read(odd)


def test_read_keeps_an_appended_analysis_and_hand_written_sets(tmp_path):
    m = cadquad.mesh("six_sided", divisions=4, scheme="quads")
    f = tmp_path / "m.inp"
    m.write(f)
    with open(f, "a") as out:
        out.write(
            "*NSET, NSET=corner\n1\n*MATERIAL, NAME=STEEL\n*ELASTIC\n210000., 0.3\n*STEP\n*STATIC\n*END STEP\n"
        )
    back = cadquad.read(f)
    assert np.array_equal(back.point_sets["corner"], [0])
    assert sorted(back.point_sets) == sorted([*m.point_sets, "corner"])


# -- the command line ----------------------------------------------------------------------


def test_cli_element_and_dialect(tmp_path, capsys):
    out = tmp_path / "six.inp"
    assert (
        main(
            [
                "mesh",
                "six_sided",
                "-n",
                "4",
                "--scheme",
                "quads",
                "-o",
                str(out),
                "--no-picture",
                "-q",
                "--element",
                "cpe4",
            ]
        )
        == 0
    )
    assert "*ELEMENT, TYPE=CPE4, ELSET=EALL" in out.read_text()
    args = ["mesh", "six_sided", "-n", "4", "-o", str(out), "--no-picture", "-q", "--element", "S4"]
    assert main([*args, "--dialect", "abaqus"]) == 0
    text = out.read_text()
    assert "*ELEMENT, TYPE=S4, ELSET=EALL" in text and "(abaqus)" in text
    assert re.search(r"^\d+, E\d$", text, flags=re.M)  # Abaqus' shell edge labels
    assert main(args) == 0
    assert re.search(r"^\d+, S[3-6]$", out.read_text(), flags=re.M) and "(calculix)" in out.read_text()


@pytest.mark.parametrize(
    "extra", [["--element", "S4"], ["--dialect", "abaqus"], ["--element", "CPS4", "--dialect", "calculix"]]
)
def test_cli_refuses_deck_options_for_other_outputs(tmp_path, capsys, extra):
    out = tmp_path / "six.obj"
    assert main(["mesh", "six_sided", "-o", str(out), "--no-picture", *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "only apply to .inp output" in err[0] and "six.obj" in err[0]
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_cli_bad_element_is_one_line(tmp_path, capsys):
    out = tmp_path / "six.inp"
    assert main(["mesh", "six_sided", "-o", str(out), "--no-picture", "--element", "S8"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'S8' does not fit quad cells" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_cad_deck_reads_back_each_edge_once(tmp_path):
    """An edge between two faces is on its surface twice (once per face's element); the
    read edge set listed it twice."""
    from cadquad.quadmesh import repeated_set_members

    m = cadquad.mesh(Path(__file__).resolve().parent.parent / "models" / "cad" / "l_bracket.step", size=8)
    m.write(tmp_path / "x.inp")
    back = cadquad.read(tmp_path / "x.inp")
    assert repeated_set_members(back) == []
    for name, edges in m.edge_sets.items():
        a = np.sort(np.sort(np.asarray(edges), axis=1), axis=0)
        b = np.sort(np.sort(np.asarray(back.edge_sets[name]), axis=1), axis=0)
        assert np.array_equal(a, b), name
