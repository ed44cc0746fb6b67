"""The README's examples work from an installed wheel, outside a checkout: the bundled
polygons and CAD parts are found by name."""

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """cadquad unpacked from a freshly built wheel (what pip would install)."""
    tmp = tmp_path_factory.mktemp("wheel")
    r = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp), str(ROOT)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    (wheel,) = tmp.glob("cadquad-*.whl")
    site = tmp / "site"
    zipfile.ZipFile(wheel).extractall(site)
    return site


def _run(site, cwd, *args):
    env = {"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin", "HOME": str(cwd)}
    return subprocess.run(
        [sys.executable, "-m", "cadquad", *args], cwd=cwd, env=env, capture_output=True, text=True
    )


def test_wheel_holds_the_cad_parts(installed, tmp_path):
    r = subprocess.run(
        [sys.executable, "-c", "import cadquad; print(cadquad.__file__)"],
        cwd=tmp_path,
        env={"PYTHONPATH": str(installed)},
        capture_output=True,
        text=True,
    )
    assert Path(r.stdout.strip()).is_relative_to(installed), r.stdout + r.stderr
    listing = _run(installed, tmp_path, "models")
    assert listing.returncode == 0, listing.stderr
    for name in ("l_bracket", "plate_with_holes", "eight_sided"):
        assert name in listing.stdout


def test_cad_part_by_name_outside_a_checkout(installed, tmp_path):
    r = _run(installed, tmp_path, "mesh", "l_bracket", "--size", "8", "-o", "bracket.inp", "--no-picture")
    assert r.returncode == 0, r.stderr
    assert "l_bracket" in r.stdout and (tmp_path / "bracket.inp").stat().st_size > 0


def test_unknown_name_lists_the_cad_parts(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "cadquad", "mesh", "l_brackett", "--size", "8"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "plate_with_holes" in r.stderr and "Traceback" not in r.stderr
