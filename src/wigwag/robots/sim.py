"""The built-in simulator: a 2D unicycle with velocity and acceleration limits."""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from wigwag.robots.base import RobotState, register_robot
from wigwag.types import Command, Stop, Task, Velocity

__all__ = ["SimRobot"]

logger = logging.getLogger(__name__)

#: Longest integration step in seconds; short enough that ramps and arcs stay accurate.
_SUBSTEP = 0.01
#: How many seconds of trail the minimap shows.
_TRAIL_S = 10.0


@register_robot("sim")
class SimRobot:
    """A differential-drive base on an empty plane: x, y in metres, yaw in radians
    (0 = +x, counter-clockwise positive, wrapped to [-pi, pi]).

    ``execute(Velocity)`` sets a target clamped to ``max_linear`` / ``max_angular``; actual
    velocities ramp toward it at ``max_linear_accel`` / ``max_angular_accel``. ``Stop``, a
    non-finite Velocity, and ``command_timeout`` seconds without a Velocity (as on a real
    base) all set the target to zero and brake at ``stop_decel`` / ``stop_angular_decel``.
    Other command types are not supported yet: they are logged and ignored.
    """

    def __init__(
        self,
        *,
        max_linear: float = 0.5,
        max_angular: float = 1.5,
        max_linear_accel: float = 1.0,
        max_angular_accel: float = 3.0,
        stop_decel: float = 2.0,
        stop_angular_decel: float = 6.0,
        command_timeout: float = 1.0,
        x: float = 0.0,
        y: float = 0.0,
        yaw: float = 0.0,
    ) -> None:
        limits = {
            "max_linear": max_linear,
            "max_angular": max_angular,
            "max_linear_accel": max_linear_accel,
            "max_angular_accel": max_angular_accel,
            "stop_decel": stop_decel,
            "stop_angular_decel": stop_angular_decel,
            "command_timeout": command_timeout,
        }
        for key, value in limits.items():
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{key} must be a positive finite number, got {value!r}")
        for key, value in {"x": x, "y": y, "yaw": yaw}.items():
            if not math.isfinite(value):
                raise ValueError(f"{key} must be finite, got {value!r}")
        self.name = "sim"
        self.max_linear = max_linear
        self.max_angular = max_angular
        self.max_linear_accel = max_linear_accel
        self.max_angular_accel = max_angular_accel
        self.stop_decel = stop_decel
        self.stop_angular_decel = stop_angular_decel
        self.command_timeout = command_timeout
        self._x, self._y, self._yaw = x, y, math.remainder(yaw, math.tau)
        self._linear = self._angular = 0.0
        self._target_linear = self._target_angular = 0.0
        # True while the zero target comes from a stop (brake hard), not from a Velocity.
        self._braking = True
        self._t: float | None = None  # the clock starts at the first time we are given
        self._last_velocity_t = -math.inf
        self._distance = 0.0
        self._closed = False
        self._trajectory: list[RobotState] = []

    @property
    def state(self) -> RobotState:
        """The current state; ``t`` is 0.0 until the first update or command."""
        return RobotState(
            t=0.0 if self._t is None else self._t,
            x=self._x,
            y=self._y,
            yaw=self._yaw,
            linear=self._linear,
            angular=self._angular,
        )

    @property
    def trajectory(self) -> list[RobotState]:
        """One state per distinct time the robot was advanced to, oldest first."""
        return list(self._trajectory)

    def distance_travelled(self) -> float:
        """Path length in metres since creation; reversing counts as distance too."""
        return self._distance

    def execute(self, command: Command, t: float) -> Task | None:
        """Advance to ``t``, then act on ``command``. Always returns None for now."""
        if not math.isfinite(t):
            logger.warning("sim: %r arrived with non-finite time %r; stopping instead", command, t)
            self._stop()
            return None
        self.update(t)
        if self._closed:
            logger.warning("sim: robot is closed; ignoring %r at t=%.3f", command, t)
            return None
        if isinstance(command, Velocity) and not (
            math.isfinite(command.linear) and math.isfinite(command.angular)
        ):
            logger.warning("sim: non-finite %r at t=%.3f; stopping instead", command, t)
            command = Stop()
        if isinstance(command, Velocity):
            self._target_linear = _limit(command.linear, self.max_linear)
            self._target_angular = _limit(command.angular, self.max_angular)
            self._braking = False
            self._last_velocity_t = self.state.t
        elif isinstance(command, Stop):
            self._stop()
        else:
            logger.warning("sim: %s is not supported yet; ignoring it", type(command).__name__)
        return None

    def update(self, t: float) -> None:
        """Integrate the motion up to ``t``; a ``t`` earlier than the clock is ignored."""
        if not math.isfinite(t):
            logger.warning("sim: ignoring update to non-finite time %r", t)
            return
        if self._t is None:
            self._t = t
        elif t < self._t:
            logger.warning("sim: time went backwards (%.3f -> %.3f); ignoring it", self._t, t)
            return
        else:
            self._integrate(self._t, t)
        if not self._trajectory or self._trajectory[-1].t != t:
            self._trajectory.append(self.state)

    def close(self, t: float) -> None:
        """Brake to rest and ignore motion commands from then on.

        The sim brakes physically, so afterwards ``state.t`` is the moment it came to rest,
        which is later than ``t`` when it was moving.
        """
        if self._closed:
            return
        self.update(t)
        self._stop()
        self._closed = True
        now = self.state.t
        braking_time = max(abs(self._linear) / self.stop_decel, abs(self._angular) / self.stop_angular_decel)
        if braking_time > 0:
            # One sub-step of slack absorbs rounding in the ramp; integration ends at rest.
            self.update(now + braking_time + _SUBSTEP)

    def _stop(self) -> None:
        self._target_linear = self._target_angular = 0.0
        self._braking = True

    def _integrate(self, start: float, t: float) -> None:
        steps = max(1, math.ceil((t - start) / _SUBSTEP))
        h = (t - start) / steps
        for i in range(steps):
            now = start + i * h
            if not self._braking and now - self._last_velocity_t >= self.command_timeout:
                logger.info("sim: no Velocity for %.2f s at t=%.3f; stopping", self.command_timeout, now)
                self._stop()
            if (self._linear, self._angular, self._target_linear, self._target_angular) == (0, 0, 0, 0):
                break  # at rest with nothing to do: skip ahead, however long the gap
            self._step(h)
        self._t = t

    def _step(self, h: float) -> None:
        linear_accel = self.stop_decel if self._braking else self.max_linear_accel
        angular_accel = self.stop_angular_decel if self._braking else self.max_angular_accel
        v0, w0 = self._linear, self._angular
        self._linear = v0 + _limit(self._target_linear - v0, linear_accel * h)
        self._angular = w0 + _limit(self._target_angular - w0, angular_accel * h)
        # Mean velocities over the step make the linear ramps exact; the midpoint heading
        # keeps arcs accurate.
        v = (v0 + self._linear) / 2
        w = (w0 + self._angular) / 2
        heading = self._yaw + w * h / 2
        self._x += v * h * math.cos(heading)
        self._y += v * h * math.sin(heading)
        self._yaw = math.remainder(self._yaw + w * h, math.tau)
        self._distance += abs(v) * h

    def render_trajectory_png(
        self,
        path: str | os.PathLike[str],
        *,
        title: str | None = None,
        events: Sequence[tuple[float, str]] | None = None,
    ) -> Path:
        """Write a top-down plot of the trajectory to ``path`` and return the path.

        Heading arrows mark every second (sparser on long drives); ``events`` are
        (t, label) pairs annotated where the robot was at that time.
        """
        states = self._trajectory or [self.state]
        ts = np.array([s.t for s in states])
        xs = np.array([s.x for s in states])
        ys = np.array([s.y for s in states])
        yaws = np.array([s.yaw for s in states])
        # A view of at least 2 m keeps whole-metre grid lines visible for short drives.
        half = max(float(np.ptp(xs)), float(np.ptp(ys)), 2.0) / 2 * 1.15
        cx, cy = (xs.min() + xs.max()) / 2, (ys.min() + ys.max()) / 2

        fig = Figure(figsize=(7, 7), dpi=110)
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        ax.plot(xs, ys, color="tab:blue", lw=2, label="path")
        # Every second, or sparser on long drives so the arrows never hide the path.
        every = max(1, math.ceil((ts[-1] - ts[0]) / 25))
        marks = np.unique(np.searchsorted(ts, np.arange(ts[0], ts[-1] + 1e-9, every)).clip(0, len(ts) - 1))
        arrow = 0.07 * half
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
        ax.set_xlim(cx - half, cx + half)
        ax.set_ylim(cy - half, cy + half)
        ax.set_aspect("equal")
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(MaxNLocator(steps=[1, 2, 5, 10], integer=True))
        ax.minorticks_on()
        ax.grid(True, which="major", alpha=0.5)
        ax.grid(True, which="minor", alpha=0.15)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(title or f"{self.name}: {self._distance:.2f} m in {ts[-1] - ts[0]:.1f} s")
        ax.legend(loc="best", fontsize=8)
        fig.tight_layout()
        out = Path(path)
        fig.savefig(out)
        return out

    def minimap(self, size_px: int = 200, *, span_m: float = 5.0) -> npt.NDArray[np.uint8]:
        """A north-up BGR uint8 image (size_px, size_px, 3) centred on the robot, showing
        ``span_m`` metres across: metre grid, the last 10 s of trail, start point, the robot
        as a triangle pointing along its heading, and its velocities."""
        if size_px < 32:
            raise ValueError(f"size_px must be at least 32, got {size_px}")
        img = np.full((size_px, size_px, 3), 32, np.uint8)
        scale = size_px / span_m
        shift = 4  # cv2 sub-pixel drawing: coordinates carry 4 fractional bits

        def pixel(x: float, y: float) -> tuple[int, int]:
            u = size_px / 2 + (x - self._x) * scale
            v = size_px / 2 - (y - self._y) * scale
            return round(u * (1 << shift)), round(v * (1 << shift))

        def line(a: tuple[float, float], b: tuple[float, float], colour: tuple[int, int, int]) -> None:
            cv2.line(img, pixel(*a), pixel(*b), colour, 1, cv2.LINE_AA, shift)

        half = span_m / 2
        for k in range(math.floor(self._x - half), math.ceil(self._x + half) + 1):
            line((k, self._y - half), (k, self._y + half), (110, 110, 110) if k == 0 else (64, 64, 64))
        for k in range(math.floor(self._y - half), math.ceil(self._y + half) + 1):
            line((self._x - half, k), (self._x + half, k), (110, 110, 110) if k == 0 else (64, 64, 64))

        now = self.state.t
        trail = [pixel(p.x, p.y) for p in self._trajectory if p.t >= now - _TRAIL_S]
        if self._trajectory:  # its last state is the current pose, so the trail ends at the robot
            cv2.polylines(img, [np.array(trail, np.int32)], False, (255, 191, 0), 2, cv2.LINE_AA, shift)
            start = self._trajectory[0]
            cv2.circle(img, pixel(start.x, start.y), 4 << shift, (80, 200, 80), -1, cv2.LINE_AA, shift)

        body = max(6.0, size_px / 16) / scale  # robot drawn at a fixed pixel size, in metres
        c, s = math.cos(self._yaw), math.sin(self._yaw)
        corners = [(body, 0.0), (-0.6 * body, 0.55 * body), (-0.6 * body, -0.55 * body)]
        points = [pixel(self._x + c * a - s * b, self._y + s * a + c * b) for a, b in corners]
        triangle = np.array(points, np.int32)
        cv2.fillPoly(img, [triangle], (0, 165, 255), cv2.LINE_AA, shift)
        cv2.polylines(img, [triangle], True, (255, 255, 255), 1, cv2.LINE_AA, shift)

        font_scale = size_px / 600
        text = f"{self._linear:+.2f} m/s {self._angular:+.2f} rad/s"
        cv2.putText(img, text, (4, round(size_px * 0.07)), cv2.FONT_HERSHEY_SIMPLEX, font_scale,
                    (230, 230, 230), 1, cv2.LINE_AA)  # fmt: skip
        bar_y = size_px - 8
        cv2.line(img, (8, bar_y), (8 + round(scale), bar_y), (230, 230, 230), 2)
        cv2.putText(img, "1 m", (12 + round(scale), bar_y + 4), cv2.FONT_HERSHEY_SIMPLEX, font_scale,
                    (230, 230, 230), 1, cv2.LINE_AA)  # fmt: skip
        cv2.rectangle(img, (0, 0), (size_px - 1, size_px - 1), (150, 150, 150), 1)
        return img


def _limit(value: float, bound: float) -> float:
    return min(max(value, -bound), bound)
