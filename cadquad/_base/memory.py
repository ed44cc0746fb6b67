"""How much memory a mesh may take, checked before anything is allocated.

:func:`available` is the least of what the machine has free (``MemAvailable``), what
the process's control group still allows (cgroup v2 ``memory.max``, or v1
``memory.limit_in_bytes``, minus what it uses) and what its resource limits leave
(``RLIMIT_AS`` minus the address space in use, ``RLIMIT_DATA`` minus the data in use).
:func:`check` refuses a request that would take more than
:data:`MEMORY_FRACTION` of it, naming the mesh's size.
"""

from __future__ import annotations

import os

from cadquad.errors import MeshTooLargeError

__all__ = [
    "available",
    "check",
    "human",
    "MEMORY_FRACTION",
    "MAPPED_BYTES_PER_QUAD",
    "GENERAL_BYTES_PER_QUAD",
]

#: Fraction of the available memory a single mesh request may use.
MEMORY_FRACTION = 0.8

#: Peak bytes per quad of the mapped scheme and of the general (pieces) mesher and CAD
#: faces, smoothing included: the largest ratio of traced peak memory to quads measured
#: by ``benchmarks/memory_peak.py``, with half again as margin. (The paper's refinement
#: is counted exactly by :func:`cadquad.schemes.paper.assemble.estimate_bytes`.)
MAPPED_BYTES_PER_QUAD = 6500
GENERAL_BYTES_PER_QUAD = 3500

_NO_LIMIT = 1 << 60  # cgroup v1 writes a huge number for "no limit"


def _read_int(path: str) -> int | None:
    try:
        with open(path, encoding="ascii") as f:
            text = f.read().strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def _proc_status(key: str) -> int | None:
    """A ``kB`` field of /proc/self/status, in bytes."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _cgroup_room(root: str = "/sys/fs/cgroup", proc: str = "/proc/self/cgroup") -> int | None:
    """What this process's control group (and every group above it) still allows, or
    None where no limit is set. cgroup v2: ``memory.max - memory.current``; v1:
    ``memory.limit_in_bytes - memory.usage_in_bytes``."""
    try:
        with open(proc, encoding="ascii") as f:
            lines = f.read().splitlines()
    except OSError:
        lines = []
    rooms = []
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        controllers, path = parts[1].split(","), parts[2].strip("/")
        if parts[1] == "":  # v2: one unified hierarchy
            base, files = root, ("memory.max", "memory.current")
        elif "memory" in controllers:  # v1: the memory controller's own hierarchy
            base, files = os.path.join(root, "memory"), ("memory.limit_in_bytes", "memory.usage_in_bytes")
        else:
            continue
        # The group itself and its ancestors up to the mount's root (a container often sees
        # its own group as the root); the tightest limit counts.
        steps = path.split("/") if path else []
        for depth in range(len(steps), -1, -1):
            folder = os.path.join(base, *steps[:depth])
            limit = _read_int(os.path.join(folder, files[0]))
            if limit is not None and limit < _NO_LIMIT:
                rooms.append(max(0, limit - (_read_int(os.path.join(folder, files[1])) or 0)))
    return min(rooms) if rooms else None


def _rlimit_room() -> int | None:
    try:
        import resource
    except ImportError:  # not on POSIX
        return None
    rooms = []
    for name, used in (("RLIMIT_AS", "VmSize"), ("RLIMIT_DATA", "VmData")):
        kind = getattr(resource, name, None)
        if kind is None:
            continue
        soft, _ = resource.getrlimit(kind)
        if soft != resource.RLIM_INFINITY:
            rooms.append(max(0, soft - (_proc_status(used) or 0)))
    return min(rooms) if rooms else None


def _machine_free() -> int | None:
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def available() -> int | None:
    """Bytes this process may still allocate (see the module docstring); None if unknown."""
    rooms = [r for r in (_machine_free(), _cgroup_room(), _rlimit_room()) if r is not None]
    return min(rooms) if rooms else None


def check(need: int, what: str, hint: str = "Use fewer divisions or a larger size.") -> None:
    """Raise :class:`MeshTooLargeError` if ``need`` bytes exceed the fraction allowed of
    :func:`available`; ``what`` describes the mesh (its counts and the parameter)."""
    have = available()
    if have is not None and need > MEMORY_FRACTION * have:
        raise MeshTooLargeError(
            f"{what} need about {human(need)}; this process has {human(have)} available. {hint}"
        )


def check_mesh(n_nodes: int, n_quads: int, need: int, what: str) -> None:
    """:func:`check` for a mesh of ``n_quads`` quads and ``n_nodes`` nodes needing ``need``
    bytes; ``what`` names the parameter that asks for it (``"n = 8"``, ``"size = 0.1"``)."""
    check(need, f"the mesh would have {n_quads:,} quads and {n_nodes:,} nodes ({what}) and")


def human(b: float) -> str:
    """``b`` bytes in binary units.

    >>> human(1536), human(3 * 2**30)
    ('1.5 KiB', '3.0 GiB')
    """
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if b < 1024 or unit == "EiB":
            return f"{b:.1f} {unit}"
        b /= 1024
    return f"{b:.1f} EiB"
