"""Occupancy grids as ROS's nav_msgs/OccupancyGrid holds them: the simulator's map, the
planner's input and what exploration reveals.

Cells hold -1 (unknown), 0 (free) or 100 (occupied); ``data[row, col]`` with the row index
growing with y and the column index with x; cell (0, 0) has its lower-left corner at
``origin``. A point belongs to the cell whose square contains it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["FREE", "OCCUPIED", "UNKNOWN", "OccupancyGrid"]

UNKNOWN = -1
FREE = 0
OCCUPIED = 100


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """A 2D grid of int8 cells, ``resolution`` metres per side, placed at ``origin`` (x, y)."""

    data: np.ndarray
    resolution: float
    origin: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if self.data.ndim != 2:
            raise ValueError(f"an occupancy grid is 2D, got shape {self.data.shape}")
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"resolution must be a positive number of metres, got {self.resolution!r}")
        if not all(math.isfinite(v) for v in self.origin):
            raise ValueError(f"origin must be finite, got {self.origin!r}")

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns)."""
        return int(self.data.shape[0]), int(self.data.shape[1])

    @property
    def size_m(self) -> tuple[float, float]:
        """(width, height) in metres."""
        return self.shape[1] * self.resolution, self.shape[0] * self.resolution

    def to_cell(self, x: float, y: float) -> tuple[int, int]:
        """The (row, col) containing the point; may lie outside the grid (see ``contains``)."""
        return (
            math.floor((y - self.origin[1]) / self.resolution),
            math.floor((x - self.origin[0]) / self.resolution),
        )

    def to_world(self, row: float, col: float) -> tuple[float, float]:
        """The (x, y) of a cell's centre."""
        return (
            self.origin[0] + (col + 0.5) * self.resolution,
            self.origin[1] + (row + 0.5) * self.resolution,
        )

    def contains(self, row: int, col: int) -> bool:
        return 0 <= row < self.shape[0] and 0 <= col < self.shape[1]

    def value_at(self, x: float, y: float) -> int:
        """The cell value under a point; points outside the grid are UNKNOWN."""
        row, col = self.to_cell(x, y)
        return int(self.data[row, col]) if self.contains(row, col) else UNKNOWN

    def with_data(self, data: np.ndarray) -> OccupancyGrid:
        """The same placement with other cells (e.g. an inflated or partly known copy)."""
        return OccupancyGrid(data, self.resolution, self.origin)
