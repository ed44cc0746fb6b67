"""Every bad command line ends in one line on stderr and exit status 2, never a traceback."""

import subprocess
import sys

import pytest

from cadquad import cli

SQUARE = "[[0,0],[1,0],[1,1],[0,1]]"

FILES = {
    "bad.geojson": '{"type": "Polygon", "coordinates": 5}',
    "nullpt.geojson": '{"type": "Polygon", "coordinates": [[[0,0],[1,0],null,[0,1]]]}',
    "feat.geojson": '{"type": "FeatureCollection", "features": 5}',
    "bad.step": "ISO-10303-21;\ngarbage",
    "empty.json": "",
    "sq.json": SQUARE,
}

BAD = [
    ["mesh", "bad.geojson"],
    ["mesh", "nullpt.geojson"],
    ["mesh", "feat.geojson"],
    ["mesh", "bad.step", "--size", "1"],
    ["mesh", "empty.json"],
    ["mesh", "sq.json", "-o", "adir"],
    ["mesh", "sq.json", "-o", "/nonexistent/x.obj"],
    ["mesh", "sq.json", "-o", "x.unknown"],
    ["mesh", "sq.json", "--size", "-1"],
    ["mesh", "sq.json", "--size", "nan"],
    ["mesh", "sq.json", "--divisions", "3"],
    ["mesh", "sq.json", "--interior-point", "5,5"],
    ["mesh", "sq.json", "--interior-point", "x,y,z"],
    ["mesh", "sq.json", "--second-order", "quad8", "-o", "x.obj"],
    ["mesh", "sq.json", "-o", "a" * 300 + ".obj"],
    ["mesh", "l_bracket", "--divisions", "4"],
    ["mesh", "l_bracket", "--size", "1e-9", "--no-picture", "-o", "x.inp"],
    ["mesh", "l_bracket", "--size", "1e9"],
    ["mesh", "sq.json", "--divisions", "100000000"],
    ["quality", "nothing"],
    ["mesh", "adir"],
]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    for name, text in FILES.items():
        (d / name).write_text(text)
    (d / "adir").mkdir()
    return d


@pytest.mark.parametrize("args", BAD, ids=[" ".join(a)[:60] for a in BAD])
def test_bad_command_lines_print_one_line(folder, args):
    r = subprocess.run(
        [sys.executable, "-m", "cadquad", *args], cwd=folder, capture_output=True, text=True, timeout=900
    )
    assert "Traceback" not in r.stderr, r.stderr
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("cadquad: error:")]
    assert len(lines) == 1, r.stderr


def test_an_internal_error_is_one_line_with_a_hint(monkeypatch, capsys):
    import cadquad.api

    def broken(*a, **k):
        raise RuntimeError("a bug")

    monkeypatch.setattr(cadquad.api, "mesh", broken)
    assert cli.main(["mesh", "six_sided", "-o", "/nonexistent/x.obj"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "cadquad: internal error (please report it): RuntimeError: a bug (set CADQUAD_TRACEBACK=1 to see where)"
    ]
    monkeypatch.setenv("CADQUAD_TRACEBACK", "1")
    with pytest.raises(RuntimeError, match="a bug"):
        cli.main(["mesh", "six_sided", "-o", "/nonexistent/x.obj"])
