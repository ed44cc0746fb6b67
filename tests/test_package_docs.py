"""The docs' promises (docs/*.md): every Python block runs, every fence says what it is,
the error messages quoted are the real ones, and every relative link leads somewhere."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

import cadquad

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted((ROOT / "docs").glob("*.md"))
PAGES = [ROOT / "README.md", *DOCS]
FENCE = re.compile(r"^```(\S*)\n(.*?)^```", flags=re.S | re.M)
# Only python blocks run; the others are shown, not executed.
LANGUAGES = {"python", "bash", "console", "text", "json"}


def _blocks(page: Path, language: str) -> list[str]:
    return [body for lang, body in FENCE.findall(page.read_text()) if lang == language]


def _run_block(code: str, name: str, tmp_path: Path, monkeypatch) -> dict:
    """Run ``code`` in a fresh namespace inside ``tmp_path``, with the CAD sample paths
    pointed at this checkout's models/cad (as a user runs them from the repository root)."""
    monkeypatch.chdir(tmp_path)
    code = code.replace('"models/cad/', f'"{ROOT / "models" / "cad"}/')
    namespace: dict = {"__name__": "__docs__"}
    exec(compile(code, name, "exec"), namespace)
    return namespace


DOC_BLOCKS = [(page, i, code) for page in DOCS for i, code in enumerate(_blocks(page, "python"))]


def test_the_docs_have_pages_and_examples():
    names = {p.name for p in DOCS}
    assert {"method.md", "cad.md", "formats.md", "errors.md", "quality.md", "benchmarks.md"} <= names
    assert len(DOC_BLOCKS) >= 6


@pytest.mark.parametrize(
    ("page", "index", "code"), DOC_BLOCKS, ids=[f"{p.stem}-{i}" for p, i, _ in DOC_BLOCKS]
)
def test_docs_python_block_runs(page, index, code, tmp_path, monkeypatch):
    assert "CadQuadFreeCAD" not in code  # FreeCAD examples need freecadcmd: tests/test_freecad.py
    _run_block(code, f"{page.name} block {index}", tmp_path, monkeypatch)


def test_every_fence_names_a_known_language():
    for page in PAGES:
        for lang, _body in FENCE.findall(page.read_text()):
            # An unmarked or misspelt fence (```py) would silently escape the runner.
            assert lang in LANGUAGES, f"{page.name}: a ```{lang} block"


def test_every_readme_python_block_is_run_somewhere():
    blocks = _blocks(ROOT / "README.md", "python")
    # The first two run in tests/test_package_readme.py, the FreeCAD one in tests/test_freecad.py.
    assert len(blocks) == 3 and "CadQuadFreeCAD" in blocks[2]


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    text = FENCE.sub("", page.read_text())
    return {_slug(h) for h in re.findall(r"^#+ (.*)$", text, flags=re.M)}


def test_relative_links_lead_to_files_and_headings():
    checked = 0
    for page in PAGES:
        text = FENCE.sub("", page.read_text())
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+:", target):
                continue  # http(s), mailto: not checked offline
            path, _, anchor = target.partition("#")
            dest = (page.parent / path).resolve() if path else page
            assert dest.exists(), f"{page.name}: link to {target}: no such file"
            if anchor and dest.suffix == ".md":
                assert anchor in _anchors(dest), f"{page.name}: link to {target}: no such heading"
            checked += 1
    assert checked > 40


def _quoted(page: Path, heading: str) -> list[str]:
    """The lines of the first ``text`` block after ``heading``."""
    text = page.read_text()
    (block,) = FENCE.findall(text[text.index(heading) :])[:1]
    assert block[0] == "text"
    return [line for line in block[1].splitlines() if line]


def test_error_messages_quoted_are_the_real_ones():
    cases = [
        (([(0, 0), (1, 0), (1, 1), (0.5, 0.4), (0, 1)],), {"scheme": "quads"}),
        (([(0, 0), (1, 0), (1, 0), (0, 1)],), {}),
        (([(0, 0), (1, 0), (1, 1), (0, 1)],), {"divisions": 3}),
        (([(0, 0), (1, 0), (1, 1), (0, 1)],), {"interior_point": (2, 2)}),
        (("six_sided",), {"divisions": 2_000_000, "scheme": "quads"}),
    ]
    real = []
    for args, kw in cases:
        with pytest.raises(cadquad.CadquadError) as ei:
            cadquad.mesh(*args, **kw)
        real.append(str(ei.value))
    quoted = _quoted(ROOT / "docs" / "errors.md", "## The messages")
    assert len(quoted) == len(real)
    for doc, message in zip(quoted, real, strict=True):
        # "..." stands for the part that depends on the machine (the memory available).
        assert message.startswith(doc[:-3]) if doc.endswith("...") else doc == message


def test_cli_error_line_is_real(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "cadquad", "mesh", "-n", "3"], cwd=tmp_path, capture_output=True, text=True
    )
    assert r.returncode == 2
    console = [b for lang, b in FENCE.findall((ROOT / "docs" / "errors.md").read_text()) if lang == "console"]
    assert console[-1].splitlines()[1] == r.stderr.strip()
    assert f"`{r.stderr.strip()}`" in (ROOT / "docs" / "cli.md").read_text()


def test_renumbering_figures_are_measured():
    text = (ROOT / "docs" / "formats.md").read_text()
    before, after = map(int, re.search(r"m\.bandwidth (\d+) -> r\.bandwidth (\d+) here", text).groups())
    m = cadquad.mesh("six_sided", size=0.05)
    assert (m.bandwidth, m.renumbered().bandwidth) == (before, after)
