"""Validate ComPush's friction model against 697 real pushes (Zhou et al., ICRA 2016; docs/validation.md).

    python baselines/validate_real.py                      # the full run, into docs/results/validation
    python baselines/validate_real.py --doc docs/validation.md   # ... and refresh the doc's tables
    python baselines/validate_real.py --limit 40 --no-sensitivity  # a smoke test

The data (``--data``, default ``../shared/data/zhou-pushing`` beside the repository; not part of
it) are pushes of a 1.518 kg right-isosceles triangle standing on three feet at known places, or
on its flat face (``patch``), on plywood and on hardboard, each reduced to a measured
quasi-static load (the pusher's force and moment about the CoM) and the body twist it produced.
For every friction tier this script asks ComPush's limit surface (:class:`compush.LimitSurface`,
the payload and feet of the push, ``floor.mu`` = 1) three questions:

- the twist a measured load produces: angle to the measured twist;
- the load a measured twist needs: angle to the measured load;
- how large the measured load is on the surface (its load factor at μ = 1): the friction
  coefficient the tier identifies from the data, one per surface (the median over pushes);

and, with :class:`compush.PointPusher` (a pin that may slide along the edge with
``--contact-mu``), replays each push's logged pusher path from the measured start pose and
compares the end pose with the measured one. Angles are taken in the data's normalised frame:
loads ``(fx, fy, mz/ρ)`` and twists ``(vx, vy, ω·ρ)``, ρ = 70.7 mm (the original evaluation's).
Nothing is fitted except the friction coefficient, which the angles do not depend on; the
replay depends on ``--contact-mu`` (the data README's estimate, 0.5), and ``--sensitivity`` says
how much. Writes ``validation.json`` (every number) and ``validation.md`` (the tables) into
``--out``.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from compush.bench.validation import TIER_CHOICES, TIERS, MissingData, render, update_doc, validate

#: The repository root (this file is ``baselines/validate_real.py``).
REPO = Path(__file__).resolve().parents[1]

#: Where the data live unless ``--data`` says otherwise: ``../shared/data/zhou-pushing``.
DEFAULT_DATA = REPO.parent / "shared" / "data" / "zhou-pushing"


def run(args: argparse.Namespace, progress: Callable[[str], None] = print) -> dict[str, Any]:
    """The whole validation (:func:`compush.bench.validation.validate`); returns the report, also
    written to ``args.out`` as validation.json and validation.md (and into ``args.doc``'s block)."""
    report = validate(
        Path(args.data),
        command=args.command,
        tiers=args.tiers,
        limit=args.limit,
        contact_mu=args.contact_mu,
        replay=not args.no_replay,
        sensitivity=not args.no_sensitivity,
        per_push=args.per_push,
        progress=progress,
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "validation.json").write_text(json.dumps(report, indent=1, allow_nan=True) + "\n")
    tables = render(report)
    (out / "validation.md").write_text("# Validation against Zhou et al.'s pushes (generated)\n\n" + tables)
    if args.doc:
        try:
            update_doc(Path(args.doc), tables)
        except ValueError as e:
            raise SystemExit(str(e)) from None
    progress(f"wrote {out / 'validation.json'} and {out / 'validation.md'} in {report['seconds']:.0f} s")
    return report


def parser() -> argparse.ArgumentParser:
    """The command line."""
    p = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    p.add_argument("--data", default=str(DEFAULT_DATA), help=f"the data set's folder (default {DEFAULT_DATA})")
    p.add_argument("--out", default="docs/results/validation", help="output folder (validation.json, validation.md)")
    p.add_argument(
        "--doc", default="", help="also rewrite the generated block of this Markdown file (docs/validation.md)"
    )
    p.add_argument("--tiers", nargs="+", default=list(TIERS), choices=TIER_CHOICES, help="friction tiers to validate")
    p.add_argument(
        "--contact-mu", type=float, default=0.5, help="pin-edge friction coefficient of the replay (data README: ~0.5)"
    )
    p.add_argument("--no-replay", action="store_true", help="skip the point-pusher replay")
    p.add_argument("--no-sensitivity", action="store_true", help="skip the replay's contact-friction sensitivity")
    p.add_argument("--per-push", action="store_true", help="also write every push's errors into validation.json")
    p.add_argument("--limit", type=int, default=0, help="only the first N pushes (a smoke test)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser().parse_args(argv)
    if not (math.isfinite(args.contact_mu) and args.contact_mu >= 0.0):
        raise SystemExit(f"--contact-mu must be a finite number >= 0, got {args.contact_mu}")
    args.command = shlex.join(["python", "baselines/validate_real.py", *argv])
    try:
        run(args)
    except MissingData as e:
        print(f"{e}; pass --data DIR (default {DEFAULT_DATA})", file=sys.stderr)
        return 2
    except FileNotFoundError as e:
        print(e, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
