"""``cadquad.batch`` on a real ``dask scheduler`` and ``dask worker`` started as processes on
localhost: good files and parametric parts, a corrupt file, an input that hangs past the
timeout, one that segfaults the process meshing it and one that kills its Dask worker
process; the manifest, the outputs read back and the resume."""

from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import cadquad

pytest.importorskip("distributed", reason="cadquad.batch needs the batch extra: pip install 'cadquad[batch]'")

from test_batch import (  # noqa: E402  (after the skip: it imports nothing of Dask itself)
    SAFETY,
    SIZE,
    TIMEOUT,
    check_output,
    hang_guard,  # noqa: F401  (a fixture: used by being here)
    kill_dask_worker,
    make_inputs,
    manifest_rows,
    plate,
    raises,
    segfault,
    sleeper,
)

ROOT = Path(__file__).resolve().parent.parent
TESTS = Path(__file__).resolve().parent


def _env() -> dict[str, str]:
    """The workers import cadquad from this tree, and this folder's test_batch for the
    callables (pickled by reference, as a user's own module would be)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), str(TESTS), *filter(None, [env.get("PYTHONPATH")])])
    # A worker that dies takes its running task with it: after one retry on another
    # worker the task is lost (KilledWorker); one task at a time per worker thread, so
    # that a death takes no queued neighbour along.
    env["DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES"] = "1"
    env["DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION"] = "1.0"
    return env


def _wait_for(what: str, ready, procs, logs) -> None:
    """Poll until ``ready()``; fail at once (with its log) if a process died meanwhile, or
    after SAFETY seconds (a safety net against a hang, not a time limit)."""
    deadline = time.monotonic() + SAFETY
    while not ready():
        for p, log in zip(procs, logs, strict=True):
            if p.poll() is not None:
                pytest.fail(f"{what}: {p.args[3]} exited with {p.returncode}:\n{log.read_text()[-3000:]}")
        if time.monotonic() > deadline:
            pytest.fail(f"{what}: not ready after {SAFETY:g} s:\n{logs[-1].read_text()[-3000:]}")
        time.sleep(0.1)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler and two single-threaded worker processes (with their nannies)."""
    from distributed import Client

    tmp = tmp_path_factory.mktemp("cluster")
    scheduler_file = tmp / "scheduler.json"
    procs, logs = [], []

    def start(role: str, *args: str) -> None:
        # Logs go to files, not pipes: a pipe nobody reads fills up and blocks the process.
        logs.append(tmp / f"{role}.log")
        with open(logs[-1], "w") as log:
            procs.append(
                subprocess.Popen(
                    [sys.executable, "-m", "dask", role, *args],
                    env=_env(),
                    cwd=tmp,
                    stdout=log,
                    stderr=subprocess.STDOUT,
                )
            )

    def address() -> str | None:
        try:
            return json.loads(scheduler_file.read_text())["address"]
        except (OSError, ValueError, KeyError):  # not written yet, or half
            return None

    try:
        start("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
              "--scheduler-file", str(scheduler_file))  # fmt: skip
        _wait_for("the scheduler", address, procs, logs)
        start("worker", address(), "--nworkers", "2", "--nthreads", "1", "--no-dashboard",
              "--local-directory", str(tmp))  # fmt: skip
        with Client(address(), timeout=SAFETY) as client:
            _wait_for("two workers", lambda: len(client.scheduler_info()["workers"]) >= 2, procs, logs)
        yield address(), tmp
    finally:
        for p in reversed(procs):
            p.send_signal(signal.SIGTERM)
        for p in reversed(procs):
            try:
                p.wait(timeout=60)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


@pytest.fixture(scope="module")
def run(cluster):
    address, tmp = cluster
    src = make_inputs(tmp / "in")
    pid_file = tmp / "sleeper.pid"
    hang = functools.partial(sleeper, str(pid_file))
    hang.name = "sleeper"
    inputs = [
        str(src / "*.json"),
        src / "bracket.step",
        src / "corrupt.step",
        functools.partial(plate, 10.0),
        hang,
        segfault,
        kill_dask_worker,
        raises,
    ]
    out = tmp / "out"
    rows = cadquad.batch(inputs, out, size=SIZE, scheduler=address, timeout=TIMEOUT, quiet=True)
    return address, src, out, inputs, rows, pid_file


def test_rows_and_outputs_from_worker_processes(run):
    address, src, out, _, rows, _ = run
    by_name = {r["name"]: r for r in rows}
    assert list(by_name) == [
        "ell",
        "hexagon",
        "bracket",
        "corrupt",
        "plate-10",
        "sleeper",
        "segfault",
        "kill_dask_worker",
        "raises",
    ]
    assert [r["status"] for r in rows] == [
        "ok",
        "ok",
        "ok",
        "failed",
        "ok",
        "failed",
        "failed",
        "failed",
        "failed",
    ]
    assert manifest_rows(out) == list(rows)
    for name, domain in (
        ("ell", src / "ell.json"),
        ("hexagon", src / "hexagon.json"),
        ("bracket", src / "bracket.step"),
        ("plate-10", plate(10.0)),
    ):
        check_output(out, by_name[name], domain)
        assert by_name[name]["worker"].startswith("tcp://127.0.0.1:")  # meshed in a worker process
    assert {p.name for p in out.iterdir()} == {r["output"] for r in rows if r["output"]} | {
        "manifest.jsonl",
        ".cadquad-batch.lock",
    }


def test_failures_from_worker_processes(run):
    _, _, _, _, rows, pid_file = run
    by_name = {r["name"]: r for r in rows}
    assert "corrupt.step" in by_name["corrupt"]["error"]
    assert by_name["sleeper"]["error"] == f"timed out after {TIMEOUT:g} s: the process meshing it was killed"
    assert by_name["segfault"]["error"].startswith("the process meshing it crashed: SIGSEGV (signal 11)")
    # The Dask worker itself died (twice, with one retry; and twice more when it was tried
    # on its own): the scheduler gave it up. Inputs that were beside it on a dying worker
    # (the sleeper was, once) are tried again alone and come out as themselves.
    killer = by_name["kill_dask_worker"]["error"]
    assert killer.startswith("the Dask worker process meshing it died, also when it was tried on its own")
    assert "KilledWorker: " in killer, killer
    assert by_name["raises"]["error"] == "RuntimeError: no part today: bad parameters"
    pid = int(pid_file.read_text())
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def test_resume_on_the_cluster_and_without_it(run):
    address, src, out, inputs, rows, _ = run
    good = inputs[:2] + inputs[3:4]
    again = cadquad.batch(good, out, size=SIZE, scheduler=address, quiet=True)
    assert [r["status"] for r in again] == ["cached"] * 4
    # Everything cached: no scheduler is even contacted (this address has none).
    offline = cadquad.batch(good, out, size=SIZE, scheduler="tcp://127.0.0.1:9", quiet=True)
    assert [r["status"] for r in offline] == ["cached"] * 4
    # A changed option: meshed again on the cluster.
    other = cadquad.batch(good, out, size=SIZE * 1.5, scheduler=address, quiet=True)
    assert [r["status"] for r in other] == ["ok"] * 4
    assert all(r["quads"] < f["quads"] for r, f in zip(other, again, strict=True))
