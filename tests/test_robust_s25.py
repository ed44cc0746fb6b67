"""Reproducers of the failures the seeded sweep (``benchmarks/fuzz.py``) found, one test each.

Each test is the smallest input found for its failure; each failed before its fix.
"""

from __future__ import annotations

import subprocess
import sys

import pytest


@pytest.mark.parametrize("flag", [["--tolerance", "0.1"], ["--strict"]])
def test_cli_refuses_cad_options_on_a_polygon(tmp_path, flag):
    """The CLI used to drop --tolerance and --strict for a polygon and mesh it (exit 0), where
    the API refuses them: the option given is named on one line, exit 2, nothing written."""
    out = tmp_path / "m.inp"
    r = subprocess.run(
        [sys.executable, "-m", "cadquad", "mesh", "six_sided", *flag, "-o", str(out), "--no-picture"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and flag[0].lstrip("-") in lines[0], r.stderr
    assert list(tmp_path.iterdir()) == []
