"""Long work reports its stages to whoever asks; nobody else sees anything."""

import io
from pathlib import Path

import cadquad
from cadquad._base.progress import StderrReporter, report, reporting

ROOT = Path(__file__).resolve().parent.parent


def test_a_callable_gets_every_face_and_sweep():
    seen = []
    cadquad.mesh(ROOT / "models" / "cad" / "l_bracket.step", size=6, progress=lambda *a: seen.append(a))
    faces = [a for a in seen if a[0] == "meshing faces"]
    assert [d for _, d, _ in faces] == list(range(12)) and {t for *_, t in faces} == {12}
    assert any(stage == "smoothing" for stage, *_ in seen)


def test_nothing_is_reported_unless_asked(capsys):
    report("smoothing", 1, 2)  # no reporter installed: a no-op
    cadquad.mesh("six_sided", size=0.05)
    assert capsys.readouterr().err == ""


def test_stderr_reporter_lines():
    out = io.StringIO()
    reporter = StderrReporter(stream=out, delay=0.0)
    with reporting(reporter):
        report("meshing faces", 3, 10)
    assert out.getvalue().startswith("cadquad: meshing faces 3/10 (")

    # A terminal gets one line redrawn in place, cleared at the end.
    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty = Tty()
    reporter = StderrReporter(stream=tty, delay=0.0)
    with reporting(reporter):
        report("smoothing", 1, 30)
    assert tty.getvalue().startswith("\r\033[Kcadquad: smoothing 1/30") and tty.getvalue().endswith(
        "\r\033[K"
    )


def test_the_cli_takes_progress_flags(tmp_path):
    from cadquad.cli import main

    assert (
        main(["mesh", "six_sided", "-o", str(tmp_path / "m.obj"), "--no-picture", "--no-progress", "-q"]) == 0
    )
    assert main(["mesh", "six_sided", "-o", str(tmp_path / "m.obj"), "--no-picture", "--progress", "-q"]) == 0
