"""Copies the generated result tables into the README and the docs pages, so that no published number is typed by hand.

A page's table stands between two markers that name the generated file and the section it
comes from (the heading's text; empty for the file's first table)::

    <!-- table: docs/results/v1/leaderboard.md#ComPush-v1 -->
    | agent | ... |
    <!-- /table -->

``python scripts/copy_tables.py`` rewrites every such table of :data:`PAGES` (or of the pages
named on the command line) from its file; ``--check`` only says which ones differ (exit status
1), which ``tests/test_readme.py`` runs.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
#: The pages whose tables are copies: the README and the docs that publish generated tables.
PAGES = (README, ROOT / "docs" / "fidelity.md")
BLOCK = re.compile(r"(<!-- table: (?P<source>[^#\s]+)#(?P<section>[^>]*?) -->\n)(?P<table>.*?)(<!-- /table -->)", re.S)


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


def copied(readme: str) -> tuple[str, list[str]]:
    """The README with every marked table replaced by its source's, and the sources that differed."""
    stale: list[str] = []

    def replace(match: re.Match[str]) -> str:
        table = source_table(ROOT / match["source"], match["section"])
        if table != match["table"]:
            stale.append(f"{match['source']}#{match['section']}")
        return match[1] + table + match[5]

    return BLOCK.sub(replace, readme), stale


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only report stale tables (exit 1 if any)")
    parser.add_argument(
        "pages", nargs="*", type=Path, help="pages to update (default: the README and docs/fidelity.md)"
    )
    args = parser.parse_args(argv)
    any_stale = False
    for page in args.pages or PAGES:
        text = page.read_text()
        new, stale = copied(text)
        for name in stale:
            print(f"{page.name}: table from {name} {'differs from its source' if args.check else 'updated'}")
        any_stale = any_stale or bool(stale)
        if not args.check and new != text:
            page.write_text(new)
    return 1 if args.check and any_stale else 0


if __name__ == "__main__":
    sys.exit(main())
