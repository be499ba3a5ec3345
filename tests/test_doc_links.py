"""Every relative link on a hand-written Markdown page (the README, the changelog, docs/ outside
docs/results) points at a file that exists, and its ``#anchor`` at a heading of that page."""

from __future__ import annotations

import re
from pathlib import Path
from urllib.parse import unquote

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
FENCE = re.compile(r"^```.*?^```", re.S | re.M)
LINK = re.compile(r"\]\(([^)\s]+)\)|<img [^>]*src=\"([^\"]+)\"")


def _pages() -> list[Path]:
    pages = sorted(ROOT.glob("*.md")) + sorted((ROOT / "docs").rglob("*.md"))
    return [page for page in pages if RESULTS not in page.parents]


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation but hyphens dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower().replace("`", ""))
    return text.replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    seen: dict[str, int] = {}
    anchors = set()
    for heading in re.findall(r"^#+ (.*)$", FENCE.sub("", page.read_text()), flags=re.M):
        slug = _slug(heading)
        anchors.add(slug if slug not in seen else f"{slug}-{seen[slug]}")
        seen[slug] = seen.get(slug, 0) + 1
    return anchors


def _relative_links(page: Path) -> list[str]:
    found = (a or b for a, b in LINK.findall(FENCE.sub("", page.read_text())))
    return [link for link in found if not re.match(r"[a-z]+:", link)]


def test_the_pages_are_found() -> None:
    names = {str(page.relative_to(ROOT)) for page in _pages()}
    assert {"README.md", "CHANGELOG.md", "docs/leaderboards.md", "docs/architecture.md"} <= names
    assert not any(name.startswith("docs/results/") for name in names)


def test_slugs_are_githubs() -> None:
    assert _slug("v2: each track's error by ablation") == "v2-each-tracks-error-by-ablation"
    assert _slug("10. The v2 tracks") == "10-the-v2-tracks"
    assert _slug("The `compush` command") == "the-compush-command"


def test_every_relative_link_resolves() -> None:
    broken = []
    for page in _pages():
        for link in _relative_links(page):
            path, _, anchor = unquote(link).partition("#")
            target = (page.parent / path).resolve() if path else page
            if not target.exists():
                broken.append(f"{page.relative_to(ROOT)}: {link} (no such file)")
            elif anchor and target.suffix == ".md" and anchor not in _anchors(target):
                broken.append(f"{page.relative_to(ROOT)}: {link} (no such heading)")
    assert broken == []


def test_a_broken_link_is_noticed(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text("# Top\n\n[a](missing.md) [b](#top) [c](#nowhere)\n\n```sh\n# not a heading [d](x.md)\n```\n")
    assert _relative_links(page) == ["missing.md", "#top", "#nowhere"]
    assert _anchors(page) == {"top"}
