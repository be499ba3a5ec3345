"""The README's Python examples run as written and print what it says; its result tables are the generated ones."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import re
from pathlib import Path
from typing import Any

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


def _copy_tables() -> Any:
    """``scripts/copy_tables.py``, imported by path (``scripts/`` is not a package)."""
    path = README.parent / "scripts" / "copy_tables.py"
    spec = importlib.util.spec_from_file_location("copy_tables", path)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_result_tables_are_the_generated_ones() -> None:
    # The README's boards are copies of the generated files (`python scripts/copy_tables.py`);
    # a number typed or edited by hand, or a board regenerated without copying, fails here.
    copy_tables = _copy_tables()
    text = README.read_text()
    sources = [m["source"] + "#" + m["section"] for m in copy_tables.BLOCK.finditer(text)]
    assert "docs/results/v1/leaderboard.md#ComPush-v1" in sources
    assert "docs/results/v1/leaderboard.md#ComPushLab-v1" in sources
    assert "docs/results/v1/leaderboard.md#ComPushUnseenTest-v1" in sources
    _, stale = copy_tables.copied(text)
    assert stale == [], f"stale README tables (run `python scripts/copy_tables.py`): {stale}"
    # The check itself notices an edited number.
    tampered = text.replace("| secant | — | 1 | 50 |", "| secant | — | 1 | 49 |", 1)
    assert tampered != text
    assert copy_tables.copied(tampered)[1] != []


def test_fidelity_tables_are_the_generated_ones() -> None:
    # docs/fidelity.md's ablation tables are copies of docs/results/v2/ablation/ablation.md too.
    copy_tables = _copy_tables()
    page = README.parent / "docs" / "fidelity.md"
    assert page in copy_tables.PAGES
    text = page.read_text()
    sources = [m["source"] for m in copy_tables.BLOCK.finditer(text)]
    assert sources.count("docs/results/v2/ablation/ablation.md") == 4
    _, stale = copy_tables.copied(text)
    assert stale == [], f"stale docs/fidelity.md tables (run `python scripts/copy_tables.py`): {stale}"
