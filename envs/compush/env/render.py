"""Software rendering of a ComPush scene into an RGB array, with numpy only.

Every primitive is drawn from a signed distance evaluated at pixel centres over the
primitive's bounding box, with a one-pixel linear ramp for antialiasing, so the same scene
always gives the same pixels (no OpenGL, no pygame, no platform rasteriser). The view follows
the payload: the image is centred on its centroid at a scale fixed by its diameter, and a
floor grid fixed in the world shows how it moves.

`HumanWindow` shows frames in a pygame window for ``render_mode="human"``.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

__all__ = [
    "COLORS",
    "LEGEND",
    "HumanWindow",
    "SceneLike",
    "render_scene",
]

Color = tuple[int, int, int]

#: The palette, by what is drawn; tests look pixels up by these names.
COLORS: dict[str, Color] = {
    "floor": (236, 236, 230),
    "grid": (218, 218, 210),
    "payload": (176, 198, 228),
    "payload_edge": (52, 74, 116),
    "com_true": (214, 39, 40),
    "estimate": (24, 150, 64),
    "attachment": (20, 20, 20),
    "pusher": (242, 151, 39),
    "heading": (31, 70, 180),
    "bounds": (128, 128, 128),
    "line": (148, 52, 170),
    "line_unconverged": (206, 164, 214),
    "occluded": (200, 30, 30),
    "white": (255, 255, 255),
}

#: What each colour of :data:`COLORS` shows in a frame: the legend of a rendered scene.
LEGEND: dict[str, str] = {
    "floor": "the floor",
    "grid": "the floor grid, fixed in the world (its motion shows the payload's)",
    "payload": "the payload's contact face",
    "payload_edge": "the payload's edge",
    "com_true": "the true CoM (a dot ringed in white)",
    "estimate": "the CoM estimate (a cross), once the episode has ended with one",
    "attachment": "the attachment point",
    "pusher": "the robot, behind the attachment point",
    "heading": "the push heading (an arrow from the attachment point)",
    "bounds": (
        "the agent's heading bounds (agent_bounds): two grey rays from the attachment point "
        "between which the agent searches for the line of action"
    ),
    "line": "a line of action the stop rule accepted",
    "line_unconverged": "a line of action whose phase ran out of time",
    "occluded": "the payload is occluded (a red square, top right)",
    "white": "the ring around the true CoM and the cross of the occlusion square",
}

#: Width of the view in payload diameters: room for the pusher and the rays around the payload.
VIEW_DIAMETERS = 2.4
#: Spacing of the floor grid [m].
GRID_SPACING = 0.05

FloatArray = npt.NDArray[np.float64]
Image = npt.NDArray[np.uint8]


class LineLike(Protocol):
    """A line of action as a scene holds it (``compush._core.LineOfAction``)."""

    @property
    def point(self) -> tuple[float, float]: ...
    @property
    def direction(self) -> tuple[float, float]: ...
    @property
    def converged(self) -> bool: ...


class SceneLike(Protocol):
    """What :func:`render_scene` draws: ``compush._core.Scene`` (see its attributes there), or
    any object with the same attributes (a test's synthetic scene)."""

    @property
    def centroid(self) -> tuple[float, float]: ...
    @property
    def yaw(self) -> float: ...
    @property
    def outline(self) -> Sequence[tuple[float, float]]: ...
    @property
    def radius(self) -> float | None: ...
    @property
    def com_true(self) -> tuple[float, float]: ...
    @property
    def com_estimate(self) -> tuple[float, float] | None: ...
    @property
    def attachment_point(self) -> tuple[float, float]: ...
    @property
    def attachment_normal(self) -> tuple[float, float]: ...
    @property
    def heading(self) -> float: ...
    @property
    def lines(self) -> Sequence[LineLike]: ...
    @property
    def measured_valid(self) -> bool: ...
    @property
    def diameter(self) -> float: ...


class _Canvas:
    """An RGB float image with a world-to-pixel map, drawn on by coverage blending."""

    def __init__(self, size: int, center: tuple[float, float], scale: float) -> None:
        self.size = size
        self.img = np.empty((size, size, 3), dtype=np.float64)
        self.img[:] = COLORS["floor"]
        self.cx, self.cy = center
        self.scale = scale  # [px/m]

    def to_px(self, x: float, y: float) -> tuple[float, float]:
        """Pixel coordinates (column, row; continuous, centres at .5) of a world point [m]."""
        half = self.size / 2.0
        return half + (x - self.cx) * self.scale, half - (y - self.cy) * self.scale

    def _grid(self, x0: float, x1: float, y0: float, y1: float) -> tuple[slice, slice, FloatArray, FloatArray] | None:
        """Pixel-centre coordinates of the clipped box [x0, x1] × [y0, y1] (pixels)."""
        c0, c1 = max(math.floor(x0), 0), min(math.ceil(x1) + 1, self.size)
        r0, r1 = max(math.floor(y0), 0), min(math.ceil(y1) + 1, self.size)
        if c0 >= c1 or r0 >= r1:
            return None
        cols = np.arange(c0, c1, dtype=np.float64) + 0.5
        rows = np.arange(r0, r1, dtype=np.float64) + 0.5
        px, py = np.meshgrid(cols, rows)
        return slice(r0, r1), slice(c0, c1), px, py

    def _blend(self, rs: slice, cs: slice, coverage: FloatArray, color: Color, alpha: float) -> None:
        k = (np.clip(coverage, 0.0, 1.0) * alpha)[..., None]
        region = self.img[rs, cs]
        region *= 1.0 - k
        region += k * np.asarray(color, dtype=np.float64)

    def disk(self, x: float, y: float, radius_px: float, color: Color, alpha: float = 1.0) -> None:
        """A filled disk at world (x, y) with a radius in pixels."""
        u, v = self.to_px(x, y)
        r = radius_px + 1.0
        box = self._grid(u - r, u + r, v - r, v + r)
        if box is None:
            return
        rs, cs, px, py = box
        dist = np.hypot(px - u, py - v)
        self._blend(rs, cs, radius_px + 0.5 - dist, color, alpha)

    def segment(
        self,
        a: tuple[float, float],
        b: tuple[float, float],
        width_px: float,
        color: Color,
        alpha: float = 1.0,
    ) -> None:
        """A segment between world points with round caps, `width_px` wide."""
        (u0, v0), (u1, v1) = self.to_px(*a), self.to_px(*b)
        h = width_px / 2.0 + 1.0
        box = self._grid(min(u0, u1) - h, max(u0, u1) + h, min(v0, v1) - h, max(v0, v1) + h)
        if box is None:
            return
        rs, cs, px, py = box
        du, dv = u1 - u0, v1 - v0
        length2 = du * du + dv * dv
        if length2 > 0.0:
            t = np.clip(((px - u0) * du + (py - v0) * dv) / length2, 0.0, 1.0)
        else:
            t = np.zeros_like(px)
        dist = np.hypot(px - (u0 + t * du), py - (v0 + t * dv))
        self._blend(rs, cs, width_px / 2.0 + 0.5 - dist, color, alpha)

    def polygon(self, pts: Sequence[tuple[float, float]], color: Color, alpha: float = 1.0) -> None:
        """A filled simple polygon with world vertices (even-odd rule, antialiased edge)."""
        uv = np.array([self.to_px(x, y) for x, y in pts], dtype=np.float64)
        box = self._grid(uv[:, 0].min() - 1, uv[:, 0].max() + 1, uv[:, 1].min() - 1, uv[:, 1].max() + 1)
        if box is None:
            return
        rs, cs, px, py = box
        inside = np.zeros(px.shape, dtype=bool)
        dist2 = np.full(px.shape, np.inf)
        nxt = np.roll(uv, -1, axis=0)
        for (ua, va), (ub, vb) in zip(uv, nxt, strict=True):
            # Crossing test for the horizontal ray to +u.
            crosses = (va > py) != (vb > py)
            with np.errstate(divide="ignore", invalid="ignore"):
                u_at = ua + (py - va) * (ub - ua) / (vb - va)
            inside ^= crosses & (px < u_at)
            du, dv = ub - ua, vb - va
            length2 = du * du + dv * dv
            t = np.clip(((px - ua) * du + (py - va) * dv) / length2, 0.0, 1.0)
            dist2 = np.minimum(dist2, (px - ua - t * du) ** 2 + (py - va - t * dv) ** 2)
        signed = np.where(inside, 1.0, -1.0) * np.sqrt(dist2)
        self._blend(rs, cs, signed + 0.5, color, alpha)

    def to_uint8(self) -> Image:
        return np.clip(np.rint(self.img), 0, 255).astype(np.uint8)


def _rot(v: tuple[float, float], angle: float) -> tuple[float, float]:
    s, c = math.sin(angle), math.cos(angle)
    return c * v[0] - s * v[1], s * v[0] + c * v[1]


def _pair(value: Any) -> tuple[float, float]:
    x, y = value
    return float(x), float(y)


def render_scene(
    scene: SceneLike,
    bounds: tuple[float, float] | None = None,
    size: int = 400,
) -> Image:
    """Draws one scene (``Episode.scene()``, a ``compush._core.Scene``) as a ``(size, size, 3)``
    uint8 array.

    Args:
        scene: the scene: ``centroid`` (world [m]), ``yaw`` [rad], ``outline`` (payload frame
            [m]) or, for a disk, ``radius``, ``com_true``, ``attachment_point``,
            ``attachment_normal`` (payload frame), ``heading`` [rad from the inward normal],
            ``lines`` (``point``, ``direction``, ``converged``), ``com_estimate`` (the core's
            estimate once the episode has ended, else None), ``measured_valid``, ``diameter``.
        bounds: the agent's current heading bounds [rad from the inward normal], drawn as two
            grey rays from the attachment point; None draws none.
        size: width and height of the image [px].

    Returns:
        The frame (:data:`LEGEND` says what each colour shows). Drawn in this order, later on
        top: floor and grid, payload, lines of action, bounds, heading arrow, pusher,
        attachment point, true CoM, the estimate, the occlusion indicator (while
        ``measured_valid`` is false).
    """
    if size < 16:
        raise ValueError(f"size must be at least 16 pixels, got {size}")
    diameter = float(scene.diameter)
    cx, cy = _pair(scene.centroid)
    yaw = float(scene.yaw)
    scale = size / (VIEW_DIAMETERS * diameter)
    canvas = _Canvas(size, (cx, cy), scale)
    px_per_m = scale

    def world(p: tuple[float, float]) -> tuple[float, float]:
        rx, ry = _rot(p, yaw)
        return cx + rx, cy + ry

    # Floor grid, fixed in the world, so that the payload's motion shows against it.
    half = VIEW_DIAMETERS * diameter / 2.0
    grid_w = max(1.0, size / 400.0)
    k0, k1 = math.floor((cx - half) / GRID_SPACING), math.ceil((cx + half) / GRID_SPACING)
    for k in range(k0, k1 + 1):
        x = k * GRID_SPACING
        canvas.segment((x, cy - half), (x, cy + half), grid_w, COLORS["grid"])
    k0, k1 = math.floor((cy - half) / GRID_SPACING), math.ceil((cy + half) / GRID_SPACING)
    for k in range(k0, k1 + 1):
        y = k * GRID_SPACING
        canvas.segment((cx - half, y), (cx + half, y), grid_w, COLORS["grid"])

    # The payload at its pose.
    edge_w = max(1.5, size / 200.0)
    if scene.radius is not None:
        r_px = float(scene.radius) * px_per_m
        canvas.disk(cx, cy, r_px, COLORS["payload_edge"])
        canvas.disk(cx, cy, r_px - edge_w, COLORS["payload"])
    else:
        outline = [world(_pair(p)) for p in scene.outline]
        canvas.polygon(outline, COLORS["payload"])
        for a, b in zip(outline, outline[1:] + outline[:1], strict=True):
            canvas.segment(a, b, edge_w, COLORS["payload_edge"])

    # Lines of action found so far, long enough to cross the whole view.
    line_w = max(2.0, size / 200.0)
    reach = 2.0 * VIEW_DIAMETERS * diameter
    for line in scene.lines:
        p = world(_pair(line.point))
        d = _rot(_pair(line.direction), yaw)
        n = math.hypot(*d) or 1.0
        d = (d[0] / n, d[1] / n)
        color = COLORS["line"] if line.converged else COLORS["line_unconverged"]
        canvas.segment(
            (p[0] - reach * d[0], p[1] - reach * d[1]),
            (p[0] + reach * d[0], p[1] + reach * d[1]),
            line_w,
            color,
        )

    attach = _pair(scene.attachment_point)
    normal = _pair(scene.attachment_normal)
    attach_w = world(attach)

    def direction(heading: float) -> tuple[float, float]:
        return _rot(_rot(normal, heading), yaw)

    # The agent's bounds, as rays into the payload.
    if bounds is not None:
        for bound in bounds:
            d = direction(float(bound))
            tip = (attach_w[0] + 0.9 * diameter * d[0], attach_w[1] + 0.9 * diameter * d[1])
            canvas.segment(attach_w, tip, line_w, COLORS["bounds"])

    # Heading arrow: shaft and head along the push direction.
    heading = float(scene.heading)
    d = direction(heading)
    arrow = 0.45 * diameter
    tip = (attach_w[0] + arrow * d[0], attach_w[1] + arrow * d[1])
    canvas.segment(attach_w, tip, max(2.0, size / 150.0), COLORS["heading"])
    head = 0.08 * diameter
    side = (-d[1], d[0])
    canvas.polygon(
        [
            (tip[0] + head * d[0], tip[1] + head * d[1]),
            (tip[0] + 0.6 * head * side[0], tip[1] + 0.6 * head * side[1]),
            (tip[0] - 0.6 * head * side[0], tip[1] - 0.6 * head * side[1]),
        ],
        COLORS["heading"],
    )

    # The pusher: a small disk just outside the edge, behind the attachment point.
    pusher_r = 0.07 * diameter
    centre = (attach_w[0] - 1.15 * pusher_r * d[0], attach_w[1] - 1.15 * pusher_r * d[1])
    canvas.disk(centre[0], centre[1], pusher_r * px_per_m, COLORS["pusher"])
    marker = max(3.0, size / 100.0)
    canvas.disk(attach_w[0], attach_w[1], 0.8 * marker, COLORS["attachment"])

    # True CoM: a ringed dot.
    com = world(_pair(scene.com_true))
    canvas.disk(com[0], com[1], marker + 1.5, COLORS["white"])
    canvas.disk(com[0], com[1], marker, COLORS["com_true"])

    # The core's estimate, once the episode has ended with one.
    estimate = None if scene.com_estimate is None else _pair(scene.com_estimate)
    if estimate is not None:
        e = world(estimate)
        canvas.segment(
            (e[0] - 1.4 * marker / px_per_m, e[1]),
            (e[0] + 1.4 * marker / px_per_m, e[1]),
            max(2.0, marker / 2.0),
            COLORS["estimate"],
        )
        canvas.segment(
            (e[0], e[1] - 1.4 * marker / px_per_m),
            (e[0], e[1] + 1.4 * marker / px_per_m),
            max(2.0, marker / 2.0),
            COLORS["estimate"],
        )

    # Occlusion indicator: a red square with a white cross, top right.
    if not scene.measured_valid:
        s = max(8, size // 20)
        r0, c1 = s // 2, size - s // 2
        img = canvas.img
        img[r0 : r0 + s, c1 - s : c1] = COLORS["occluded"]
        for i in range(2, s - 2):
            img[r0 + i, c1 - s + i] = COLORS["white"]
            img[r0 + i, c1 - 1 - i] = COLORS["white"]

    return canvas.to_uint8()


class HumanWindow:
    """A pygame window that shows RGB frames at a fixed rate (``render_mode="human"``).

    Raises:
        gymnasium.error.DependencyNotInstalled: pygame is not installed.
        RuntimeError: there is no display to open a window on.
    """

    def __init__(self, size: int = 400, fps: float = 50.0, title: str = "ComPush") -> None:
        if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise RuntimeError(
                "render_mode='human' needs a display, but neither DISPLAY nor WAYLAND_DISPLAY "
                "is set; use render_mode='rgb_array' (e.g. with gymnasium.wrappers.RecordVideo)"
            )
        try:
            import pygame
        except ImportError as e:
            from gymnasium.error import DependencyNotInstalled

            raise DependencyNotInstalled("render_mode='human' needs pygame: pip install compush[render]") from e
        self._pygame: Any = pygame
        pygame.display.init()  # the display only: pygame.init() would open audio too
        self._screen: Any = pygame.display.set_mode((size, size))
        pygame.display.set_caption(title)
        self._clock: Any = pygame.time.Clock()
        self.size = size
        self.fps = fps
        self.closed = False

    def show(self, frame: Image) -> None:
        """Shows `frame` ((H, W, 3) uint8) and waits to keep `fps`."""
        if self.closed:
            raise RuntimeError("the window was closed")
        pg = self._pygame
        pg.event.pump()
        surface = pg.surfarray.make_surface(np.ascontiguousarray(frame.transpose(1, 0, 2)))
        if surface.get_size() != self._screen.get_size():
            surface = pg.transform.smoothscale(surface, self._screen.get_size())
        self._screen.blit(surface, (0, 0))
        pg.display.flip()
        self._clock.tick(self.fps)

    def close(self) -> None:
        """Closes the window; further calls do nothing."""
        if not self.closed:
            self._pygame.display.quit()
            self.closed = True
