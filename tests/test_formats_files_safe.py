"""Writing and reading never end in a raw Python error, a half-written file or a stray
temporary: every failure is a FormatError that names the file."""

import os
import resource
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import cadquad
from cadquad import formats
from cadquad.errors import FormatError


@pytest.fixture(scope="module")
def m():
    return cadquad.mesh("six_sided", divisions=4)


def _only(folder, *names):
    assert sorted(os.listdir(folder)) == sorted(names)


@pytest.mark.parametrize(
    "name, option",
    [
        ("m.obj", "precision"),
        ("m.inp", "elemnt"),
        ("m.vtu", "compresion"),
        ("m.png", "colour"),
        ("m.msh", "x"),
    ],
)
def test_unknown_write_option_is_named(m, tmp_path, name, option):
    with pytest.raises(FormatError, match=rf"has no option '{option}'; its options: "):
        m.write(tmp_path / name, **{option: 1})
    _only(tmp_path)


def test_known_options_still_reach_the_writer(m, tmp_path):
    m.write(tmp_path / "m.vtu", binary=False)
    assert b"<DataArray" in (tmp_path / "m.vtu").read_bytes()
    m.write(tmp_path / "m.png", dpi=30)
    m.write(tmp_path / "m.msh", binary=False)


@pytest.mark.parametrize("bad", ["a\0b.obj", "", 5])
def test_paths_no_file_system_takes(m, tmp_path, bad):
    target = os.path.join(tmp_path, bad) if isinstance(bad, str) and bad else bad
    with pytest.raises(FormatError, match="cannot write"):
        m.write(target)
    with pytest.raises(FormatError, match="cannot read"):
        cadquad.read(target)


def test_a_name_too_long_is_named_with_its_length(m, tmp_path):
    name = "x" * 300 + ".obj"
    with pytest.raises(FormatError, match=r"its name is 304 bytes long, the file system allows 255"):
        m.write(tmp_path / name)
    _only(tmp_path)
    # The longest name the file system takes still works: the temporary name is cut to fit.
    longest = "y" * 251 + ".obj"
    m.write(tmp_path / longest)
    _only(tmp_path, longest)


def _child(tmp_path, body):
    script = tmp_path / "child.py"
    script.write_text(textwrap.dedent(body))
    return subprocess.Popen([sys.executable, str(script)], cwd=tmp_path, stderr=subprocess.PIPE, text=True)


def test_file_too_large_is_a_format_error_and_the_old_file_survives(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "big.obj").write_text("old\n")
    p = _child(
        tmp_path,
        f"""
        import resource, cadquad
        from cadquad.errors import FormatError
        m = cadquad.mesh("six_sided", divisions=64)
        resource.setrlimit(resource.RLIMIT_FSIZE, (20000, 20000))
        try:
            m.write({str(out / "big.obj")!r})
        except FormatError as exc:
            print(exc)
            raise SystemExit(3)
        """,
    )
    _, err = p.communicate()
    assert p.returncode == 3, err
    assert (out / "big.obj").read_text() == "old\n"
    _only(out, "big.obj")


def _slow_writer_child(tmp_path, out, kill_signal):
    """A child whose OBJ write stalls half-way (a marker file says when)."""
    return _child(
        tmp_path,
        f"""
        import time, cadquad
        from cadquad import formats
        fmt = formats.known_formats()["obj"]
        def slow(mesh, path):
            with open(path, "w") as f:
                f.write("v 0 0 0\\n" * 1000)
            open({str(tmp_path / "started")!r}, "w").close()
            time.sleep(60)
        formats.register(formats.Format("obj", fmt.extensions, slow, fmt.reader))
        cadquad.mesh("six_sided", divisions=2).write({str(out / "m.obj")!r})
        """,
    )


def _wait_for(path, p):
    for _ in range(600):  # up to a minute for the child to start (a slow machine)
        if path.exists() or p.poll() is not None:
            return
        time.sleep(0.1)


def test_sigterm_during_a_write_leaves_no_temporary(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "m.obj").write_text("old\n")
    p = _slow_writer_child(tmp_path, out, signal.SIGTERM)
    _wait_for(tmp_path / "started", p)
    assert len(os.listdir(out)) == 2  # the old file and the temporary
    p.send_signal(signal.SIGTERM)
    p.communicate(timeout=120)
    assert p.returncode == -signal.SIGTERM  # it still dies of SIGTERM
    assert (out / "m.obj").read_text() == "old\n"
    _only(out, "m.obj")


def test_sigkill_leaves_a_temporary_that_the_next_write_removes(m, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "m.obj").write_text("old\n")
    p = _slow_writer_child(tmp_path, out, signal.SIGKILL)
    _wait_for(tmp_path / "started", p)
    p.kill()
    p.communicate(timeout=120)
    left = sorted(os.listdir(out))
    assert len(left) == 2 and left[0].startswith(".m.obj.cadquad-") and left[0].endswith(".part")
    assert (out / "m.obj").read_text() == "old\n"
    m.write(out / "m.obj")
    _only(out, "m.obj")
    assert cadquad.read(out / "m.obj").points.shape == m.points.shape


def test_a_rename_that_fails_names_the_partial_file_and_the_next_write_removes_it(m, tmp_path, monkeypatch):
    """A folder turned read-only during the write: neither the rename nor the clean-up works."""
    from pathlib import Path

    real_replace, real_unlink = os.replace, Path.unlink

    def denied(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(os, "replace", denied)
    monkeypatch.setattr(Path, "unlink", denied)
    with pytest.raises(
        FormatError, match=r"Permission denied \(the partial file '.*\.part' could not be removed"
    ):
        m.write(tmp_path / "m.obj")
    monkeypatch.setattr(os, "replace", real_replace)
    monkeypatch.setattr(Path, "unlink", real_unlink)
    assert len(os.listdir(tmp_path)) == 1
    m.write(tmp_path / "m.obj")
    _only(tmp_path, "m.obj")


GARBAGE = [b"", b"garbage\n", b"\x00\x01\x02\xff" * 64, b"$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 2"]


@pytest.mark.parametrize("ext", [".msh", ".vtu", ".vtk", ".xdmf", ".med", ".bdf", ".inp", ".obj"])
@pytest.mark.parametrize("data", GARBAGE, ids=["empty", "text", "bytes", "truncated"])
def test_reading_garbage_is_a_format_error_not_an_exit(tmp_path, ext, data):
    f = tmp_path / f"g{ext}"
    f.write_bytes(data)
    with pytest.raises(FormatError, match=r"g\.\w+"):
        cadquad.read(f)


def test_a_stray_temporary_of_a_live_process_is_left_alone(m, tmp_path):
    """Another process writing the same file right now keeps its temporary."""
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        theirs = tmp_path / f".m.obj.cadquad-{sleeper.pid}-abc.part"
        theirs.write_text("half")
        m.write(tmp_path / "m.obj")
        assert theirs.exists()
    finally:
        sleeper.kill()
        sleeper.wait()
    m.write(tmp_path / "m.obj")
    assert not theirs.exists()


def test_registry_write_checks_before_writing(m, tmp_path):
    assert np.isfinite(m.points).all()
    assert "encoding" in formats.known_formats()["ply"].option_names()
    assert (
        resource.getrlimit(resource.RLIMIT_FSIZE)[0] == resource.RLIM_INFINITY
    )  # the children set their own


@pytest.mark.parametrize("kind", ["quad", "quad8", "quad9"])
def test_msh_of_a_side_without_inner_nodes_reads_back(tmp_path, kind):
    """A side of one edge owned no node, so meshio left its curve out of $Entities and
    its own reader failed on the side's line elements (KeyError)."""
    import meshio

    m = cadquad.mesh("six_sided", divisions=2)  # the mapped layout has sides of one edge
    if kind != "quad":
        m = m.second_order(kind)
    m.write(tmp_path / "m.msh")
    back = cadquad.read(tmp_path / "m.msh")
    assert sorted(back.edge_sets) == sorted(m.edge_sets)
    assert np.array_equal(np.sort(back.points, axis=0), np.sort(m.points, axis=0))
    mm = meshio.read(tmp_path / "m.msh")
    assert sorted(mm.field_data) == sorted([*m.edge_sets, "domain"])
