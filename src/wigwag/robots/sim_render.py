"""Pictures of the simulator: a trajectory plot (PNG, matplotlib), and the minimap and
whole-map frames (BGR arrays, OpenCV) a video or an overlay shows.

:class:`~wigwag.robots.sim.SimRobot`'s ``render_trajectory_png``, ``minimap`` and
``map_image`` call these and import this module only then, so that simulating never loads
matplotlib. :func:`write_frames` makes an animation (GIF or MP4) of such frames.
"""

from __future__ import annotations

import itertools
import math
import os
import unicodedata
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np
import numpy.typing as npt
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.text import Text
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import Bbox

from wigwag.robots.grid import FREE, OCCUPIED, UNKNOWN

if TYPE_CHECKING:
    from wigwag.robots.base import RobotState
    from wigwag.robots.sim import SimRobot
    from wigwag.robots.world import World

__all__ = [
    "EVENT_LABEL",
    "label_box",
    "map_image",
    "minimap",
    "render_trajectory_png",
    "trajectory_figure",
    "write_frames",
]

#: How many seconds of trail the minimap shows.
_TRAIL_S = 10.0


#: The gid of the event labels on a trajectory figure (what tests look them up by).
EVENT_LABEL = "event-label"
#: Events whose points lie closer than this on the figure (pixels) share one label.
_NEAR_PX = 14.0
#: Pixels kept free around each label.
_LABEL_PAD_PX = 3.0


def render_trajectory_png(
    robot: SimRobot,
    path: str | os.PathLike[str],
    *,
    title: str | None = None,
    events: Sequence[tuple[float, str]] | None = None,
    status_text: str | None = None,
) -> Path:
    """Draw :meth:`SimRobot.render_trajectory_png` with matplotlib."""
    fig = trajectory_figure(robot, title=title, events=events, status_text=status_text)
    out = Path(path)
    fig.savefig(out)
    return out


def trajectory_figure(
    robot: SimRobot,
    *,
    title: str | None = None,
    events: Sequence[tuple[float, str]] | None = None,
    status_text: str | None = None,
) -> Figure:
    """The figure :func:`render_trajectory_png` saves. Event labels (annotations with gid
    :data:`EVENT_LABEL`) do not overlap: events at nearly the same point share one label
    (a repeated gesture as ``left ×3``), and each label is put at the first of a ring of
    offsets around its point where it touches no label placed before and stays inside the
    axes (or, when none is free, where it overlaps least)."""
    states = robot.trail.states() or [robot.state]
    ts = np.array([s.t for s in states])
    xs = np.array([s.x for s in states])
    ys = np.array([s.y for s in states])
    yaws = np.array([s.yaw for s in states])
    world = robot.world
    limits, half = _view(xs, ys, world)
    width_m, height_m = limits[1] - limits[0], limits[3] - limits[2]
    tall = 7.0 if world is None else max(3.5, min(10.0, 7 * height_m / width_m + 0.8))
    fig = Figure(figsize=(7, tall), dpi=110)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    if world is not None:
        _draw_world(ax, robot, world)
    _draw_path(ax, ts, xs, ys, yaws, arrow=0.07 * half if world is None else 0.03 * half)
    points = [(t, float(np.interp(t, ts, xs)), float(np.interp(t, ts, ys)), name) for t, name in events or ()]
    for _, ex, ey, _ in points:
        ax.plot(ex, ey, "D", color="tab:orange", ms=6)
    _metre_axes(ax, limits)
    heading = title or f"{robot.name}: {robot.distance_travelled():.2f} m in {ts[-1] - ts[0]:.1f} s"
    status = status_text if status_text is not None else robot.status_text
    ax.set_title(heading if not status else f"{heading}\n{status}", fontsize=10)
    ax.legend(loc="best", fontsize=7, framealpha=0.85)
    fig.tight_layout()
    # Labels are placed on the final layout, in pixels: nothing may move the axes after this.
    _place_event_labels(fig, ax, points, np.column_stack([xs, ys]))
    return fig


def _view(
    xs: np.ndarray, ys: np.ndarray, world: World | None
) -> tuple[tuple[float, float, float, float], float]:
    """The plot's limits (x0, x1, y0, y1) and half its larger side: the world, or the path."""
    if world is None:
        # A view of at least 2 m keeps whole-metre grid lines visible for short drives.
        half = max(float(np.ptp(xs)), float(np.ptp(ys)), 2.0) / 2 * 1.15
        cx, cy = (xs.min() + xs.max()) / 2, (ys.min() + ys.max()) / 2
        return (cx - half, cx + half, cy - half, cy + half), half
    limits = world.extent
    return limits, max(limits[1] - limits[0], limits[3] - limits[2]) / 2


def _draw_path(
    ax: Any, ts: np.ndarray, xs: np.ndarray, ys: np.ndarray, yaws: np.ndarray, *, arrow: float
) -> None:
    """The path, heading arrows ``arrow`` metres long, its start and its end."""
    ax.plot(xs, ys, color="tab:blue", lw=2, label="path")
    # Every second, or sparser on long drives so the arrows never hide the path.
    every = max(1, math.ceil((ts[-1] - ts[0]) / 25))
    marks = np.unique(np.searchsorted(ts, np.arange(ts[0], ts[-1] + 1e-9, every)).clip(0, len(ts) - 1))
    ax.quiver(
        xs[marks], ys[marks], np.cos(yaws[marks]) * arrow, np.sin(yaws[marks]) * arrow,
        angles="xy", scale_units="xy", scale=1.0, color="0.2", width=0.005, zorder=3,
        label=f"heading, every {every} s",
    )  # fmt: skip
    ax.plot(xs[0], ys[0], "o", color="tab:green", ms=10, label=f"start ({ts[0]:.1f} s)")
    ax.plot(xs[-1], ys[-1], "s", color="tab:red", ms=10, label=f"end ({ts[-1]:.1f} s)")


def _metre_axes(ax: Any, limits: tuple[float, float, float, float]) -> None:
    """Equal axes over ``limits`` with a grid in whole metres."""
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


def _event_groups(ax: Any, points: Sequence[tuple[float, float, float, str]]) -> list[list[int]]:
    """Consecutive events whose points lie within :data:`_NEAR_PX` of their group's first."""
    pixels = ax.transData.transform([(x, y) for _, x, y, _ in points]) if points else np.empty((0, 2))
    groups: list[list[int]] = []
    for i in range(len(points)):
        if groups and float(np.hypot(*(pixels[i] - pixels[groups[-1][0]]))) < _NEAR_PX:
            groups[-1].append(i)
        else:
            groups.append([i])
    return groups


def _group_label(points: Sequence[tuple[float, float, float, str]], group: list[int]) -> str:
    """One line per run of the same gesture: ``stop (18.5 s)``, ``left ×3 (6.7–9.2 s)``."""
    lines: list[str] = []
    runs = [list(run) for _, run in itertools.groupby(group, key=lambda i: points[i][3])]
    for run in runs:
        first, last = points[run[0]], points[run[-1]]
        if len(run) == 1:
            lines.append(f"{first[3]} ({first[0]:.1f} s)")
        else:
            lines.append(f"{first[3]} \u00d7{len(run)} ({first[0]:.1f}\u2013{last[0]:.1f} s)")
    return "\n".join(lines)


def _place_event_labels(
    fig: Figure, ax: Any, points: Sequence[tuple[float, float, float, str]], path: np.ndarray
) -> None:
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    frame = ax.get_window_extent(renderer)
    placed: list[Bbox] = []
    # What a label should not hide: the event markers, and (less) the path.
    anchors = ax.transData.transform([(x, y) for _, x, y, _ in points]) if points else np.empty((0, 2))
    trail = ax.transData.transform(path[:: max(1, len(path) // 400)])
    # A ring of directions (up-right first, as labels read best there), farther out in turn.
    directions = [(math.cos(a), math.sin(a)) for a in np.deg2rad([45, 135, -45, -135, 90, -90, 0, 180])]
    offsets = [(r * dx, r * dy) for r in (12.0, 24.0, 38.0, 54.0, 72.0) for dx, dy in directions]
    for group in _event_groups(ax, points):
        _, ex, ey, _ = points[group[0]]
        label = ax.annotate(
            _group_label(points, group), (ex, ey), xytext=offsets[0], textcoords="offset points",
            fontsize=8, multialignment="left",
            arrowprops={"arrowstyle": "-", "color": "tab:orange", "lw": 0.8},
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "tab:orange", "alpha": 0.9}, zorder=5,
        )  # fmt: skip
        label.set_gid(EVENT_LABEL)
        best: tuple[float, tuple[float, float]] | None = None
        for dx, dy in offsets:
            _aim(label, dx, dy)
            box = label_box(label, renderer).padded(_LABEL_PAD_PX)
            cost = (
                sum(_overlap(box, other) for other in placed)
                + _outside(box, frame)
                + 200.0 * _covered(box, anchors)
                + 20.0 * _covered(box, trail)
            )
            if best is None or cost < best[0]:
                best = (cost, (dx, dy))
            if cost == 0.0:
                break
        assert best is not None
        _aim(label, *best[1])
        placed.append(label_box(label, renderer).padded(_LABEL_PAD_PX))


def _aim(label: Any, dx: float, dy: float) -> None:
    """Put a label ``dx``, ``dy`` points from its point, aligned to grow away from it."""
    label.xyann = (dx, dy)
    label.set_horizontalalignment("left" if dx > 1 else "right" if dx < -1 else "center")
    label.set_verticalalignment("bottom" if dy > 1 else "top" if dy < -1 else "center")


def label_box(label: Any, renderer: Any) -> Bbox:
    """The pixels an event label's text (with its box) covers; its connecting line is not counted."""
    label.update_positions(renderer)
    return Text.get_window_extent(label, renderer).padded(2.0)


def _covered(box: Bbox, pixels: np.ndarray) -> int:
    """How many of these pixel positions lie in ``box``."""
    if not len(pixels):
        return 0
    inside = (
        (pixels[:, 0] >= box.x0)
        & (pixels[:, 0] <= box.x1)
        & (pixels[:, 1] >= box.y0)
        & (pixels[:, 1] <= box.y1)
    )
    return int(inside.sum())


def _overlap(a: Bbox, b: Bbox) -> float:
    width = min(a.x1, b.x1) - max(a.x0, b.x0)
    height = min(a.y1, b.y1) - max(a.y0, b.y0)
    return max(width, 0.0) * max(height, 0.0)


def _outside(box: Bbox, frame: Bbox) -> float:
    inside = _overlap(box, frame)
    # Leaving the axes is worse than touching a neighbour: weigh it double.
    return 2.0 * (box.width * box.height - inside)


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
        _minimap_world(img, robot, world, pixel, shift, font_scale)

    now = pose.t
    trail = [pixel(p.x, p.y) for p in robot.trail.since(now - _TRAIL_S)]
    start = robot.trail.first
    if trail and start is not None:  # its last state is the current pose: the trail ends at the robot
        cv2.polylines(img, [np.array(trail, np.int32)], False, (255, 191, 0), 2, cv2.LINE_AA, shift)
        cv2.circle(img, pixel(start.x, start.y), 4 << shift, (80, 200, 80), -1, cv2.LINE_AA, shift)

    body = max(6.0, size_px / 16) / scale  # robot drawn at a fixed pixel size, in metres
    _minimap_robot(img, pose, body, pixel, shift, carrying=world is not None and world.carried is not None)
    status = status_text if status_text is not None else robot.status_text
    _minimap_captions(img, pose, status, scale, font_scale)
    return img


_Pixel = Callable[[float, float], tuple[int, int]]


def _minimap_world(
    img: npt.NDArray[np.uint8], robot: SimRobot, world: World, pixel: _Pixel, shift: int, font_scale: float
) -> None:
    """The planned path, the waypoints' letters and the parcels on the ground."""
    size_px = img.shape[0]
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


def _minimap_robot(
    img: npt.NDArray[np.uint8], pose: RobotState, body: float, pixel: _Pixel, shift: int, *, carrying: bool
) -> None:
    """The robot as a triangle ``body`` metres long along its heading, with the parcel it carries."""
    size_px = img.shape[0]
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    corners = [(body, 0.0), (-0.6 * body, 0.55 * body), (-0.6 * body, -0.55 * body)]
    points = [pixel(pose.x + c * a - s * b, pose.y + s * a + c * b) for a, b in corners]
    triangle = np.array(points, np.int32)
    cv2.fillPoly(img, [triangle], (0, 165, 255), cv2.LINE_AA, shift)
    cv2.polylines(img, [triangle], True, (255, 255, 255), 1, cv2.LINE_AA, shift)
    if carrying:
        _parcel(img, pixel(pose.x - c * 0.3 * body, pose.y - s * 0.3 * body), max(2, size_px // 60), shift)


def _minimap_captions(
    img: npt.NDArray[np.uint8], pose: RobotState, status: str | None, scale: float, font_scale: float
) -> None:
    """The velocities, the status line, a one-metre bar and the frame."""
    size_px = img.shape[0]
    text = f"{pose.linear:+.2f} m/s {pose.angular:+.2f} rad/s"
    _text(img, text, (4, round(size_px * 0.07)), font_scale, (230, 230, 230))
    if status:
        _text(img, status, (4, round(size_px * 0.14)), font_scale, (80, 220, 255))
    bar_y = size_px - 8
    cv2.line(img, (8, bar_y), (8 + round(scale), bar_y), (230, 230, 230), 2)
    _text(img, "1 m", (12 + round(scale), bar_y + 4), font_scale, (230, 230, 230))
    cv2.rectangle(img, (0, 0), (size_px - 1, size_px - 1), (150, 150, 150), 1)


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


def write_frames(
    frames: Iterable[npt.NDArray[np.uint8]], path: str | os.PathLike[str], *, fps: float = 10.0
) -> Path:
    """Write BGR frames (e.g. from :meth:`SimRobot.map_image`) as an animated GIF (``.gif``)
    or an H.264 MP4 video (any other suffix, :class:`wigwag.video.VideoSink`). Frames of
    other sizes are resized to the first one; missing folders are created. Returns the path;
    raises :class:`~wigwag.errors.WigwagError` when it cannot be written."""
    # OpenCV, PyAV and imageio load only when frames are written, not with the simulator.
    import cv2
    import imageio.v3 as iio

    from wigwag.output_paths import prepare_output
    from wigwag.video import VideoSink

    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps}")
    images = [np.asarray(f, dtype=np.uint8) for f in frames]
    if not images:
        raise ValueError("no frames to write")
    out = Path(path)
    if out.suffix.lower() != ".gif":
        with VideoSink(out, fps=fps) as video:
            for frame in images:
                video.write(frame)
        return out
    prepare_output(out, what="animation")
    size = (images[0].shape[1], images[0].shape[0])
    images = [
        f if (f.shape[1], f.shape[0]) == size else np.asarray(cv2.resize(f, size), np.uint8) for f in images
    ]
    iio.imwrite(out, np.stack([f[:, :, ::-1] for f in images]), duration=1000.0 / fps, loop=0)
    return out
