"""A world file: its model (:class:`WorldFile`), and how a validated one becomes a world's
parts (the map refined to cells of at most :data:`MAX_CELL` metres, waypoints, parcels and
start), with the limits on its size checked before anything is allocated. The world itself
is :class:`wigwag.robots.world.World`; the file format is described there."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, FiniteFloat, model_validator

from wigwag.config import LineMap, format_loc, line_of
from wigwag.errors import ConfigError
from wigwag.robots.base import MAX_COORDINATE
from wigwag.robots.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid

__all__ = [
    "MAX_CELL",
    "MAX_RADIUS_CELLS",
    "MAX_SENSOR_CELLS",
    "MAX_WORLD_CELLS",
    "PlacementError",
    "Problem",
    "Waypoint",
    "WorldFile",
    "WorldParts",
    "describe_problems",
    "read_world_parts",
]

#: A problem with a world file: where in the file (keys and indices), and what is wrong.
Problem = tuple[tuple[str | int, ...], str]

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
    image: str | None = Field(
        default=None,
        description="A PNG map, relative to this file and in its folder (or below) (ROS map_server).",
    )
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
class PlacementError(Exception):
    """Misplaced waypoints, parcels or start, as (location in the file, message) pairs."""

    problems: list[Problem] = field(default_factory=list)

    def __str__(self) -> str:
        return "; ".join(f"{format_loc(loc)}: {message}" for loc, message in self.problems)


@dataclass(frozen=True)
class WorldParts:
    """What a world file gives a world: the refined map, the waypoints by name, the
    parcels' positions and the start (None: the first place the robot fits)."""

    grid: OccupancyGrid
    waypoints: dict[str, Waypoint]
    parcels: dict[str, tuple[float, float]]
    start: tuple[float, float, float] | None


def read_world_parts(spec: WorldFile, path: Path, lines: LineMap) -> WorldParts:
    """The parts of the world a validated file describes; ``path`` locates its image and
    names it in errors. ConfigError lists every problem with file and line."""
    factor = max(1, math.ceil(spec.resolution / MAX_CELL - 1e-9))
    scale = _scale_problems(spec, spec.resolution / factor)
    if scale:
        raise ConfigError(describe_problems(path, lines, scale))
    letters: dict[str, tuple[int, int]] = {}
    if spec.rows is not None:
        data, letters = _parse_rows(spec.rows, path, lines, factor=factor)
    else:
        assert spec.image is not None  # the model requires one of them
        data = _read_image(path.parent / spec.image, spec, path, lines, factor=factor)
    origin = (spec.origin[0], spec.origin[1])
    coarse = OccupancyGrid(data, spec.resolution, origin)
    fine = np.repeat(np.repeat(data, factor, axis=0), factor, axis=1)
    grid = OccupancyGrid(fine, spec.resolution / factor, origin)
    problems: list[Problem] = []
    waypoints = _waypoints(spec, coarse, letters, problems)
    parcels = _parcels(spec, waypoints, problems)
    start = _start(spec, waypoints, problems)
    if problems:
        raise ConfigError(describe_problems(path, lines, problems))
    return WorldParts(grid, waypoints, parcels, start)


def _waypoints(
    spec: WorldFile, coarse: OccupancyGrid, letters: dict[str, tuple[int, int]], problems: list[Problem]
) -> dict[str, Waypoint]:
    """The letters drawn in the rows (at their cells' centres), then the listed waypoints."""
    waypoints: dict[str, Waypoint] = {}
    for letter, (row, col) in letters.items():
        x, y = coarse.to_world(row, col)
        waypoints[letter] = Waypoint(letter, x, y)
    for key, xy in spec.waypoints.items():
        if key in waypoints:
            problems.append((("waypoints", key), f"waypoint {key} is also marked in rows; keep one"))
            continue
        waypoints[key] = Waypoint(key, xy[0], xy[1], xy[2] if len(xy) == 3 else None)
    return waypoints


def _parcels(
    spec: WorldFile, waypoints: dict[str, Waypoint], problems: list[Problem]
) -> dict[str, tuple[float, float]]:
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
    return parcels


def _start(
    spec: WorldFile, waypoints: dict[str, Waypoint], problems: list[Problem]
) -> tuple[float, float, float] | None:
    if isinstance(spec.start, str):
        if spec.start not in waypoints:
            known = ", ".join(sorted(waypoints)) or "none"
            problems.append((("start",), f"no waypoint {spec.start!r}; waypoints: {known}"))
            return None
        w = waypoints[spec.start]
        return (w.x, w.y, w.yaw or 0.0)
    if spec.start is not None:
        return (spec.start[0], spec.start[1], spec.start[2] if len(spec.start) == 3 else 0.0)
    return None


_CELLS = {"#": OCCUPIED, ".": FREE, "?": UNKNOWN, " ": UNKNOWN}


def _scale_problems(spec: WorldFile, cell: float) -> list[Problem]:
    """What makes the robot or its laser span too many cells of ``cell`` metres."""
    problems: list[Problem] = []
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
    # As an automaton's macros: a shared world file cannot make wigwag read (and quote in
    # an error) any file but an image in its own folder or below it.
    folder = path.parent.resolve()
    if not image.resolve().is_relative_to(folder):
        raise ConfigError(
            f"{where}: {spec.image!r} is outside the world's folder {folder}; a world file may only "
            "name a map image in its folder or below it"
        )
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


def describe_problems(path: Path, lines: LineMap, problems: list[Problem]) -> str:
    """Each problem as ``file:line: location: message``, one a line."""
    messages = []
    for loc, message in problems:
        messages.append(f"{path}:{line_of(lines, loc)}: {format_loc(loc)}: {message}")
    return "\n".join(messages)
