"""``cadquad.batch`` on a real Dask ``LocalCluster`` of 2 workers: good files and
parametric parts, a corrupt STEP file, an input that hangs past the timeout, one that
crashes the process meshing it and one that raises; the manifest, the outputs read back,
and the resume.

The callables here are also the ones ``tests/test_batch_cluster.py`` sends to worker
processes (which import this module by name to unpickle them).
"""

from __future__ import annotations

import faulthandler
import functools
import json
import os
import shutil
import signal
import time
from pathlib import Path

import numpy as np
import pytest
import shapely

import cadquad
from cadquad.errors import FormatError, ParameterError

pytest.importorskip("distributed", reason="cadquad.batch needs the batch extra: pip install 'cadquad[batch]'")

ROOT = Path(__file__).resolve().parent.parent
STEP = ROOT / "models" / "cad" / "l_bracket.step"

#: The batch's timeout: far above what a good input here takes (well under a second),
#: so that only the input that sleeps meets it.
TIMEOUT = 15.0

SIZE = 4.0

#: Not a time limit (every test here takes well under a minute): a batch that hangs, a
#: bug, ends the test run with every thread's traceback after this long instead of
#: blocking CI for ever.
SAFETY = 900.0


@pytest.fixture(scope="module", autouse=True)
def hang_guard():
    faulthandler.dump_traceback_later(SAFETY, exit=True)
    yield
    faulthandler.cancel_dump_traceback_later()


# -- inputs (module level: pickled by reference for worker processes) ----------------


def plate(r: float, w: float = 60.0) -> shapely.Polygon:
    """A parametric plate with a round hole."""
    return shapely.box(0.0, 0.0, w, 40.0).difference(shapely.Point(w / 2, 20.0).buffer(r, 16))


def sleeper(pid_file: str) -> None:
    """Hangs: writes its pid first, so the test can check that the process is gone."""
    Path(pid_file).write_text(str(os.getpid()))
    time.sleep(3600)


def segfault() -> None:
    """Crashes the process meshing it, as OpenCascade does on some bad files."""
    os.kill(os.getpid(), signal.SIGSEGV)


def raises() -> None:
    raise RuntimeError("no part today:\nbad parameters")


def kill_dask_worker() -> None:
    """Kills the Dask worker process itself (the parent of the process meshing it)."""
    os.kill(os.getppid(), signal.SIGKILL)
    time.sleep(60)


# -- helpers ---------------------------------------------------------------------------


def write_polygon(path: Path, vertices) -> Path:
    path.write_text(json.dumps({"name": path.stem, "vertices": [list(map(float, v)) for v in vertices]}))
    return path


def make_inputs(folder: Path) -> Path:
    """Good polygon files (convex, concave), a STEP part and a corrupt STEP file."""
    folder.mkdir(parents=True, exist_ok=True)
    angles = np.linspace(0.0, 2 * np.pi, 7)[:-1]
    write_polygon(folder / "hexagon.json", np.c_[30 * np.cos(angles), 30 * np.sin(angles)])
    write_polygon(folder / "ell.json", [(0, 0), (40, 0), (40, 15), (15, 15), (15, 40), (0, 40)])
    shutil.copy(STEP, folder / "bracket.step")
    (folder / "corrupt.step").write_text("ISO-10303-21;\nHEADER;\nthis is not a STEP file\n")
    return folder


def manifest_rows(out: Path) -> list[dict]:
    lines = (out / "manifest.jsonl").read_text().splitlines()
    return [json.loads(line) for line in lines]


def check_output(out: Path, row: dict, domain) -> None:
    """The output file reads back as the mesh cadquad.mesh makes of the same input."""
    assert row["status"] in ("ok", "cached"), row
    m = cadquad.read(out / row["output"])
    ref = cadquad.mesh(domain, size=SIZE)
    assert (row["quads"], row["nodes"]) == (len(ref.quads), len(ref.points)) == (len(m.quads), len(m.points))
    np.testing.assert_array_equal(m.quads, ref.quads)
    scale = float(np.ptp(ref.points, axis=0).max())
    np.testing.assert_allclose(m.points[:, :2], ref.points[:, :2], rtol=0, atol=1e-12 * scale)
    sj = cadquad.quality(ref).scaled_jacobian
    assert row["min_sj"] == pytest.approx(float(sj.min()), rel=1e-12)
    assert row["mean_sj"] == pytest.approx(float(sj.mean()), rel=1e-12)
    assert row["bytes"] == (out / row["output"]).stat().st_size


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


# -- the local cluster -----------------------------------------------------------------


@pytest.fixture(scope="module")
def first(tmp_path_factory):
    """One batch on a LocalCluster of 2 workers, with every kind of failure in it."""
    tmp = tmp_path_factory.mktemp("batch")
    src = make_inputs(tmp / "in")
    pid_file = tmp / "sleeper.pid"
    hang = functools.partial(sleeper, str(pid_file))
    hang.name = "sleeper"  # a name attribute names the input (not its arguments, a path here)
    inputs = [
        str(src / "*.json"),  # ell, hexagon (sorted)
        src / "bracket.step",
        src / "corrupt.step",
        functools.partial(plate, 10.0),
        functools.partial(plate, 12.5, w=70.0),
        hang,
        segfault,
        raises,
    ]
    out = tmp / "out"
    rows = cadquad.batch(inputs, out, size=SIZE, workers=2, timeout=TIMEOUT, quiet=True)
    return tmp, src, out, inputs, rows, pid_file


def test_every_input_has_a_row_in_order(first):
    _, _, out, _, rows, _ = first
    names = [
        "ell",
        "hexagon",
        "bracket",
        "corrupt",
        "plate-10",
        "plate-12.5-w=70",
        "sleeper",
        "segfault",
        "raises",
    ]
    assert [r["name"] for r in rows] == names
    assert manifest_rows(out) == list(rows)  # the manifest is the returned table, line for line
    assert rows.counts == {"ok": 5, "failed": 4, "cached": 0}
    assert [r["status"] for r in rows] == ["ok"] * 3 + ["failed"] + ["ok"] * 2 + ["failed"] * 3


def test_good_outputs_read_back_as_the_same_meshes(first):
    _, src, out, _, rows, _ = first
    by_name = {r["name"]: r for r in rows}
    check_output(out, by_name["ell"], src / "ell.json")
    check_output(out, by_name["hexagon"], src / "hexagon.json")
    check_output(out, by_name["bracket"], src / "bracket.step")
    check_output(out, by_name["plate-10"], plate(10.0))
    check_output(out, by_name["plate-12.5-w=70"], plate(12.5, w=70.0))
    assert by_name["bracket"]["output"] == "bracket.inp"
    assert all(r["error"] is None and r["seconds"] > 0 for r in rows if r["status"] == "ok")


def test_failures_are_rows_that_say_why(first):
    _, _, out, _, rows, pid_file = first
    by_name = {r["name"]: r for r in rows}
    corrupt = by_name["corrupt"]["error"]
    assert "corrupt.step" in corrupt and "STEP" in corrupt, corrupt
    assert by_name["sleeper"]["error"] == f"timed out after {TIMEOUT:g} s: the process meshing it was killed"
    assert by_name["sleeper"]["seconds"] >= TIMEOUT
    crash = by_name["segfault"]["error"]
    assert crash.startswith("the process meshing it crashed: SIGSEGV (signal 11)"), crash
    assert "test_batch.py" in crash and "in segfault" in crash, crash  # where, from faulthandler
    assert by_name["raises"]["error"] == "RuntimeError: no part today: bad parameters"  # one line
    for name in ("corrupt", "sleeper", "segfault", "raises"):
        assert by_name[name]["output"] is None
        assert "\n" not in by_name[name]["error"]
    # The hung process was killed, not left running.
    assert not alive(int(pid_file.read_text()))


def test_nothing_but_outputs_and_manifest_is_left(first):
    _, _, out, _, rows, _ = first
    expected = {r["output"] for r in rows if r["output"]} | {"manifest.jsonl", ".cadquad-batch.lock"}
    assert {p.name for p in out.iterdir()} == expected  # no temporary folders or partial files


def test_resume_meshes_only_what_changed(first, tmp_path):
    tmp, src, out, inputs, rows, _ = first
    work = tmp_path / "out"
    shutil.copytree(out, work)
    good = inputs[:2] + inputs[3:5]  # the json glob, the STEP part, the two plates
    before = {p.name: p.stat() for p in work.glob("*.inp")}

    again = cadquad.batch(good, work, size=SIZE, workers=2, quiet=True)
    assert [r["status"] for r in again] == ["cached"] * 5
    for r in again:  # same rows as the first run, and the files were not touched
        first_row = next(f for f in rows if f["name"] == r["name"])
        assert {k: v for k, v in r.items() if k != "status"} == {
            k: v for k, v in first_row.items() if k != "status"
        }
        st = (work / r["output"]).stat()
        assert (st.st_ino, st.st_mtime_ns) == (before[r["output"]].st_ino, before[r["output"]].st_mtime_ns)
    assert [r["name"] for r in manifest_rows(work)] == [r["name"] for r in again]  # only this run's inputs

    # A changed input file is meshed again; the others stay cached.
    changed = tmp_path / "in"
    shutil.copytree(src, changed)
    angles = np.linspace(0.0, 2 * np.pi, 7)[:-1]
    write_polygon(changed / "hexagon.json", np.c_[36 * np.cos(angles), 30 * np.sin(angles)])
    inputs2 = [str(changed / "*.json"), changed / "bracket.step", *inputs[3:5]]
    third = cadquad.batch(inputs2, work, size=SIZE, workers=2, quiet=True)
    assert [(r["name"], r["status"]) for r in third] == [
        ("ell", "cached"),
        ("hexagon", "ok"),
        ("bracket", "cached"),
        ("plate-10", "cached"),
        ("plate-12.5-w=70", "cached"),
    ]
    check_output(work, third[1], changed / "hexagon.json")

    # A changed option is meshed again, everything.
    fourth = cadquad.batch(inputs2, work, size=SIZE, workers=2, quiet=True, scheme="triangles")
    assert [r["status"] for r in fourth] == ["ok"] * 5
    assert len({r["key"] for r in fourth} & {r["key"] for r in third}) == 0

    # A deleted or truncated output is made again.
    (work / "ell.inp").unlink()
    (work / "bracket.inp").write_text("*NODE\n")
    fifth = cadquad.batch(inputs2, work, size=SIZE, workers=2, quiet=True, scheme="triangles")
    assert [r["status"] for r in fifth] == ["ok", "cached", "ok", "cached", "cached"]

    # resume=False meshes everything again.
    sixth = cadquad.batch(inputs2, work, size=SIZE, workers=2, quiet=True, scheme="triangles", resume=False)
    assert [r["status"] for r in sixth] == ["ok"] * 5


def test_failed_inputs_are_tried_again(first, tmp_path):
    _, src, out, inputs, rows, _ = first
    work = tmp_path / "out"
    shutil.copytree(out, work)
    again = cadquad.batch([src / "corrupt.step", raises], work, size=SIZE, workers=2, quiet=True)
    assert [r["status"] for r in again] == ["failed", "failed"]
    assert [r["error"] for r in again] == [r["error"] for r in rows if r["name"] in ("corrupt", "raises")]


def test_an_input_that_now_fails_loses_its_old_output(tmp_path):
    src = make_inputs(tmp_path / "in")
    out = tmp_path / "out"
    first = cadquad.batch([src / "ell.json"], out, size=SIZE, workers=1, quiet=True)
    assert first[0]["status"] == "ok" and (out / "ell.inp").is_file()
    (src / "ell.json").write_text('{"vertices": [[0, 0], [1, 1]]}')  # two vertices: not a polygon
    second = cadquad.batch([src / "ell.json"], out, size=SIZE, workers=1, quiet=True)
    assert second[0]["status"] == "failed" and "vertices" in second[0]["error"]
    assert not (out / "ell.inp").exists()  # not left to look like a mesh of the new file


def test_an_interrupted_run_resumes_from_its_journal(tmp_path):
    """Rows are appended as inputs finish; a later row of a name wins, a torn line is
    skipped, and the end of the next run rewrites one row per input."""
    src = make_inputs(tmp_path / "in")
    out = tmp_path / "out"
    first = cadquad.batch([src / "ell.json", src / "hexagon.json"], out, size=SIZE, workers=1, quiet=True)
    lines = (out / "manifest.jsonl").read_text().splitlines()
    stale = dict(json.loads(lines[0]), status="failed", error="an older attempt")
    # As a killed run leaves it: an older row before the good one, and a torn last line.
    (out / "manifest.jsonl").write_text(json.dumps(stale) + "\n" + "\n".join(lines) + '\n{"input": "x", "na')
    again = cadquad.batch([src / "ell.json", src / "hexagon.json"], out, size=SIZE, workers=1, quiet=True)
    assert [r["status"] for r in again] == ["cached", "cached"]
    assert manifest_rows(out) == list(again) and [r["key"] for r in again] == [r["key"] for r in first]


def test_mapping_names_and_vertex_arrays(tmp_path):
    square = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 20.0], [0.0, 20.0]])
    rows = cadquad.batch(
        {
            "plate A": functools.partial(plate, 8.0),
            "square": square,
            "ring": shapely.Point(0, 0).buffer(30, 16),
        },
        tmp_path,
        size=SIZE,
        format="msh",
        workers=2,
        quiet=True,
    )
    assert [(r["name"], r["output"], r["status"]) for r in rows] == [
        ("plate_A", "plate_A.msh", "ok"),
        ("square", "square.msh", "ok"),
        ("ring", "ring.msh", "ok"),
    ]
    check_output(tmp_path, rows[1], square)


def test_build123d_shape_input(tmp_path):
    build123d = pytest.importorskip("build123d")
    part = build123d.Box(40, 30, 5) - build123d.Cylinder(6, 5)  # a boolean: it does not pickle
    part.label = "holed block"
    rows = cadquad.batch([part], tmp_path, size=SIZE, workers=1, quiet=True)
    assert rows[0]["name"] == "holed_block" and rows[0]["status"] == "ok", rows[0]
    check_output(tmp_path, rows[0], part)
    again = cadquad.batch([part], tmp_path, size=SIZE, workers=1, quiet=True)
    assert again[0]["status"] == "cached"


def test_progress_and_summary_on_stderr(tmp_path, capfd):
    src = make_inputs(tmp_path / "in")
    cadquad.batch([src / "ell.json", raises], tmp_path / "out", size=SIZE, workers=1)
    err = capfd.readouterr().err
    assert "cadquad batch: failed: raises: RuntimeError: no part today: bad parameters" in err
    assert "cadquad batch: 2 inputs: 1 ok, 1 failed, 0 cached in" in err and "on 1 worker;" in err
    cadquad.batch([src / "ell.json"], tmp_path / "out2", size=SIZE, workers=1, quiet=True)
    assert capfd.readouterr() == ("", "")


# -- bad input: a clear error, and nothing written -------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "error", "words"),
    [
        ({"size": 0}, ParameterError, "size must be a positive number, got 0"),
        ({"size": float("nan")}, ParameterError, "size must be a positive number, got nan"),
        ({"size": "2"}, ParameterError, "size must be a positive number, got '2'"),
        ({"size": 2, "timeout": -1}, ParameterError, "timeout must be a positive number of seconds, got -1"),
        ({"size": 2, "workers": 0}, ParameterError, "workers must be a whole number >= 1, got 0"),
        (
            {"size": 2, "workers": 2, "scheduler": "tcp://127.0.0.1:1"},
            ParameterError,
            "the cluster has its own",
        ),
        ({"size": 2, "format": "docx"}, FormatError, "unknown format 'docx'"),
        ({"size": 2, "divisions": 4}, ParameterError, "give size=, not divisions="),
        ({"size": 2, "colour": "red"}, ParameterError, "cadquad.mesh has no option 'colour'"),
        ({"size": 2, "scheme": "hexes"}, ParameterError, "unknown scheme 'hexes'"),
        (
            {"size": 2, "write_options": {"elements": "S4"}},
            ParameterError,
            "format abaqus has no option 'elements'",
        ),
    ],
)
def test_bad_options_raise_before_anything_is_written(tmp_path, kwargs, error, words):
    out = tmp_path / "out"
    with pytest.raises(error) as info:
        cadquad.batch([functools.partial(plate, 5.0)], out, **kwargs)
    assert words in str(info.value)
    assert not out.exists()


@pytest.mark.parametrize(
    ("make", "words"),
    [
        (lambda d: [d / "ell.json", d / "missing.step"], "no such file or bundled model: "),
        (lambda d: [str(d / "*.stp")], "no file matches "),
        (lambda d: [d], "is a folder: give the files, or a glob"),
        (lambda d: [ROOT / "README.md"], "cannot mesh "),
        (lambda d: [d / "ell.json", 42], "input 1 (int 42) is not an input"),
        (lambda d: [], "no inputs given"),
        (lambda d: {"both": str(d / "*.json")}, "which matches 2 files; one name cannot name them all"),
    ],
)
def test_bad_inputs_raise_before_anything_is_written(tmp_path, make, words):
    src = make_inputs(tmp_path / "in")
    out = tmp_path / "out"
    with pytest.raises((FormatError, ParameterError)) as info:
        cadquad.batch(make(src), out, size=SIZE, workers=1)
    assert words in str(info.value)
    assert not out.exists()


def test_unreachable_scheduler_is_a_clear_error(tmp_path):
    with pytest.raises(ParameterError, match="cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'"):
        cadquad.batch([functools.partial(plate, 5.0)], tmp_path, size=SIZE, scheduler="tcp://127.0.0.1:9")
    assert [p.name for p in tmp_path.iterdir()] == [".cadquad-batch.lock"]  # nothing meshed, no manifest


def test_one_batch_at_a_time_per_folder(tmp_path):
    """Another process's batch holds the folder's lock: refused, and nothing written."""
    import subprocess
    import sys

    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import fcntl, sys, time\n"
            f"f = open({str(tmp_path / '.cadquad-batch.lock')!r}, 'a')\n"
            "fcntl.lockf(f, fcntl.LOCK_EX)\n"
            "print('locked', flush=True)\n"
            "sys.stdin.read()\n",
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline() == "locked\n"
        with pytest.raises(FormatError, match="another cadquad batch is writing to"):
            cadquad.batch([functools.partial(plate, 5.0)], tmp_path, size=SIZE, workers=1, quiet=True)
        assert not (tmp_path / "manifest.jsonl").exists()
    finally:
        holder.stdin.close()
        holder.wait()
    assert (
        cadquad.batch([functools.partial(plate, 5.0)], tmp_path, size=SIZE, workers=1, quiet=True).counts[
            "ok"
        ]
        == 1
    )


def test_a_second_batch_in_this_process_is_refused_while_one_runs(tmp_path):
    from cadquad._batch._manifest import locked

    with locked(tmp_path), pytest.raises(FormatError, match="another cadquad batch is writing to"):
        cadquad.batch([functools.partial(plate, 5.0)], tmp_path, size=SIZE, workers=1, quiet=True)


def test_batches_one_after_another_on_a_cluster_that_stays(tmp_path):
    """The workers' helper processes outlive a batch on a cluster the caller keeps; they
    must not keep the folder locked (they did, when the lock was a flock they inherited)."""
    from distributed import Client, LocalCluster

    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=False) as cluster,
        Client(cluster) as client,
    ):
        first = cadquad.batch(
            [functools.partial(plate, 5.0)], tmp_path, size=SIZE, scheduler=client, quiet=True
        )
        second = cadquad.batch(
            [functools.partial(plate, 5.0), functools.partial(plate, 6.0)],
            tmp_path,
            size=SIZE,
            scheduler=client,
            quiet=True,
        )
    assert first.counts["ok"] == 1 and second.counts == {"ok": 1, "failed": 0, "cached": 1}


def test_the_local_cluster_wakes_its_event_loop_rarely():
    """The local cluster's scheduler and workers share this process's event loop thread
    with the client: no 10 ms profiler, no 20 ms tick, no memory monitor waking it (they
    took ~0.1 of a core from the helpers), and the caller's own Dask settings untouched."""
    import dask

    from cadquad._batch._cluster import connect

    before = dask.config.get("distributed.admin.tick.interval")
    with connect(None, 2, dashboard=False) as (client, local):
        assert local
        servers = [client.cluster.scheduler, *client.cluster.workers.values()]
        for server in servers:
            callbacks = server.periodic_callbacks
            assert "profile" not in callbacks and "memory_monitor" not in callbacks, sorted(callbacks)
            assert callbacks["tick"].callback_time >= 1000
            assert callbacks["monitor"].callback_time >= 2000
    assert dask.config.get("distributed.admin.tick.interval") == before
    assert dask.config.get("distributed.worker.profile.enabled")


@pytest.mark.parametrize("dashboard", [False, True])
def test_a_busy_dashboard_port_prints_nothing(dashboard):
    """Dask's default port 8787 is often another cluster's (a notebook's): the local
    cluster then warned 'Port 8787 is already in use' on stderr, even under ``quiet``
    (seen as a failure of the CLI's quiet test beside other runs). Without a dashboard
    it takes any free port; with one, the port Dask moves to is the one reported."""
    import socket
    import warnings

    from cadquad._batch._cluster import connect
    from cadquad._batch._cluster import dashboard as link

    holder = socket.socket()
    try:
        holder.bind(("0.0.0.0", 8787))
        holder.listen()
    except OSError:
        pass  # held already: by another cluster, as in the case this is about
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with connect(None, 1, dashboard=dashboard) as (client, _local):
                port = client.cluster.scheduler.http_server.port
                shown = link(client)
            shown_warnings = [str(w.message) for w in caught if not issubclass(w.category, ResourceWarning)]
            assert shown_warnings == []  # (a ResourceWarning is not shown by default)
        assert port != 8787
        if dashboard and shown is not None:  # bokeh installed: its link names the port used
            assert f":{port}/" in shown, shown
    finally:
        holder.close()


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="reads /proc (Linux)")
def test_helpers_do_not_hold_the_callers_pipes(tmp_path):
    """A pipe the caller has open when a helper forks (a subprocess it runs, say) must not
    stay open in the helper: its reader would wait for an end of file for as long as the
    helper lives, which on a cluster the caller keeps is until the cluster closes."""
    from distributed import Client, LocalCluster

    from cadquad._batch import _worker

    r, w = os.pipe()
    ours = os.fstat(w).st_ino
    try:
        with (
            LocalCluster(n_workers=1, threads_per_worker=1, processes=False) as cluster,
            Client(cluster) as client,
        ):
            done = cadquad.batch(
                [functools.partial(plate, 5.0)], tmp_path, size=SIZE, scheduler=client, quiet=True
            )
            assert done.counts["ok"] == 1
            helpers = list(_worker._HELPERS)
            assert helpers  # still alive: the cluster stays
            for pid in helpers:
                held = [os.readlink(f) for f in Path(f"/proc/{pid}/fd").iterdir()]
                assert f"pipe:[{ours}]" not in held, held
    finally:
        os.close(r)
        os.close(w)
