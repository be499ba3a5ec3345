"""The benchmark protocol's statistics and boards: IQM, stratified-bootstrap CIs, probability of
improvement and performance profiles (rliable), run files grouped into boards and rows, and
`compush compare` printing them."""

from __future__ import annotations

import builtins
import dataclasses
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import compush
import compush.sim.scenario
from compush import _core
from compush.bench import boards, statistics, tracks
from compush.bench.runs import reusable
from compush.cli.commands import main
from compush.sim.args import UsageError

ROOT = Path(__file__).resolve().parents[1]
REPS = 200  # enough for the tests' CIs, a tenth of the default's time


def _rliable() -> None:
    pytest.importorskip("rliable")


# -- the statistics over one matrix ----------------------------------------------------------
def test_iqm_and_mean_are_the_hand_computed_values() -> None:
    _rliable()
    # Eight scores: the IQM drops the two lowest and two highest (0, 1 and 6, 100): mean(2..5).
    err = [[0.0, 1.0, 2.0, 3.0], [4.0, 5.0, 6.0, 100.0]]
    time = [[10.0, 20.0, 30.0, 40.0], [10.0, 10.0, 10.0, 10.0]]
    ok = [[1, 1, 1, 0], [1, 0, 0, 0]]
    e = statistics.estimates(err, time, ok, reps=REPS)
    assert e.iqm_error_pct.value == pytest.approx(3.5)
    assert e.mean_error_pct.value == pytest.approx(121 / 8)
    assert e.mean_time_s.value == pytest.approx(140 / 8)
    assert e.success_rate.value == pytest.approx(4 / 8)
    assert (e.runs, e.episodes) == (2, 4)


def test_a_ci_holds_its_estimate_and_narrows_with_more_episodes() -> None:
    _rliable()
    rng = np.random.default_rng(3)
    widths = []
    for episodes in (20, 400):
        err = rng.lognormal(0.0, 0.7, size=(1, episodes))
        e = statistics.estimates(err, err * 10, err < 1.0, reps=REPS)
        for i in (e.iqm_error_pct, e.mean_error_pct, e.mean_time_s, e.success_rate):
            assert i.lo <= i.value <= i.hi
        # One run: the CI comes from resampling the episodes (task_bootstrap), not zero-width.
        assert e.iqm_error_pct.hi - e.iqm_error_pct.lo > 0
        widths.append(e.iqm_error_pct.hi - e.iqm_error_pct.lo)
    assert widths[1] < widths[0] / 2, widths


def test_probability_of_improvement_over_itself_is_a_half_and_over_a_worse_agent_one() -> None:
    _rliable()
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 5, size=(3, 30))
    same = statistics.probability_of_improvement(x, x, reps=REPS)
    assert same.value == 0.5 and same.lo <= 0.5 <= same.hi
    single = statistics.probability_of_improvement(x[:1], x[:1], reps=REPS)
    assert (single.value, single.lo, single.hi) == (0.5, 0.5, 0.5)
    # Strictly smaller errors on every episode and every run: always better.
    better = statistics.probability_of_improvement(x - 10, x[:1], reps=REPS)
    assert (better.value, better.lo, better.hi) == (1.0, 1.0, 1.0)
    worse = statistics.probability_of_improvement(x[:1] + 10, x, reps=REPS)
    assert worse.value == 0.0 and worse.hi == 0.0


def test_the_resampled_statistic_is_rliables_probability_of_improvement() -> None:
    # The bootstrap computes the figure in one array operation; it must be rliable's, ties too.
    _rliable()
    from rliable import metrics

    rng = np.random.default_rng(7)
    for nx, ny in [(1, 1), (3, 1), (2, 5)]:
        x = rng.integers(0, 4, size=(nx, 25)).astype(float)
        y = rng.integers(0, 4, size=(ny, 25)).astype(float)
        want = metrics.probability_of_improvement(-x, -y)
        assert statistics._improvement(x, y) == pytest.approx(want, abs=1e-12)


def test_the_bootstrap_is_seeded_reproducible_and_leaves_numpys_generator_alone() -> None:
    _rliable()
    rng = np.random.default_rng(1)
    err = rng.uniform(0, 5, size=(3, 40))
    t = rng.uniform(5, 30, size=(3, 40))
    # rliable draws from NumPy's legacy global generator; the statistics must leave it as found.
    np.random.seed(123)  # noqa: NPY002
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    a = statistics.estimates(err, t, err < 2, reps=REPS, seed=4)
    b = statistics.estimates(err, t, err < 2, reps=REPS, seed=4)
    c = statistics.estimates(err, t, err < 2, reps=REPS, seed=5)
    assert a == b and a != c, "the seed, and only the seed, sets the CIs"
    pa = statistics.performance_profile(err, reps=REPS, seed=4)
    pb = statistics.performance_profile(err, reps=REPS, seed=4)
    assert all(np.array_equal(u, v) for u, v in zip(pa, pb, strict=True))
    ia = statistics.probability_of_improvement(err, t, reps=REPS, seed=4)
    assert ia == statistics.probability_of_improvement(err, t, reps=REPS, seed=4)
    assert np.array_equal(np.random.get_state()[1], before), "the global generator is restored"  # noqa: NPY002


def test_the_performance_profile_is_the_fraction_below_each_threshold() -> None:
    _rliable()
    err = np.array([[0.5, 2.0, 100.0], [0.05, 3.0, 8.0]])
    taus = [0.1, 1.0, 2.0, 5.0, 10.0, 100.0]
    profile, lo, hi = statistics.performance_profile(err, taus, reps=REPS)
    # Strictly below τ: 2.0 is not below 2, and a degenerate episode's 100 is below no τ here.
    np.testing.assert_allclose(profile, [1 / 6, 2 / 6, 2 / 6, 4 / 6, 5 / 6, 5 / 6])
    assert np.all(lo <= profile) and np.all(profile <= hi)
    assert np.all(np.diff(statistics.performance_profile(err, reps=REPS)[0]) >= 0)


def test_matrices_that_are_not_runs_by_episodes_are_refused() -> None:
    _rliable()
    with pytest.raises(UsageError, match="runs x episodes"):
        statistics.estimates([1.0, 2.0], [1.0, 2.0], [1, 1])
    with pytest.raises(UsageError, match="not finite"):
        statistics.estimates([[1.0, float("nan")]], [[1.0, 2.0]], [[1, 1]])
    with pytest.raises(UsageError, match="must be the same"):
        statistics.probability_of_improvement([[1.0, 2.0]], [[1.0, 2.0, 3.0]])


# -- rliable is an optional extra ------------------------------------------------------------
def test_without_rliable_the_statistics_name_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "rliable", None)
    with pytest.raises(UsageError, match=r"pip install 'compush\[stats\]'"):
        statistics.require_rliable()
    # rliable imported under pandas 3 fails inside arch with a TypeError: named the same way.
    real_import = builtins.__import__

    def broken(name: str, *args: Any, **kwargs: Any) -> Any:
        if name.startswith("rliable"):
            raise TypeError("deprecate_kwarg() missing 1 required positional argument: 'new_arg_name'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", broken)
    with pytest.raises(UsageError, match=r"deprecate_kwarg.*pip install 'compush\[stats\]'"):
        statistics.require_rliable()


def test_compare_without_rliable_is_a_one_line_error_before_any_output(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _write(tmp_path / "bs.json", _run("binary-search", [1.0, 2.0, 3.0]))
    board = tmp_path / "board.md"
    monkeypatch.setitem(sys.modules, "rliable", None)
    assert main(["compare", str(path), "--markdown", str(board)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and not board.exists()
    (line,) = captured.err.splitlines()
    assert line.startswith("compush compare: ") and "pip install 'compush[stats]'" in line


def test_importing_compush_and_its_commands_needs_no_rliable() -> None:
    code = (
        "import sys; sys.modules['rliable'] = None\n"
        "import compush, compush.cli.commands, compush.bench.boards, compush.bench.statistics\n"
        "print('ok')"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr


# -- run files into boards and rows ----------------------------------------------------------
def _run(
    agent: str,
    errors: list[float | None],
    *,
    scenario: str = "ComPush-v1",
    seed: int = 10_000,
    training: dict[str, Any] | None = None,
    covered: list[bool | None] | None = None,
    env_kwargs: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """A `compush eval --json` document with these errors (None: degenerate), made without an episode."""
    from compush.bench.suite import EpisodeRecord, summarize

    records = [
        EpisodeRecord(
            position=k,
            seed=seed + k,
            com_true_mm=(1.0, 2.0),
            com_estimate_mm=(1.0, 2.0),
            error_mm=float("nan") if e is None else 1.72 * e,
            error_pct=float("nan") if e is None else e,
            time_s=20.0 + k,
            phases_converged=2,
            phases=2,
            success=e is not None and e < 5.0,
            episode_return=-1.0,
        )
        for k, e in enumerate(errors)
    ]
    doc: dict[str, Any] = {
        "agent": agent,
        "scenario": scenario,
        "seed": seed,
        "episodes": len(errors),
        "summary": summarize(records, n_boot=20).as_dict(),
        "records": [r.as_dict() for r in records],
    }
    if env_kwargs is not None:
        doc["env_kwargs"] = env_kwargs
    if training is not None:
        doc["training"] = training
    if covered is not None:
        for r, c in zip(doc["records"], covered, strict=True):
            r["covered"] = c
    return doc


def _write(path: Path, doc: dict[str, Any]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc))
    return path


def _ppo_run_dir(root: Path, seed: int, errors: list[float | None], *, env_id: str = "ComPush-v1") -> Path:
    """A run directory as train_sb3.py wrote it before eval.json had `training`: args.json beside."""
    run = root / f"{env_id}__ppo__{seed}"
    _write(run / "args.json", {"env_id": env_id, "algo": "ppo", "total_timesteps": 1000, "seed": seed, "gamma": 0.9})
    return _write(run / "eval.json", _run(f"ppo (1000 steps, seed {seed})", errors, scenario=env_id))


def _board(paths: list[Path]) -> list[boards.Board]:
    return boards.group_boards(boards.read_runs([str(p) for p in paths]))


def test_the_rest_of_a_recipe_keeps_a_row_of_its_own(tmp_path: Path) -> None:
    """Regression: runs of one algorithm, budget and seed trained on another friction tier, in
    heading increments or on stacked observations were one row, and compare refused them as one
    seed given twice; each recipe field train_sb3.py writes now names a row of its own."""
    fields = {"algo": "ppo", "env_id": "ComPush-v1", "total_timesteps": 1000, "seed": 0}
    recipes = [{}, {"train_tier": "fast"}, {"heading_increment_deg": 0.5}, {"frame_stack": 4, "train_tier": "fast"}]
    assert _row_labels(tmp_path, fields, recipes) == [
        "ppo (1000 steps)",
        "ppo (1000 steps, trained on the fast tier)",
        "ppo (1000 steps, heading increments of 0.5 deg)",
        "ppo (1000 steps, 4 stacked observations, trained on the fast tier)",
    ]


def _row_labels(tmp_path: Path, fields: dict[str, Any], recipes: list[dict[str, Any]]) -> list[str]:
    """The board's row labels for one run per recipe (same algorithm, budget and seed)."""
    files = [
        _write(tmp_path / f"{i}.json", _run("x", [1.0, 2.0], training={**fields, **recipe}))
        for i, recipe in enumerate(recipes)
    ]
    (board,) = _board(files)
    return [r.label for r in board.rows]


def test_exploration_and_penalty_settings_keep_rows_of_their_own(tmp_path: Path) -> None:
    # Regression: the recipe search on ComPushLab-v2 varied gSDE's redraw interval, the initial
    # log std and the rotation penalty; runs that differed only there were one row, and a
    # setting at its default (train_sb3.py's) must name nothing, so old rows keep their labels.
    fields = {"algo": "ppo", "env_id": "ComPushLab-v2", "total_timesteps": 1000, "seed": 0}
    recipes = [
        {"log_std_init": -5.0, "sde_sample_freq": -1, "rotation_penalty": 0.1},
        {"sde_sample_freq": 1, "log_std_init": -4.0},
        {"rotation_penalty": 1.0, "rotation_signal": "window"},
    ]
    assert _row_labels(tmp_path, fields, recipes) == [
        "ppo (1000 steps)",
        "ppo (1000 steps, gSDE noise redrawn every 1 steps, initial log std -4)",
        "ppo (1000 steps, rotation penalty 1, penalty on the window rate)",
    ]
    from compush.bench import training

    defaults = {f.name: f.default for f in dataclasses.fields(training.Args)}
    assert {k: d for k, (_, d) in boards.RECIPE_FIELDS.items()} == {k: defaults[k] for k in boards.RECIPE_FIELDS}


def test_a_recipe_field_missing_from_the_training_field_is_read_from_args_json(tmp_path: Path) -> None:
    fields = {"algo": "ppo", "env_id": "ComPush-v1", "total_timesteps": 1000}
    old = tmp_path / "old" / "eval.json"
    _write(old, _run("x", [1.0, 2.0], training={**fields, "seed": 0}))
    _write(old.parent / "args.json", {**fields, "seed": 0, "frame_stack": 4, "train_tier": ""})
    new = _write(tmp_path / "new.json", _run("x", [1.0, 2.0], training={**fields, "seed": 1, "frame_stack": 4}))
    (board,) = _board([old, new])
    assert [(r.label, r.training_seeds) for r in board.rows] == [("ppo (1000 steps, 4 stacked observations)", [0, 1])]


def test_three_training_seeds_are_one_row_with_three_runs(tmp_path: Path) -> None:
    files = [_ppo_run_dir(tmp_path, s, [0.1 * s, 0.2, 0.3]) for s in (0, 1, 2)]
    files.append(_write(tmp_path / "bs.json", _run("binary-search", [4.0, 5.0, None])))
    (board,) = _board(files)
    assert board.name == "ComPush-v1" and board.seeds == (10_000, 10_001, 10_002)
    ppo, bs = board.rows
    assert (ppo.label, ppo.trained_on, ppo.training_seeds) == ("ppo (1000 steps)", "ComPush-v1", [0, 1, 2])
    assert np.asarray(ppo.error_pct).shape == (3, 3)
    assert (bs.label, bs.trained_on) == ("binary-search", None)
    assert bs.error_pct == [[4.0, 5.0, 100.0]], "a degenerate episode scores 100 % D"


def test_the_training_field_groups_like_args_json_and_other_recipes_stay_apart(tmp_path: Path) -> None:
    fields = {"algo": "ppo", "env_id": "ComPush-v1", "total_timesteps": 1000}
    files = [
        _ppo_run_dir(tmp_path, 0, [1.0, 2.0]),
        _write(tmp_path / "a.json", _run("ppo (1000 steps)", [1.0, 2.0], training={**fields, "seed": 1})),
        _write(tmp_path / "b.json", _run("x", [1.0, 2.0], training={**fields, "seed": 0, "total_timesteps": 5})),
        # Sim-to-lab: trained on the lab, scored on v1; a row of its own.
        _write(tmp_path / "c.json", _run("x", [1.0, 2.0], training={**fields, "seed": 0, "env_id": "ComPushLab-v1"})),
    ]
    (board,) = _board(files)
    assert [(r.label, r.trained_on, len(r.files)) for r in board.rows] == [
        ("ppo (1000 steps)", "ComPush-v1", 2),
        ("ppo (5 steps)", "ComPush-v1", 1),
        ("ppo (1000 steps)", "ComPushLab-v1", 1),
    ]


def test_boards_are_the_env_ids_scored_on_and_the_settings_that_change_them(tmp_path: Path) -> None:
    files = [
        _write(tmp_path / "a.json", _run("binary-search", [1.0, 2.0])),
        _write(tmp_path / "b.json", _run("binary-search", [1.0, 2.0], scenario="ComPushLab-v1")),
        # The registered decision period given explicitly changes nothing: the same board.
        _write(tmp_path / "c.json", _run("secant", [0.0, 0.0], env_kwargs={"timing": {"dt_control": 0.02}})),
        _write(tmp_path / "d.json", _run("secant", [0.0, 0.0], env_kwargs={"timing": {"dt_control": 0.25}})),
        _write(tmp_path / "e.json", _run("x", [0.0, 0.0], scenario="ComPushUnseenTest-v1")),
    ]
    got = {b.name: [r.label for r in b.rows] for b in _board(files)}
    assert got == {
        "ComPush-v1": ["binary-search", "secant"],
        "ComPushLab-v1": ["binary-search"],
        'ComPush-v1 with {"timing": {"dt_control": 0.25}}': ["secant"],
        "ComPushUnseenTest-v1": ["x"],
    }


def test_runs_on_other_episodes_are_refused_naming_both_files(tmp_path: Path) -> None:
    good = _write(tmp_path / "bs.json", _run("binary-search", [1.0, 2.0, 3.0]))
    shifted = _write(tmp_path / "other.json", _run("secant", [1.0, 2.0, 3.0], seed=0))
    with pytest.raises(UsageError) as info:
        _board([good, shifted])
    message = str(info.value)
    assert str(shifted) in message and str(good) in message and "seeds 0–2" in message
    # Fewer episodes from the same seed are other episodes too.
    short = _write(tmp_path / "short.json", _run("secant", [1.0, 2.0]))
    with pytest.raises(UsageError, match="2 episodes"):
        _board([good, short])


def test_one_training_seed_twice_in_a_row_is_refused(tmp_path: Path) -> None:
    first = _ppo_run_dir(tmp_path / "x", 0, [1.0, 2.0])
    again = _ppo_run_dir(tmp_path / "y", 0, [1.0, 2.0])
    with pytest.raises(UsageError, match="seed 0") as info:
        _board([first, again])
    assert str(first) in str(info.value) and str(again) in str(info.value)


def test_a_bad_training_record_is_named(tmp_path: Path) -> None:
    run = _ppo_run_dir(tmp_path, 0, [1.0, 2.0])
    (run.parent / "args.json").write_text(json.dumps({"env_id": "ComPush-v1", "algo": "ppo", "seed": 0}))
    with pytest.raises(UsageError, match=r"args\.json.*`total_timesteps` is missing"):
        _board([run])
    doc = json.loads(run.read_text())
    doc["training"] = {"algo": "ppo", "env_id": "ComPush-v1", "total_timesteps": "1e6", "seed": 0}
    run.write_text(json.dumps(doc))
    with pytest.raises(UsageError, match=r"eval\.json.*`total_timesteps` must be a whole number, got '\"1e6\"'"):
        _board([run])


def test_coverage_comes_from_the_records_when_they_carry_it(tmp_path: Path) -> None:
    files = [
        _write(tmp_path / "a.json", _run("secant", [1.0, 2.0, 3.0, 4.0], covered=[True, False, None, True])),
        _write(tmp_path / "b.json", _run("binary-search", [1.0, 2.0, 3.0, 4.0])),
        _write(tmp_path / "c.json", _run("rest", [1.0, 2.0, 3.0, 4.0], covered=[None, None, None, None])),
    ]
    (board,) = _board(files)
    coverage = {r.label: r.coverage() for r in board.rows}
    # An episode without a region claims nothing: 2 of the 3 regions hold the CoM. No key, or
    # no region at all, is no figure.
    assert coverage == {"secant": boards.Coverage(2 / 3, 3, 4), "binary-search": None, "rest": None}
    assert str(coverage["secant"]) == "0.67 (3/4 with a region)"


def test_a_malformed_covered_is_named(tmp_path: Path) -> None:
    path = _write(tmp_path / "a.json", _run("secant", [1.0, 2.0], covered=[True, "yes"]))  # type: ignore[list-item]
    with pytest.raises(UsageError, match=r"records\[1\].covered` must be a boolean or null, got str"):
        boards.read_runs([str(path)])


# -- compare prints the boards ---------------------------------------------------------------
def _table(text: str, board: str) -> list[list[str]]:
    """The rows (cells) of the table under ``## board`` in ``text``."""
    section = text.split(f"## {board}\n", 1)[1].split("\n## ", 1)[0]
    lines = [line for line in section.splitlines() if line.startswith("| ") and not line.startswith("| agent |")]
    return [[c.strip() for c in line.strip("|").split("|")] for line in lines]


def test_compare_prints_one_board_per_env_id_with_rows_cis_and_coverage(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _rliable()
    pytest.importorskip("matplotlib")
    errors = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    files = [_ppo_run_dir(tmp_path / "runs", s, [e / 10 + s for e in errors]) for s in (0, 1, 2)]
    files += [
        _write(tmp_path / "bs.json", _run("binary-search", errors)),
        _write(tmp_path / "sec.json", _run("secant", [e / 100 for e in errors], covered=[True] * 5 + [None])),
        _write(tmp_path / "lab-bs.json", _run("binary-search", errors, scenario="ComPushLab-v1")),
        _write(tmp_path / "lab-ppo.json", _run("ppo", errors, scenario="ComPushLab-v1", training={
            "algo": "ppo", "env_id": "ComPush-v1", "total_timesteps": 1000, "seed": 0})),
    ]  # fmt: skip
    md, profiles = tmp_path / "board.md", tmp_path / "profiles"
    argv = ["compare", *map(str, files), "--markdown", str(md), "--profile-dir", str(profiles), "--reps", str(REPS)]
    assert main(argv) == 0
    out = capsys.readouterr().out
    sim = _table(out, "ComPush-v1")
    assert [r[0] for r in sim] == ["secant", "ppo (1000 steps)", "binary-search"], "best IQM error first"
    secant, ppo, bs = sim
    assert ppo[1:4] == ["ComPush-v1", "3", "6"] and bs[1:4] == ["—", "1", "6"]
    assert float(secant[4].split()[0]) == pytest.approx(0.035, abs=0.006) and bs[-2] == "(baseline)"
    assert secant[-2] == "1.00 [1.00, 1.00]", "secant beats the binary search on every episode"
    assert secant[-1] == "1.00 (5/6 with a region)" and bs[-1] == "—" and ppo[-1] == "—"
    lab = _table(out, "ComPushLab-v1")
    assert [(r[0], r[1]) for r in lab] == [("binary-search", "—"), ("ppo (1000 steps)", "ComPush-v1")]
    assert lab[1][-2] == "0.50 [0.50, 0.50]", "the same errors: as likely better as worse"
    # The markdown: the same boards, each with the command that makes it and its profile figure.
    text = md.read_text()
    assert text.count("\n## ") + text.startswith("## ") == 2
    assert _table(text, "ComPush-v1") == sim
    lab_files = " ".join(str(f) for f in files[-2:])
    assert f"`compush compare {lab_files} --reps {REPS}`" in text
    for name in ("profile-ComPush-v1.png", "profile-ComPushLab-v1.png"):
        assert (profiles / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f'<img src="profiles/{name}"' in text


def test_compare_is_the_same_bit_for_bit_twice_and_the_seed_changes_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _rliable()
    rng = np.random.default_rng(2)
    files = [
        str(_write(tmp_path / f"{a}.json", _run(a, [float(v) for v in rng.uniform(0, 8, 12)])))
        for a in ("binary-search", "secant")
    ]
    outs = []
    for seed in ("0", "0", "1"):
        assert main(["compare", *files, "--reps", str(REPS), "--seed", seed]) == 0
        outs.append(capsys.readouterr().out)
    assert outs[0] == outs[1] and outs[0] != outs[2]


def test_compare_refuses_misaligned_episodes_before_printing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    good = _write(tmp_path / "bs.json", _run("binary-search", [1.0, 2.0]))
    bad = _write(tmp_path / "late.json", _run("secant", [1.0, 2.0], seed=5))
    assert main(["compare", str(good), str(bad)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    (line,) = captured.err.splitlines()
    assert line.startswith("compush compare: board ComPush-v1: ") and str(bad) in line and str(good) in line


def test_compare_groups_the_published_v1_runs_into_one_ppo_row(capsys: pytest.CaptureFixture[str]) -> None:
    # The committed run directories predate eval.json's `training`: args.json beside each says it.
    _rliable()
    v1 = ROOT / "docs" / "results" / "v1"
    files = [str(v1 / "eval-ComPush-v1-binary-search.json"), *sorted(str(p) for p in v1.glob("runs/*/eval.json"))]
    assert len(files) == 4
    assert main(["compare", *files, "--reps", str(REPS)]) == 0
    rows = _table(capsys.readouterr().out, "ComPush-v1")
    assert [r[:4] for r in rows] == [
        ["ppo (1000000 steps)", "ComPush-v1", "3", "50"],
        ["binary-search", "—", "1", "50"],
    ]


def _compare_script(*argv: str) -> subprocess.CompletedProcess[str]:
    """``python baselines/compare.py ARGV``, as its command line runs it."""
    _rliable()
    pytest.importorskip("matplotlib")
    script = ROOT / "baselines" / "compare.py"
    return subprocess.run([sys.executable, str(script), *argv], capture_output=True, text=True, timeout=600, cwd=ROOT)


def test_the_compare_script_makes_a_board_per_track_from_built_ins_and_runs(tmp_path: Path) -> None:
    # A run trained and scored on ComPush-v0 (its eval.json, on the suite), and none on the lab.
    fields = {"algo": "ppo", "env_id": "ComPush-v0", "total_timesteps": 1000, "seed": 0}
    run = tmp_path / "runs" / "ComPush-v0__ppo__0"
    _write(run / "eval.json", _run("ppo (1000 steps)", [0.5, 0.7], scenario="ComPush-v0", training=fields))
    out = tmp_path / "out"
    argv = ["--track", "ComPush-v0", "--track", "ComPushLab-v0", "--agents", "binary-search",
            "--episodes", "2", "--runs", str(run), "--out", str(out), "--reps", str(REPS)]  # fmt: skip
    done = _compare_script(*argv)
    assert done.returncode == 0, done.stderr
    assert f"note: {run} has no score on ComPushLab-v0" in done.stderr, "a run without the track's file is left off"
    text = (out / "leaderboard.md").read_text()
    assert text.startswith("# Leaderboards\n\nMade by `python baselines/compare.py --track ComPush-v0")
    assert [line for line in text.splitlines() if line.startswith("## ")] == ["## ComPush-v0", "## ComPushLab-v0"]
    assert [r[:2] for r in _table(text, "ComPush-v0")] == [["ppo (1000 steps)", "ComPush-v0"], ["binary-search", "—"]]
    assert [r[0] for r in _table(text, "ComPushLab-v0")] == ["binary-search"]
    for name in ("eval-ComPush-v0-binary-search.json", "eval-ComPushLab-v0-binary-search.json"):
        assert json.loads((out / name).read_text())["scenario"] == name[5:-19]
    assert (out / "profile-ComPushLab-v0.png").is_file()
    # A run scored on another suite is left off too, not refused by compare.
    done = _compare_script(*argv[:-4], "--episodes", "3", "--out", str(out), "--reps", str(REPS))
    assert done.returncode == 0, done.stderr
    assert "has no score on ComPush-v0 for 3 episodes" in done.stderr


def _mark(path: Path) -> None:
    """Adds a key no scoring writes to the run file ``path``: it survives only if the file is kept."""
    path.write_text(json.dumps({**json.loads(path.read_text()), "kept": True}))


def _kept(path: Path) -> bool:
    return bool(json.loads(path.read_text()).get("kept"))


def test_the_compare_script_reuses_a_built_in_run_only_on_request_and_only_on_the_same_suite(tmp_path: Path) -> None:
    out = tmp_path / "out"
    built_in = out / "eval-ComPush-v0-binary-search.json"
    argv = ["--track", "ComPush-v0", "--agents", "binary-search", "--episodes", "2", "--out", str(out),
            "--reps", str(REPS)]  # fmt: skip
    assert _compare_script(*argv).returncode == 0
    _mark(built_in)
    assert _compare_script(*argv, "--reuse").returncode == 0
    assert _kept(built_in), "the run on the same suite is kept"
    # The printed command is the one that makes the same board without the cache.
    assert "Made by `python baselines/compare.py --track ComPush-v0 --agents binary-search --episodes 2 --out" in (
        (out / "leaderboard.md").read_text()
    )
    assert "--reuse" not in (out / "leaderboard.md").read_text()
    argv[argv.index("--episodes") + 1] = "3"
    assert _compare_script(*argv, "--reuse").returncode == 0
    assert not _kept(built_in) and json.loads(built_in.read_text())["episodes"] == 3, "another suite is scored again"
    _mark(built_in)
    assert _compare_script(*argv).returncode == 0
    assert not _kept(built_in), "without --reuse every built-in is scored"


def test_reuse_never_builds_a_board_from_another_agents_or_ids_run(tmp_path: Path) -> None:
    # Regression: --reuse kept any file with the right seed and episode count, so a random-agent
    # run on ComPush-v1 saved as eval-ComPushUnseenTest-v1-secant.json replaced the secant row on
    # the unseen board. The file's agent, id and env overrides must be the row's too.
    out = tmp_path / "out"
    out.mkdir()
    impostor = out / "eval-ComPush-v0-binary-search.json"
    assert main(["eval", "--agent", "random", "--scenario", "ComPush-v0", "--episodes", "2", "--seed", "10000",
                 "--json", str(impostor)]) == 0  # fmt: skip
    argv = ["--track", "ComPush-v0", "--agents", "binary-search", "--episodes", "2", "--out", str(out),
            "--reps", str(REPS), "--reuse"]  # fmt: skip
    done = _compare_script(*argv)
    assert done.returncode == 0, done.stderr
    assert "not reusing" in done.stderr
    assert json.loads(impostor.read_text())["agent"] == "binary-search", "the impostor was reused"
    other_id = {"agent": "binary-search", "scenario": "ComPushLab-v0", "seed": 10000, "episodes": 2}
    overridden = {**other_id, "scenario": "ComPush-v0", "env_kwargs": {"floor": {"mu": 0.2}}}
    for doc, why in ((other_id, "scenario"), (overridden, "env_kwargs")):
        path = tmp_path / "other.json"
        path.write_text(json.dumps(doc))
        reason = reusable(path, agent="binary-search", scenario="ComPush-v0", seed=10000, episodes=2)
        assert reason is not None and why in reason
    path.write_text("[1, 2]")
    assert "not a run file" in str(reusable(path, agent="a", scenario="b", seed=0, episodes=1))
    assert reusable(path.with_name("missing.json"), agent="a", scenario="b", seed=0, episodes=1) is not None


def test_the_unseen_test_track_defaults_to_one_episode_per_test_payload() -> None:
    assert "ComPushUnseenTest-v1" in tracks.TRACKS
    family = _core.PayloadFamily(_core.family_json("unseen-v1"), compush.sim.scenario.scenario_json("paper-sim"))
    assert tracks.TRACK_EPISODES["ComPushUnseenTest-v1"] == tracks.track_episodes("ComPushUnseenTest-v1")
    assert tracks.track_episodes("ComPushUnseenTest-v1") == family.n_test
    assert tracks.track_episodes("ComPush-v1") == tracks.DEFAULT_EPISODES


def test_the_time_budget_plot_labels_each_seed_and_board(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # A trained run's label names no seed: the figure of every run file says it, and the board.
    _rliable()
    pytest.importorskip("matplotlib")
    import compush.cli.commands

    drawn: list[str] = []
    monkeypatch.setattr(compush.cli.commands, "plot_runs", lambda runs, path: drawn.extend(r["agent"] for r in runs))
    files = [_ppo_run_dir(tmp_path, s, [1.0, 2.0]) for s in (0, 1)]
    files.append(_write(tmp_path / "lab.json", _run("binary-search", [1.0, 2.0], scenario="ComPushLab-v1")))
    assert main(["compare", *map(str, files), "--plot", str(tmp_path / "t.png"), "--reps", str(REPS)]) == 0
    assert drawn == [
        "ppo (1000 steps), trained on ComPush-v1, seed 0 on ComPush-v1",
        "ppo (1000 steps), trained on ComPush-v1, seed 1 on ComPush-v1",
        "binary-search on ComPushLab-v1",
    ]


def test_compare_counts_a_file_once_and_refuses_a_baseline_no_board_has(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Regression: `compush compare a.json a.json` counted one run as two, and `--baseline nosuch`
    # printed a column of dashes.
    from compush.cli.commands import main

    a = _write(tmp_path / "a.json", _run("binary-search", [1.0, 2.0]))
    b = _write(tmp_path / "b.json", _run("secant", [0.5, 0.7]))
    assert main(["compare", str(a), str(tmp_path / "." / "a.json")]) == 2
    err = capsys.readouterr().err
    assert "given twice" in err and "a.json" in err
    assert main(["compare", str(a), str(b), "--baseline", "nosuch", "--reps", str(REPS)]) == 2
    err = capsys.readouterr().err
    assert "--baseline 'nosuch'" in err and "binary-search, secant" in err


def test_an_agent_label_cannot_break_its_boards_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # Regression: a `--name` holding `|` or a line break split the markdown row. `compush eval`
    # refuses a label with a line break; a run file from elsewhere is escaped cell by cell.
    _rliable()
    from compush.cli.commands import main

    with pytest.raises(SystemExit) as exit_:
        main(["eval", "--agent", "random", "--episodes", "1", "--name", "two\nlines"])
    assert exit_.value.code == 2
    assert "argument --name: expected one line of printable text" in capsys.readouterr().err
    piped = _write(tmp_path / "p.json", _run("a | b\nc", [1.0, 2.0]))
    md = tmp_path / "board.md"
    assert main(["compare", str(piped), "--markdown", str(md), "--reps", str(REPS)]) == 0
    rows = [line for line in md.read_text().splitlines() if line.startswith("| a \\|")]
    assert rows and rows[0].startswith("| a \\| b c |")
    assert rows[0].count(" | ") == 9  # ten cells, as in the header


def test_per_run_lists_each_training_seed_with_its_own_figures(tmp_path: Path) -> None:
    # A row pools its seeds; --per-run shows how they spread: one line per trained run, by seed,
    # each run's own IQM (the board's IQM of that run alone), the built-in agents left out.
    pytest.importorskip("rliable")
    files = [
        _ppo_run_dir(tmp_path, 1, [100.0, None, 100.0, 100.0]),
        _ppo_run_dir(tmp_path, 0, [0.5, 1.0, 1.5, 40.0]),
        _write(tmp_path / "bs.json", _run("binary-search", [4.0, 5.0, 6.0, 7.0])),
    ]
    (board,) = _board(files)
    scored = boards.score_board(board, reps=20)
    text = boards.board_markdown(board, scored, reps=20, per_run=True)
    assert "--per-run" in text.splitlines()[2], "the printed command makes the same section"
    lines = [line for line in text.splitlines() if line.startswith("| ppo")]
    per_run = lines[1:]
    assert len(lines) == 3 and len(per_run) == 2, text
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in per_run]
    assert [c[2] for c in cells] == ["0", "1"], "ordered by training seed"
    # Seed 0: the middle two of (0.5, 1.0, 1.5, 40) are 1.0 and 1.5; seed 1 is degenerate throughout.
    assert [c[3] for c in cells] == ["1.25", "100.00"]
    assert cells[0][-1] == str(files[1]) and cells[1][-1] == str(files[0])
    assert not any(line.startswith("| binary-search") for line in text.split("Per training seed")[1].splitlines())
    assert "Per training seed" not in boards.board_markdown(board, scored, reps=20)
