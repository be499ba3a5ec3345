"""Rendering: deterministic pixels, what a frame shows, RecordVideo, and the human window's errors."""

from __future__ import annotations

import hashlib
import math
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import compush  # noqa: F401  (registers the ids)
from compush import _core
from compush.env.render import COLORS, LEGEND, VIEW_DIAMETERS, HumanWindow, render_scene
from compush.env.vector import ComPushVectorEnv

SHORT: dict[str, Any] = {"task": {"phase_time_limit": 4.0, "t_check": 1.0}}


def digest(frame: np.ndarray) -> str:
    return hashlib.sha256(frame.tobytes()).hexdigest()


#: The attributes of a scene that render_scene reads.
SCENE_FIELDS = (
    "centroid",
    "yaw",
    "outline",
    "radius",
    "com_true",
    "com_estimate",
    "attachment_point",
    "attachment_normal",
    "heading",
    "lines",
    "measured_valid",
    "diameter",
)


def changed(scene: Any, **changes: Any) -> SimpleNamespace:
    """A synthetic scene: ``scene``'s attributes with ``changes`` (core scenes are immutable)."""
    return SimpleNamespace(**{**{name: getattr(scene, name) for name in SCENE_FIELDS}, **changes})


def pixel_of(scene: Any, p: tuple[float, float], size: int = 400) -> tuple[int, int]:
    """(row, column) of the pixel holding payload-frame point `p`, as render_scene maps it."""
    cx, cy = scene.centroid
    yaw = scene.yaw
    x = cx + math.cos(yaw) * p[0] - math.sin(yaw) * p[1]
    y = cy + math.sin(yaw) * p[0] + math.cos(yaw) * p[1]
    scale = size / (VIEW_DIAMETERS * scene.diameter)
    return int(size / 2 - (y - cy) * scale), int(size / 2 + (x - cx) * scale)


def finished_scene() -> _core.Scene:
    """The scene of an episode that has just ended (every phase has its line)."""
    # A time limit past both phases and the settling between them: the episode terminates.
    vec = ComPushVectorEnv(1, scenario=SHORT, time_limit_s=60.0)
    vec.reset(seed=3, options={"com": (0.012, -0.018)})
    for _ in range(2000):
        _, _, terminated, _, _ = vec.step(np.zeros((1, 1), np.float32))
        if terminated[0]:
            scene = vec.scene(0)
            assert scene.com_true == pytest.approx((0.012, -0.018))
            return scene
    pytest.fail("the episode did not end")


def test_same_scene_gives_identical_pixels() -> None:
    a = gym.make("ComPush-v0", render_mode="rgb_array")
    b = gym.make("ComPush-v0", render_mode="rgb_array")
    a.reset(seed=5)
    b.reset(seed=5)
    for _ in range(30):
        a.step(np.array([0.3], np.float32))
        b.step(np.array([0.3], np.float32))
    fa, fb = a.render(), b.render()
    assert isinstance(fa, np.ndarray) and isinstance(fb, np.ndarray)
    assert fa.shape == (400, 400, 3) and fa.dtype == np.uint8
    assert digest(fa) == digest(fb)
    assert digest(fa) == digest(a.render())  # rendering does not change state


def test_frame_shows_payload_com_pusher_and_heading() -> None:
    env = gym.make("ComPush-v0", render_mode="rgb_array")
    env.reset(seed=0, options={"com": (0.02, 0.0)})
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    colors = {tuple(int(c) for c in px) for px in frame.reshape(-1, 3)}
    for name in ("floor", "payload", "payload_edge", "com_true", "pusher", "heading", "attachment"):
        assert COLORS[name] in colors, name
    scene = env.unwrapped._episode.scene()
    r, c = pixel_of(scene, scene.com_true)
    assert tuple(frame[r, c]) == COLORS["com_true"]
    assert COLORS["estimate"] not in colors  # not before the episode ends


def test_finished_episode_draws_the_estimate() -> None:
    scene = finished_scene()
    # The scene carries the result's estimate: the core's intersection of the lines it uses.
    estimate = scene.com_estimate
    assert estimate is not None and scene.done
    used = [(line.point, line.direction) for line in scene.lines if line.in_estimate]
    assert estimate == _core.intersect_lines(used)
    frame = render_scene(scene)
    r, c = pixel_of(scene, estimate)
    assert tuple(frame[r, c]) == COLORS["estimate"]
    # Both lines of action are drawn, converged or not.
    colors = {tuple(int(v) for v in px) for px in frame.reshape(-1, 3)}
    assert COLORS["line"] in colors or COLORS["line_unconverged"] in colors


def test_the_estimate_drawn_is_the_scenes() -> None:
    scene = changed(finished_scene(), com_estimate=(-0.03, 0.03))
    frame = render_scene(scene)
    r, c = pixel_of(scene, (-0.03, 0.03))
    assert tuple(frame[r, c]) == COLORS["estimate"]
    scene.com_estimate = None  # degenerate: nothing drawn
    assert COLORS["estimate"] not in {tuple(int(v) for v in px) for px in render_scene(scene).reshape(-1, 3)}


def test_the_legend_names_every_color() -> None:
    assert set(LEGEND) == set(COLORS)
    assert "agent_bounds" in LEGEND["bounds"]


def test_bounds_and_occlusion_are_drawn() -> None:
    env = gym.make("ComPush-v0", render_mode="rgb_array")
    env.reset(seed=0)
    scene = env.unwrapped._episode.scene()
    plain = render_scene(scene)
    with_bounds = render_scene(scene, bounds=(-0.6, 0.6))
    assert COLORS["bounds"] in {tuple(int(v) for v in px) for px in with_bounds.reshape(-1, 3)}
    assert COLORS["bounds"] not in {tuple(int(v) for v in px) for px in plain.reshape(-1, 3)}
    occluded = render_scene(changed(scene, measured_valid=False))
    assert COLORS["occluded"] in {tuple(int(v) for v in px) for px in occluded.reshape(-1, 3)}


def test_polygon_payload_and_size() -> None:
    scene = SimpleNamespace(
        centroid=(0.1, -0.05),
        yaw=0.4,
        outline=[(-0.08, -0.05), (0.08, -0.05), (0.08, 0.05), (-0.08, 0.05)],
        radius=None,
        com_true=(0.01, 0.0),
        com_estimate=None,
        attachment_point=(0.0, 0.05),
        attachment_normal=(0.0, -1.0),
        heading=0.1,
        lines=[],
        measured_valid=True,
        diameter=2 * math.hypot(0.08, 0.05),
    )
    frame = render_scene(scene, size=128)
    assert frame.shape == (128, 128, 3)
    r, c = pixel_of(scene, (-0.06, -0.03), size=128)
    assert tuple(frame[r, c]) == COLORS["payload"]
    with pytest.raises(ValueError, match="size"):
        render_scene(scene, size=4)


def test_render_reads_a_core_scene_of_a_polygon() -> None:
    env = gym.make(
        "ComPush-v0", render_mode="rgb_array", payload={"shape": {"kind": "rectangle", "width": 0.2, "height": 0.1}}
    )
    env.reset(seed=0)
    scene = env.unwrapped._episode.scene()
    assert scene.radius is None
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    r, c = pixel_of(scene, (-0.08, -0.04))
    assert tuple(frame[r, c]) == COLORS["payload"]


def test_record_video_writes_a_file(tmp_path: Path) -> None:
    pytest.importorskip("moviepy")
    env = gym.make("ComPush-v0", render_mode="rgb_array")
    folder = tmp_path / "videos"  # RecordVideo warns when its folder already exists
    env = gym.wrappers.RecordVideo(
        env, str(folder), episode_trigger=lambda _: True, video_length=12, disable_logger=True
    )
    env.reset(seed=0)
    for _ in range(15):
        env.step(np.array([0.1], np.float32))
    env.close()
    videos = list(folder.glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 0


def test_vector_env_frames_match_single_env_frames() -> None:
    vec = ComPushVectorEnv(2, render_mode="rgb_array", autoreset_mode=AutoresetMode.SAME_STEP)
    vec.reset(seed=9)
    single = gym.make("ComPush-v0", scenario=None, render_mode="rgb_array")
    single.reset(seed=10)
    frame = single.render()
    assert isinstance(frame, np.ndarray)
    assert digest(vec.render_env(1)) == digest(frame)


def test_human_window_without_display_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    with pytest.raises(RuntimeError, match="DISPLAY"):
        HumanWindow()


def test_human_window_without_pygame_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setitem(sys.modules, "pygame", None)  # import pygame raises ImportError
    with pytest.raises(gym.error.DependencyNotInstalled, match=r"compush\[render\]"):
        HumanWindow()


def test_human_window_shows_the_frame(monkeypatch: pytest.MonkeyPatch) -> None:
    pygame = pytest.importorskip("pygame")
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")  # a window without a display server
    env = gym.make("ComPush-v0", render_mode="human")
    env.reset(seed=0)
    env.step(np.zeros(1, np.float32))
    shown = pygame.surfarray.array3d(pygame.display.get_surface()).transpose(1, 0, 2)
    np.testing.assert_array_equal(shown, render_scene(env.unwrapped._episode.scene()))
    env.close()
