"""The README's promises: CI runs its test command, and its Python and CAD examples run.
(The docs' examples, error messages and links, and the README's links: tests/test_package_docs.py.)"""

import re
from pathlib import Path

import cadquad

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def _bash_blocks():
    return re.findall(r"```bash\n(.*?)```", README, flags=re.S)


def test_ci_runs_the_readme_test_command():
    setup = _bash_blocks()[:2]
    assert "cadquad mesh" in setup[0] and "pytest" in setup[1]
    test_command = setup[1].strip()
    ci_lines = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert test_command in ci_lines


def test_python_example_runs(tmp_path, monkeypatch):
    code = re.findall(r"```python\n(.*?)```", README, flags=re.S)[0]
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    m = namespace["m"]
    assert isinstance(m, cadquad.QuadMesh) and (tmp_path / "plate.obj").exists()
    e = m.points[m.quads] - m.points[m.quads[:, [1, 2, 3, 0]]]
    assert (e**2).sum(-1).max() ** 0.5 <= 0.05


def test_cad_example_runs(tmp_path, monkeypatch):
    code = re.findall(r"```python\n(.*?)```", README, flags=re.S)[1]
    assert "l_bracket.step" in code
    monkeypatch.chdir(tmp_path)
    code = code.replace('"models/cad/', f'"{ROOT / "models" / "cad"}/')
    exec(compile(code, "README.md (CAD)", "exec"), {})
    assert (tmp_path / "bracket.inp").stat().st_size > 0
