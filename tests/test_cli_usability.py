"""What a new user of `compush` runs into: missing extras named before any work, videos at the
simulated speed, figures of any shape, help for every flag, progress and "wrote" lines on stderr."""

from __future__ import annotations

import argparse
import importlib.util
import io
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import compush.cli.commands
from compush.cli import figures
from compush.cli.commands import main
from compush.cli.inputs import random_com_radius
from compush.cli.parser import build_parser
from compush.cli.progress import LOG_EVERY_S, Progress
from compush.sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
RECTANGLE = '{"preset": "paper-sim", "payload": {"shape": {"kind": "rectangle", "width": 0.2, "height": 0.12}}}'


def _no_work(monkeypatch: pytest.MonkeyPatch) -> None:
    def ran(*args: object, **kwargs: object) -> None:
        raise AssertionError("the work started before the user error was found")

    monkeypatch.setattr(compush.cli.commands, "run_suite", ran)
    monkeypatch.setattr(compush.cli.commands, "run_episode", ran)


def _error_line(capsys: pytest.CaptureFixture[str], command: str) -> str:
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"compush {command}: "), captured.err
    return lines[0]


# -- optional dependencies, named before any episode runs ------------------------------------
def test_a_video_without_moviepy_names_the_extra_before_any_work(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _no_work(monkeypatch)
    monkeypatch.setitem(sys.modules, "moviepy", None)
    monkeypatch.setitem(sys.modules, "moviepy.editor", None)
    for suffix in (".gif", ".mp4"):
        assert main(["render", "--out", str(tmp_path / f"x{suffix}")]) == 2
        line = _error_line(capsys, "render")
        assert "moviepy" in line and "pip install 'compush[render]'" in line


@pytest.mark.parametrize(
    "argv",
    [
        ["render", "--out", "OUT/x.png"],
        ["render", "--style", "frame", "--out", "OUT/x.png"],
        ["render", "--trials", "3", "--out", "OUT/x.png"],
        ["baseline", "--plot", "OUT/x.png"],
        ["compare", "RUN", "--plot", "OUT/x.png"],
    ],
)
def test_a_figure_without_matplotlib_names_the_extra_before_any_work(
    argv: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _no_work(monkeypatch)
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    argv = [a.replace("OUT", str(tmp_path)).replace("RUN", str(tmp_path / "run.json")) for a in argv]
    assert main(argv) == 2
    assert "pip install 'compush[plot]'" in _error_line(capsys, argv[0])


def test_render_refuses_formats_and_directories_before_any_work(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _no_work(monkeypatch)
    monkeypatch.chdir(tmp_path)
    for out, says in [
        ("x.bmp", "must end in .gif, .mp4, .png, got '.bmp'"),
        ("x.jpg", "must end in .gif, .mp4, .png"),
        ("nodir/x.png", "directory 'nodir' does not exist"),
        ("/nonexistent/dir/x.gif", "directory '/nonexistent/dir' does not exist"),
    ]:
        assert main(["render", "--out", out]) == 2
        assert says in _error_line(capsys, "render")
    assert main(["eval", "--agent", "random", "--json", "/nonexistent/dir/out.json"]) == 2
    assert "does not exist" in _error_line(capsys, "eval")


def _missing_sb3(code: str) -> subprocess.CompletedProcess[str]:
    """``code`` run in a fresh interpreter where stable-baselines3 cannot be imported."""
    prelude = "import sys; sys.modules['stable_baselines3'] = None\n"
    return subprocess.run([sys.executable, "-c", prelude + code], capture_output=True, text=True, timeout=120, cwd=ROOT)


def test_the_sb3_adapter_without_sb3_says_which_extra_to_install() -> None:
    done = _missing_sb3("import compush.sb3")
    assert done.returncode != 0
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("ImportError: ") and "pip install 'compush[sb3]'" in last, done.stderr


def test_train_sb3_without_sb3_says_which_extra_to_install(tmp_path: Path) -> None:
    # The script runs as a user runs it, where importing stable-baselines3 fails: a package of
    # that name first on the path that raises as a missing module does.
    shadow = tmp_path / "shadow" / "stable_baselines3"
    shadow.mkdir(parents=True)
    (shadow / "__init__.py").write_text(
        "raise ModuleNotFoundError(\"No module named 'stable_baselines3'\", name='stable_baselines3')\n"
    )
    path = os.pathsep.join([str(shadow.parent), *filter(None, [os.environ.get("PYTHONPATH")])])
    runs = tmp_path / "runs"
    script = [sys.executable, str(ROOT / "baselines" / "train_sb3.py")]

    def train(*argv: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([*script, *argv], capture_output=True, text=True, timeout=120, cwd=ROOT,
                              env={**os.environ, "PYTHONPATH": path})  # fmt: skip

    done = train("--run-dir", str(runs))
    last = done.stderr.strip().splitlines()[-1]
    assert last.startswith("ImportError: ") and "pip install 'compush[sb3]'" in last, done.stderr
    assert not runs.exists(), "no run directory is made before the check"
    # --help needs no SB3.
    done = train("--help", "--run-dir", str(runs))
    assert done.returncode == 0 and "--total-timesteps" in done.stdout
    assert done.stdout.count("Train a stable-baselines3 agent on ComPush") == 1, "the script's docstring heads --help"


# -- help ------------------------------------------------------------------------------------
def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(sub.choices)


def test_every_flag_of_every_command_has_help() -> None:
    commands = _subcommands(build_parser())
    assert set(commands) == {"baseline", "eval", "compare", "sweep", "render"}
    for name, parser in commands.items():
        for action in parser._actions:
            assert action.help, f"compush {name} {'/'.join(action.option_strings) or action.dest} has no help"
    assert "reset seed" in commands["render"].format_help()


# -- videos play at the simulated speed ------------------------------------------------------
class _FakeClip:
    made: list[dict[str, Any]] = []  # noqa: RUF012

    def __init__(self, frames: list[np.ndarray], fps: float) -> None:
        _FakeClip.made.append({"frames": len(frames), "fps": fps})

    def write_gif(self, path: str, logger: object = None) -> None:
        Path(path).write_bytes(b"GIF89a")

    write_videofile = write_gif


@pytest.mark.parametrize(("dt_control", "frame_step", "fps"), [(0.02, 5, 10.0), (0.1, 2, 5.0), (0.25, 1, 4.0)])
def test_a_video_plays_at_the_simulated_speed(
    dt_control: float, frame_step: int, fps: float, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _FakeClip.made.clear()
    monkeypatch.setattr(compush.cli.commands, "image_sequence_clip", lambda suffix: _FakeClip)
    scenario = json.dumps({"preset": "paper-sim", "timing": {"dt_control": dt_control}})
    out = tmp_path / "x.gif"
    argv = ["render", "--scenario", scenario, "--frame-step", str(frame_step), "--out", str(out)]
    assert main(argv) == 0
    assert out.read_bytes() == b"GIF89a"
    (clip,) = _FakeClip.made
    assert clip["fps"] == pytest.approx(fps) and clip["frames"] > 1


# -- figures of any shape --------------------------------------------------------------------
def test_the_search_figure_uses_each_lines_own_normal() -> None:
    from compush.bench.agent_specs import load_agent
    from compush.bench.episode import run_episode

    disk = load_scenario("paper-sim")
    trace = run_episode(load_agent("binary-search", disk, 0), disk, com=(0.01, -0.01), seed=0)
    for line in trace.info["lines"]:
        p = np.asarray(line["point"])
        np.testing.assert_allclose(figures.inward_normal(line), -p / np.linalg.norm(p), atol=1e-9)
    rect = load_scenario(json.loads(RECTANGLE))
    trace = run_episode(load_agent("binary-search", rect, 0), rect, com=(0.01, 0.005), seed=0)
    for line in trace.info["lines"]:
        p, n = np.asarray(line["point"]), figures.inward_normal(line)
        # On a rectangle's side the inward normal is the side's, not the direction to the centroid.
        side = np.where(np.isclose(np.abs(p), [0.1, 0.06]), -np.sign(p), 0.0)
        np.testing.assert_allclose(n, side, atol=1e-9)


def test_render_draws_a_rectangle(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib")
    out = tmp_path / "rect.png"
    assert main(["render", "--scenario", RECTANGLE, "--com", "10", "5", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    captured = capsys.readouterr()
    assert captured.out == "" and f"compush render: wrote {out} (error " in captured.err


def test_the_trials_legend_explains_every_mark(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("matplotlib")
    labels: list[str] = []
    real_save = figures._save

    def spy(fig: Any, ax: Any, title: str, out: Path, **kw: Any) -> None:
        labels.extend(ax.get_legend_handles_labels()[1])
        real_save(fig, ax, title, out, **kw)

    monkeypatch.setattr(figures, "_save", spy)
    assert main(["render", "--trials", "2", "--out", str(tmp_path / "t.png")]) == 0
    assert labels[:2] == ["LoA 1 of each trial", "LoA 2 of each trial"]
    assert "true CoM" in labels and any(label.startswith("estimates (") for label in labels)
    assert "2 trials, mean error" in capsys.readouterr().err


# -- --positions random:N on any shape -------------------------------------------------------
def test_random_positions_draw_within_the_scenarios_radius(tmp_path: Path) -> None:
    assert random_com_radius(load_scenario("paper-sim")) == 0.086 / 3
    rect = json.loads(RECTANGLE)
    assert random_com_radius(load_scenario(rect)) == pytest.approx(0.06 / 3)
    rect["task"] = {"com_sampling": {"radius": 0.005}}
    assert random_com_radius(load_scenario(rect)) == 0.005
    out = tmp_path / "rows.json"
    assert main(["baseline", "--scenario", RECTANGLE, "--positions", "random:3", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["rows"]
    radii = [np.hypot(*row["com_true_mm"]) for row in rows]
    assert len(rows) == 3 and max(radii) <= 20.0 and len(set(radii)) == 3


# -- progress and "wrote" on stderr, tables alone on stdout ----------------------------------
def test_progress_redraws_on_a_terminal_and_logs_rarely_elsewhere() -> None:
    now = [0.0]
    tty = io.StringIO()
    show = Progress("eval x", stream=tty, interactive=True, clock=lambda: now[0])
    for k in range(1, 5):
        now[0] = 2.0 * k
        show(k, 4)
    text = tty.getvalue()
    assert text.count("\r") == 4 and text.endswith("\n") and "4/4 episodes, 8.0 s" in text
    assert "1/4 episodes, 2.0 s, ~6 s left" in text
    log = io.StringIO()
    now[0] = 0.0
    show = Progress("eval x", stream=log, interactive=False, clock=lambda: now[0])
    now[0] = 1.0
    show(1, 100)
    assert log.getvalue() == "", "a short run prints nothing to a log"
    now[0] += LOG_EVERY_S
    show(2, 100)
    assert log.getvalue().splitlines() == [f"eval x: 2/100 episodes, {now[0]:.1f} s, ~{now[0] / 2 * 98:.0f} s left"]


def test_baseline_says_what_it_wrote_on_stderr(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib")
    rows, plot = tmp_path / "rows.json", tmp_path / "b.png"
    assert main(["baseline", "--json", str(rows), "--plot", str(plot)]) == 0
    captured = capsys.readouterr()
    assert captured.out.startswith("binary-search on paper-sim") and "wrote" not in captured.out
    assert captured.err.splitlines() == [
        f"compush baseline: wrote {rows} (5 rows)",
        f"compush baseline: wrote {plot} (the figure)",
    ]
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ray_without_ray_names_the_extra_before_any_work(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import compush.bench.sweep

    _no_work(monkeypatch)
    monkeypatch.setattr(compush.bench.sweep, "run_sweep", lambda *a, **k: pytest.fail("the sweep started"))
    monkeypatch.setitem(sys.modules, "ray", None)
    out = tmp_path / "s"
    for argv, command in [
        (["sweep", "--backend", "ray", "--agents", "random", "--out", str(out)], "sweep"),
        (["sweep", "--agents", "rllib:ckpt", "--out", str(out)], "sweep"),
        (["eval", "--agent", "rllib:ckpt"], "eval"),
        # A .png needs matplotlib, which is checked first: without it that is what render names.
        *(
            [(["render", "--agent", "rllib:ckpt", "--style", "frame", "--out", str(tmp_path / "x.png")], "render")]
            if importlib.util.find_spec("matplotlib")
            else []
        ),
    ]:
        assert main(argv) == 2, argv
        assert "pip install 'compush[ray]'" in _error_line(capsys, command)
    assert not out.exists()


@pytest.mark.parametrize("value", ["nan", "inf", "1e999"])
def test_render_refuses_a_com_that_is_not_finite_in_one_line(value: str, tmp_path: Path) -> None:
    # Regression: `compush render --com nan 0` ended in the core's ValueError traceback.
    done = subprocess.run(
        [sys.executable, "-m", "compush", "render", "--out", str(tmp_path / "x.png"), "--com", value, "0"],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert f"argument --com: expected a finite number, got {value!r}" in done.stderr


@pytest.mark.parametrize(
    ("spec", "why"),
    [("builtins:print", "is not an agent factory"), ("builtins:dict", "has no predict()")],
)
def test_eval_refuses_a_factory_that_makes_no_agent_in_one_line(
    spec: str, why: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # Regression: `compush eval --agent builtins:print` ended in print()'s TypeError traceback.
    _no_work(monkeypatch)
    assert main(["eval", "--agent", spec, "--episodes", "1"]) == 2
    line = _error_line(capsys, "eval")
    assert spec in line and why in line
