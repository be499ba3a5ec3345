"""The ``compush`` argument parser: every command's flags, their types and their help."""

from __future__ import annotations

import argparse

from compush.agents import AGENTS
from compush.sim.scenario import quote

#: The scenario each built-in agent runs on by default, in words.
_DEFAULT_PRESETS = "paper-sim" + "".join(
    f"; {entry.preset} for {name}" for name, entry in AGENTS.items() if entry.preset != "paper-sim"
)

__all__ = ["SEED_LIMIT", "build_parser", "positive_int", "seed"]

#: Seeds are below 2**63: the core takes u64 seeds, and episode k of a run is reset with
#: seed + k, which must stay below 2**64 for any number of episodes a run could have.
SEED_LIMIT = 2**63

DESCRIPTION = """\
ComPush: find a payload's centre of mass by pushing it. Run the benchmark, score agents,
print the tables, draw the pictures.

Units: CoM positions and errors in mm (errors also in % of the payload's diameter), times in
simulated seconds. Tables go to stdout; progress and what was written go to stderr. A user
error (a bad flag, an output path that cannot be written, a missing optional dependency, a
malformed scenario or run file) is one line on stderr and exit status 2, found before any
episode runs.
"""

EPILOG = """\
examples:
  compush baseline                                   the study's table for binary search
  compush baseline --agent multipoint --plot b.png
  compush eval --agent binary-search --episodes 300 --json bs.json
  compush eval --agent random --json random.json
  compush compare bs.json random.json --profile-dir boards/   (needs compush[stats])
  compush sweep --agents binary-search random --seeds 4 --out sweep/
  compush render --com 22.68 -15.12 --out search.png
  compush render --out episode.gif                   (needs compush[render])

optional extras: compush[plot] (figures, PNG frames), compush[render] (GIF/MP4 videos),
compush[sb3] (trained SB3 agents), compush[ray] (sweep --backend ray, RLlib agents),
compush[stats] (compare's statistics: rliable).
Run `compush COMMAND --help` for a command's flags.
"""

_SCENARIO = "env id (ComPush-v1, ...), preset name (paper-sim, paper-lab, paper-sim-3pt), JSON file or inline JSON"
_AGENT_SPECS = "built-in name, SB3 .zip (compush[sb3]), rllib:CHECKPOINT_DIR (compush[ray]) or module:factory"


def finite_float(text: str) -> float:
    """A finite number (``render --com``: NaN or inf reached the core as a traceback)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def agent_label(text: str) -> str:
    """``eval --name``: one line of printable text (a line break or control character would
    break the boards' tables and the printed summary)."""
    if not text.strip() or any(ord(c) < 32 or ord(c) == 127 for c in text):
        raise argparse.ArgumentTypeError(f"expected one line of printable text, got {text!r}")
    return text


def _whole_number(text: str) -> int:
    # Bounded before int(): a 5000-digit argument would raise Python's int-string limit error.
    if len(text) > 40:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {quote(text, 20)}")
    try:
        return int(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from e


def positive_int(text: str) -> int:
    """A whole number > 0."""
    v = _whole_number(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {v}")
    return v


def seed(text: str) -> int:
    """``--seed``: the core's seeds are u64, and episode indices are added to it (:data:`SEED_LIMIT`)."""
    v = _whole_number(text)
    if not 0 <= v < SEED_LIMIT:
        raise argparse.ArgumentTypeError(f"a seed must be >= 0 and < 2**63, got {v}")
    return v


def bootstrap_seed(text: str) -> int:
    """``compare --seed``: NumPy's RandomState, which the bootstraps draw from, takes seeds below 2**32."""
    v = _whole_number(text)
    if not 0 <= v < 2**32:
        raise argparse.ArgumentTypeError(f"a bootstrap seed must be >= 0 and < 2**32, got {v}")
    return v


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (exposed for the docs and the tests). Each command's namespace has
    ``command``, its name."""
    fmt = argparse.RawDescriptionHelpFormatter
    p = argparse.ArgumentParser(prog="compush", description=DESCRIPTION, epilog=EPILOG, formatter_class=fmt)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    agents = ", ".join(f"{k} ({v})" for k, v in AGENTS.items())

    def command(name: str, summary: str, description: str) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=summary, description=description, formatter_class=fmt)

    b = command(
        "baseline",
        "run a built-in agent over the study's CoM positions and print the study's table",
        "Runs a built-in agent on fixed CoM positions (the study's five by default) and prints one\n"
        "row per episode and the means, as the study's table.",
    )
    b.add_argument("--agent", default="binary-search", choices=list(AGENTS), help=f"built-in agent: {agents}")
    b.add_argument("--scenario", help=f"{_SCENARIO} (default {_DEFAULT_PRESETS})")
    b.add_argument(
        "--positions",
        default="paper",
        metavar="SPEC",
        help="'paper' (the study's five) or 'random:N' (N drawn in the scenario's task.com_sampling "
        "radius, else a third of the shape's inscribed radius) (default: paper)",
    )
    b.add_argument(
        "--seeds",
        type=positive_int,
        default=1,
        metavar="K",
        help="episodes per position, seeds seed..seed+K-1 (default 1)",
    )
    b.add_argument("--seed", type=seed, default=0, help="first seed, 0 <= seed < 2**63 (default 0)")
    b.add_argument("--json", metavar="PATH", help="write the rows as JSON to this file (its directory must exist)")
    b.add_argument(
        "--plot",
        metavar="PATH",
        help="write a figure of true CoMs and estimates: .png, .pdf, .svg, ... (needs compush[plot])",
    )

    e = command(
        "eval",
        "score an agent on a fixed seed suite, with bootstrap CIs",
        "Scores an agent on episodes seed, seed+1, ... (the CoM drawn per episode unless --positions)\n"
        "and prints mean and IQM error, success rate and time with 95 % bootstrap CIs.",
    )
    e.add_argument("--agent", required=True, help=f"{_AGENT_SPECS}; built-in: {', '.join(AGENTS)}")
    e.add_argument("--scenario", help=f"{_SCENARIO} (default: ComPush-v1's, the CoM drawn within R/3)")
    e.add_argument(
        "--overrides",
        metavar="JSON",
        help="scenario sections as JSON, merged over --scenario; a trained run's env_kwargs (its eval.json), "
        """e.g. '{"timing": {"dt_control": 0.25}}' for the decision period train_sb3.py trains at""",
    )
    e.add_argument("--episodes", type=positive_int, default=50, metavar="N", help="episodes (default 50)")
    e.add_argument(
        "--seed", type=seed, default=0, help="episode k is reset with seed + k, 0 <= seed < 2**63 (default 0)"
    )
    e.add_argument(
        "--positions",
        metavar="SPEC",
        help="'paper' or 'random:N' to fix the CoM positions (default: drawn per episode)",
    )
    e.add_argument("--json", metavar="PATH", help="write summary and records as JSON (what `compush compare` reads)")
    e.add_argument(
        "--name", type=agent_label, help="the agent's label in tables and the leaderboard (default: --agent)"
    )

    c = command(
        "compare",
        "leaderboards of `compush eval --json` runs, with the benchmark's statistics (needs compush[stats])",
        "Groups `compush eval --json` runs (and train_sb3.py's eval.json, evaluate_runs.py's eval-ENV.json)\n"
        "into one board per env id they were scored on and one row per agent (a learned agent's training\n"
        "seeds together), and ranks each board by IQM error, with 95 % stratified-bootstrap CIs,\n"
        "P(improvement) over --baseline, and coverage, as markdown tables (rliable: compush[stats]).",
    )
    c.add_argument(
        "runs", nargs="+", metavar="RUN", help="JSON files written by compush eval --json (or train_sb3.py's eval.json)"
    )
    c.add_argument("--markdown", metavar="PATH", help="also write the boards to this file")
    c.add_argument(
        "--plot", metavar="PATH", help="write error against time budget: .png, .pdf, .svg, ... (needs compush[plot])"
    )
    c.add_argument(
        "--baseline",
        default=None,
        metavar="AGENT",
        help="the row every other is compared with, P(improvement over it) (default binary-search, where a board "
        "has it; a name given here must be a row of some board)",
    )
    c.add_argument(
        "--profile-dir",
        metavar="DIR",
        help="write one performance-profile figure per board, DIR/profile-<board>.png (made when missing; "
        "needs compush[plot]); --markdown links them",
    )
    c.add_argument(
        "--per-run",
        action="store_true",
        help="also list each trained run of a board with its own figures (a row pools its training seeds)",
    )
    c.add_argument(
        "--reps", type=positive_int, default=2000, metavar="N", help="bootstrap resamples of every CI (default 2000)"
    )
    c.add_argument(
        "--seed",
        type=bootstrap_seed,
        default=0,
        help="seed of every bootstrap, 0 <= seed < 2**32: the same seed gives the same boards (default 0)",
    )

    w = command(
        "sweep",
        "agents x scenarios x seed blocks on a local process pool or a Ray cluster, into one table",
        "Runs every agent on every scenario in --seeds blocks of --episodes episodes, in parallel,\n"
        "and writes the pooled leaderboard, per-task tables and run files to --out.",
    )
    w.add_argument("--agents", nargs="+", required=True, metavar="AGENT", help=_AGENT_SPECS)
    w.add_argument(
        "--scenarios",
        nargs="+",
        default=["ComPush-v1"],
        metavar="SCENARIO",
        help=f'{_SCENARIO}, e.g. \'{{"preset": "paper-sim", "floor": {{"mu": 0.2}}}}\' or, over an env id, '
        f'\'{{"preset": "ComPush-v1", "floor": {{"tier": "fast"}}}}\' (default ComPush-v1)',
    )
    w.add_argument(
        "--seeds", type=positive_int, default=1, metavar="K", help="seed blocks per agent and scenario (default 1)"
    )
    w.add_argument(
        "--episodes", type=positive_int, default=10, metavar="N", help="episodes per seed block (default 10)"
    )
    w.add_argument(
        "--seed",
        type=seed,
        default=0,
        help="block j runs seeds seed + j*episodes onwards, 0 <= seed < 2**63 (default 0)",
    )
    w.add_argument(
        "--positions",
        metavar="SPEC",
        help="'paper' or 'random:N' to fix the CoM positions (default: drawn per episode)",
    )
    w.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="directory for sweep.json, sweep.csv, leaderboard.md, runs/, plot (made when missing; "
        "one that already holds a sweep.json needs --force)",
    )
    w.add_argument(
        "--force",
        action="store_true",
        help="overwrite the sweep already in --out (its sweep.json, tables, runs/ and plot are replaced)",
    )
    w.add_argument(
        "--backend",
        choices=["local", "ray"],
        default="local",
        help="process pool or Ray tasks (compush[ray]) (default local)",
    )
    w.add_argument(
        "--workers",
        type=positive_int,
        metavar="N",
        help="processes (local) or tasks in flight (ray); default: all CPUs",
    )
    w.add_argument("--address", help="Ray cluster address (default $RAY_ADDRESS, else start a local cluster)")
    w.add_argument("--no-plot", action="store_true", help="skip the error-against-time-budget plot")

    r = command(
        "render",
        "a figure, frame or video of one episode, or a multi-trial LoA plot",
        "Runs one episode and draws it: the study-style figure (.png, default), the env's last frame\n"
        "(--style frame), a video of the episode (.gif or .mp4), or --trials N episodes' lines overlaid.",
    )
    r.add_argument("--agent", default="binary-search", help=f"{_AGENT_SPECS} (default binary-search)")
    r.add_argument("--scenario", help=f"{_SCENARIO} (default {_DEFAULT_PRESETS})")
    r.add_argument(
        "--com",
        nargs=2,
        type=finite_float,
        metavar=("X_MM", "Y_MM"),
        default=(22.68, -15.12),
        help="true CoM [mm from the centroid] (default: the study's second position, 22.68 -15.12)",
    )
    r.add_argument(
        "--seed",
        type=seed,
        default=0,
        help="the episode's reset seed (sensing noise, slip; trial i uses seed + i), 0 <= seed < 2**63 (default 0)",
    )
    r.add_argument(
        "--out",
        required=True,
        metavar="PATH",
        help=".png (figure or frame; needs compush[plot]), .gif or .mp4 (video; needs compush[render])",
    )
    r.add_argument(
        "--style",
        choices=["figure", "frame"],
        default="figure",
        help="PNG style: the study-style figure or the env's last rgb frame (default figure)",
    )
    r.add_argument(
        "--trials", type=positive_int, default=1, metavar="N", help="N > 1: overlay the LoAs of N seeded trials (.png)"
    )
    r.add_argument(
        "--frame-step",
        type=positive_int,
        default=5,
        metavar="K",
        help="video: keep every k-th control step's frame, played at the simulated speed (default 5)",
    )
    return p
