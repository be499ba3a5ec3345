"""Copies the generated result tables and outputs into the README and the docs pages: no number is typed by hand.

A page's table stands between two markers that name the generated file and the section it
comes from (the heading's text; empty for the file's first table), each on a line of its own::

    <!-- table: docs/results/v1/leaderboard.md#ComPush-v1 -->
    | agent | ... |
    <!-- /table -->

A command's printed output (a text file of ``docs/results``) is copied the same way into a
``text`` block, whole or its last lines::

    <!-- output: docs/results/baseline-paper-lab.txt#last 2 lines -->
    ```text
    ...
    ```
    <!-- /output -->

The source path is relative to the repository root, whichever page the marker is on.

``python scripts/copy_tables.py [PAGE ...]`` rewrites every such block of the pages named (by
default every page that carries a marker: :func:`marked_pages`); ``--check`` only says which
blocks differ from their source (exit status 1), which ``tests/test_readme.py`` runs.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: Where a page's tables are copied from: generated output, never a page to copy into.
RESULTS = ROOT / "docs" / "results"
OPENING = re.compile(r"^<!-- (table|output): ", re.M)
BLOCK = re.compile(
    r"^(<!-- table: (?P<source>[^#\s]+)#(?P<section>[^>]*?) -->\n)(?P<table>.*?)^(<!-- /table -->)", re.S | re.M
)
OUTPUT = re.compile(
    r"^(<!-- output: (?P<source>[^#\s]+)(?:#last (?P<last>[1-9]\d*) lines)? -->\n```text\n)"
    r"(?P<text>.*?)^(```\n<!-- /output -->)",
    re.S | re.M,
)


def markdown_pages() -> list[Path]:
    """The hand-written Markdown pages: those at the repository's top and under ``docs/``, but not ``docs/results``."""
    pages = sorted(ROOT.glob("*.md")) + sorted((ROOT / "docs").rglob("*.md"))
    return [page for page in pages if RESULTS not in page.parents]


def marked_pages() -> list[Path]:
    """The pages that carry at least one table or output marker: what a bare ``copy_tables.py`` updates."""
    return [page for page in markdown_pages() if OPENING.search(page.read_text())]


def source_table(path: Path, section: str) -> str:
    """The first Markdown table under the heading ``section`` of ``path`` (the file's first if empty)."""
    lines = path.read_text().splitlines()
    start = 0
    if section:
        heads = [i for i, line in enumerate(lines) if re.fullmatch(r"#+ " + re.escape(section), line)]
        if len(heads) != 1:
            raise SystemExit(f"{path}: {len(heads)} headings read {section!r} (want exactly one)")
        start = heads[0] + 1
    table: list[str] = []
    for line in lines[start:]:
        if line.startswith("|"):
            table.append(line)
        elif table or (section and line.startswith("#")):
            break
    if not table:
        raise SystemExit(f"{path}: no table under {section or 'the top'!r}")
    return "\n".join(table) + "\n"


def source_output(path: Path, last: int | None) -> str:
    """The text of ``path``, or its ``last`` lines."""
    lines = path.read_text().splitlines()
    return "\n".join(lines[-last:] if last else lines) + "\n"


def copied(page: str) -> tuple[str, list[str]]:
    """The page with every marked table and output replaced by its source's, and the sources that differed.

    A marker that opens a block and never closes it is refused: its block would go unchecked.
    """
    for kind, pattern, closing in (("table", BLOCK, "<!-- /table -->"), ("output", OUTPUT, "```\n<!-- /output -->")):
        opened = len(re.findall(f"^<!-- {kind}: ", page, flags=re.M))
        if opened != len(pattern.findall(page)):
            raise ValueError(f"{kind} marker(s) without a {closing!r} that closes them")
    stale: list[str] = []

    def replace_table(match: re.Match[str]) -> str:
        table = source_table(ROOT / match["source"], match["section"])
        if table != match["table"]:
            stale.append(f"{match['source']}#{match['section']}")
        return match[1] + table + match[5]

    def replace_output(match: re.Match[str]) -> str:
        last = int(match["last"]) if match["last"] else None
        text = source_output(ROOT / match["source"], last)
        if text != match["text"]:
            stale.append(match["source"] + (f"#last {last} lines" if last else ""))
        return match[1] + text + match[5]

    return OUTPUT.sub(replace_output, BLOCK.sub(replace_table, page)), stale


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only report stale tables (exit 1 if any)")
    parser.add_argument(
        "pages", nargs="*", type=Path, help="pages to update (default: every page that carries a marker)"
    )
    args = parser.parse_args(argv)
    pages: list[Path] = args.pages or marked_pages()
    missing = [str(page) for page in pages if not page.is_file()]
    if missing:
        parser.error(f"no such page: {', '.join(missing)}")
    unmarked = [str(page) for page in pages if not OPENING.search(page.read_text())]
    if unmarked:
        parser.error(f"no table or output markers in {', '.join(unmarked)}")
    any_stale = False
    for page in pages:
        text = page.read_text()
        try:
            new, stale = copied(text)
        except ValueError as err:
            parser.exit(2, f"{page}: {err}\n")
        for name in stale:
            print(f"{page}: copy of {name} {'differs from its source' if args.check else 'updated'}")
        any_stale = any_stale or bool(stale)
        if not args.check and new != text:
            page.write_text(new)
    return 1 if args.check and any_stale else 0


if __name__ == "__main__":
    sys.exit(main())
