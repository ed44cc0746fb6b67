"""The FreeCAD plugin (plugins/freecad), in the real FreeCAD: no mocks.

pytest drives FreeCAD as a subprocess. A session fixture runs the plugin's own
``install.sh`` into a temporary FreeCAD user folder and venv (as a user would, over
FreeCAD's system Python), then each test runs a script of ``tests/freecad`` in
``freecadcmd`` (or, for the GUI command, in ``freecad`` under Xvfb) and checks what
it reports: the FemMesh FreeCAD holds, FreeCAD's own search for the nodes on each
CAD edge, and a CalculiX analysis run by FreeCAD's FEM workbench.

FreeCAD must be installed (``apt-get install -y freecad xvfb xauth``; ``.ci/run``
does it); when it is missing these tests fail, they do not skip.
"""

import json
import os
import re
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

import cadquad
from cadquad.cad import NonPlanarFaceWarning

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = Path(__file__).resolve().parent / "freecad"


def _exe(name: str) -> str:
    exe = shutil.which(name)
    assert exe, (
        f"{name} is not on PATH; install FreeCAD (Debian/Ubuntu: apt-get install -y freecad xvfb xauth). "
        "These tests must run, not skip."
    )
    return exe


@pytest.fixture(scope="session")
def freecad_env(tmp_path_factory):
    """The environment of a FreeCAD with the plugin installed by its install.sh."""
    _exe("freecadcmd")
    base = tmp_path_factory.mktemp("freecad")
    env = dict(os.environ, FREECAD_USER_DATA=f"{base / 'user'}/", CADQUAD_FREECAD_VENV=str(base / "venv"))
    # Twice: running install.sh again updates what it made (and a broken venv it finds
    # is made afresh, which the second run exercises once the first venv's pip is gone).
    for run in range(2):
        if run:
            shutil.rmtree(base / "venv" / "lib" / "python3.11" / "site-packages" / "pip", ignore_errors=True)
        r = subprocess.run(
            ["bash", str(ROOT / "plugins/freecad/install.sh")],
            env=env,
            capture_output=True,
            text=True,
            timeout=900,
        )
        assert r.returncode == 0, r.stdout + r.stderr
        assert re.search(r"^FreeCAD \d+\.\d+\.\d+: Python 3\.\d+, numpy ", r.stdout, flags=re.M), r.stdout
        assert "installed: cadquad" in r.stdout, r.stdout
        # Debian 12's FreeCAD has numpy 1.24, for which install.sh pins a numba.
        assert "compiled smoothing: numba==" in r.stdout, r.stdout + r.stderr
    assert (base / "user" / "Mod" / "CadQuad").resolve() == ROOT / "plugins/freecad/CadQuad"
    assert (base / "user" / "QuadMeshSelectedFaces.FCMacro").exists()
    return env


def _run(cmd, env, timeout=600) -> str:
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout, errors="replace")
    out = r.stdout + r.stderr
    assert r.returncode == 0, out[-4000:]
    return out


def _result(out: str) -> dict:
    found = re.findall(r"CADQUAD-RESULT (\{.*\})", out)
    assert found, out[-4000:]
    return json.loads(found[-1])


def _mesh_part(env, tmp_path, case, size, order=1, faces=None):
    npz = tmp_path / f"{case}.npz"
    run_env = dict(
        env, CADQUAD_CASE=case, CADQUAD_SIZE=str(size), CADQUAD_ORDER=str(order), CADQUAD_OUT=str(npz)
    )
    run_env["CADQUAD_FACES"] = json.dumps(faces)
    out = _run([_exe("freecadcmd"), str(SCRIPTS / "mesh_part.py")], run_env)
    assert "CADQUAD-DONE Fem::FemMeshObject" in out, out[-4000:]
    return dict(np.load(npz)), out


def _build123d_twin(case):
    """The same part built with build123d, meshed by cadquad's build123d path: the
    FreeCAD plugin's counts should match it (the edges divide the same way; only the
    loops' starting vertices may differ)."""
    import build123d as bd

    if case == "plate":
        part = bd.Box(100, 60, 5, align=bd.Align.MIN)
        for x, y, r in [(20, 15, 5), (80, 15, 5), (20, 45, 5), (80, 45, 5), (50, 30, 12)]:
            part -= bd.Pos(x, y, 0) * bd.Cylinder(
                r, 5, align=(bd.Align.CENTER, bd.Align.CENTER, bd.Align.MIN)
            )
    else:
        pts = [(0, 0), (60, 0), (60, 8), (8, 8), (8, 40), (0, 40)]
        part = bd.extrude(bd.Face(bd.Polyline(*pts, close=True)), 30)
        part -= bd.Pos(30, 0, 10) * bd.Box(12, 8, 10, align=bd.Align.MIN)
    return part


def _sides(elems):
    """Each element's sides as (node, node) pairs, in the element's direction; an
    8-node quad's sides are its eight halves, corner to mid-edge node to corner."""
    ring = elems if elems.shape[1] == 4 else elems[:, [0, 4, 1, 5, 2, 6, 3, 7]]
    return np.stack([ring, np.roll(ring, -1, axis=1)], axis=-1).reshape(-1, 2)


def _check_common(d, scale):
    """What every plugin mesh must satisfy, as FreeCAD holds it."""
    assert str(d["type_id"]) == "Fem::FemMeshObject"
    nodes, ids, elems = d["nodes"], d["node_ids"], d["elems"]
    assert np.array_equal(ids, np.arange(1, len(ids) + 1))
    assert len(d["elem_ids"]) == int(d["quads"])
    # No duplicate nodes: conforming across shared edges means shared nodes.
    assert not cKDTree(nodes).query_pairs(1e-9 * scale)
    # Every element on exactly one meshed face, by FreeCAD's own search.
    on_face = np.concatenate([d[f"elems_face{i}"] for i in d["meshed"]])
    assert np.array_equal(np.sort(on_face), np.sort(d["elem_ids"]))
    # Area per face, from the quads' corners (two triangles each).
    p = nodes[elems[:, :4] - 1]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]) + np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0])
    for k, i in enumerate(d["meshed"]):
        sel = np.searchsorted(d["elem_ids"], d[f"elems_face{i}"])
        normal = d["face_normals"][k]
        signed = 0.5 * cross[sel] @ normal
        # Oriented with the face's outward normal: every quad counter-clockwise about it.
        assert (cross[sel] @ normal > 0).all(), f"face {i}: clockwise quads"
        assert signed.sum() == pytest.approx(d["face_areas"][k], rel=2e-3)
    # Every node FreeCAD finds on a CAD edge is on it (measured by FreeCAD), and the
    # nodes it finds run along the edge as a chain of mesh sides: none is missed.
    uniq, count = np.unique(np.sort(_sides(elems), axis=1), axis=0, return_counts=True)
    for j in d["edges"]:
        found, dist = d[f"found_edge{j}"], d[f"dist_edge{j}"]
        assert len(found) >= 2, f"edge {j}: FreeCAD finds {len(found)} nodes on it"
        assert dist.max() < 1e-9 * scale, f"edge {j}: a node {dist.max():.3g} off it"
        chain = int(np.isin(uniq, found).all(axis=1).sum())
        closed = len(found) >= 3 and chain == len(found)
        assert chain == len(found) - 1 or closed, f"edge {j}: {len(found)} nodes but {chain} sides along it"
    # Every boundary side of the mesh lies on a CAD edge.
    assert count.max() <= 2  # conforming: no side in three quads
    on_edges = np.concatenate([d[f"found_edge{j}"] for j in d["edges"]])
    assert np.isin(uniq[count == 1], on_edges).all()
    return uniq, count


def test_plate_with_holes(freecad_env, tmp_path):
    d, out = _mesh_part(freecad_env, tmp_path, "plate", 3.0)
    # The six planar faces meshed, the five cylinders skipped and named in FreeCAD's words.
    assert len(d["meshed"]) == 6
    assert "5 non-planar face(s) not meshed: Face7 (CYLINDER)" in out
    _check_common(d, 100.0)
    assert int(d["quads"]) == pytest.approx(3036, rel=0.02)  # fingerprint
    with pytest.warns(UserWarning, match="5 non-planar face"):
        twin = cadquad.mesh(_build123d_twin("plate"), size=3.0)
    assert int(d["quads"]) == pytest.approx(len(twin.quads), rel=0.02)
    assert len(d["nodes"]) == pytest.approx(len(twin.points), rel=0.02)
    assert float(d["min_sj"]) > 0.5 and float(d["mean_sj"]) > 0.9


def test_l_bracket_is_watertight(freecad_env, tmp_path):
    d, _ = _mesh_part(freecad_env, tmp_path, "bracket", 2.0)
    assert len(d["meshed"]) == 12  # 8 around the L, 4 in the window
    uniq, count = _check_common(d, 60.0)
    # A closed solid of planar faces: every side in exactly two quads, opposite ways ...
    assert (count == 2).all()
    s = _sides(d["elems"])
    assert len(np.unique(s, axis=0)) == len(s)
    # ... enclosing the part's volume (divergence theorem over the outward quads).
    p = d["nodes"][d["elems"][:, :4] - 1]
    vol = (
        sum(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, a], p[:, b])).sum() for a, b in ((1, 2), (2, 3))) / 6
    )
    assert vol == pytest.approx(float(d["volume"]), rel=1e-9)
    assert int(d["quads"]) == pytest.approx(2208, rel=0.02)  # fingerprint
    twin = cadquad.mesh(_build123d_twin("bracket"), size=2.0)
    assert int(d["quads"]) == pytest.approx(len(twin.quads), rel=0.02)
    assert len(d["nodes"]) == pytest.approx(len(twin.points), rel=0.02)


def test_selected_faces_and_eight_node_quads(freecad_env, tmp_path):
    d, _ = _mesh_part(freecad_env, tmp_path, "plate", 3.0, order=2, faces=["Face6", "Face2"])
    assert sorted(d["meshed"].tolist()) == [1, 5]
    assert d["elems"].shape[1] == 8
    _check_common(d, 100.0)
    # Mid-edge nodes halfway along their sides (straight faces here, on the circles for holes).
    corners = d["nodes"][d["elems"][:, :4] - 1]
    mids = d["nodes"][d["elems"][:, 4:] - 1]
    chord_mid = 0.5 * (corners + np.roll(corners, -1, axis=1))
    assert np.abs(mids - chord_mid).max() < 0.05 * 3.0


def test_many_shapes_and_the_step_models(freecad_env):
    """Fillets, chamfers, an ellipse, a B-spline, a tilted plane, a compound, a reversed
    face, a thin slot, a PartDesign body, and models/cad's STEP files read by FreeCAD's own importer: each
    meshed, its area that of its planar faces, no edge over the size, no bad quad; and
    the STEP models as cadquad meshes them through build123d."""
    env = dict(freecad_env, CADQUAD_MODELS=str(ROOT / "models" / "cad"))
    r = _result(_run([_exe("freecadcmd"), str(SCRIPTS / "sweep.py")], env))
    assert len(r) == 16
    for name, c in r.items():
        assert isinstance(c, dict), f"{name}: {c}"
        assert c["fem_quads"] == c["quads"] > 0, name
        assert c["faces"] == c["planar"], name
        assert abs(c["area"] - c["planar_area"]) <= c["slack"] + 1e-9 * c["planar_area"], name
        assert c["longest"] <= c["size"] * (1 + 1e-9), name
        assert c["min_sj"] > 0.4, name
        if name.startswith("step:"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", NonPlanarFaceWarning)
                twin = cadquad.mesh(ROOT / "models" / "cad" / name[5:], size=c["size"])
            assert len(twin.cad.faces) == c["faces"], name
            assert twin.area == pytest.approx(c["area"], rel=1e-9), name
            assert c["quads"] == pytest.approx(len(twin.quads), rel=0.03), name


def test_a_sketch_gives_the_faces_its_wires_bound(freecad_env, tmp_path):
    script = tmp_path / "sketch.py"
    script.write_text(
        "import json, math, FreeCAD, Part, Sketcher, CadQuadFreeCAD\n"
        "from FreeCAD import Vector as V\n"
        "doc = FreeCAD.newDocument('sketch')\n"
        "def sketch(name, closed):\n"
        "    sk = doc.addObject('Sketcher::SketchObject', name)\n"
        "    pts = [V(0, 0, 0), V(40, 0, 0), V(40, 20, 0), V(0, 20, 0)]\n"
        "    for a, b in list(zip(pts, pts[1:] + pts[:1]))[: 4 if closed else 3]:\n"
        "        sk.addGeometry(Part.LineSegment(a, b))\n"
        "    sk.addGeometry(Part.Circle(V(20, 10, 0), V(0, 0, 1), 5))\n"
        "    doc.recompute()\n"
        "    return sk\n"
        "sk = sketch('Plate', True)\n"
        "m = CadQuadFreeCAD.mesh(sk.Shape, size=2.0)\n"
        "mesh_obj = CadQuadFreeCAD.mesh_faces(sk, size=2.0)\n"
        "found = [len(mesh_obj.FemMesh.getNodesByEdge(e)) for e in sk.Shape.Edges]\n"
        "out = dict(quads=mesh_obj.Quads, faces=list(mesh_obj.Faces), area=m.area, slack=m.cad.area_slack.sum(),\n"
        "           exact=800 - 25 * math.pi, found=found)\n"
        "try:\n"
        "    CadQuadFreeCAD.mesh_faces(sketch('Open', False), size=2.0)\n"
        "except ValueError as exc:\n"
        "    out['open'] = str(exc)\n"
        "print('CADQUAD-RESULT ' + json.dumps(out))\n"
    )
    r = _result(_run([_exe("freecadcmd"), str(script)], freecad_env))
    assert r["faces"] == ["Face1"] and r["quads"] > 0
    assert abs(r["area"] - r["exact"]) <= r["slack"] + 1e-9  # the hole is a hole
    # FEM constraints can reference the sketch's own edges: FreeCAD finds the nodes on each.
    assert len(r["found"]) == 5 and min(r["found"]) >= 3
    assert "wire 1 of its 2 is open: its ends are 20 apart" in r["open"]


def test_bad_input_is_named(freecad_env, tmp_path):
    script = tmp_path / "bad.py"
    script.write_text(
        "import json, FreeCAD, Part, CadQuadFreeCAD\n"
        "doc = FreeCAD.newDocument('bad')\n"
        "obj = doc.addObject('Part::Feature', 'Can')\n"
        "obj.Shape = Part.makeCylinder(5, 10)\n"
        "out = {}\n"
        "for key, faces, kw in [('curved', ['Face1'], {}), ('unknown', ['Face9'], {}), ('name', ['Top'], {}),\n"
        "                       ('size', None, {'size': -1.0})]:\n"
        "    try:\n"
        "        CadQuadFreeCAD.mesh_faces(obj, faces, **(kw or {'size': 1.0}))\n"
        "        out[key] = 'no error'\n"
        "    except Exception as exc:\n"
        "        out[key] = f'{type(exc).__name__}: {exc}'\n"
        "out['objects'] = [o.TypeId for o in doc.Objects]\n"
        "print('CADQUAD-RESULT ' + json.dumps(out))\n"
    )
    r = _result(_run([_exe("freecadcmd"), str(script)], freecad_env))
    assert "not planar: Face1 (CYLINDER)" in r["curved"]
    assert "there is no Face9: the shape has 3 faces" in r["unknown"]
    assert "'Top' is not a face name" in r["name"]
    assert "size must be a positive" in r["size"]
    assert r["objects"] == ["Part::Feature"]  # nothing half-made


@pytest.mark.parametrize("order, element", [(1, "S4"), (2, "S8")])
def test_calculix_tension_through_freecad_fem(freecad_env, tmp_path, order, element):
    _exe("ccx")
    work = tmp_path / "ccx"
    work.mkdir()  # FemToolsCcx needs it to exist
    env = dict(freecad_env, CADQUAD_WORKDIR=str(work), CADQUAD_ORDER=str(order), CADQUAD_SIZE="4")
    r = _result(_run([_exe("freecadcmd"), str(SCRIPTS / "tension.py")], env))
    assert r["problems"] == "" and r["rc"] == 0 and r["n_results"] == 1, r
    assert r["element_types"] == [element]
    assert r["clamped_max"] == 0.0
    ux = np.array(r["end_ux"])
    assert len(ux) >= 3
    # The pulled edge moves F L / (E A): within 1 %, and evenly.
    assert ux.mean() == pytest.approx(r["expected"], rel=0.01)
    assert np.ptp(ux) < 1e-3 * r["expected"]


def test_gui_command_under_xvfb(freecad_env, tmp_path):
    shot = tmp_path / "quadmesh.png"
    env = dict(freecad_env, CADQUAD_SHOT=str(shot), CADQUAD_SIZE="2.5", QTWEBENGINE_DISABLE_SANDBOX="1")
    cmd = [
        _exe("xvfb-run"),
        "-a",
        "-s",
        "-screen 0 1600x1000x24",
        _exe("freecad"),
        str(SCRIPTS / "gui_command.py"),
    ]
    out = _run(cmd, env)
    r = json.loads(Path(f"{shot}.json").read_text())
    # The report view says what was made, how fast and how good.
    assert re.search(
        r"CadQuad: \d+ quads on 2 faces of Plate in [0-9.]+ s, scaled Jacobian worst 0\.\d+", out
    ), out[-3000:]
    assert "error" not in r, r.get("error")
    assert r["accepted"] and r["type_id"] == "Fem::FemMeshObject"
    assert sorted(r["panel_faces"]) == sorted(r["faces"]) and len(r["faces"]) == 2
    assert r["quads"] > 500
    assert r["after_undo"] == ["Part::Feature"]  # Edit > Undo takes the mesh away again
    assert r["curved_accepted"] is False and r["curved_objects"] == ["Part::Feature"]
    assert len(r["curved_said"]) == 1 and "not planar: Face7 (CYLINDER)" in r["curved_said"][0]
    # The refinement fields: near the selected edge and curved face, which is not meshed.
    assert r["refine_accepted"] and not r["refine_said"], r["refine_said"]
    assert r["refine_panel_near"] == [r["refine_edge"], r["refine_bore"]] == r["refine_near"]
    assert sorted(r["refine_panel_faces"]) == sorted(r["top"]) == sorted(r["refine_faces"])
    assert r["refine_size"] == 0.6 and r["refine_growth"] == 1.25
    # Refined: clearly finer (3557 against 1752 with the graded quadtree's sqrt 2 levels,
    # which made the refined mesh less over-fine than the 2x this asked before).
    assert r["refine_quads"] > 1.5 * r["quads"]
    assert shot.stat().st_size > 10_000 and shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_readme_freecad_example_runs(freecad_env, tmp_path):
    readme = (ROOT / "README.md").read_text()
    code = [c for c in re.findall(r"```python\n(.*?)```", readme, flags=re.S) if "CadQuadFreeCAD" in c]
    assert len(code) == 1
    script = tmp_path / "readme_example.py"
    script.write_text(
        "import json, FreeCAD, Part\n"
        "doc = FreeCAD.newDocument('readme')\n"
        "part_obj = doc.addObject('Part::Feature', 'Part')\n"
        "part_obj.Shape = Part.makeBox(40, 20, 10).cut(Part.makeCylinder(4, 10, FreeCAD.Vector(20, 10, 0)))\n"
        + code[0]
        + "\nprint('CADQUAD-RESULT ' + json.dumps(dict(faces=list(mesh_obj.Faces), "
        "quads=mesh_obj.FemMesh.QuadrangleCount, nodes=mesh_obj.FemMesh.NodeCount, order=mesh_obj.Order)))\n"
    )
    r = _result(_run([_exe("freecadcmd"), str(script)], freecad_env))
    assert r["faces"] == ["Face2", "Face6"] and r["order"] == 2 and r["quads"] > 0


def test_refine_near_a_bore_and_an_edge(freecad_env):
    """The plugin's refinement: finer near the bore's wall (a curved face) and a straight
    edge, measured in 3-D; the promise kept; what made it recorded; bad names named."""
    r = _result(_run([_exe("freecadcmd"), str(SCRIPTS / "refine.py")], freecad_env))
    assert "error" not in r, r.get("error")
    assert r["graded"] > 2 * r["plain"]
    assert r["worst_ratio"] <= 1.25 + 0.01  # EDGE_SLACK, against sizes sampled every refine_size / 4
    assert r["near_bore_longest"] < 0.8 * 1.3 and r["far_longest"] > 2.5
    assert r["refine_near"] == [r["bore"], r["edge"]] and r["refine_size"] == 0.8 and r["growth"] == 1.2
    assert r["bore"] not in r["faces"] and r["min_sj"] > 0.2
    assert "there is no Edge999: the shape has" in r["bad_Edge999"]
    assert "'Wire1' is not a sub-shape name" in r["bad_Wire1"]
    assert f"{r['bore']} of area 376.991 sampled every 2.5e-05" in r[f"bad_{r['bore']}"]
    assert "takes over 4,000,000 points" in r[f"bad_{r['bore']}"]


def test_compiled_smoothing_runs_inside_freecad(freecad_env):
    """install.sh's numba imports in FreeCAD's process and gives the numpy path's bits."""
    out = _run([_exe("freecadcmd"), str(SCRIPTS / "kernel.py")], dict(freecad_env, CADQUAD_KERNELS="numba"))
    assert _result(out) == {"kernel": "numba", "same": True}
