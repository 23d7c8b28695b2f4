"""Pictures of the simulator: a trajectory plot (PNG, matplotlib), and the minimap and
whole-map frames (BGR arrays, OpenCV) a video or an overlay shows.

:class:`~wigwag.robots.sim.SimRobot`'s ``render_trajectory_png``, ``minimap`` and
``map_image`` call these and import this module only then, so that simulating never loads
matplotlib.
"""

from __future__ import annotations

import math
import os
import unicodedata
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np
import numpy.typing as npt
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.ticker import MaxNLocator

from wigwag.robots.grid import FREE, OCCUPIED, UNKNOWN

if TYPE_CHECKING:
    from wigwag.robots.sim import SimRobot
    from wigwag.robots.world import World

__all__ = ["map_image", "minimap", "render_trajectory_png"]

#: How many seconds of trail the minimap shows.
_TRAIL_S = 10.0


def render_trajectory_png(
    robot: SimRobot,
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
    events: Sequence[tuple[float, str]] | None = None,
    status_text: str | None = None,
) -> Path:
    """Draw :meth:`SimRobot.render_trajectory_png` with matplotlib."""
    states = robot.trail.states() or [robot.state]
    ts = np.array([s.t for s in states])
    xs = np.array([s.x for s in states])
    ys = np.array([s.y for s in states])
    yaws = np.array([s.yaw for s in states])
    world = robot.world
    if world is None:
        # A view of at least 2 m keeps whole-metre grid lines visible for short drives.
        half = max(float(np.ptp(xs)), float(np.ptp(ys)), 2.0) / 2 * 1.15
        cx, cy = (xs.min() + xs.max()) / 2, (ys.min() + ys.max()) / 2
        limits = (cx - half, cx + half, cy - half, cy + half)
    else:
        limits = world.extent
        half = max(limits[1] - limits[0], limits[3] - limits[2]) / 2

    width_m, height_m = limits[1] - limits[0], limits[3] - limits[2]
    tall = 7.0 if world is None else max(3.5, min(10.0, 7 * height_m / width_m + 0.8))
    fig = Figure(figsize=(7, tall), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    if world is not None:
        _draw_world(ax, robot, world)
    ax.plot(xs, ys, color="tab:blue", lw=2, label="path")
    # Every second, or sparser on long drives so the arrows never hide the path.
    every = max(1, math.ceil((ts[-1] - ts[0]) / 25))
    marks = np.unique(np.searchsorted(ts, np.arange(ts[0], ts[-1] + 1e-9, every)).clip(0, len(ts) - 1))
    arrow = 0.07 * half if world is None else 0.03 * half
    ax.quiver(
        xs[marks], ys[marks], np.cos(yaws[marks]) * arrow, np.sin(yaws[marks]) * arrow,
        angles="xy", scale_units="xy", scale=1.0, color="0.2", width=0.005, zorder=3,
        label=f"heading, every {every} s",
    )  # fmt: skip
    ax.plot(xs[0], ys[0], "o", color="tab:green", ms=10, label=f"start ({ts[0]:.1f} s)")
    ax.plot(xs[-1], ys[-1], "s", color="tab:red", ms=10, label=f"end ({ts[-1]:.1f} s)")
    for i, (event_t, label) in enumerate(events or ()):
        ex, ey = float(np.interp(event_t, ts, xs)), float(np.interp(event_t, ts, ys))
        ax.plot(ex, ey, "D", color="tab:orange", ms=6)
        # Staggered offsets keep labels of nearby events from overlapping.
        ax.annotate(
            f"{label} ({event_t:.1f} s)", (ex, ey), xytext=(10, 10 + 14 * (i % 3)),
            textcoords="offset points", fontsize=8,
            arrowprops={"arrowstyle": "-", "color": "tab:orange", "lw": 0.8},
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "tab:orange", "alpha": 0.9},
        )  # fmt: skip
    ax.set_xlim(limits[0], limits[1])
    ax.set_ylim(limits[2], limits[3])
    ax.set_aspect("equal")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(steps=[1, 2, 5, 10], integer=True))
    ax.minorticks_on()
    ax.grid(True, which="major", alpha=0.5)
    ax.grid(True, which="minor", alpha=0.15)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    heading = title or f"{robot.name}: {robot.distance_travelled():.2f} m in {ts[-1] - ts[0]:.1f} s"
    status = status_text if status_text is not None else robot.status_text
    ax.set_title(heading if not status else f"{heading}\n{status}", fontsize=10)
    ax.legend(loc="best", fontsize=7, framealpha=0.85)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out)
    return out


def _draw_world(ax: Any, robot: SimRobot, world: World) -> None:
    pose = robot.state
    x0, x1, y0, y1 = world.extent
    ax.imshow(_map_rgb(world), extent=(x0, x1, y0, y1), origin="lower", interpolation="nearest", zorder=0)
    shown = robot.planned_path()
    if shown:
        px, py = zip(*shown, strict=True)
        ax.plot(px, py, "--", color="tab:green", lw=1.5, label="planned path", zorder=2)
    for w in world.waypoints.values():
        ax.annotate(w.name, (w.x, w.y), xytext=(-7, 5), textcoords="offset points", ha="right",
                    fontsize=9, fontweight="bold", color="tab:purple", zorder=6)  # fmt: skip
    parcels = [p for p in world.parcels.values() if not p.carried]
    if parcels:
        ax.scatter([p.x for p in parcels], [p.y for p in parcels], marker="s", s=90, color="tab:brown",
                   edgecolors="black", zorder=4, label="parcels")  # fmt: skip
        for p in parcels:
            ax.annotate(f"parcel {p.name}", (p.x, p.y), xytext=(7, -12), textcoords="offset points",
                        fontsize=7, color="tab:brown", zorder=5)  # fmt: skip
    ax.add_patch(Circle((pose.x, pose.y), world.robot_radius, color="tab:orange", alpha=0.6, zorder=5))
    carried = world.carried
    if carried is not None:
        ax.plot(pose.x, pose.y, "s", color="tab:brown", ms=7, mec="black", zorder=6)
        ax.annotate(f"carrying {carried}", (pose.x, pose.y), xytext=(8, 8), textcoords="offset points",
                    fontsize=8, color="tab:brown", zorder=6)  # fmt: skip


def minimap(
    robot: SimRobot, size_px: int = 200, *, span_m: float = 5.0, status_text: str | None = None
) -> npt.NDArray[np.uint8]:
    """Draw :meth:`SimRobot.minimap` with OpenCV."""
    pose = robot.state
    if size_px < 32:
        raise ValueError(f"size_px must be at least 32, got {size_px}")
    img = np.full((size_px, size_px, 3), 32, np.uint8)
    scale = size_px / span_m
    shift = 4  # cv2 sub-pixel drawing: coordinates carry 4 fractional bits
    world = robot.world
    if world is not None:
        centres = (np.arange(size_px) + 0.5 - size_px / 2) / scale
        gx, gy = np.meshgrid(pose.x + centres, pose.y - centres)
        img[:] = _map_bgr(world, gx, gy)

    def pixel(x: float, y: float) -> tuple[int, int]:
        u = size_px / 2 + (x - pose.x) * scale
        v = size_px / 2 - (y - pose.y) * scale
        return round(u * (1 << shift)), round(v * (1 << shift))

    def line(a: tuple[float, float], b: tuple[float, float], colour: tuple[int, int, int]) -> None:
        cv2.line(img, pixel(*a), pixel(*b), colour, 1, cv2.LINE_AA, shift)

    half = span_m / 2
    for k in range(math.floor(pose.x - half), math.ceil(pose.x + half) + 1):
        line((k, pose.y - half), (k, pose.y + half), (110, 110, 110) if k == 0 else (64, 64, 64))
    for k in range(math.floor(pose.y - half), math.ceil(pose.y + half) + 1):
        line((pose.x - half, k), (pose.x + half, k), (110, 110, 110) if k == 0 else (64, 64, 64))

    font_scale = size_px / 600
    if world is not None:
        shown = robot.planned_path()
        if shown:
            cv2.polylines(img, [np.array([pixel(*p) for p in shown], np.int32)], False, (80, 220, 80), 1,
                          cv2.LINE_AA, shift)  # fmt: skip
        for w in world.waypoints.values():
            u, v = (c >> shift for c in pixel(w.x, w.y))
            if 0 <= u < size_px and 0 <= v < size_px:
                _text(img, w.name, (u - 4, v + 4), font_scale * 1.2, (255, 120, 220))
        for p in world.parcels.values():
            if not p.carried:
                _parcel(img, pixel(p.x, p.y), max(3, size_px // 40), shift)

    now = pose.t
    trail = [pixel(p.x, p.y) for p in robot.trail.since(now - _TRAIL_S)]
    start = robot.trail.first
    if trail and start is not None:  # its last state is the current pose: the trail ends at the robot
        cv2.polylines(img, [np.array(trail, np.int32)], False, (255, 191, 0), 2, cv2.LINE_AA, shift)
        cv2.circle(img, pixel(start.x, start.y), 4 << shift, (80, 200, 80), -1, cv2.LINE_AA, shift)

    body = max(6.0, size_px / 16) / scale  # robot drawn at a fixed pixel size, in metres
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    corners = [(body, 0.0), (-0.6 * body, 0.55 * body), (-0.6 * body, -0.55 * body)]
    points = [pixel(pose.x + c * a - s * b, pose.y + s * a + c * b) for a, b in corners]
    triangle = np.array(points, np.int32)
    cv2.fillPoly(img, [triangle], (0, 165, 255), cv2.LINE_AA, shift)
    cv2.polylines(img, [triangle], True, (255, 255, 255), 1, cv2.LINE_AA, shift)
    if world is not None and world.carried is not None:
        _parcel(img, pixel(pose.x - c * 0.3 * body, pose.y - s * 0.3 * body), max(2, size_px // 60), shift)

    text = f"{pose.linear:+.2f} m/s {pose.angular:+.2f} rad/s"
    _text(img, text, (4, round(size_px * 0.07)), font_scale, (230, 230, 230))
    status = status_text if status_text is not None else robot.status_text
    if status:
        _text(img, status, (4, round(size_px * 0.14)), font_scale, (80, 220, 255))
    bar_y = size_px - 8
    cv2.line(img, (8, bar_y), (8 + round(scale), bar_y), (230, 230, 230), 2)
    _text(img, "1 m", (12 + round(scale), bar_y + 4), font_scale, (230, 230, 230))
    cv2.rectangle(img, (0, 0), (size_px - 1, size_px - 1), (150, 150, 150), 1)
    return img


def map_image(
    robot: SimRobot, width_px: int = 640, *, status_text: str | None = None
) -> npt.NDArray[np.uint8]:
    """Draw :meth:`SimRobot.map_image` with OpenCV."""
    pose = robot.state
    world = robot.world
    if world is None:
        raise ValueError("map_image needs a world; use minimap() on an empty plane")
    x0, x1, y0, y1 = world.extent
    scale = width_px / (x1 - x0)
    banner = 22
    height_px = max(32, round((y1 - y0) * scale))
    xs = x0 + (np.arange(width_px) + 0.5) / scale
    ys = y1 - (np.arange(height_px) + 0.5) / scale
    gx, gy = np.meshgrid(xs, ys)
    img = np.zeros((height_px + banner, width_px, 3), np.uint8)
    img[banner:] = _map_bgr(world, gx, gy)
    shift = 4

    def pixel(x: float, y: float) -> tuple[int, int]:
        return round((x - x0) * scale * (1 << shift)), round(((y1 - y) * scale + banner) * (1 << shift))

    shown = robot.planned_path()
    if shown:
        cv2.polylines(img, [np.array([pixel(*p) for p in shown], np.int32)], False, (80, 220, 80), 2,
                      cv2.LINE_AA, shift)  # fmt: skip
    trail = [pixel(p.x, p.y) for p in robot.trail.states()]
    if len(trail) > 1:
        cv2.polylines(img, [np.array(trail, np.int32)], False, (255, 191, 0), 1, cv2.LINE_AA, shift)
    font = max(0.35, width_px / 1600)
    for w in world.waypoints.values():
        u, v = (c >> shift for c in pixel(w.x, w.y))
        _text(img, w.name, (u - 5, v + 5), font * 1.3, (200, 60, 170))
    size = max(3, round(0.12 * scale))
    for p in world.parcels.values():
        if not p.carried:
            _parcel(img, pixel(p.x, p.y), size, shift)
    radius = max(3.0, world.robot_radius * scale)
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    cv2.circle(
        img, pixel(pose.x, pose.y), round(radius * (1 << shift)), (0, 165, 255), -1, cv2.LINE_AA, shift
    )
    tip = (pose.x + c * radius / scale, pose.y + s * radius / scale)
    cv2.line(img, pixel(pose.x, pose.y), pixel(*tip), (255, 255, 255), 2, cv2.LINE_AA, shift)
    if world.carried is not None:
        _parcel(img, pixel(pose.x, pose.y), max(2, size - 1), shift)
    status = status_text if status_text is not None else robot.status_text
    line = f"t={pose.t:6.1f} s"
    task = robot.navigation
    if task is not None:
        line += f"  -> {task.target}  {task.feedback['distance_remaining']:.1f} m"
    if world.carried is not None:
        line += f"  carrying {world.carried}"
    if status:
        line += f"  |  {status}"
    _text(img, line, (6, 16), font, (230, 230, 230))
    return img


# Map colours: RGB floats for matplotlib, BGR bytes for the cv2 images.
_RGB = {"free": (1.0, 1.0, 1.0), "wall": (0.15, 0.15, 0.15), "unknown": (0.78, 0.78, 0.78),
        "hidden wall": (0.6, 0.6, 0.6), "unmapped": (0.45, 0.45, 0.45)}  # fmt: skip
_BGR = {"free": (40, 40, 40), "wall": (190, 190, 190), "unknown": (78, 78, 78),
        "hidden wall": (105, 105, 105), "unmapped": (60, 60, 60)}  # fmt: skip


def _classes(known: np.ndarray, truth: np.ndarray) -> dict[str, np.ndarray]:
    return {
        "free": known == FREE,
        "wall": (known == OCCUPIED) & (truth != UNKNOWN),
        "unmapped": truth == UNKNOWN,
        "unknown": (known == UNKNOWN) & (truth == FREE),
        "hidden wall": (known == UNKNOWN) & (truth == OCCUPIED),
    }


def _map_rgb(world: World) -> np.ndarray:
    rgb = np.ones((*world.grid.shape, 3))
    for name, mask in _classes(world.known.data, world.grid.data).items():
        rgb[mask] = _RGB[name]
    return rgb


def _map_bgr(world: World, gx: np.ndarray, gy: np.ndarray) -> npt.NDArray[np.uint8]:
    """The map colour at each of the points (gx, gy); off the map is unmapped."""
    res = world.grid.resolution
    rr = np.floor((gy - world.grid.origin[1]) / res).astype(np.int64)
    cc = np.floor((gx - world.grid.origin[0]) / res).astype(np.int64)
    rows, cols = world.grid.shape
    inside = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
    known = np.full(gx.shape, UNKNOWN, np.int8)
    truth = np.full(gx.shape, UNKNOWN, np.int8)
    known[inside] = world.known.data[rr[inside], cc[inside]]
    truth[inside] = world.grid.data[rr[inside], cc[inside]]
    img = np.zeros((*gx.shape, 3), np.uint8)
    for name, mask in _classes(known, truth).items():
        img[mask] = _BGR[name]
    return img


def _parcel(img: npt.NDArray[np.uint8], centre: tuple[int, int], half_px: int, shift: int) -> None:
    u, v = centre[0] >> shift, centre[1] >> shift
    cv2.rectangle(img, (u - half_px, v - half_px), (u + half_px, v + half_px), (40, 90, 160), -1)
    cv2.rectangle(img, (u - half_px, v - half_px), (u + half_px, v + half_px), (0, 0, 0), 1)


def _text(img: npt.NDArray[np.uint8], text: str, origin: tuple[int, int], scale: float,
          colour: tuple[int, int, int]) -> None:  # fmt: skip
    cv2.putText(img, _ascii(text), origin, cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv2.LINE_AA)


def _ascii(text: str) -> str:
    """cv2's fonts draw ASCII only: dashes become '-', accents drop, the rest '?'."""
    text = text.replace("\u2014", "-").replace("\u2013", "-").replace("\u2192", "->")
    text = "".join(c for c in unicodedata.normalize("NFKD", text) if not unicodedata.combining(c))
    return text.encode("ascii", "replace").decode("ascii")
