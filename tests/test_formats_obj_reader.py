"""``cadquad.read`` of OBJ files: what it takes, and what it refuses, naming the line."""

from __future__ import annotations

import os

import numpy as np
import pytest

import cadquad
from cadquad import errors

SQUARE = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"


def read(tmp_path, text: str | bytes):
    f = tmp_path / "m.obj"
    f.write_bytes(text if isinstance(text, bytes) else text.encode())
    return cadquad.read(f)


def refuses(tmp_path, text: str | bytes, match: str) -> None:
    with pytest.raises(errors.FormatError, match=match):
        read(tmp_path, text)


def test_takes_what_other_writers_write(tmp_path):
    text = (
        "\ufeff# a comment\nmtllib m.mtl\no part\n"
        "v 0 0 0 1\nv 1 0 0 0.5 0.5 0.5\n  v 1 1 0\nv 0 1 0\r\n"
        "vt 0 0\nvn 0 0 1\ng side\nusemtl steel\ns off\n\n"
        "f 1/1/1 2//1 3/1 -1\n"
    )
    m = read(tmp_path, text)
    assert m.quads.tolist() == [[0, 1, 2, 3]]
    assert m.points.tolist() == [[0, 0], [1, 0], [1, 1], [0, 1]]


def test_negative_indices_count_back_from_the_vertices_so_far(tmp_path):
    m = read(tmp_path, SQUARE + "f -4 -3 -2 -1\nv 2 0 0\nv 2 1 0\nf -5 -2 -1 -4\n")
    assert m.quads.tolist() == [[0, 1, 2, 3], [1, 4, 5, 2]]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        (b"", r"m.obj: no vertices \('v x y z' lines\): not an OBJ mesh"),
        (b"# only a comment\n\n", r"no vertices"),
        (SQUARE, r"m.obj: 4 vertices but no faces \('f' lines\)"),
        (
            SQUARE + "v 1 2 x\nf 1 2 3 4\n",
            r"m.obj, line 5: malformed OBJ: vertex coordinate 'x' is not a number",
        ),
        (
            SQUARE + "v 12-3 x 0\nf 1 2 3 4\n",
            r"line 5: malformed OBJ: vertex coordinate '12-3' is not a number",
        ),
        (SQUARE + "v 1 2\nf 1 2 3 4\n", r"line 5: vertex 5 has 2 coordinate\(s\); it needs 3 \(x y z\)"),
        ("# x\n" + SQUARE + "v\nf 1 2 3 4\n", r"line 6: vertex 5 has 0 coordinate\(s\)"),
        (SQUARE + "v nan 0 0\nf 1 2 3 4\n", r"line 5: vertex 5 is not finite: \[nan, 0.0, 0.0\]"),
        (SQUARE + "f\n", r"line 5: face 0 has 0 vertices; cadquad reads quads only"),
        (SQUARE + "f 1 2 3 4\nf 2 3 4\n", r"line 6: face 1 has 3 vertices; cadquad reads quads only"),
        (SQUARE + "f 1 2 3 4 1\n", r"line 5: face 0 has 5 vertices"),
        (SQUARE + "f 1 2 3 9\n", r"line 5: face 0 points at vertex 9, but there are 4 vertices"),
        (SQUARE + "f 0 1 2 3\n", r"line 5: face 0 points at vertex 0, but OBJ indices start at 1"),
        (
            "v 0 0 0\nf -1 -2 -3 -4\n" + SQUARE,
            r"line 2: face 0 points at vertex -2, but only 1 vertices come before it",
        ),
        (SQUARE + "f 1 2 3 4.5\n", r"line 5: malformed OBJ: face index '4.5' is not an integer index"),
        (SQUARE + "f 1 2 3 4\nf 1 2 3 4-1\n", r"line 6: malformed OBJ: face index '4-1' is not an integer"),
        (SQUARE + "f 1 2 3 -\n", r"line 5: malformed OBJ: face index '-' is not an integer"),
        (
            SQUARE + "f 1 2 3 99999999999999999999\n",
            r"line 5: malformed OBJ: face index '9+' is not an integer",
        ),
        (
            SQUARE + "f 1 2 3 999999999999999999\n",
            r"line 5: face 0 points at vertex 999999999999999999, but there",
        ),
        (
            SQUARE + "f 1 2 3 4\nl 1 2\n",
            r"line 6: 'l' statements \(polylines\) cannot be read; cadquad reads quad faces",
        ),
        (SQUARE + "curv 0 1 1 2\n", r"line 5: 'curv' statements \(free-form geometry\)"),
        (SQUARE + "vx 1 2 3\n", r"line 5: unknown OBJ statement 'vx'"),
        (SQUARE + "f 1 2 \\\n3 4\n", r"line 6: unknown OBJ statement '3'"),
        (b"v 0 0 0\n\x00\x01binary", r"line 2: byte 0x00 at column 1 is not text: not an OBJ file"),
    ],
)
def test_refuses_naming_the_line(tmp_path, text, match):
    refuses(tmp_path, text, match)


def test_random_bytes_are_refused(tmp_path):
    rng = np.random.default_rng(0)
    for n in (1, 10, 1000, 100_000):
        refuses(tmp_path, rng.integers(0, 256, n, dtype=np.uint8).tobytes(), r"m\.obj(, line \d+)?: ")


def test_refusals_leave_the_file_alone(tmp_path):
    f = tmp_path / "m.obj"
    f.write_text(SQUARE + "f 1 2 3 9\n")
    with pytest.raises(errors.FormatError):
        cadquad.read(f)
    assert f.read_text() == SQUARE + "f 1 2 3 9\n"
    assert os.listdir(tmp_path) == ["m.obj"]
