"""Learning curves of training runs: IQM error against environment steps, per recipe, beside the scripted searchers.

    python baselines/curves.py --out docs/results/v2/curves docs/results/v2/grid/*/

Reads each run directory's ``curve.json`` (written by ``baselines/train_sb3.py`` at its start,
every checkpoint and its end), groups the curves by suite (scenario, seed, episodes, env
overrides) and, within one, by recipe, and writes per suite ``curves-<SCENARIO>.png`` and a
table into ``curves.md`` with the command that made them. The binary search and ``secant`` are
scored on the same suite for the horizontal lines.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from compush.bench.curves import curve_rows, curve_table, plot_curves, read_curves, reference_lines, suite_key
from compush.sim.args import UsageError


def main(argv: list[str] | None = None) -> Path:
    """Writes the tables and figures; returns curves.md."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run directories (or their curve.json)")
    parser.add_argument("--out", type=Path, default=Path("docs/results/v2/curves"))
    parser.add_argument("--reps", type=int, default=2000, help="bootstrap resamples of each CI")
    args = parser.parse_args(argv)
    try:
        curves = read_curves(args.runs)
    except UsageError as e:
        parser.error(str(e))
    suites: dict[tuple[str, int, int, str], list[dict]] = {}  # type: ignore[type-arg]
    for curve in curves:
        suites.setdefault(suite_key(curve), []).append(curve)
    args.out.mkdir(parents=True, exist_ok=True)
    made = shlex.join(["python", "baselines/curves.py", *(argv if argv is not None else sys.argv[1:])])
    parts = ["# Learning curves", "", f"Made by `{made}`.", ""]
    for (scenario, seed, episodes, overrides), group in sorted(suites.items()):
        title = f"{scenario}, {episodes} episodes from seed {seed}" + ("" if overrides == "{}" else f", {overrides}")
        rows = curve_rows(group, reps=args.reps)
        references = reference_lines(group[0])
        figure = args.out / f"curves-{scenario}.png"
        if any(k[0] == scenario for k in suites if k != (scenario, seed, episodes, overrides)):
            figure = args.out / f"curves-{scenario}-seed{seed}-{episodes}-{abs(hash(overrides)) % 10**6}.png"
        plot_curves(title, rows, references, figure)
        parts += [curve_table(title, rows, references), f"![{title}]({figure.name})", ""]
    out = args.out / "curves.md"
    out.write_text("\n".join(parts))
    print(out)
    return out


if __name__ == "__main__":
    main()
