"""CAD read through OpenCascade (OCP) alone gives bit-identical meshes to reading through build123d.

``cadquad.cad`` reads STEP / BREP files and shapes with OCP directly (build123d's import
costs seconds). The oracle here is the reader it replaced, kept below as it was: the
same steps through build123d's own objects (``import_step``, ``shape.faces()``,
``Plane(face)``, ``edge @ 0``, ``Face(wire)``, ...). Every array of every mesh, every
set and the ``cad`` info must be equal bit for bit, over the bundled STEP parts, a
sweep of build123d shapes, and STEP files with several roots and assemblies.
"""

import os
import subprocess
import sys
import warnings
from functools import partial
from pathlib import Path

import numpy as np
import pytest

import cadquad
from cadquad import cad, errors
from cadquad.cad import occ, occ_topology

bd = pytest.importorskip("build123d")

ROOT = Path(__file__).resolve().parent.parent
MODELS = ROOT / "models" / "cad"
STEP_MODELS = sorted(MODELS.glob("*.step"))


# --- the oracle: the reader before OCP, through build123d's objects ------------------


def old_load(obj):
    if isinstance(obj, (str, os.PathLike)):
        path = os.fspath(obj)
        return bd.import_brep(path) if path.lower().endswith(".brep") else bd.import_step(path)
    if isinstance(obj, bd.Wire) or (not obj.faces() and obj.wires()):
        wires = [obj] if isinstance(obj, bd.Wire) else list(obj.wires())
        faces = [bd.Face(w) for w in wires]
        return bd.Compound(faces) if len(faces) > 1 else faces[0]
    return obj


def old_topology(shape):
    from OCP.TopExp import TopExp

    faces, all_edges, vertices = list(shape.faces()), list(shape.edges()), list(shape.vertices())
    vertex_index = {v: k for k, v in enumerate(vertices)}
    edge_index = {e: j for j, e in enumerate(all_edges)}
    edges = []
    for e in all_edges:
        a = vertex_index[bd.Vertex(TopExp.FirstVertex_s(e.wrapped, True))]
        b = vertex_index[bd.Vertex(TopExp.LastVertex_s(e.wrapped, True))]
        kind = e.geom_type.name
        radius = float(e.radius) if kind == "CIRCLE" else 0.0
        edges.append(cad.CadEdge(kind, float(e.length), a, b, partial(old_edge_points, e), radius))
    out_faces = []
    for f in faces:
        if f.geom_type == bd.GeomType.PLANE:
            loops = tuple(tuple(edge_index[e] for e in w.edges()) for w in [f.outer_wire(), *f.inner_wires()])
            plane = bd.Plane(f)
            o, z, x = (np.array(tuple(v), dtype=np.float64) for v in (plane.origin, plane.z_dir, plane.x_dir))
            # The face's tolerance came with the OCP reader (it widens validate's area check);
            # build123d has no call for it, so the oracle asks OpenCascade the same way.
            tolerance = occ_topology._max_tolerance(f.wrapped)
            out_faces.append(
                cad.CadFace(f.geom_type.name, float(f.area), loops, o, z, x, tolerance=tolerance)
            )
        else:
            out_faces.append(cad.CadFace(f.geom_type.name, float(f.area), ()))
    bb = shape.bounding_box()
    # The faces of each solid, through build123d's own solids() and faces().
    face_index = {f: i for i, f in enumerate(faces)}
    solids = tuple(tuple(face_index[f] for f in s.faces()) for s in shape.solids())
    return cad.Topology(
        tuple(out_faces),
        tuple(edges),
        np.array([tuple(v) for v in vertices], dtype=np.float64).reshape(-1, 3),
        np.array([bb.size.X, bb.size.Y, bb.size.Z], dtype=np.float64),
        solids=solids,
    )


def old_edge_points(edge, k):
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GCPnts import GCPnts_UniformAbscissa
    from OCP.TopAbs import TopAbs_REVERSED

    kind = edge.geom_type.name
    a, b = np.array(tuple(edge @ 0)), np.array(tuple(edge @ 1))
    t = np.linspace(0.0, 1.0, k + 1)
    reverse = edge.wrapped.Orientation() == TopAbs_REVERSED
    ad = BRepAdaptor_Curve(edge.wrapped)
    if kind == "LINE":
        return a + t[:, None] * (b - a)
    if kind == "CIRCLE":
        circ = ad.Circle()
        c, xa, ya = circ.Location(), circ.XAxis().Direction(), circ.YAxis().Direction()
        u0, u1 = ad.FirstParameter(), ad.LastParameter()
        if reverse:
            u0, u1 = u1, u0
        u = u0 + t * (u1 - u0)
        pts = (
            np.array([c.X(), c.Y(), c.Z()])
            + circ.Radius() * np.cos(u)[:, None] * np.array([xa.X(), xa.Y(), xa.Z()])
            + circ.Radius() * np.sin(u)[:, None] * np.array([ya.X(), ya.Y(), ya.Z()])
        )
        if np.linalg.norm(pts[0] - a) <= 1e-9 * max(1.0, float(edge.radius)):
            return pts
    u0, u1 = ad.FirstParameter(), ad.LastParameter()
    ua = GCPnts_UniformAbscissa(ad, k + 1, u0, u1, 1e-12 * max(1.0, float(edge.length)))
    if not ua.IsDone() or ua.NbPoints() != k + 1:
        d = (t * float(edge.length)).tolist()
        return np.array([tuple(v) for v in edge.positions(d, bd.PositionMode.LENGTH)])
    out = np.array([(p.X(), p.Y(), p.Z()) for p in (ad.Value(ua.Parameter(i)) for i in range(1, k + 2))])
    return out[::-1].copy() if reverse else out


# --- comparing, bit for bit ----------------------------------------------------------


def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_same_topology(new, old):
    assert same(new.vertices, old.vertices) and same(new.bbox, old.bbox)
    assert len(new.faces) == len(old.faces) and len(new.edges) == len(old.edges)
    assert new.solids == old.solids
    for f, g in zip(new.faces, old.faces, strict=True):
        assert (f.kind, f.area, f.loops) == (g.kind, g.area, g.loops)
        assert same(f.origin, g.origin) and same(f.normal, g.normal) and same(f.x_dir, g.x_dir)
    for e, g in zip(new.edges, old.edges, strict=True):
        assert (e.kind, e.length, e.start, e.end, e.radius) == (g.kind, g.length, g.start, g.end, g.radius)
        for k in (2, 7, 40):
            assert same(e.sample(k), g.sample(k))


def assert_same_mesh(new, old):
    assert same(new.points, old.points) and same(new.quads, old.quads)
    for kind in ("point_sets", "edge_sets", "cell_sets"):
        a, b = getattr(new, kind), getattr(old, kind)
        assert list(a) == list(b), kind
        for name in a:
            assert same(a[name], b[name]), (kind, name)
    for name in ("faces", "skipped", "tolerance"):
        assert getattr(new.cad, name) == getattr(old.cad, name)
    for name in ("normals", "origins", "areas", "area_slack", "curve_edges", "curve_points"):
        assert same(getattr(new.cad, name), getattr(old.cad, name)), name


def check(obj, sizes, make_old=None):
    """Mesh ``obj`` through the OCP reader and through the oracle, at each size."""
    old_obj = obj if make_old is None else make_old()
    new_topo, old_topo = cad.topology(cad.load_shape(obj)), old_topology(old_load(old_obj))
    assert_same_topology(new_topo, old_topo)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cad.NonPlanarFaceWarning)
        for h in sizes:
            assert_same_mesh(cadquad.mesh(obj, size=h), cad.mesh_topology(old_topo, size=h))
    return new_topo


# --- the sweep ---------------------------------------------------------------------


def _plate_with_holes():
    return bd.Box(40, 24, 3) - [bd.Pos(x, y) * bd.Cylinder(2.5, 3) for x in (-12, 12) for y in (-6, 6)]


def _slotted_sketch():
    with bd.BuildSketch() as sk:
        bd.Rectangle(30, 14)
        bd.SlotOverall(12, 4, mode=bd.Mode.SUBTRACT)
        with bd.Locations((9, 0)):
            bd.SlotCenterToCenter(3, 2, rotation=90, mode=bd.Mode.SUBTRACT)
    return sk.sketch


def _ellipse_face():
    with bd.BuildSketch() as sk:
        bd.Ellipse(10, 4)
        bd.Rectangle(3, 1, mode=bd.Mode.SUBTRACT)
    return sk.sketch


def _spline_face():
    with bd.BuildSketch() as sk:
        with bd.BuildLine():
            bd.Spline((0, 0), (5, 3), (10, -1), (15, 2), (20, 0))
            bd.Polyline((20, 0), (20, -8), (0, -8), (0, 0))
        bd.make_face()
    return sk.sketch


def _tilted_face():
    face = bd.Face(bd.Rectangle(20, 12).wire()) - bd.Pos(3, 1) * bd.Face(bd.Circle(2.5).wire())
    return bd.Pos(4, -2, 7) * bd.Rot(30, 15, 20) * face


def _two_face_sketch():
    with bd.BuildSketch() as sk:
        with bd.Locations((-8, 0), (8, 0)):
            bd.Rectangle(6, 4)
        with bd.Locations((8, 0)):
            bd.Circle(1, mode=bd.Mode.SUBTRACT)
    return sk.sketch


def _wire_curve():  # a Curve of two closed loops and nothing else: each becomes a face
    with bd.BuildLine() as ln:
        bd.Polyline((0, 0), (5, 0), (5, 4), (0, 4), close=True)
        bd.CenterArc((12, 2), 2, 0, 360)
    return ln.line


def _hex_flange_face():
    outline = bd.Circle(20) - bd.RegularPolygon(7, 6, major_radius=False)
    return outline - [loc * bd.Circle(2) for loc in bd.PolarLocations(14, 5)]


def _revolved_ring():
    with bd.BuildSketch(bd.Plane.XZ) as sk:
        with bd.Locations((6, 2)):
            bd.Rectangle(3, 4)
    return bd.revolve(sk.sketch, bd.Axis.Z, 270)


SHAPES = {
    "box": (lambda: bd.Box(4, 2, 1), (0.5, 0.3)),
    "plate_with_holes": (_plate_with_holes, (4.0, 2.5)),
    "filleted_box": (lambda: bd.fillet(bd.Box(10, 6, 4).edges().group_by(bd.Axis.Z)[-1], 1.2), (1.5, 1.0)),
    "chamfered_box": (lambda: bd.chamfer(bd.Box(10, 6, 4).edges().group_by(bd.Axis.Z)[0], 0.8), (1.5, 1.0)),
    "slotted_sketch": (_slotted_sketch, (2.5, 1.5)),
    "slotted_part": (lambda: bd.extrude(_slotted_sketch(), 2), (3.0, 2.0)),
    "ellipse_face": (_ellipse_face, (2.0, 1.0)),
    "spline_face": (_spline_face, (3.0, 1.5)),
    "spline_extrusion": (lambda: bd.extrude(_spline_face(), 3), (3.0, 2.0)),
    "tilted_face": (_tilted_face, (3.0, 1.5)),
    "rotated_solid": (
        lambda: bd.Pos(1, 2, 3) * bd.Rot(25, 40, 10) * (bd.Box(8, 5, 3) - bd.Cylinder(1.5, 3)),
        (1.5, 1.0),
    ),
    "mirrored_part": (
        lambda: bd.mirror(bd.Box(6, 4, 2) - bd.Pos(1, 0.5) * bd.Box(2, 1, 2), about=bd.Plane.YZ),
        (1.2, 0.7),
    ),
    "two_faces": (
        lambda: bd.Compound(
            [bd.Face(bd.Rectangle(10, 10).wire()), bd.Pos(15, 0) * bd.Face(bd.Circle(4).wire())]
        ),
        (2.0, 1.2),
    ),
    "two_face_sketch": (_two_face_sketch, (1.5, 0.8)),
    "two_solids": (
        lambda: bd.Compound([bd.Box(4, 4, 2), bd.Pos(8, 0, 0) * (bd.Cylinder(2, 3) - bd.Box(1, 1, 3))]),
        (1.2, 0.8),
    ),
    "closed_polyline": (lambda: bd.Polyline((0, 0), (6, 0), (6, 3), (3, 5), (0, 3), close=True), (1.2, 0.7)),
    "wire_curve": (_wire_curve, (1.2, 0.7)),
    "hex_flange_face": (_hex_flange_face, (4.0, 2.5)),
    "cylinder": (lambda: bd.Cylinder(3, 5), (1.2, 0.8)),  # the side is skipped
    "revolved_ring": (_revolved_ring, (1.5, 1.0)),
    "solid": (lambda: bd.Solid.make_box(3, 2, 1), (0.5, 0.35)),
    "shell": (lambda: bd.Shell(bd.Box(3, 2, 1).faces()[:3]), (0.5, 0.35)),
}


@pytest.mark.parametrize("path", STEP_MODELS, ids=[p.stem for p in STEP_MODELS])
def test_step_models_mesh_bit_identically(path):
    check(path, (8.0, 5.0))


@pytest.mark.parametrize("name", list(SHAPES))
def test_build123d_shapes_mesh_bit_identically(name):
    make, sizes = SHAPES[name]
    topo = check(make(), sizes, make_old=make)
    assert topo.faces  # the sweep meshes something


def test_an_ocp_shape_is_taken_as_its_build123d_shape():
    part = _plate_with_holes()
    warnings.simplefilter("ignore", cad.NonPlanarFaceWarning)  # its holes' walls
    assert_same_mesh(cadquad.mesh(part.wrapped, size=3.0), cadquad.mesh(part, size=3.0))
    assert cad.load_shape(part) is part.wrapped


# --- STEP files with several roots and assemblies -------------------------------------


def _write_two_roots(path):
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer

    writer = STEPControl_Writer()
    for shape in (
        bd.Box(4, 3, 2),
        bd.Pos(9, 0, 0) * bd.Rot(0, 0, 30) * (bd.Cylinder(2, 2) - bd.Box(1, 1, 2)),
    ):
        writer.Transfer(shape.wrapped, STEPControl_AsIs)
    assert writer.Write(str(path)) == IFSelect_RetDone


def _write_assembly(path):
    a = bd.Box(4, 3, 2)
    a.label = "a"
    b = bd.Pos(7, 1, 0) * bd.Rot(10, 0, 45) * (bd.Cylinder(2, 2) - bd.Box(1, 1, 2))
    b.label = "b"
    sub = bd.Compound(
        children=[bd.Pos(0, 8, 0) * bd.Box(2, 2, 2), bd.Pos(4, 8, 1) * bd.Box(1, 3, 1)], label="sub"
    )
    sub = bd.Pos(0, 0, 5) * sub
    bd.export_step(bd.Compound(children=[a, b, sub], label="top"), str(path))


@pytest.mark.parametrize("write", [_write_two_roots, _write_assembly], ids=["two_roots", "assembly"])
def test_step_files_with_several_roots_read_as_build123d_reads_them(tmp_path, write):
    path = tmp_path / "parts.step"
    write(path)
    new, old = cad.load_shape(path), bd.import_step(path)
    assert new.ShapeType() == old.wrapped.ShapeType()
    # Order and orientation of every face, edge and vertex, as build123d lists them.
    for kind, listing in (("FACE", old.faces()), ("EDGE", old.edges()), ("VERTEX", old.vertices())):
        from OCP import TopAbs

        mine = occ._edges(new) if kind == "EDGE" else occ._entities(new, getattr(TopAbs, f"TopAbs_{kind}"))
        assert [s.Orientation() for s in mine] == [s.wrapped.Orientation() for s in listing]
        assert len(mine) > 3
    topo = check(path, (1.5, 0.9))
    assert len(topo.faces) == len(old.faces())


def test_brep_files_mesh_bit_identically(tmp_path):
    path = tmp_path / "part.brep"
    bd.export_brep(SHAPES["rotated_solid"][0](), str(path))
    check(path, (1.5,))


# --- only OCP is imported --------------------------------------------------------------


def _run(code):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    return r.stdout.split()


def test_meshing_a_step_file_imports_neither_build123d_nor_matplotlib(tmp_path):
    # In a fresh process: the library call, then the command line.
    out = tmp_path / "x.inp"
    step = str(MODELS / "l_bracket.step")
    loaded = _run(
        "import sys, cadquad\n"
        f"m = cadquad.mesh({step!r}, size=8.0)\n"
        "print(len(m.quads) > 0, 'build123d' in sys.modules, 'OCP' in sys.modules)\n"
        "from cadquad.cli import main\n"
        f"rc = main(['mesh', {step!r}, '--size', '8', '-o', {str(out)!r}, '--no-picture', '-q'])\n"
        "print(rc, *[m in sys.modules for m in ('build123d', 'matplotlib')])"
    )
    assert loaded == ["True", "False", "True", "0", "False", "False"]
    assert out.stat().st_size > 0


def test_ocp_is_loaded_only_when_cad_input_arrives():
    loaded = _run(
        "import sys, cadquad, cadquad.cad\n"
        "cadquad.mesh([(0, 0), (2, 0), (2, 1), (0, 1)], size=0.5)\n"
        "print('OCP' in sys.modules)"
    )
    assert loaded == ["False"]


# --- errors ----------------------------------------------------------------------------


def test_an_unreadable_step_file_prints_nothing_and_says_so(tmp_path, capfd):
    from OCP.Message import Message

    path = tmp_path / "bad.step"
    path.write_text("ISO-10303-21;\nthis is not a step file\n")
    printers = Message.DefaultMessenger_s().Printers().Length()
    with pytest.raises(
        errors.FormatError, match=r"could not read .*bad\.step.* as STEP: OpenCascade could not parse"
    ):
        cadquad.mesh(path, size=1.0)
    out, err = capfd.readouterr()
    assert "StepFile" not in out + err and out + err == ""  # OpenCascade printed "**** ERR StepFile" here
    assert Message.DefaultMessenger_s().Printers().Length() == printers  # its printers are back


def test_an_empty_or_bad_cad_file_gets_one_clear_error(tmp_path, capfd):
    empty = tmp_path / "empty.stp"
    empty.write_bytes(b"")
    with pytest.raises(errors.FormatError, match=r"empty\.stp.* as STP: the file is empty"):
        cadquad.mesh(empty, size=1.0)
    bad = tmp_path / "bad.brep"
    bad.write_text("nonsense")
    with pytest.raises(errors.FormatError, match=r"bad\.brep.* as BREP: .*not an OpenCascade BREP file"):
        cadquad.mesh(bad, size=1.0)
    out, err = capfd.readouterr()
    assert out + err == ""  # BRepTools printed "File was not written with this version of the topology"


def test_a_non_planar_wire_is_a_domain_error_with_the_distance():
    # build123d raised a bare ValueError ("Cannot build face(s): wires not planar").
    wire = bd.Polyline((0, 0, 0), (1, 0, 0), (1, 1, 1), (0, 1, 0), close=True)
    with pytest.raises(
        errors.DomainError, match=r"the wire is not planar: it is up to 0\.25\d* off the plane"
    ):
        cadquad.mesh(wire, size=0.3)


def test_wire_errors_are_as_before():
    with pytest.raises(
        errors.DomainError, match=r"the wire is open: its ends are 1\.41421 apart, at \(0, 0, 0\)"
    ):
        cadquad.mesh(bd.Polyline((0, 0), (1, 0), (1, 1)), size=0.1)
    tilted = bd.Rot(20, 30, 0) * bd.Polyline((0, 0), (2, 2), (2, 0), (0, 2), close=True)
    with pytest.raises(
        errors.SelfIntersectionError, match=r"crosses itself near \(0\.866025, 1\.1107, -0\.127826\)"
    ):
        cadquad.mesh(tilted, size=0.2)


def test_not_a_shape_is_named():
    with pytest.raises(
        errors.DomainError, match=r"expected a build123d or OCP shape or a CAD file path, got ShapeList"
    ):
        cad.load_shape(bd.Box(1, 1, 1).faces())
    with pytest.raises(errors.DomainError, match="no faces to mesh"):
        cadquad.mesh(bd.Compound([]), size=0.1)
