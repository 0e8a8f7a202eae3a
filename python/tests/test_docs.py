"""docs/PYTHON.md's examples print what the page shows: each ```python block is run (from
the repository root, in a namespace of its own), and where a plain ``` block follows it, its
output must be that block, line for line. SYNCSWEEP_BLESS=1 writes what they print into the
page instead (then read the change)."""

import contextlib
import io
import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "PYTHON.md"


def examples():
    text = DOC.read_text()
    blocks = re.findall(r"```(\w*)\n(.*?)```", text, flags=re.S)
    out = []
    for i, (lang, body) in enumerate(blocks):
        if lang != "python":
            continue
        shown = blocks[i + 1][1] if i + 1 < len(blocks) and blocks[i + 1][0] == "" else None
        out.append(pytest.param(body, shown, id=f"block{i}"))
    return out


@pytest.mark.parametrize("code,shown", examples())
def test_python_md_example_prints_what_the_page_shows(code, shown, monkeypatch):
    if "check(" in code or "devices()" in code:
        pytest.skip("depends on this machine's adapters")
    monkeypatch.chdir(ROOT)
    buf = io.StringIO()
    cwd = os.getcwd()
    try:
        with contextlib.redirect_stdout(buf):
            exec(compile(code, str(DOC), "exec"), {"__name__": "__doc_example__"})
    finally:
        os.chdir(cwd)
    if shown is not None:
        got = [l.rstrip() for l in buf.getvalue().rstrip("\n").splitlines()]
        want = [l.rstrip() for l in shown.rstrip("\n").splitlines()]
        if os.environ.get("SYNCSWEEP_BLESS") == "1" and got != want:
            text = DOC.read_text()
            old = "```python\n" + code + "```\n\n```\n" + shown + "```"
            new = "```python\n" + code + "```\n\n```\n" + "\n".join(got) + "\n```"
            assert old in text, "the block is not where the page has it"
            DOC.write_text(text.replace(old, new, 1))
            return
        assert got == want, "\n".join(["got:"] + got + ["want:"] + want)
