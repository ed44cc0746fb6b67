"""Memory is checked before allocating, on every path, against the process's own limits."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import cadquad
from cadquad._base import memory as _memory
from cadquad.errors import MeshTooLargeError

ROOT = Path(__file__).resolve().parent.parent


def test_cgroup_limits_are_read_for_the_process_and_its_ancestors(tmp_path):
    proc = tmp_path / "cgroup"
    # v2: the group allows 3 GiB and uses 1 GiB; its parent allows 1.5 GiB and uses 1 GiB.
    (tmp_path / "a" / "b").mkdir(parents=True)
    (tmp_path / "a" / "b" / "memory.max").write_text(f"{3 << 30}\n")
    (tmp_path / "a" / "b" / "memory.current").write_text(f"{1 << 30}\n")
    (tmp_path / "a" / "memory.max").write_text(f"{3 << 29}\n")
    (tmp_path / "a" / "memory.current").write_text(f"{1 << 30}\n")
    (tmp_path / "memory.max").write_text("max\n")
    proc.write_text("0::/a/b\n")
    assert _memory._cgroup_room(str(tmp_path), str(proc)) == 1 << 29
    # v1: the memory controller's hierarchy; "no limit" is a huge number.
    v1 = tmp_path / "memory" / "job"
    v1.mkdir(parents=True)
    (v1 / "memory.limit_in_bytes").write_text(f"{2 << 30}\n")
    (v1 / "memory.usage_in_bytes").write_text(f"{1 << 28}\n")
    (tmp_path / "memory" / "memory.limit_in_bytes").write_text("9223372036854771712\n")
    proc.write_text("4:memory:/job\n3:cpu:/other\n")
    assert _memory._cgroup_room(str(tmp_path), str(proc)) == (2 << 30) - (1 << 28)
    proc.write_text("1:cpu:/x\n")
    assert _memory._cgroup_room(str(tmp_path), str(proc)) is None


def _in_a_limited_process(code: str, room_mib: int) -> subprocess.CompletedProcess:
    """Run ``code`` with RLIMIT_AS set to the address space in use plus ``room_mib``."""
    script = textwrap.dedent(
        f"""
        import resource
        import cadquad, build123d  # everything loaded before the limit is measured
        from cadquad._base import memory as _memory
        used = _memory._proc_status("VmSize")
        resource.setrlimit(resource.RLIMIT_AS, (used + {room_mib} * 2**20, resource.RLIM_INFINITY))
        try:
            {code}
        except cadquad.errors.MeshTooLargeError as exc:
            print("REFUSED", exc)
        """
    )
    return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT)


@pytest.mark.parametrize(
    "code",
    [
        'cadquad.mesh("six_sided", size=0.002)',  # mapped: about 250k quads
        "cadquad.mesh([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)], size=0.002)",  # pieces
        'cadquad.mesh("models/cad/plate_with_holes.step", size=0.2)',  # CAD faces
    ],
    ids=["mapped", "pieces", "cad"],
)
def test_rlimit_as_is_respected(code):
    """The machine has many GiB free, the process only 300 MiB more: refused up front,
    not a numpy MemoryError half-way."""
    r = _in_a_limited_process(code, 300)
    assert "REFUSED" in r.stdout, r.stdout + r.stderr
    assert "this process has" in r.stdout and "MemoryError" not in r.stderr


def test_cad_size_far_too_small_is_refused_before_dividing_edges():
    with pytest.raises(
        MeshTooLargeError, match=r"size=1e-06 on 12 planar face\(s\) .* quads, which need about"
    ):
        cadquad.mesh(ROOT / "models" / "cad" / "l_bracket.step", size=1e-6)


@pytest.mark.parametrize(
    "domain, size",
    [("six_sided", 0.02), ("eight_sided", 0.013), ([(0, 0), (700, 0), (699, 1), (1, 1)], 0.5)],
)
def test_smoothing_runs_once_per_call(monkeypatch, domain, size):
    """The size search re-made (and re-smoothed) whole meshes up to a dozen times: an
    aspect-700 sliver took minutes. Only the grid is searched now; smoothing runs once."""
    import cadquad.kernels.smoothing as smooth_module

    calls = []
    real = smooth_module.smooth

    def counting(*a, **k):
        calls.append(k.get("max_edge"))
        return real(*a, **k)

    monkeypatch.setattr(smooth_module, "smooth", counting)
    m = cadquad.mesh(domain, size=size)
    assert len(calls) <= 1
    if m.scheme == "mapped":
        assert calls == [size]  # and it keeps every edge within the size
    m.validate()
    e = m.points[m.edges[:, 0]] - m.points[m.edges[:, 1]]
    assert ((e**2).sum(axis=1) ** 0.5).max() <= size * (1 + 1e-9)
