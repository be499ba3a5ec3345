#!/usr/bin/env python3
"""Summarise criterion results as a markdown table.

Reads ``<criterion dir>/**/new/estimates.json`` (and the ``benchmark.json`` beside it for the
bench id and throughput) and prints one row per benchmark: its id, the mean time per
iteration with criterion's 95 % confidence interval, and, where a throughput of N elements is
set, the mean time per element (per env, per substep) in ns.

Usage: python3 benchmarks/summarize_criterion.py [target/criterion]
"""

import json
import re
import sys
from collections.abc import Iterator
from pathlib import Path


def fmt_time(ns: float) -> str:
    """A time in ns with a readable unit."""
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"


def natural_key(text: str) -> list[int | str]:
    """Sort key that orders embedded numbers numerically (n=64 before n=1024)."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text)]


def rows(root: Path) -> Iterator[tuple[str, float, float, float, int | None]]:
    for estimates in root.glob("**/new/estimates.json"):
        meta_path = estimates.parent / "benchmark.json"
        meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
        bench_id = meta.get("full_id") or str(estimates.parent.parent.relative_to(root))
        mean = json.loads(estimates.read_text())["mean"]
        ci = mean["confidence_interval"]
        elements = (meta.get("throughput") or {}).get("Elements")
        yield bench_id, mean["point_estimate"], ci["lower_bound"], ci["upper_bound"], elements


def main() -> int:
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
    found = sorted(rows(root), key=lambda r: natural_key(r[0]))
    if not found:
        print(f"no criterion results under {root}", file=sys.stderr)
        return 1
    print("| bench id | mean time / iter | 95 % CI | elements / iter | per element [ns] |")
    print("|---|---:|---:|---:|---:|")
    for bench_id, mean, lo, hi, elements in found:
        per = f"{mean / elements:.1f}" if elements else "–"
        n = str(elements) if elements else "–"
        print(f"| `{bench_id}` | {fmt_time(mean)} | {fmt_time(lo)} – {fmt_time(hi)} | {n} | {per} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
