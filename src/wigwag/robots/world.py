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
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, FiniteFloat, model_validator

from wigwag.config import LineMap, format_loc, line_of, load_document, load_model, resolve_config
from wigwag.errors import ConfigError
from wigwag.robots.base import MAX_COORDINATE
from wigwag.robots.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from wigwag.robots.navigation import inflate, solid_cells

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

#: Coarsest cell the world works with, in metres; coarser maps are refined on loading.
MAX_CELL = 0.1
#: Most cells a world may have once refined (2000 x 2000: a 200 m square at 0.1 m). The
#: simulator keeps several arrays of this size and plans paths over them.
MAX_WORLD_CELLS = 4_000_000
#: Most cells the robot's radius may span: the footprint kernel grows with its square.
MAX_RADIUS_CELLS = 50
#: Most cells the simulated laser may reach in a discovered map (``known: false``): each
#: scan casts rays whose points grow with the square of this.
MAX_SENSOR_CELLS = 250

_Coordinate = Annotated[FiniteFloat, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
Coordinates = Annotated[list[_Coordinate], Field(min_length=2, max_length=3)]
_NAME = re.compile(r"^\S+$")


class WorldFile(BaseModel):
    """A world YAML file (see the module documentation for an example)."""

    model_config = ConfigDict(extra="forbid")

    description: str | None = None
    resolution: float = Field(
        gt=0.0, le=100.0, allow_inf_nan=False, description="Metres per character or pixel."
    )
    rows: str | list[str] | None = Field(
        default=None, description="The map in characters, north row first: # wall, . free, ? unmapped, A-Z."
    )
    image: str | None = Field(default=None, description="A PNG map, relative to this file (ROS map_server).")
    origin: Coordinates = Field(
        default_factory=lambda: [0.0, 0.0], description="x, y[, yaw] of the lower-left corner."
    )
    negate: bool = False
    occupied_thresh: float = Field(default=0.65, ge=0.0, le=1.0)
    free_thresh: float = Field(default=0.196, ge=0.0, le=1.0)
    mode: Literal["trinary"] = "trinary"
    waypoints: dict[str, Coordinates] = Field(
        default_factory=dict, description="name: [x, y] or [x, y, yaw]."
    )
    parcels: dict[str, str | Coordinates] = Field(
        default_factory=dict, description="name: waypoint or [x, y]."
    )
    start: str | Coordinates | None = Field(default=None, description="x, y[, yaw] or a waypoint name.")
    robot_radius: float = Field(default=0.2, ge=0.0, le=5.0, allow_inf_nan=False)
    sensor_range: float = Field(default=3.5, gt=0.0, le=100.0, allow_inf_nan=False)
    known: bool = Field(default=True, description="false: the map is discovered by the robot's laser.")
    reach: float = Field(default=0.6, gt=0.0, allow_inf_nan=False, description="Pick-up reach in metres.")

    @model_validator(mode="after")
    def _one_map(self) -> WorldFile:
        if (self.rows is None) == (self.image is None):
            raise ValueError(
                "give the map either as 'rows' (characters) or as 'image' (a PNG), not both or none"
            )
        if self.free_thresh >= self.occupied_thresh:
            raise ValueError(
                f"free_thresh ({self.free_thresh}) must be below occupied_thresh ({self.occupied_thresh})"
            )
        if len(self.origin) == 3 and self.origin[2] != 0:
            raise ValueError("rotated maps (origin yaw other than 0) are not supported")
        for kind, names in (("waypoint", self.waypoints), ("parcel", self.parcels)):
            for name in names:
                if not _NAME.match(name):
                    raise ValueError(f"{kind} name {name!r} must be one word without spaces")
        return self


@dataclass(frozen=True)
class Waypoint:
    """A named place; ``yaw`` is None when arriving in any heading will do."""

    name: str
    x: float
    y: float
    yaw: float | None = None


@dataclass
class Parcel:
    """A parcel's position in metres; while ``carried`` it moves with the robot."""

    name: str
    x: float
    y: float
    carried: bool = False


@dataclass
class _PlacementError(Exception):
    """Misplaced waypoints, parcels or start, as (location in the file, message) pairs."""

    problems: list[tuple[tuple[str | int, ...], str]] = field(default_factory=list)

    def __str__(self) -> str:
        return "; ".join(f"{format_loc(loc)}: {message}" for loc, message in self.problems)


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
            raise _PlacementError(problems)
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
        origin = (spec.origin[0], spec.origin[1])
        factor = max(1, math.ceil(spec.resolution / MAX_CELL - 1e-9))
        scale = _scale_problems(spec, spec.resolution / factor)
        if scale:
            raise ConfigError(_describe(path, lines, scale))
        letters: dict[str, tuple[int, int]] = {}
        if spec.rows is not None:
            data, letters = _parse_rows(spec.rows, path, lines, factor=factor)
        else:
            assert spec.image is not None  # the model requires one of them
            data = _read_image(path.parent / spec.image, spec, path, lines, factor=factor)
        coarse = OccupancyGrid(data, spec.resolution, origin)
        fine = np.repeat(np.repeat(data, factor, axis=0), factor, axis=1)
        grid = OccupancyGrid(fine, spec.resolution / factor, origin)

        waypoints: dict[str, Waypoint] = {}
        problems: list[tuple[tuple[str | int, ...], str]] = []
        for letter, (row, col) in letters.items():
            x, y = coarse.to_world(row, col)
            waypoints[letter] = Waypoint(letter, x, y)
        for key, xy in spec.waypoints.items():
            if key in waypoints:
                problems.append((("waypoints", key), f"waypoint {key} is also marked in rows; keep one"))
                continue
            waypoints[key] = Waypoint(key, xy[0], xy[1], xy[2] if len(xy) == 3 else None)
        parcels: dict[str, tuple[float, float]] = {}
        for key, where in spec.parcels.items():
            if isinstance(where, str):
                if where not in waypoints:
                    known = ", ".join(sorted(waypoints)) or "none"
                    problems.append((("parcels", key), f"no waypoint {where!r}; waypoints: {known}"))
                    continue
                parcels[key] = (waypoints[where].x, waypoints[where].y)
            else:
                if len(where) != 2:
                    problems.append((("parcels", key), "a parcel's position is [x, y]"))
                    continue
                parcels[key] = (where[0], where[1])
        start: tuple[float, float, float] | None = None
        if isinstance(spec.start, str):
            if spec.start not in waypoints:
                known = ", ".join(sorted(waypoints)) or "none"
                problems.append((("start",), f"no waypoint {spec.start!r}; waypoints: {known}"))
            else:
                w = waypoints[spec.start]
                start = (w.x, w.y, w.yaw or 0.0)
        elif spec.start is not None:
            start = (spec.start[0], spec.start[1], spec.start[2] if len(spec.start) == 3 else 0.0)
        if problems:
            raise ConfigError(_describe(path, lines, problems))
        try:
            return cls(
                grid,
                waypoints=waypoints,
                parcels=parcels,
                start=start,
                robot_radius=spec.robot_radius,
                sensor_range=spec.sensor_range,
                known=spec.known,
                reach=spec.reach,
                name=path.stem,
            )
        except _PlacementError as err:
            raise ConfigError(_describe(path, lines, err.problems)) from err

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

    def _placement_problems(self) -> list[tuple[tuple[str | int, ...], str]]:
        problems: list[tuple[tuple[str | int, ...], str]] = []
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


# --- Parsing helpers ---------------------------------------------------------------------

_CELLS = {"#": OCCUPIED, ".": FREE, "?": UNKNOWN, " ": UNKNOWN}


def _scale_problems(spec: WorldFile, cell: float) -> list[tuple[tuple[str | int, ...], str]]:
    """What makes the robot or its laser span too many cells of ``cell`` metres."""
    problems: list[tuple[tuple[str | int, ...], str]] = []
    radius_cells = spec.robot_radius / cell
    if radius_cells > MAX_RADIUS_CELLS:
        problems.append(
            (
                ("resolution",),
                f"cells of {cell:g} m are too fine for a robot of radius {spec.robot_radius:g} m: it would "
                f"span {radius_cells:.3g} cells, and at most {MAX_RADIUS_CELLS} are allowed",
            )
        )
    sensor_cells = spec.sensor_range / cell
    if not spec.known and sensor_cells > MAX_SENSOR_CELLS:
        problems.append(
            (
                ("sensor_range",),
                f"a laser of {spec.sensor_range:g} m would reach {sensor_cells:.3g} cells of {cell:g} m; "
                f"at most {MAX_SENSOR_CELLS} are allowed in a map the robot discovers (known: false)",
            )
        )
    return problems


def _check_cells(height: int, width: int, factor: int, path: Path, lines: LineMap) -> None:
    """Refuse a map drawn in rows that would have more than MAX_WORLD_CELLS once refined,
    before it is made."""
    cells = height * width * factor * factor
    if cells > MAX_WORLD_CELLS:
        refined = (
            f" ({height * factor} x {width * factor} once refined to {MAX_CELL:g} m)" if factor > 1 else ""
        )
        where = f"{path}:{lines.get(('rows',), 1)}: rows"
        raise ConfigError(
            f"{where}: a map of {height} x {width}{refined} has {cells} cells; the limit is "
            f"{MAX_WORLD_CELLS} (use a coarser resolution or a smaller map)"
        )


def _parse_rows(
    rows: str | list[str], path: Path, lines: LineMap, *, factor: int = 1
) -> tuple[np.ndarray, dict[str, tuple[int, int]]]:
    """Cells (row 0 at the south edge) and the (row, col) of each letter."""
    if isinstance(rows, str):
        texts = rows.split("\n")
        while texts and not texts[-1].strip():
            texts.pop()
        # A block scalar's text begins on the line after its key.
        first = lines.get(("rows",), 0) + 1
        row_lines = [first + i for i in range(len(texts))]
    else:
        texts = list(rows)
        row_lines = [lines.get(("rows", i), lines.get(("rows",), 1)) for i in range(len(texts))]
    if not texts:
        raise ConfigError(f"{path}:{lines.get(('rows',), 1)}: rows: the map has no rows")
    width = max(len(t) for t in texts)
    if width == 0:
        raise ConfigError(f"{path}:{lines.get(('rows',), 1)}: rows: the map has no columns")
    _check_cells(len(texts), width, factor, path, lines)
    data = np.full((len(texts), width), UNKNOWN, dtype=np.int8)
    letters: dict[str, tuple[int, int]] = {}
    problems: list[str] = []
    height = len(texts)
    for i, text in enumerate(texts):
        row = height - 1 - i  # the first row drawn is the northmost
        for col, char in enumerate(text):
            if char in _CELLS:
                data[row, col] = _CELLS[char]
            elif "A" <= char <= "Z":
                data[row, col] = FREE
                if char in letters:
                    problems.append(f"{path}:{row_lines[i]}: rows[{i}]: waypoint {char} is marked twice")
                letters[char] = (row, col)
            else:
                problems.append(
                    f"{path}:{row_lines[i]}: rows[{i}]: unknown character {char!r} in column {col + 1}; "
                    "use # (wall), . (free), ? or space (unmapped), A-Z (waypoint)"
                )
    if problems:
        raise ConfigError("\n".join(problems))
    return data, letters


def _read_image(image: Path, spec: WorldFile, path: Path, lines: LineMap, *, factor: int = 1) -> np.ndarray:
    # OpenCV and Pillow load only for worlds drawn as images, not with the simulator.
    import cv2

    from wigwag.image_files import read_image

    where = f"{path}:{lines.get(('image',), 1)}: image"
    try:
        pixels = read_image(image, cv2.IMREAD_UNCHANGED, max_pixels=MAX_WORLD_CELLS // (factor * factor))
    except ValueError as err:
        refined = (
            f" (each pixel of {spec.resolution:g} m becomes {factor} x {factor} cells, and a world may have "
            f"at most {MAX_WORLD_CELLS} cells)"
            if factor > 1
            else ""
        )
        raise ConfigError(f"{where}: could not read {image}: {err}{refined}") from err
    if pixels.ndim == 3:
        # map_server averages the colour channels and ignores alpha in trinary mode.
        pixels = pixels[:, :, : min(3, pixels.shape[2])].mean(axis=2)
    if pixels.dtype == np.uint16:
        pixels = pixels / 257.0
    occupancy = pixels / 255.0 if spec.negate else (255.0 - pixels) / 255.0
    data = np.full(occupancy.shape, UNKNOWN, dtype=np.int8)
    data[occupancy > spec.occupied_thresh] = OCCUPIED
    data[occupancy < spec.free_thresh] = FREE
    return np.ascontiguousarray(data[::-1])  # image row 0 is the top; grid row 0 the bottom


def _first_free(blocked: np.ndarray) -> tuple[int, int]:
    free = np.argwhere(~blocked)
    if free.size == 0:
        raise _PlacementError([((), "the map has no place where the robot fits")])
    return int(free[0][0]), int(free[0][1])


def _describe(path: Path, lines: LineMap, problems: list[tuple[tuple[str | int, ...], str]]) -> str:
    messages = []
    for loc, message in problems:
        messages.append(f"{path}:{line_of(lines, loc)}: {format_loc(loc)}: {message}")
    return "\n".join(messages)
