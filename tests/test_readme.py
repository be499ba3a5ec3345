"""The README's Python examples run as written, and its quickstart prints what the README says."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_python_examples_run_and_print_the_stated_figures() -> None:
    blocks = _python_blocks()
    assert len(blocks) >= 2
    namespace: dict[str, object] = {}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        for block in blocks:
            exec(compile(block, str(README), "exec"), namespace)
    first = out.getvalue().splitlines()[0].split()
    # The quickstart's comment states these figures; they must be what the code prints.
    stated = re.search(r"# ([\d.]+) mm, ([\d.]+) % of the diameter, ([\d.]+) s", blocks[0])
    assert stated, "the quickstart's print has no comment stating its figures"
    assert f"{float(first[0]):.2f}" == stated[1] and f"{float(first[1]):.2f}" == stated[2]
    assert f"{float(first[2]):.1f}" == stated[3]
