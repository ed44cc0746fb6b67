"""``cadquad batch`` as a user runs it: exit status 0 / 1 / 2, one line per error, the
progress bar on a terminal only, nothing at all with --quiet."""

from __future__ import annotations

import json
import os
import pty
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("distributed", reason="cadquad batch needs the batch extra: pip install 'cadquad[batch]'")

from test_batch import (  # noqa: E402
    SAFETY,
    hang_guard,  # noqa: F401  (a fixture: used by being here)
    make_inputs,
)

ROOT = Path(__file__).resolve().parent.parent


def cadquad(*args, cwd, **kwargs):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), *filter(None, [env.get("PYTHONPATH")])])
    return subprocess.run(
        [sys.executable, "-m", "cadquad", *map(str, args)],
        cwd=cwd,
        env=env,
        text=True,
        timeout=SAFETY,  # a safety net against a hang, not a time limit
        **kwargs,
    )


def test_all_good_is_status_0_and_quiet_prints_nothing(tmp_path):
    src = make_inputs(tmp_path / "in")
    r = cadquad(
        "batch", "in/*.json", "-o", "out", "--size", "4", "-j", "2", "-q", cwd=tmp_path, capture_output=True
    )
    assert (r.returncode, r.stdout, r.stderr) == (0, "", "")
    rows = [json.loads(line) for line in (tmp_path / "out" / "manifest.jsonl").read_text().splitlines()]
    assert [(row["name"], row["status"], row["output"]) for row in rows] == [
        ("ell", "ok", "ell.inp"),
        ("hexagon", "ok", "hexagon.inp"),
    ]
    assert (tmp_path / "out" / "ell.inp").stat().st_size == rows[0]["bytes"]
    assert src.is_dir()


def test_a_failed_input_is_status_1_and_named(tmp_path):
    make_inputs(tmp_path / "in")
    r = cadquad(
        "batch", "in/ell.json", "in/corrupt.step", "-o", "out", "--size", "4", "--format", "vtu", "-j", "1",
        cwd=tmp_path, capture_output=True,
    )  # fmt: skip
    assert r.returncode == 1, r.stderr
    lines = r.stderr.splitlines()
    assert any(line.startswith("cadquad batch: failed: corrupt: ") for line in lines), r.stderr
    assert lines[-1].startswith("cadquad batch: 2 inputs: 1 ok, 1 failed, 0 cached in "), r.stderr
    assert "\r" not in r.stderr  # not a terminal: no bar
    assert (tmp_path / "out" / "ell.vtu").is_file() and not (tmp_path / "out" / "corrupt.vtu").exists()
    # Again: the good one is cached, the bad one fails again.
    r = cadquad(
        "batch",
        "in/ell.json",
        "in/corrupt.step",
        "-o",
        "out",
        "--size",
        "4",
        "-f",
        "vtu",
        cwd=tmp_path,
        capture_output=True,
    )
    assert r.returncode == 1 and "1 cached" in r.stderr.splitlines()[-1], r.stderr


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (
            ["in/ell.json", "in/missing.step", "-o", "out", "--size", "4"],
            "no such file or bundled model: 'in/missing.step'",
        ),
        (["in/*.stp", "-o", "out", "--size", "4"], "no file matches 'in/*.stp'"),
        (["in/ell.json", "-o", "out", "--size", "-1"], "size must be a positive number, got -1.0"),
        (["in/ell.json", "-o", "out", "--size", "4", "--timeout", "0"], "timeout must be a positive number"),
        (["in/ell.json", "-o", "out", "--size", "4", "-f", "docx"], "unknown format 'docx'"),
        (
            ["in/ell.json", "-o", "out", "--size", "4", "-j", "2", "--scheduler", "tcp://127.0.0.1:9"],
            "own workers",
        ),
        (["in/ell.json", "-o", "out"], "the following arguments are required: --size"),
        (["in/ell.json", "-o", "out", "--size", "big"], "argument --size: invalid float value: 'big'"),
    ],
)
def test_bad_arguments_are_status_2_in_one_line_and_write_nothing(tmp_path, args, words):
    make_inputs(tmp_path / "in")
    r = cadquad("batch", *args, cwd=tmp_path, capture_output=True)
    assert r.returncode == 2 and r.stdout == ""
    assert len(r.stderr.splitlines()) == 1 and words in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()


def test_help_tells_the_exit_status(tmp_path):
    r = cadquad("batch", "--help", cwd=tmp_path, capture_output=True)
    text = " ".join(r.stdout.split())
    assert r.returncode == 0
    assert "0 if every input is ok or cached, 1 if any input failed, 2 for bad arguments" in text
    for flag in ("--size", "--format", "--workers", "--scheduler", "--timeout", "--no-resume", "--quiet"):
        assert flag in text


def test_progress_bar_on_a_terminal(tmp_path):
    make_inputs(tmp_path / "in")
    main, secondary = pty.openpty()
    try:
        r = cadquad(
            "batch", "in/*.json", "-o", "out", "--size", "4", "-j", "2",
            cwd=tmp_path, stdout=subprocess.PIPE, stderr=secondary,
        )  # fmt: skip
        os.close(secondary)
        secondary = -1
        chunks = []
        while True:
            try:
                chunk = os.read(main, 65536)
            except OSError:  # EIO: the terminal's other end is closed and drained
                break
            if not chunk:
                break
            chunks.append(chunk)
    finally:
        os.close(main)
        if secondary >= 0:
            os.close(secondary)
    screen = b"".join(chunks).decode()
    assert r.returncode == 0, screen
    assert "\rcadquad batch [" in screen.replace("\r\x1b[K", "\r")  # redrawn in place
    assert "2/2  ok 2  failed 0  cached 0" in screen, screen
    assert "cadquad batch: 2 inputs: 2 ok, 0 failed, 0 cached in " in screen
