"""`compush sweep` on the local backend: the same table whatever the number of workers, the seed
blocks are `compush eval`'s episodes, and a failing task is retried once, then reported, never dropped."""

from __future__ import annotations

import csv
import importlib.util
import json
import textwrap
from pathlib import Path

import pytest

from compush.bench.sweep import TABLE_COLUMNS
from compush.cli.commands import main

#: A scenario variation short enough for tests: 5 s phases, so a random agent's episode is 10 s.
SHORT = '{"preset": "paper-sim", "task": {"phase_time_limit": 5}, "floor": {"mu": 0.2}}'
SWEEP = ["--agents", "binary-search", "random", "--scenarios", "ComPush-v0", SHORT, "--seeds", "2", "--episodes", "2"]


def _sweep(out: Path, *extra: str) -> int:
    return main(["sweep", *SWEEP, "--out", str(out), "--no-plot", *extra])


def test_one_and_two_workers_give_the_same_table_bit_for_bit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert _sweep(tmp_path / "w1", "--workers", "1") == 0
    assert _sweep(tmp_path / "w2", "--workers", "2") == 0
    err = capsys.readouterr().err
    assert "[8/8" in err, "progress is shown per finished task"
    for name in ("sweep.csv", "sweep.json", "leaderboard.md"):
        assert (tmp_path / "w1" / name).read_bytes() == (tmp_path / "w2" / name).read_bytes(), name
    rows = list(csv.DictReader((tmp_path / "w1" / "sweep.csv").open()))
    assert tuple(rows[0]) == TABLE_COLUMNS
    # Sorted by the cross product (agents, scenarios, seed blocks), not by completion order.
    assert [(r["agent"], r["scenario"], r["seed"]) for r in rows] == [
        (a, s, seed) for a in ("binary-search", "random") for s in ("ComPush-v0", SHORT) for seed in ("0", "2")
    ]
    assert all(r["status"] == "ok" for r in rows)
    board = (tmp_path / "w1" / "leaderboard.md").read_text().splitlines()
    assert board[0].startswith("| agent |") and len(board) == 2 + 4
    assert board[2].startswith("| binary-search"), "the better agent ranks first"
    timing = json.loads((tmp_path / "w2" / "timing.json").read_text())
    assert timing["backend"] == "local" and timing["workers"] == 2 and timing["episodes"] == 16


@pytest.mark.parametrize("positions", [None, "paper"])
def test_seed_blocks_pool_into_the_run_compush_eval_makes(tmp_path: Path, positions: str | None) -> None:
    # Block j runs seeds seed + j*E...: three blocks of 2 from seed 7 are eval's 6 episodes from
    # 7, with the same CoM positions (the paper's five cycle across the blocks as in one run).
    fixed = ["--positions", positions] if positions else []
    argv = ["--agents", "binary-search", "--scenarios", "ComPush-v1", "--seeds", "3", "--episodes", "2", *fixed]
    assert main(["sweep", *argv, "--seed", "7", "--out", str(tmp_path / "s"), "--no-plot", "--workers", "2"]) == 0
    e = ["eval", "--agent", "binary-search", "--episodes", "6", "--seed", "7", *fixed]
    assert main([*e, "--json", str(tmp_path / "e.json")]) == 0
    (run_path,) = (tmp_path / "s" / "runs").glob("*.json")
    pooled, direct = json.loads(run_path.read_text()), json.loads((tmp_path / "e.json").read_text())
    assert pooled["records"] == direct["records"]
    assert pooled["summary"] == direct["summary"]
    if positions:
        assert [r["position"] for r in pooled["records"]] == [0, 1, 2, 3, 4, 0]
    # The pooled runs are `compush compare` input (whose statistics need compush[stats]).
    status = main(["compare", str(run_path), str(tmp_path / "e.json"), "--reps", "100"])
    assert status == (0 if importlib.util.find_spec("rliable") else 2)


FAULTY = textwrap.dedent(
    """
    from pathlib import Path

    from compush.agents import BinarySearchAgent

    FLAKY_MARK = Path(__file__).with_name("flaky.started")


    class Broken(BinarySearchAgent):
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            raise RuntimeError("this agent always fails")


    def make(scenario, seed):
        # The block from seed 2 always fails; the one from seed 0 fails on its first attempt only.
        if seed == 2:
            return Broken()
        if seed == 0 and not FLAKY_MARK.exists():
            FLAKY_MARK.write_text("once")
            raise RuntimeError("flaky: first attempt")
        return BinarySearchAgent()
    """
)


def test_a_failing_task_is_retried_then_reported_not_dropped(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    module = tmp_path / "faulty_sweep_agents.py"
    module.write_text(FAULTY)
    # The spawned workers import the factory from PYTHONPATH, as Ray workers would.
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "out"
    argv = ["--agents", "faulty_sweep_agents:make", "binary-search", "--scenarios", SHORT, "--seeds", "3"]
    status = main(["sweep", *argv, "--episodes", "2", "--out", str(out), "--no-plot", "--workers", "2"])
    assert status == 1, "a task that failed twice makes the exit status 1"
    err = capsys.readouterr().err
    assert "FAILED: RuntimeError: this agent always fails" in err
    rows = list(csv.DictReader((out / "sweep.csv").open()))
    assert len(rows) == 6, "every task has its row"
    by_key = {(r["agent"], r["seed"]): r for r in rows}
    failed = by_key[("faulty_sweep_agents:make", "2")]
    assert failed["status"] == "failed" and failed["error"] == "RuntimeError: this agent always fails"
    assert failed["mean_error_pct"] == ""
    assert by_key[("faulty_sweep_agents:make", "0")]["status"] == "ok", "the flaky task succeeded on its retry"
    assert [r["status"] for r in rows].count("ok") == 5
    # The flaky block's retry computes what a clean run does: same numbers as binary-search's.
    for col in ("mean_error_pct", "iqm_error_pct", "mean_time_s", "mean_return"):
        assert by_key[("faulty_sweep_agents:make", "0")][col] == by_key[("binary-search", "0")][col]
    timing = json.loads((out / "timing.json").read_text())
    assert timing["failed"] == 1 and timing["retried"] >= 2
    board = (out / "leaderboard.md").read_text()
    assert "1 of 3 blocks failed" in board and "task 1: faulty_sweep_agents:make" in board


def test_bad_agents_and_scenarios_fail_before_anything_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["sweep", "--agents", "no-such-agent", "--out", str(out)]) == 2
    assert "neither a built-in agent" in capsys.readouterr().err
    assert main(["sweep", "--agents", "random", "--scenarios", '{"floor": {"mu": -1}}', "--out", str(out)]) == 2
    assert "floor.mu" in capsys.readouterr().err
    assert main(["sweep", "--agents", "random", "--scenarios", "{not json", "--out", str(out)]) == 2
    assert "not valid JSON" in capsys.readouterr().err
    assert not out.exists()


def test_the_ray_backend_says_how_to_get_ray_when_it_is_absent(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    try:
        import ray  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.skip("ray is installed: tests/test_ray.py runs the ray backend")
    status = main(["sweep", "--backend", "ray", "--agents", "random", "--episodes", "1", "--out", str(tmp_path)])
    assert status == 2
    assert "pip install 'compush[ray]'" in capsys.readouterr().err


def test_importing_compush_does_not_import_ray() -> None:
    import subprocess
    import sys

    code = "import sys, compush, compush.bench.sweep, compush.rllib, compush.cli; print('ray' in sys.modules)"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "False"


# -- --out and --force -------------------------------------------------------------------------
def _fake_result(agent: str) -> object:
    """A finished one-task sweep, without running it."""
    from compush.bench.suite import EpisodeRecord, summarize
    from compush.bench.sweep import SweepResult

    rec = EpisodeRecord(0, 0, (1.0, 2.0), (1.5, 2.0), 0.5, 0.29, 20.0, 2, 2, True, -1.0, [10.0, 10.0])
    row = {
        "task": 0,
        "agent": agent,
        "scenario": "ComPush-v1",
        "scenario_name": "paper-sim",
        "seed": 0,
        "episodes": 1,
        "status": "ok",
        "summary": summarize([rec], n_boot=10).as_dict(),
        "error": None,
        "records": [rec.as_dict()],
    }
    return SweepResult([row], "local", 1, 0.1, 0)


def test_out_holding_a_sweep_needs_force_and_force_replaces_all_of_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import compush.bench.sweep

    out = tmp_path / "out"
    (out / "runs").mkdir(parents=True)
    (out / "sweep.json").write_text('{"rows": []}\n')
    stale_run = out / "runs" / "000-rest-ComPush-v0.json"
    stale_run.write_text("{}")
    (out / "error-vs-time.png").write_bytes(b"old plot")
    (out / "runs" / "notes.txt").write_text("mine")

    def must_not_run(*args: object, **kwargs: object) -> None:
        raise AssertionError("the sweep ran over an earlier one without --force")

    monkeypatch.setattr(compush.bench.sweep, "run_sweep", must_not_run)
    argv = ["sweep", "--agents", "random", "--episodes", "1", "--out", str(out), "--no-plot"]
    assert main(argv) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [
        f"compush sweep: --out {str(out)!r}: already holds a sweep (sweep.json); pass --force to overwrite it"
    ]
    assert (out / "sweep.json").read_text() == '{"rows": []}\n', "the earlier sweep is untouched"

    monkeypatch.setattr(compush.bench.sweep, "run_sweep", lambda *a, **k: _fake_result("random"))
    assert main([*argv, "--force"]) == 0
    assert [r["agent"] for r in json.loads((out / "sweep.json").read_text())["rows"]] == ["random"]
    assert [p.name for p in (out / "runs").glob("*.json")] == ["000-random-ComPush-v1.json"]
    assert not stale_run.exists(), "a run file of the earlier sweep would be read as this one's"
    assert not (out / "error-vs-time.png").exists(), "the earlier sweep's plot went with it (--no-plot)"
    assert (out / "runs" / "notes.txt").read_text() == "mine", "only the sweep's own files are removed"


def test_out_that_is_an_empty_or_unrelated_directory_is_used_as_it_is(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import compush.bench.sweep

    (tmp_path / "other.txt").write_text("x")
    monkeypatch.setattr(compush.bench.sweep, "run_sweep", lambda *a, **k: _fake_result("random"))
    assert main(["sweep", "--agents", "random", "--episodes", "1", "--out", str(tmp_path), "--no-plot"]) == 0
    assert (tmp_path / "sweep.json").exists() and (tmp_path / "other.txt").read_text() == "x"


def test_force_is_in_the_help(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    assert "--force" in capsys.readouterr().out


def test_make_tasks_refuses_a_seed_the_core_cannot_take() -> None:
    from compush.bench.sweep import make_tasks

    with pytest.raises(ValueError, match="seed must be >= 0"):
        make_tasks(["random"], ["ComPush-v1"], seeds=1, episodes=1, seed=-1)
    with pytest.raises(ValueError, match="seed must be >= 0"):
        make_tasks(["random"], ["ComPush-v1"], seeds=2, episodes=3, seed=2**64 - 5)
    (task,) = make_tasks(["random"], ["ComPush-v1"], seeds=1, episodes=3, seed=2**64 - 3)
    assert task.seed == 2**64 - 3


def test_an_agent_file_that_cannot_be_read_is_named(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    model = tmp_path / "model.zip"
    model.write_bytes(b"PK")

    def unreadable(self: Path) -> bytes:
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "read_bytes", unreadable)
    assert main(["sweep", "--agents", str(model), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [f"compush sweep: agent {str(model)!r} cannot be read: Permission denied"]


def test_records_without_a_region_pool_after_their_json_round_trip() -> None:
    # Regression: the sweep rebuilt its records from JSON converting only some NaN fields back,
    # so an episode without a 95 % region (region_major_mm None in JSON) crashed `summarize`
    # with "must be real number, not NoneType" and every sweep holding a random agent failed.
    from compush.bench.agent_specs import load_agent
    from compush.bench.suite import EpisodeRecord, run_suite, summarize
    from compush.sim.scenario import ENV_IDS, load_scenario

    scenario = load_scenario(ENV_IDS["ComPush-v1"], task={"phase_time_limit": 4.0})
    records = run_suite(load_agent("random", scenario), scenario, episodes=2, seed=0)
    assert all(r.covered is None and r.region_major_mm != r.region_major_mm for r in records)
    back = [EpisodeRecord.from_dict(json.loads(json.dumps(r.as_dict()))) for r in records]
    assert [r.as_dict() for r in back] == [r.as_dict() for r in records]
    summary = summarize(back, n_boot=10)
    assert summary.regions == 0 and summary.degenerate == 2
