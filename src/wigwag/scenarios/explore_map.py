"""The maps of an exploration run (:mod:`wigwag.scenarios.explore`): what exploring can
find (the denominator of coverage) and the map goals are chosen on."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from scipy import ndimage

from wigwag.robots.grid import FREE, OCCUPIED, OccupancyGrid
from wigwag.robots.world import World

__all__ = ["exploration_view", "reachable_free"]


def reachable_free(world: World) -> np.ndarray:
    """The true free cells (rows, cols) joined to the robot's start by free cells sharing a
    side: what exploring can find, the denominator of coverage."""
    free = world.grid.data == FREE
    labels, _ = ndimage.label(free)
    row, col = world.grid.to_cell(world.start[0], world.start[1])
    mask: np.ndarray = labels == labels[row, col]
    return mask


def exploration_view(
    world: World, exhausted: Iterable[tuple[float, float]] = (), *, radius: float = 0.5
) -> OccupancyGrid:
    """The map goals are chosen on: ``world.known`` with the free cells the robot cannot
    stand on (within its radius of a known wall) and the cells within ``radius`` metres
    of each ``exhausted`` point made OCCUPIED; unknown cells stay unknown."""
    data = world.known.data.copy()
    blocked = world.blocked(unknown_is_free=True)
    data[(data == FREE) & blocked] = OCCUPIED
    points = list(exhausted)
    if points and radius > 0:
        rows, cols = data.shape
        res = world.grid.resolution
        reach = math.ceil(radius / res)
        for x, y in points:
            row, col = world.grid.to_cell(x, y)
            r0, r1 = max(0, row - reach), min(rows, row + reach + 1)
            c0, c1 = max(0, col - reach), min(cols, col + reach + 1)
            if r0 >= r1 or c0 >= c1:
                continue
            rr, cc = np.mgrid[r0:r1, c0:c1]
            xs, ys = world.grid.to_world(rr, cc)
            window = data[r0:r1, c0:c1]
            window[(np.hypot(xs - x, ys - y) <= radius) & (window == FREE)] = OCCUPIED
    return world.known.with_data(data)
