"""The simulator's world: a map, named waypoints, parcels, and what the robot has seen.

A world is a small YAML file. The map is either drawn in characters or read from an image
the way ROS's map_server reads one::

    description: two rooms joined by a door
    resolution: 0.5          # metres per character (or per pixel of an image)
    rows: |                  # the first row is the north (top) edge
      ##########
      #A...#..B#
      #....D...#
      ##########
    waypoints: {dock: [1.0, 1.0, 1.57]}   # x, y in metres and an optional yaw
    parcels: {box: A, crate: [3.2, 1.0]}  # at a waypoint or at x, y
    start: [1.25, 0.75, 0.0]              # x, y, yaw; or a waypoint name
    robot_radius: 0.2
    sensor_range: 3.5        # metres the simulated laser sees, for exploration
    known: true              # false: the robot starts knowing nothing of the map
    reach: 0.6               # metres within which the arm picks up a parcel

Characters: ``#`` wall, ``.`` free, ``?`` or a space unmapped (outside the building: solid,
drawn grey), a capital letter a free cell with a waypoint of that name at its centre.
Rows may be ragged: short rows are padded with ``?``. Instead of ``rows``, ``image:`` names
a PNG (relative to the YAML) read as ROS map_server does in trinary mode: a pixel's
occupancy is ``(255 - grey) / 255`` (``negate`` flips it); above ``occupied_thresh`` it is a
wall, below ``free_thresh`` free, between them unknown. ``origin`` is the (x, y[, yaw]) of
the map's lower-left corner, as in a ROS map YAML, which therefore loads unchanged.

Maps drawn coarser than 0.1 m are refined when loaded (a 0.5 m character becomes 5x5
cells): the robot's footprint and paths need cells smaller than the robot.

A world is held in memory cell by cell, so its size is bounded in cells, checked before
anything is allocated (an image's size is read from its header before it is decoded): at
most :data:`MAX_WORLD_CELLS` cells once refined, the robot's radius at most
:data:`MAX_RADIUS_CELLS` cells, the laser's range at most :data:`MAX_SENSOR_CELLS` cells
(when the map is discovered), and every coordinate within :data:`MAX_COORDINATE` metres.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from wigwag.config import LineMap, load_document, load_model, resolve_config
from wigwag.errors import ConfigError
from wigwag.robots.base import MAX_COORDINATE
from wigwag.robots.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from wigwag.robots.navigation import inflate, solid_cells
from wigwag.robots.world_file import (
    MAX_CELL,
    MAX_RADIUS_CELLS,
    MAX_SENSOR_CELLS,
    MAX_WORLD_CELLS,
    PlacementError,
    Problem,
    Waypoint,
    WorldFile,
    describe_problems,
    read_world_parts,
)

__all__ = [
    "MAX_CELL",
    "MAX_COORDINATE",
    "MAX_RADIUS_CELLS",
    "MAX_SENSOR_CELLS",
    "MAX_WORLD_CELLS",
    "Parcel",
    "Waypoint",
    "World",
    "WorldFile",
    "load_world",
]

logger = logging.getLogger(__name__)


@dataclass
class Parcel:
    """A parcel's position in metres; while ``carried`` it moves with the robot."""

    name: str
    x: float
    y: float
    carried: bool = False


class World:
    """Ground truth, planning grid, waypoints, parcels and the robot's knowledge of the map.

    - ``grid``: the true map (walls OCCUPIED, unmapped UNKNOWN; both are solid);
    - ``inflated``: OCCUPIED wherever the robot's centre cannot be without touching a wall;
    - ``known``: what the robot has seen, updated in place by :meth:`reveal` (all of the map
      when ``known`` is true; unmapped cells show as OCCUPIED there, as a laser sees them);
    - ``waypoints`` and ``parcels`` by name.

    Raises ValueError when a waypoint, parcel or the start lies in a wall (or, for the
    waypoints and start, too close to one for the robot to stand there).
    """

    def __init__(
        self,
        grid: OccupancyGrid,
        *,
        waypoints: Mapping[str, Waypoint] | Iterable[Waypoint] = (),
        parcels: Mapping[str, tuple[float, float]] | None = None,
        start: tuple[float, float, float] | None = None,
        robot_radius: float = 0.2,
        sensor_range: float = 3.5,
        known: bool = True,
        reach: float = 0.6,
        name: str = "world",
    ) -> None:
        for key, value in {
            "robot_radius": robot_radius,
            "sensor_range": sensor_range,
            "reach": reach,
        }.items():
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{key} must be a non-negative finite number, got {value!r}")
        self.name = name
        self.grid = grid
        self.robot_radius = robot_radius
        self.sensor_range = sensor_range
        self.reach = reach
        self.fully_known = known
        items = waypoints.values() if isinstance(waypoints, Mapping) else waypoints
        self.waypoints: dict[str, Waypoint] = {w.name: w for w in items}
        self._solid = solid_cells(grid)
        self._inflated = inflate(self._solid, robot_radius, grid.resolution)
        self.inflated = grid.with_data(np.where(self._inflated, OCCUPIED, FREE).astype(np.int8))
        start = start or (*grid.to_world(*_first_free(self._inflated)), 0.0)
        self.start = (float(start[0]), float(start[1]), float(start[2]))
        self.parcels: dict[str, Parcel] = {
            key: Parcel(key, float(x), float(y)) for key, (x, y) in (parcels or {}).items()
        }
        problems = self._placement_problems()
        if problems:
            raise PlacementError(problems)
        seen = np.where(self._solid, OCCUPIED, FREE) if known else np.full(grid.shape, UNKNOWN)
        # One array, updated in place, so ``known`` can be held on to.
        self.known = grid.with_data(seen.astype(np.int8))
        self._version = 0
        self._blocked_cache: dict[bool, tuple[int, np.ndarray]] = {}

    # --- Loading -----------------------------------------------------------------------

    @classmethod
    def load(cls, name_or_path: str | os.PathLike[str]) -> World:
        """A shipped world by name (``warehouse``) or a world file by path.

        Raises ConfigError naming file, line and field.
        """
        path = resolve_config("worlds", os.fspath(name_or_path))
        data, lines = load_document(path)
        spec = load_model(WorldFile, path, data, lines)
        return cls.from_file_model(spec, path=path, lines=lines)

    @classmethod
    def from_file_model(cls, spec: WorldFile, *, path: Path, lines: LineMap | None = None) -> World:
        """Build the world a validated file describes; ``path`` locates its image and names
        it in errors."""
        lines = lines or {}
        parts = read_world_parts(spec, path, lines)
        try:
            return cls(
                parts.grid,
                waypoints=parts.waypoints,
                parcels=parts.parcels,
                start=parts.start,
                robot_radius=spec.robot_radius,
                sensor_range=spec.sensor_range,
                known=spec.known,
                reach=spec.reach,
                name=path.stem,
            )
        except PlacementError as err:
            raise ConfigError(describe_problems(path, lines, err.problems)) from err

    @classmethod
    def from_rows(cls, rows: str | Sequence[str], resolution: float, **options: Any) -> World:
        """A world from characters, as ``rows:`` in a file; ``options`` are the other keys
        of a world file (``parcels``, ``start``, ``known`` ...). Raises ConfigError."""
        spec = load_model(WorldFile, Path("<rows>"), {"rows": rows, "resolution": resolution, **options})
        return cls.from_file_model(spec, path=Path("<rows>"))

    # --- Queries -----------------------------------------------------------------------

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the map in metres."""
        width, height = self.grid.size_m
        x0, y0 = self.grid.origin
        return x0, x0 + width, y0, y0 + height

    @property
    def carried(self) -> str | None:
        """The name of the parcel the robot carries, if any."""
        return next((p.name for p in self.parcels.values() if p.carried), None)

    def is_solid(self, x: float, y: float) -> bool:
        """Whether the point is in a wall, unmapped, or off the map."""
        row, col = self.grid.to_cell(x, y)
        return not self.grid.contains(row, col) or bool(self._solid[row, col])

    def can_stand(self, x: float, y: float) -> bool:
        """Whether the robot's centre may be at the point (its cell is not inflated)."""
        row, col = self.grid.to_cell(x, y)
        return self.grid.contains(row, col) and not self._inflated[row, col]

    def clearance(self, x: float, y: float) -> float:
        """Distance in metres from the point to the nearest solid cell, exact up to
        ``robot_radius`` plus two cells (farther distances are reported as that much)."""
        res = self.grid.resolution
        cap = self.robot_radius + 2 * res
        reach = math.ceil(cap / res) + 1
        row, col = self.grid.to_cell(x, y)
        rr, cc = np.mgrid[row - reach : row + reach + 1, col - reach : col + reach + 1]
        rows, cols = self.grid.shape
        inside = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
        solid = ~inside
        solid[inside] = self._solid[rr[inside], cc[inside]]
        if not solid.any():
            return cap
        x0, y0 = self.grid.origin
        dx = np.maximum(np.maximum(x0 + cc * res - x, x - (x0 + (cc + 1) * res)), 0.0)
        dy = np.maximum(np.maximum(y0 + rr * res - y, y - (y0 + (rr + 1) * res)), 0.0)
        return float(min(cap, np.hypot(dx, dy)[solid].min()))

    def collides(self, x: float, y: float) -> bool:
        """Whether a robot of ``robot_radius`` centred at the point overlaps a solid cell."""
        if self.can_stand(x, y):
            return False  # inflated cells cover every point that could touch a wall
        return self.clearance(x, y) < self.robot_radius - 1e-9

    def nearest_waypoint(self, x: float, y: float, *, within: float | None = None) -> str | None:
        """The waypoint nearest the point, or None when none is within ``within`` metres."""
        best = min(self.waypoints.values(), key=lambda w: math.dist((w.x, w.y), (x, y)), default=None)
        if best is None or (within is not None and math.dist((best.x, best.y), (x, y)) > within):
            return None
        return best.name

    def parcel_at(self, name: str) -> str | None:
        """The waypoint where parcel ``name`` lies (within ``reach``); None while it is
        carried or lies elsewhere. Raises KeyError for an unknown parcel."""
        parcel = self.parcels.get(name)
        if parcel is None:
            raise KeyError(f"no parcel {name!r}; parcels: {', '.join(sorted(self.parcels)) or 'none'}")
        if parcel.carried:
            return None
        return self.nearest_waypoint(parcel.x, parcel.y, within=self.reach)

    # --- Knowledge ---------------------------------------------------------------------

    @property
    def known_version(self) -> int:
        """Grows every time :meth:`reveal` changes ``known``."""
        return self._version

    def known_fraction(self) -> float:
        """The share of the map's cells that are known."""
        return float((self.known.data != UNKNOWN).mean())

    def reveal(self, x: float, y: float) -> int:
        """Cast laser rays all around from (x, y) up to ``sensor_range``, stopping at solid
        cells, and mark what they cross as known: free cells FREE, the cells that stop them
        OCCUPIED. Returns how many cells became known (0 when the map is fully known)."""
        if self.fully_known:
            return 0
        res = self.grid.resolution
        rays = max(64, math.ceil(math.tau * self.sensor_range / res))
        step = res / 2
        steps = math.ceil(self.sensor_range / step)
        angles = np.linspace(0.0, math.tau, rays, endpoint=False)
        radii = np.arange(steps + 1) * step
        px = x + np.cos(angles)[:, None] * radii[None, :]
        py = y + np.sin(angles)[:, None] * radii[None, :]
        x0, y0 = self.grid.origin
        rr = np.floor((py - y0) / res).astype(np.int64)
        cc = np.floor((px - x0) / res).astype(np.int64)
        rows, cols = self.grid.shape
        inside = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
        hit = ~inside
        hit[inside] = self._solid[rr[inside], cc[inside]]
        blocked_at = np.where(hit.any(axis=1), hit.argmax(axis=1), steps + 1)
        visible = np.arange(steps + 1)[None, :] < blocked_at[:, None]
        known = self.known.data
        before = int((known == UNKNOWN).sum())
        known[rr[visible], cc[visible]] = FREE
        stops = np.nonzero(blocked_at <= steps)[0]
        stop_r, stop_c = rr[stops, blocked_at[stops]], cc[stops, blocked_at[stops]]
        on_map = (stop_r >= 0) & (stop_r < rows) & (stop_c >= 0) & (stop_c < cols)
        known[stop_r[on_map], stop_c[on_map]] = OCCUPIED
        gained = before - int((known == UNKNOWN).sum())
        if gained:
            self._version += 1
        return gained

    def blocked(self, *, unknown_is_free: bool) -> np.ndarray:
        """Where the planner may not put the robot's centre, from what is ``known``: known
        walls grown by ``robot_radius``, and unknown cells unless ``unknown_is_free``."""
        cached = self._blocked_cache.get(unknown_is_free)
        if cached is not None and cached[0] == self._version:
            return cached[1]
        solid = solid_cells(self.known, unknown_is_free=unknown_is_free)
        blocked = inflate(solid, self.robot_radius, self.grid.resolution)
        self._blocked_cache[unknown_is_free] = (self._version, blocked)
        return blocked

    def _placement_problems(self) -> list[Problem]:
        problems: list[Problem] = []
        radius = f"{self.robot_radius:g} m"
        for w in self.waypoints.values():
            if self.is_solid(w.x, w.y):
                problems.append(
                    (("waypoints", w.name), f"waypoint {w.name} at ({w.x:g}, {w.y:g}) is inside a wall")
                )
            elif not self.can_stand(w.x, w.y):
                where = f"({w.x:g}, {w.y:g})"
                message = (
                    f"waypoint {w.name} at {where} is too close to a wall for a robot of radius {radius}"
                )
                problems.append((("waypoints", w.name), message))
        for p in self.parcels.values():
            if self.is_solid(p.x, p.y):
                problems.append(
                    (("parcels", p.name), f"parcel {p.name} at ({p.x:g}, {p.y:g}) is inside a wall")
                )
        x, y, _ = self.start
        if self.is_solid(x, y):
            problems.append((("start",), f"the start ({x:g}, {y:g}) is inside a wall"))
        elif not self.can_stand(x, y):
            problems.append(
                (
                    ("start",),
                    f"the start ({x:g}, {y:g}) is too close to a wall for a robot of radius {radius}",
                )
            )
        return problems


def load_world(name_or_path: str | os.PathLike[str]) -> World:
    """A shipped world by name or a world file by path; see :meth:`World.load`."""
    return World.load(name_or_path)


def _first_free(blocked: np.ndarray) -> tuple[int, int]:
    free = np.argwhere(~blocked)
    if free.size == 0:
        raise PlacementError([((), "the map has no place where the robot fits")])
    return int(free[0][0]), int(free[0][1])
