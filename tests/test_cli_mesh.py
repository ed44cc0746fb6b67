"""The command line: the README's main job, options, and one-line errors."""

import json
import subprocess
import sys

import pytest

import cadquad
from cadquad.cli import main


def test_main_job_meshes_the_default_model(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["mesh"]) == 0
    out = capsys.readouterr().out
    m = cadquad.mesh("eight_sided")
    assert f"p5_case09_eight_sided: {len(m.quads)} quads, {len(m.points)} nodes (scheme mapped" in out
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "p5_case09_eight_sided.obj",
        "p5_case09_eight_sided.png",
    ]


@pytest.mark.parametrize(
    "args, want",
    [
        (["six_sided", "--size", "0.05"], "layout block, 1 patch,"),
        (["six_sided", "--divisions", "4", "--scheme", "quads"], "3 subregions,"),
    ],
)
def test_summary_names_the_mapped_layout(tmp_path, capsys, args, want):
    """A mapped mesh's summary names its layout and counts patches (m.info.layout), the
    paper's its subregions."""
    assert main(["mesh", *args, "-o", str(tmp_path / "m.obj")]) == 0
    out = capsys.readouterr().out
    assert want in out
    m = cadquad.mesh(
        "six_sided", **({"size": 0.05} if "--size" in args else {"divisions": 4, "scheme": "quads"})
    )
    assert (m.info.layout is not None) == ("layout" in out)


def test_polygon_file_with_options(tmp_path, capsys):
    poly = tmp_path / "hexagon.geojson"
    poly.write_text(
        json.dumps(
            {
                "type": "Feature",
                "properties": {"name": "hex"},
                "geometry": {
                    "type": "Polygon",
                    "coordinates": [[[0, 0], [2, 0], [3, 1], [2, 2], [0, 2], [-1, 1], [0, 0]]],
                },
            }
        )
    )
    out = tmp_path / "out" / "hex.obj"
    out.parent.mkdir()
    assert main(["mesh", str(poly), "-o", str(out), "--size", "0.25", "--scheme", "fan"]) == 0
    text = capsys.readouterr().out
    assert "scheme fan" in text and out.exists() and out.with_suffix(".png").exists()
    from cadquad import read

    m = read(out)
    assert len(m.quads) == int(text.split(": ")[1].split(" quads")[0])


def test_picture_only_and_paper_numbering(tmp_path, capsys):
    assert (
        main(["mesh", "quadrilateral", "-n", "2", "--numbering", "paper", "-o", str(tmp_path / "q.svg")]) == 0
    )
    assert [p.name for p in tmp_path.iterdir()] == ["q.svg"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["mesh", "six_sided", "-n", "3"],
            "divisions must be an even integer >= 2 (the paper's n = 2m), got 3 (odd)",
        ),
        (["mesh", "nosuch"], "no such polygon file or bundled model: 'nosuch'"),
        (["mesh", "moin", "--interior-point", "5,5"], "lies outside the polygon"),
        (["mesh", "triangle", "--interior-point", "paper"], "has no interior point of its own"),
        (["mesh", "moin", "-o", "/nonexistent-folder/x.obj"], "does not exist"),
    ],
)
def test_errors_are_one_line(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("cadquad: error: ") and message in err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_usage_errors_are_one_line(capsys):
    with pytest.raises(SystemExit) as ei:
        main(["mesh", "-n", "x"])
    assert ei.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid int value: 'x'" in err


def test_models_lists_everything(capsys):
    assert main(["models"]) == 0
    out = capsys.readouterr().out
    assert "p5_case01_moin" in out and "eight_sided" in out


def test_entry_point_runs_as_a_program(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "cadquad", "mesh", "moin", "--no-picture"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "p5_case01_moin.obj").exists()
    r = subprocess.run(
        [sys.executable, "-m", "cadquad", "mesh", "x.json"], cwd=tmp_path, capture_output=True, text=True
    )
    assert r.returncode == 2 and r.stderr.count("\n") == 1


def test_formats_lists_every_writer(capsys):
    assert main(["formats"]) == 0
    out = capsys.readouterr().out
    for name in ("obj", "gmsh", "vtu", "abaqus", "step", "ply"):
        assert name in out


def test_second_order_and_rcm_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "s.msh"
    assert main(["mesh", "six_sided", "-n", "8", "--second-order", "quad8", "--rcm", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "quad8 elements" in text and "bandwidth" in text
    import meshio

    assert [c.type for c in meshio.read(out).cells][0] == "quad8"
    assert main(["mesh", "six_sided", "--second-order", "quad8", "-o", str(tmp_path / "s.obj")]) == 2
    assert "cannot hold second-order" in capsys.readouterr().err


def test_a_step_part_to_calculix_input(tmp_path, capsys):
    from pathlib import Path

    import meshio

    step = Path(__file__).resolve().parent.parent / "models" / "cad" / "plate_with_holes.step"
    out = tmp_path / "plate.inp"
    assert main(["mesh", str(step), "--size", "4", "-o", str(out), "--no-picture"]) == 0
    captured = capsys.readouterr()
    assert "plate_with_holes:" in captured.out and "scheme pieces" in captured.out
    assert "cadquad: warning: 4 non-planar face(s) not meshed: face_6 (CYLINDER)" in captured.err
    text = out.read_text()
    assert "*ELEMENT, TYPE=S4" in text and "*NSET, NSET=N_face_0" in text
    back = meshio.read(out)
    assert back.points.shape[1] == 3 and sum(len(c.data) for c in back.cells if c.type == "quad") > 0


def test_a_concave_polygon_file_uses_the_general_scheme(tmp_path, capsys):
    poly = tmp_path / "ell.json"
    poly.write_text(json.dumps({"vertices": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]}))
    assert main(["mesh", str(poly), "--size", "0.25", "-o", str(tmp_path / "ell.obj"), "--no-picture"]) == 0
    assert "scheme pieces" in capsys.readouterr().out
    assert main(["mesh", str(poly), "--scheme", "quads"]) == 2
    assert "needs a convex polygon" in capsys.readouterr().err


def test_quality_of_a_step_part(tmp_path, capsys):
    from pathlib import Path

    from cadquad.cli import quality as _cli_quality

    step = Path(__file__).resolve().parent.parent / "models" / "cad" / "l_bracket.step"
    picture = tmp_path / "q.png"
    assert main(["quality", str(step), "--size", "4", "--picture", str(picture)]) == 0
    out = capsys.readouterr().out
    m = cadquad.mesh(step, size=4)
    assert out.startswith(f"l_bracket: {len(m.quads)} quads, {len(m.points)} nodes")
    assert "scaled_jacobian" in out and picture.stat().st_size > 1000
    assert _cli_quality  # the subcommand module is the one the CLI runs
