"""The README's commands and Python examples work as written; every page's result tables are the generated ones."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import re
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def _python_blocks(page: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)


def _run_blocks(page: Path) -> tuple[list[str], list[str]]:
    """Runs every Python block of ``page`` in order in one namespace; the blocks and what they printed."""
    blocks = _python_blocks(page)
    namespace: dict[str, object] = {}
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        for block in blocks:
            exec(compile(block, str(page), "exec"), namespace)
    return blocks, out.getvalue().splitlines()


def test_readme_python_examples_run_and_print_the_stated_figures() -> None:
    blocks, printed = _run_blocks(README)
    assert len(blocks) >= 2
    first = printed[0].split()
    # The quickstart's comment states these figures; they must be what the code prints.
    stated = re.search(r"# ([\d.]+) mm, ([\d.]+) % of the diameter, ([\d.]+) s", blocks[0])
    assert stated, "the quickstart's print has no comment stating its figures"
    assert f"{float(first[0]):.2f}" == stated[1] and f"{float(first[1]):.2f}" == stated[2]
    assert f"{float(first[2]):.1f}" == stated[3]


def test_environments_page_example_runs_the_test_split_in_order() -> None:
    # docs/environments.md says sub-env i of the test split's vector env runs test scenario i.
    blocks, printed = _run_blocks(ROOT / "docs" / "environments.md")
    assert len(blocks) == 1
    assert printed[0].startswith("[0 1 2]"), printed


def _section(page: Path, heading: str) -> str:
    text = page.read_text()
    start = text.index(f"\n## {heading}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end >= 0 else None]


def test_readme_gives_a_newcomer_exactly_two_commands_and_ci_runs_the_second() -> None:
    blocks = re.findall(r"```sh\n(.*?)```", _section(README, "Two commands"), flags=re.S)
    assert len(blocks) == 1
    install_and_run, test = blocks[0].splitlines()
    assert "pip install ." in install_and_run and install_and_run.endswith("compush baseline")
    assert test == "bash scripts/test.sh"
    assert (ROOT / "scripts" / "test.sh").is_file()
    assert "exec bash scripts/test.sh" in (ROOT / ".ci" / "run").read_text()


def _copy_tables() -> Any:
    """``scripts/copy_tables.py``, imported by path (``scripts/`` is not a package)."""
    path = ROOT / "scripts" / "copy_tables.py"
    spec = importlib.util.spec_from_file_location("copy_tables", path)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


#: Which page publishes which generated tables (each source of a page, with how many times).
PUBLISHED = {
    "README.md": {"docs/results/v1/leaderboard.md#ComPush-v1": 1},
    "docs/leaderboards.md": {
        "docs/results/v2/leaderboard.md#ComPush-v2": 1,
        "docs/results/v2/leaderboard.md#ComPushLab-v2": 1,
        "docs/results/v2/leaderboard.md#ComPushUnseenTest-v2": 1,
        "docs/results/v2/leaderboard.md#ComPushLabUnseenTest-v2": 1,
        "docs/results/v1/leaderboard.md#ComPush-v1": 1,
        "docs/results/v1/leaderboard.md#ComPushLab-v1": 1,
        "docs/results/v1/leaderboard.md#ComPushUnseenTest-v1": 1,
        "docs/results/v1/decision-period/decision-period.md#": 1,
    },
    "docs/leaderboards-v0.md": {
        "docs/results/leaderboard.md#ComPush-v0": 1,
        'docs/results/leaderboard.md#ComPush-v0 with {"timing": {"dt_control": 0.25}}': 1,
        "docs/results/leaderboard.md#fast-push-3pt (CoM within R/3)": 1,
    },
}


def test_every_page_with_table_markers_is_found_and_publishes_its_boards() -> None:
    copy_tables = _copy_tables()
    marked = {str(page.relative_to(ROOT)) for page in copy_tables.marked_pages()}
    assert set(PUBLISHED) | {"docs/fidelity.md"} <= marked
    assert not any(name.startswith("docs/results/") for name in marked)
    for name, sources in PUBLISHED.items():
        text = (ROOT / name).read_text()
        found = [m["source"] + "#" + m["section"] for m in copy_tables.BLOCK.finditer(text)]
        for source, count in sources.items():
            assert found.count(source) == count, f"{name}: {source}"
    leaderboards = (ROOT / "docs" / "leaderboards.md").read_text()
    outputs = [
        m["source"] + (f"#last {m['last']} lines" if m["last"] else "")
        for m in copy_tables.OUTPUT.finditer(leaderboards)
    ]
    assert outputs == ["docs/results/baseline-paper-sim.txt", "docs/results/baseline-paper-lab.txt#last 2 lines"]
    fidelity = (ROOT / "docs" / "fidelity.md").read_text()
    sources = [m["source"] for m in copy_tables.BLOCK.finditer(fidelity)]
    assert sources.count("docs/results/v2/ablation/ablation.md") == 4


def test_every_marked_table_and_output_is_the_generated_one() -> None:
    # A page's boards and printed outputs are copies of the generated files (`python
    # scripts/copy_tables.py`); a number typed or edited by hand, or a board regenerated
    # without copying, fails here.
    copy_tables = _copy_tables()
    for page in copy_tables.marked_pages():
        _, stale = copy_tables.copied(page.read_text())
        assert stale == [], f"stale tables in {page} (run `python scripts/copy_tables.py`): {stale}"


def test_an_edited_number_is_noticed() -> None:
    copy_tables = _copy_tables()
    text = README.read_text()
    tampered = text.replace("| secant | — | 1 | 50 |", "| secant | — | 1 | 49 |", 1)
    assert tampered != text
    assert copy_tables.copied(tampered)[1] == ["docs/results/v1/leaderboard.md#ComPush-v1"]
    page = (ROOT / "docs" / "leaderboards.md").read_text()
    tampered = page.replace(
        "off-centre mean (the study reports this)            9.32",
        "off-centre mean (the study reports this)            9.31",
        1,
    )
    assert tampered != page
    assert copy_tables.copied(tampered)[1] == ["docs/results/baseline-paper-lab.txt#last 2 lines"]


STALE_PAGE = """# A page

<!-- table: docs/results/v1/leaderboard.md#ComPush-v1 -->
| agent | made up |
<!-- /table -->

<!-- output: docs/results/baseline-paper-sim.txt#last 1 lines -->
```text
made up
```
<!-- /output -->
"""


def test_copy_tables_updates_the_page_it_is_given(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    copy_tables = _copy_tables()
    page = tmp_path / "page.md"
    page.write_text(STALE_PAGE)
    assert copy_tables.main(["--check", str(page)]) == 1
    assert page.read_text() == STALE_PAGE, "--check must not write"
    assert copy_tables.main([str(page)]) == 0
    assert "updated" in capsys.readouterr().out
    board = copy_tables.source_table(ROOT / "docs/results/v1/leaderboard.md", "ComPush-v1")
    last_line = (ROOT / "docs/results/baseline-paper-sim.txt").read_text().splitlines()[-1]
    assert last_line.startswith("off-centre mean")
    assert page.read_text() == STALE_PAGE.replace("| agent | made up |\n", board).replace("made up\n", last_line + "\n")
    assert copy_tables.main(["--check", str(page)]) == 0


def test_copy_tables_refuses_a_page_without_markers_or_with_an_unclosed_one(tmp_path: Path) -> None:
    copy_tables = _copy_tables()
    plain = tmp_path / "plain.md"
    plain.write_text("# No tables here\n")
    with pytest.raises(SystemExit) as refused:
        copy_tables.main([str(plain)])
    assert refused.value.code == 2
    unclosed = tmp_path / "unclosed.md"
    for opening in ("<!-- table: docs/results/v1/leaderboard.md#ComPush-v1 -->\n| a |\n", "<!-- output: x.txt -->\n"):
        unclosed.write_text(STALE_PAGE + "\n" + opening)
        with pytest.raises(SystemExit) as refused:
            copy_tables.main([str(unclosed)])
        assert refused.value.code == 2
        assert unclosed.read_text() == STALE_PAGE + "\n" + opening, "a refused page is left as it was"
