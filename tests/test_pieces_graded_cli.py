"""``cadquad mesh --refine-near X,Y --refine-size S --growth G``: a graded mesh from the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

import cadquad
from cadquad.cli import main


def l_shape(tmp_path):
    path = tmp_path / "l.geojson"
    ring = [[0, 0], [10, 0], [10, 4], [4, 4], [4, 10], [0, 10], [0, 0]]
    path.write_text(json.dumps({"type": "Polygon", "coordinates": [ring]}))
    return str(path)


def test_cli_refine_near(tmp_path, capsys):
    out = tmp_path / "m.inp"
    args = ["mesh", l_shape(tmp_path), "-o", str(out), "--no-picture", "-q", "--size", "2"]
    assert main(args) == 0
    plain = cadquad.read(out)
    refined = ["--refine-near", "4,4", "--refine-size", "0.2", "--growth", "1.3"]
    assert main(args + refined) == 0
    graded = cadquad.read(out)
    assert len(graded.quads) > len(plain.quads)
    # Finer near the point: the edges there are far shorter than the mean.
    mid = 0.5 * (graded.points[graded.edges[:, 0]] + graded.points[graded.edges[:, 1]])
    length = np.hypot(*(graded.points[graded.edges[:, 0]] - graded.points[graded.edges[:, 1]]).T[:2])
    d = np.hypot(mid[:, 0] - 4, mid[:, 1] - 4)
    assert (length <= 1.25 * np.minimum(2.0, 0.2 + 0.3 * d)).all()
    assert length[d < 0.5].max() < 0.5


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--refine-near", "1,2"], "go together"),
        (["--refine-near", "1,2,3", "--refine-size", "0.1"], "pairs X,Y"),
        (["--growth", "1.3"], "give --refine-near"),
        (["--refine-near", "a,b", "--refine-size", "0.1"], "give numbers"),
    ],
)
def test_cli_refine_errors(tmp_path, capsys, extra, message):
    args = ["mesh", l_shape(tmp_path), "-o", str(tmp_path / "m.inp"), "--no-picture", "-q"] + extra
    assert main(args) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "m.inp").exists()
