"""The `compush` command: baseline table and JSON, eval/compare, render, agreement with SB3's evaluate_policy."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import compush
from compush.agents import BinarySearchAgent
from compush.bench.suite import run_suite
from compush.cli.commands import BASELINE_KEYS, main


def test_baseline_prints_the_study_table_and_writes_documented_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "rows.json"
    assert main(["baseline", "--json", str(out)]) == 0
    table = capsys.readouterr().out
    assert "true CoM (mm)" in table and "error (%D)" in table and "mean" in table
    doc = json.loads(out.read_text())
    assert doc["scenario"] == "paper-sim" and doc["agent"] == "binary-search"
    rows = doc["rows"]
    assert len(rows) == 5
    for row in rows:
        assert set(BASELINE_KEYS) <= set(row), set(BASELINE_KEYS) - set(row)
        assert len(row["com_true_mm"]) == 2 and len(row["com_estimate_mm"]) == 2
        assert isinstance(row["error_mm"], float) and math.isfinite(row["error_mm"])
        assert row["error_pct"] == pytest.approx(100 * row["error_mm"] / 172.0, rel=1e-9)
        assert row["time_s"] > 0
    assert rows[1]["com_true_mm"] == pytest.approx([22.68, -15.12])


def test_bad_flags_are_clear_errors(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["baseline", "--positions", "random:x"]) == 2
    assert "random:N" in capsys.readouterr().err
    assert main(["eval", "--agent", "no-such-agent.zip", "--episodes", "1"]) == 2
    assert "neither a built-in agent" in capsys.readouterr().err
    assert main(["baseline", "--scenario", "paper-sum"]) == 2
    assert "paper-sim" in capsys.readouterr().err


def test_eval_overrides_merge_over_the_scenario_and_bad_ones_are_named(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # The overrides reach the episodes: the suite is the one on the merged scenario.
    out = tmp_path / "e.json"
    slow = '{"timing": {"dt_control": 0.1}}'
    assert main(["eval", "--agent", "binary-search", "--episodes", "2", "--overrides", slow, "--json", str(out)]) == 0
    records = json.loads(out.read_text())["records"]
    scenario = compush.load_scenario(compush.ENV_IDS["ComPush-v1"], timing={"dt_control": 0.1})
    want = run_suite(BinarySearchAgent(), scenario, episodes=2, seed=0)
    assert want != run_suite(BinarySearchAgent(), compush.ENV_IDS["ComPush-v1"], episodes=2, seed=0)
    assert records == [r.as_dict() for r in want]
    capsys.readouterr()
    for bad, named in [
        ("{oops", "--overrides"),
        ("[1]", "JSON object"),
        ('{"timing": {"dt_control": -1}}', "dt_control"),
    ]:
        assert main(["eval", "--agent", "random", "--episodes", "1", "--overrides", bad]) == 2
        assert named in capsys.readouterr().err


def _board_rows(text: str) -> list[str]:
    """The table rows of `compush compare`'s boards (not their headers)."""
    return [line for line in text.splitlines() if line.startswith("| ") and not line.startswith("| agent |")]


def test_eval_and_compare_produce_a_leaderboard(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("rliable")  # compare's statistics (compush[stats])
    runs = []
    for agent in ("binary-search", "random"):
        path = tmp_path / f"{agent}.json"
        assert main(["eval", "--agent", agent, "--episodes", "3", "--seed", "5", "--json", str(path)]) == 0
        runs.append(str(path))
    capsys.readouterr()
    assert main(["compare", *runs, "--markdown", str(tmp_path / "board.md"), "--reps", "200"]) == 0
    board = (tmp_path / "board.md").read_text()
    lines = board.strip().splitlines()
    assert lines[0] == "## ComPush-v1", "one board: both ran on ComPush-v1 (eval's default)"
    assert lines[2] == f"`compush compare {' '.join(runs)} --reps 200`", "the command that makes the board"
    header = next(line for line in lines if line.startswith("| agent |"))
    assert "| trained on | runs | episodes | IQM error (% D) |" in header and header.endswith("| coverage |")
    rows = _board_rows(board)
    assert len(rows) == 2
    assert rows[0].startswith("| binary-search | — | 1 | 3 |"), "the leaderboard must rank the better agent first"
    assert rows[1].startswith("| random |") and "| 0.00 [0.00, 0.00] |" in rows[1], "never better than the search"
    assert capsys.readouterr().out.strip() == board.strip(), "stdout prints the same boards"


def test_our_evaluator_agrees_with_sb3_evaluate_policy() -> None:
    """Episode k of our suite is reset with seed + k; SB3's evaluate_policy on a venv seeded with
    seed + k plays that same episode, so the returns must agree episode by episode."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    episodes, seed = 3, 11
    ours = run_suite(BinarySearchAgent(), compush.ENV_IDS["ComPush-v0"], episodes=episodes, seed=seed)
    theirs = []
    for k in range(episodes):
        venv = DummyVecEnv([lambda: Monitor(gym.make("ComPush-v0"))])
        venv.seed(seed + k)
        returns, _ = evaluate_policy(BinarySearchAgent(), venv, n_eval_episodes=1, return_episode_rewards=True)
        theirs.append(returns[0])
    np.testing.assert_allclose(theirs, [r.episode_return for r in ours], rtol=0, atol=1e-5)
    assert len({round(r.error_pct, 6) for r in ours}) == episodes, "the suite's episodes should differ"


def test_render_writes_a_png(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")  # PNGs are written through matplotlib (compush[plot])
    out = tmp_path / "frame.png"
    assert main(["render", "--style", "frame", "--com", "10", "-5", "--out", str(out)]) == 0
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000
    # The frame itself, pixel for pixel: the episode's last frame.
    plt = pytest.importorskip("matplotlib.pyplot")
    from compush.agents import BinarySearchAgent as Agent
    from compush.bench.episode import run_episode

    frame = run_episode(Agent(), "paper-sim", com=(0.010, -0.005), seed=0).frames[-1]
    assert np.array_equal((plt.imread(out)[..., :3] * 255).round().astype(np.uint8), frame)


# -- user errors: exit 2, one line naming the flag and the path, before any work -------------
def _no_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """Makes running an episode, a suite or a sweep fail the test: the errors below must be found first."""
    import compush.bench.sweep
    import compush.cli.commands

    def ran(*args: object, **kwargs: object) -> None:
        raise AssertionError("the work started before the user error was found")

    monkeypatch.setattr(compush.cli.commands, "run_suite", ran)
    monkeypatch.setattr(compush.cli.commands, "run_episode", ran)
    monkeypatch.setattr(compush.bench.sweep, "run_sweep", ran)


def _one_line_error(capsys: pytest.CaptureFixture[str], command: str, *named: str) -> str:
    """The captured stderr: exactly one line, from `command`, naming each of `named`; nothing on stdout."""
    captured = capsys.readouterr()
    assert captured.out == "", "nothing is printed (no table) before a user error"
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"compush {command}: "), lines[0]
    for text in named:
        assert text in lines[0], (text, lines[0])
    return lines[0]


def _run_doc(episodes: int = 2) -> dict[str, object]:
    """A valid `compush eval --json` document, made without running an episode."""
    from compush.bench.suite import EpisodeRecord, summarize

    records = [
        EpisodeRecord(
            position=k,
            seed=k,
            com_true_mm=(1.0, 2.0),
            com_estimate_mm=(1.5, 2.0),
            error_mm=0.5 + k,
            error_pct=(0.5 + k) / 1.72,
            time_s=20.0 + k,
            phases_converged=2,
            phases=2,
            success=True,
            episode_return=-1.0,
            phase_times_s=[10.0, 10.0 + k],
        )
        for k in range(episodes)
    ]
    summary = summarize(records, n_boot=50)
    return {
        "agent": "fake",
        "scenario": "ComPush-v1",
        "seed": 0,
        "episodes": episodes,
        "summary": summary.as_dict(),
        "records": [r.as_dict() for r in records],
    }


@pytest.fixture
def run_file(tmp_path: Path) -> Path:
    path = tmp_path / "run.json"
    path.write_text(json.dumps(_run_doc()))
    return path


def _bad_outputs(tmp: Path, run: Path) -> list[tuple[list[str], str, str]]:
    """(argv, flag, what the message says) for each kind of unwritable output path; the path
    given to the flag is argv's last but one or last item."""
    missing = str(tmp / "no-such-dir" / "out")
    a_file = tmp / "a-file.txt"
    a_file.write_text("x")
    r = str(run)
    return [
        (["baseline", "--json", f"{missing}.json"], "--json", "does not exist"),
        (["baseline", "--json", str(tmp)], "--json", "is a directory"),
        (["baseline", "--json", f"{a_file}/x.json"], "--json", "is not a directory"),
        (["baseline", "--plot", f"{missing}.png"], "--plot", "does not exist"),
        (["baseline", "--plot", str(tmp / "plot.txt")], "--plot", "must end in"),
        (["baseline", "--plot", str(tmp / "plot")], "--plot", "no suffix"),
        (["eval", "--agent", "random", "--json", f"{missing}.json"], "--json", "does not exist"),
        (["eval", "--agent", "random", "--json", str(tmp)], "--json", "is a directory"),
        (["compare", r, "--markdown", f"{missing}.md"], "--markdown", "does not exist"),
        (["compare", r, "--markdown", str(tmp)], "--markdown", "is a directory"),
        (["compare", r, "--plot", f"{missing}.png"], "--plot", "does not exist"),
        (["compare", r, "--plot", str(tmp / "board.csv")], "--plot", "must end in"),
        (["render", "--out", f"{missing}.png"], "--out", "does not exist"),
        (["render", "--out", str(tmp / "x.jpg")], "--out", "must end in .gif, .mp4, .png"),
        (["render", "--trials", "2", "--out", str(tmp / "x.gif")], "--out", "must end in .png"),
        (["sweep", "--agents", "random", "--out", str(a_file)], "--out", "is a file"),
        (["sweep", "--agents", "random", "--out", f"{a_file}/sub/dir"], "--out", "cannot be made"),
    ]


def test_unwritable_outputs_are_one_line_errors_before_any_work(
    tmp_path: Path, run_file: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("matplotlib")
    _no_work(monkeypatch)
    for argv, flag, says in _bad_outputs(tmp_path, run_file):
        assert argv[-2] == flag
        assert main(argv) == 2, argv
        _one_line_error(capsys, argv[0], f"{flag} {argv[-1]!r}", says)
    assert not (tmp_path / "no-such-dir").exists()


def test_a_directory_that_is_not_writable_is_named(
    tmp_path: Path, run_file: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # Root may write anywhere, so the permission is faked: os.access says no for this directory.
    import os

    locked = tmp_path / "locked"
    locked.mkdir()
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda p, mode, **kw: Path(p) != locked and real_access(p, mode, **kw))
    _no_work(monkeypatch)
    assert main(["eval", "--agent", "random", "--json", str(locked / "e.json")]) == 2
    _one_line_error(capsys, "eval", "--json", str(locked), "is not writable")
    assert main(["compare", str(run_file), "--markdown", str(locked / "b.md")]) == 2
    _one_line_error(capsys, "compare", "--markdown", "is not writable")
    assert main(["sweep", "--agents", "random", "--out", str(locked / "new" / "sweep")]) == 2
    _one_line_error(capsys, "sweep", "--out", str(locked), "is not writable")


def test_a_write_that_fails_after_the_checks_is_still_a_named_error(tmp_path: Path) -> None:
    from compush.cli.files import CliError, writing

    with pytest.raises(CliError, match=r"--json '.*x\.json': cannot write it: No space left on device"):
        with writing("--json", tmp_path / "x.json"):
            raise OSError(28, "No space left on device")
    with pytest.raises(KeyError):  # not an OSError: a bug, which must still raise
        with writing("--json", tmp_path / "x.json"):
            raise KeyError("x")


@pytest.mark.parametrize("command", ["baseline", "eval", "sweep", "render"])
@pytest.mark.parametrize(
    ("seed", "says"),
    [
        ("-5", "a seed must be >= 0 and < 2**63, got -5"),
        ("-1", "a seed must be >= 0 and < 2**63, got -1"),
        (str(2**63), f"a seed must be >= 0 and < 2**63, got {2**63}"),
        ("1" * 5000, "expected a whole number, got '11111111111111111111'... (5000 characters)"),
        ("1.5", "expected a whole number, got '1.5'"),
    ],
)
def test_a_bad_seed_is_refused_by_the_parser(
    command: str,
    seed: str,
    says: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    # argparse's own error: its usage, then one line naming the flag, exit status 2.
    _no_work(monkeypatch)
    argv = {
        "baseline": ["baseline"],
        "eval": ["eval", "--agent", "random"],
        "sweep": ["sweep", "--agents", "random", "--out", str(tmp_path / "s")],
        "render": ["render", "--out", str(tmp_path / "r.png")],
    }[command]
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--seed", seed])
    assert exit_.value.code == 2
    last = capsys.readouterr().err.splitlines()[-1]
    assert last == f"compush {command}: error: argument --seed: {says}"
    assert not (tmp_path / "s").exists()


def test_the_largest_seed_is_accepted() -> None:
    from compush.cli.parser import SEED_LIMIT, build_parser

    args = build_parser().parse_args(["eval", "--agent", "random", "--seed", str(SEED_LIMIT - 1)])
    assert args.seed == 2**63 - 1
    assert build_parser().parse_args(["baseline", "--seed", "0"]).seed == 0


def test_a_bad_scenario_file_is_one_line_naming_it_before_any_work(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from compush.sim.scenario import MAX_SCENARIO_BYTES

    _no_work(monkeypatch)
    cases = {
        "deep.json": ("[" * 10_000 + "]" * 10_000, "nested more than 64 levels"),
        "digits.json": ('{"floor": {"mu": ' + "1" * 5000 + "}}", "5000 digits"),
        "inf.json": ('{"floor": {"mu": 1e999}}', "`floor.mu` = inf"),
        "latin1.json": (b'{"name": "caf\xe9"}', "not UTF-8"),
        "big.json": (b" " * (MAX_SCENARIO_BYTES + 1), "more than the limit"),
    }
    for name, (text, says) in cases.items():
        path = tmp_path / name
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(text)
        for argv, command in [
            (["eval", "--agent", "random", "--scenario", str(path)], "eval"),
            (["baseline", "--scenario", str(path)], "baseline"),
            (["sweep", "--agents", "random", "--scenarios", str(path), "--out", str(tmp_path / "s")], "sweep"),
        ]:
            assert main(argv) == 2, argv
            _one_line_error(capsys, command, f"scenario file {str(path)!r}", says)
    assert not (tmp_path / "s").exists()


def test_overrides_are_bounded_like_scenario_files(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _no_work(monkeypatch)
    deep = '{"timing": ' + "[" * 5000 + "]" * 5000 + "}"
    assert main(["eval", "--agent", "random", "--overrides", deep]) == 2
    line = _one_line_error(capsys, "eval", "--overrides", "nested more than 64 levels")
    assert len(line) < 200, "a long value is cut in the message"


def test_unexpected_os_and_json_errors_are_one_line_but_bugs_still_raise(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import compush.cli.commands

    def raising(error: BaseException) -> Any:
        def command(args: object) -> int:
            raise error

        return command

    monkeypatch.setattr(
        compush.cli.commands, "cmd_compare", raising(PermissionError(13, "Permission denied", "/x/run.json"))
    )
    assert main(["compare", "run.json"]) == 2
    _one_line_error(capsys, "compare", "'/x/run.json'", "Permission denied")
    monkeypatch.setattr(compush.cli.commands, "cmd_compare", raising(json.JSONDecodeError("Expecting value", "{", 1)))
    assert main(["compare", "run.json"]) == 2
    _one_line_error(capsys, "compare", "not valid JSON", "Expecting value")
    monkeypatch.setattr(compush.cli.commands, "cmd_compare", raising(KeyError("summary")))
    with pytest.raises(KeyError):
        main(["compare", "run.json"])


# -- compare: every run file checked before the leaderboard ----------------------------------
def _set(doc: dict[str, Any], key: str, value: object) -> None:
    """Sets (or with value ``...`` deletes) the dotted ``key`` (list indices as numbers)."""
    *parents, last = key.split(".")
    node: Any = doc
    for part in parents:
        node = node[int(part)] if part.isdigit() else node[part]
    index: Any = int(last) if last.isdigit() else last
    if value is ...:
        del node[index]
    else:
        node[index] = value


@pytest.mark.parametrize(
    ("key", "value", "says"),
    [
        ("agent", ..., "`agent` is missing"),
        ("scenario", ..., "`scenario` is missing"),
        ("summary", ..., "`summary` is missing"),
        ("agent", 3, "`agent` must be a string, got int"),
        ("summary", [], "`summary` must be an object, got list"),
        ("summary", None, "`summary` must be an object, got null"),
        ("summary.iqm_error_pct", ..., "`summary.iqm_error_pct` is missing"),
        ("summary.mean_time_s_ci", ..., "`summary.mean_time_s_ci` is missing"),
        ("summary.episodes", ..., "`summary.episodes` is missing"),
        ("summary.mean_error_pct", "12.5", "`summary.mean_error_pct` must be a number, got str"),
        ("summary.success_rate", None, "`summary.success_rate` must be a number, got null"),
        ("summary.success_rate", True, "`summary.success_rate` must be a number, got bool"),
        ("summary.episodes", 2.5, "`summary.episodes` must be a whole number"),
        ("summary.iqm_error_pct_ci", [1.0], "`summary.iqm_error_pct_ci` must be a pair of numbers"),
        ("summary.iqm_error_pct_ci", "[1, 2]", "`summary.iqm_error_pct_ci` must be a pair of numbers"),
        ("summary.iqm_error_pct_ci", [1.0, None], "`summary.iqm_error_pct_ci` must be a pair of numbers"),
    ],
)
def test_compare_names_the_file_and_key_of_a_malformed_run(
    key: str, value: object, says: str, tmp_path: Path, run_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = _run_doc()
    _set(doc, key, value)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    board = tmp_path / "board.md"
    # The good run first: nothing may be printed or written before the bad one is found.
    assert main(["compare", str(run_file), str(bad), "--markdown", str(board)]) == 2
    _one_line_error(capsys, "compare", f"run file {str(bad)!r}", says)
    assert not board.exists()


@pytest.mark.parametrize(
    ("key", "value", "says"),
    [
        ("records", ..., "`records` must be a non-empty list"),
        ("records", [], "`records` must be a non-empty list"),
        ("records.1", "episode", "`records[1]` must be an object, got str"),
        ("records.0.time_s", ..., "`records[0].time_s` is missing"),
        ("records.0.time_s", None, "`records[0].time_s` must be a number, got null"),
        ("records.1.error_pct", "3", "`records[1].error_pct` must be a number or null, got str"),
    ],
)
def test_compare_plot_checks_the_records_it_draws(
    key: str, value: object, says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("matplotlib")
    doc = _run_doc()
    _set(doc, key, value)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    png = tmp_path / "plot.png"
    assert main(["compare", str(bad), "--plot", str(png)]) == 2
    _one_line_error(capsys, "compare", f"run file {str(bad)!r}", says)
    assert not png.exists()
    # Without the plot too: the statistics are computed from the records.
    assert main(["compare", str(bad)]) == 2
    _one_line_error(capsys, "compare", f"run file {str(bad)!r}", says)


@pytest.mark.parametrize(
    ("key", "value", "says"),
    [
        ("records.0.seed", ..., "`records[0].seed` is missing"),
        ("records.1.seed", 1.5, "`records[1].seed` must be a whole number, got float"),
        ("records.0.success", ..., "`records[0].success` is missing"),
        ("records.0.success", 1, "`records[0].success` must be a boolean, got int"),
        ("records.0.covered", 0.9, "`records[0].covered` must be a boolean or null, got float"),
    ],
)
def test_compare_checks_the_records_the_statistics_read(
    key: str, value: object, says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    doc = _run_doc()
    _set(doc, key, value)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    assert main(["compare", str(bad)]) == 2
    _one_line_error(capsys, "compare", f"run file {str(bad)!r}", says)


def test_compare_names_a_run_file_that_is_not_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cases = {
        "missing.json": (None, "cannot be read"),
        "list.json": (b"[1, 2]", "must hold a JSON object, got list"),
        "broken.json": (b'{"agent": ', "not valid JSON"),
        "latin1.json": (b'{"agent": "caf\xe9"}', "not UTF-8"),
        "deep.json": (b"[" * 10_000 + b"]" * 10_000, "nested more than 64 levels"),
        "nan.json": (b'{"summary": {"iqm_error_pct": NaN}}', "`summary.iqm_error_pct` = nan"),
    }
    for name, (data, says) in cases.items():
        path = tmp_path / name
        if data is not None:
            path.write_bytes(data)
        assert main(["compare", str(path)]) == 2, name
        _one_line_error(capsys, "compare", f"run file {str(path)!r}", says)


def test_compare_reads_the_published_runs_and_plots_them(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # The check is no stricter than what `compush eval --json` and train_sb3.py wrote.
    pytest.importorskip("matplotlib")
    pytest.importorskip("rliable")
    published = sorted(str(p) for p in (Path(__file__).parents[1] / "docs" / "results").glob("eval-*.json"))
    assert published, "docs/results holds the published eval runs"
    png = tmp_path / "plot.png"
    assert main(["compare", *published, "--plot", str(png), "--reps", "100"]) == 0
    out = capsys.readouterr().out
    # One row per file, on two boards: ComPush-v0's, and multipoint's own three-point env.
    assert len(_board_rows(out)) == len(published)
    assert [line for line in out.splitlines() if line.startswith("## ")] == [
        "## ComPush-v0",
        "## fast-push-3pt (CoM within R/3)",
    ]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
