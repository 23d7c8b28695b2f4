"""Planning and path following on occupancy grids: pure functions the simulator drives.

- :func:`inflate` grows obstacles by the robot's radius, so the robot becomes a point.
- :func:`astar` finds the shortest 8-connected path between two cells, never cutting a
  corner; :func:`simplify` shortens it by line of sight; :func:`plan_path` does all three
  in metres on an :class:`~wigwag.robots.grid.OccupancyGrid`.
- :func:`follow_path` is a turn-then-drive follower: it turns on the spot toward each
  vertex, drives with pure-pursuit corrections along the segment, slows down so that it
  can stop at every vertex, and finally turns to the goal yaw.

Cells are ``(row, col)`` with rows growing with y, as in ``OccupancyGrid``. Arrays of
``bool`` mark blocked cells (``True`` = the robot's centre may not be there).
"""

from __future__ import annotations

import heapq
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wigwag import jit
from wigwag.robots.grid import OCCUPIED, UNKNOWN, OccupancyGrid

__all__ = [
    "Cell",
    "FollowState",
    "FollowerSettings",
    "astar",
    "follow_path",
    "inflate",
    "line_of_sight",
    "path_length",
    "plan_path",
    "simplify",
    "solid_cells",
]

Cell = tuple[int, int]
Point = tuple[float, float]

_SQRT2 = math.sqrt(2.0)
#: Step costs in integer milli-cells: exact sums make equal-cost paths tie exactly, so the
#: tie-break (nearer the goal first) keeps the search narrow on open floors.
_STRAIGHT, _DIAGONAL = 1000, 1414
#: The 8 moves as (d_row, d_col, cost).
_MOVES = ((1, 1, _DIAGONAL), (1, -1, _DIAGONAL), (-1, 1, _DIAGONAL), (-1, -1, _DIAGONAL),
          (1, 0, _STRAIGHT), (-1, 0, _STRAIGHT), (0, 1, _STRAIGHT), (0, -1, _STRAIGHT))  # fmt: skip
#: Half-width, in cells, of the corridor a shortcut must keep free: room for the follower's
#: tracking error. With the cell's half-diagonal it reproduces the no-corner-cutting rule.
_SHORTCUT_HALF_WIDTH = 0.25


def solid_cells(grid: OccupancyGrid, *, unknown_is_free: bool = False) -> np.ndarray:
    """Cells the robot's body may not overlap: occupied ones, and unknown ones unless
    ``unknown_is_free`` (the optimistic choice for exploring)."""
    solid = grid.data >= OCCUPIED
    if not unknown_is_free:
        solid |= grid.data == UNKNOWN
    return np.asarray(solid)


def inflate(solid: np.ndarray, radius: float, resolution: float) -> np.ndarray:
    """Cells any point of which is closer than ``radius`` metres to a solid cell; the space
    beyond the grid's edges counts as solid.

    This is stricter than testing cell centres: a robot whose centre is anywhere inside a
    cell that is not inflated keeps its whole body clear of every solid cell, so a path
    through free cells stays collision-free even when followed a little off-centre.
    """
    if radius <= 0:
        return np.asarray(solid, dtype=bool).copy()
    reach = math.ceil(radius / resolution) + 1
    offsets = np.arange(-reach, reach + 1)
    gap_r = np.maximum(np.abs(offsets)[:, None] - 1, 0)
    gap_c = np.maximum(np.abs(offsets)[None, :] - 1, 0)
    kernel = (np.hypot(gap_r, gap_c) * resolution < radius - 1e-9).astype(np.uint8)
    import cv2  # here, not at the top: importing the robots package stays light

    grown = cv2.dilate(
        np.asarray(solid, dtype=np.uint8), kernel, borderType=cv2.BORDER_CONSTANT, borderValue=(1,)
    )
    return np.asarray(grown.astype(bool))


def _octile(dr: np.ndarray, dc: np.ndarray) -> np.ndarray:
    """The octile distance in the integer step costs: exact on a free grid, so consistent."""
    return np.asarray(_STRAIGHT * np.maximum(dr, dc) + (_DIAGONAL - _STRAIGHT) * np.minimum(dr, dc))


def astar(blocked: np.ndarray, start: Cell, goal: Cell) -> list[Cell] | None:
    """The shortest 8-connected path of cells from ``start`` to ``goal``, both included.

    A diagonal step needs both cells beside it free (no corner cutting); steps cost 1 and
    1.414; the octile distance guides the search. The start cell may be blocked (the
    robot is already there); a blocked or outside goal, or one that cannot be reached,
    gives None. Ties go to the cell nearer the goal, then to diagonal moves.
    """
    rows, cols = blocked.shape
    if not (0 <= start[0] < rows and 0 <= start[1] < cols and 0 <= goal[0] < rows and 0 <= goal[1] < cols):
        return None
    if blocked[goal]:
        return None
    if start == goal:
        return [start]
    free = ~np.asarray(blocked, dtype=bool)
    free[start] = True
    # Without corner cutting, 8-connected reachability is 4-connected reachability: a
    # cheap labelling answers "no path" without searching the whole component.
    from scipy import ndimage  # here, not at the top: importing the robots package stays light

    labels, _ = ndimage.label(free)
    if labels[start] != labels[goal]:
        return None
    # A one-cell blocked border removes every bounds check from the inner loop.
    width = cols + 2
    padded = np.zeros((rows + 2, width), dtype=bool)
    padded[1:-1, 1:-1] = free
    if jit.ENABLED:
        source, target = (start[0] + 1) * width + start[1] + 1, (goal[0] + 1) * width + goal[1] + 1
        nodes = _ASTAR.compiled(padded.view(np.uint8).ravel(), width, source, target)
        if len(nodes) == 0:
            return None
        r_all, c_all = np.divmod(nodes, width)
        return list(zip((r_all - 1).tolist(), (c_all - 1).tolist(), strict=True))
    return _reference_astar(padded, start, goal)


def warm_up_planner() -> None:
    """Compile (or load from the cache) A*, so the first plan is not slowed by it."""
    if jit.ENABLED:
        astar(np.zeros((3, 3), dtype=bool), (0, 0), (2, 2))


def _reference_astar(padded: np.ndarray, start: Cell, goal: Cell) -> list[Cell] | None:
    """A* in Python over the padded free-cell array: the reference for :func:`_astar_cells`."""
    width = padded.shape[1]
    open_cells = padded.ravel().tolist()
    rr, cc = np.divmod(np.arange(padded.size), width)
    h_all = _octile(np.abs(rr - (goal[0] + 1)), np.abs(cc - (goal[1] + 1))).tolist()
    moves = [(dr * width + dc, cost, dr * width, dc) for dr, dc, cost in _MOVES]
    source = (start[0] + 1) * width + start[1] + 1
    target = (goal[0] + 1) * width + goal[1] + 1
    unseen = 1 << 62
    g = [unseen] * padded.size
    parent = [-1] * padded.size
    closed = bytearray(padded.size)
    g[source] = 0
    heap: list[tuple[int, int, int]] = [(h_all[source], h_all[source], source)]
    push, pop = heapq.heappush, heapq.heappop
    while heap:
        _, _, node = pop(heap)
        if closed[node]:
            continue
        if node == target:
            break
        closed[node] = 1
        g_node = g[node]
        for step, cost, side_r, side_c in moves:
            nxt = node + step
            if not open_cells[nxt] or closed[nxt]:
                continue
            if side_c and side_r and not (open_cells[node + side_r] and open_cells[node + side_c]):
                continue
            g_next = g_node + cost
            if g_next < g[nxt]:
                g[nxt] = g_next
                parent[nxt] = node
                h = h_all[nxt]
                push(heap, (g_next + h, h, nxt))
    if parent[target] < 0:
        return None
    path: list[Cell] = []
    node = target
    while node >= 0:
        r, c = divmod(node, width)
        path.append((r - 1, c - 1))
        node = parent[node]
    path.reverse()
    return path


def _astar_cells(open_cells: np.ndarray, width: int, source: int, target: int) -> np.ndarray:
    """:func:`_reference_astar` as loops, for numba: over the flat padded grid
    ``open_cells`` (uint8, 1 = free) of row length ``width``, the flat indices of the path
    from ``source`` to ``target`` (both included), or an empty array.

    Its binary heap orders entries by (f, h, cell), as the reference's ``heapq`` of
    tuples does; that order is total, so both pop the same cells in the same order and
    find the same path, ties included.
    """
    size = open_cells.shape[0]
    goal_r, goal_c = target // width, target % width
    # One byte per cell: 0 blocked, 1 free, 2 free and closed (expanded).
    state = open_cells.copy()
    g = np.full(size, np.int64(1) << 62, dtype=np.int64)
    parent = np.full(size, -1, dtype=np.int64)
    steps = np.empty(8, dtype=np.int64)
    costs = np.empty(8, dtype=np.int64)
    side_r = np.empty(8, dtype=np.int64)
    side_c = np.empty(8, dtype=np.int64)
    move_r = np.empty(8, dtype=np.int64)
    for k in range(8):
        dr, dc, cost = _MOVES[k]
        steps[k] = dr * width + dc
        costs[k] = cost
        side_r[k] = dr * width
        side_c[k] = dc
        move_r[k] = dr
    # Rows (f, h, cell): an entry's three keys share a cache line.
    heap = np.empty((1024, 3), dtype=np.int64)
    dr0, dc0 = abs(source // width - goal_r), abs(source % width - goal_c)
    h0 = _STRAIGHT * max(dr0, dc0) + (_DIAGONAL - _STRAIGHT) * min(dr0, dc0)
    heap[0, 0], heap[0, 1], heap[0, 2] = h0, h0, source
    length = 1
    g[source] = 0
    while length > 0:
        node = heap[0, 2]
        # Pop: move the last entry to the root and sift it down.
        length -= 1
        if length > 0:
            f_x, h_x, n_x = heap[length, 0], heap[length, 1], heap[length, 2]
            i = 0
            while True:
                child = 2 * i + 1
                if child >= length:
                    break
                right = child + 1
                if right < length:
                    f_l, f_r = heap[child, 0], heap[right, 0]
                    if f_r < f_l or (
                        f_r == f_l
                        and (
                            heap[right, 1] < heap[child, 1]
                            or (heap[right, 1] == heap[child, 1] and heap[right, 2] < heap[child, 2])
                        )
                    ):
                        child = right
                f_c = heap[child, 0]
                if f_c < f_x or (
                    f_c == f_x and (heap[child, 1] < h_x or (heap[child, 1] == h_x and heap[child, 2] < n_x))
                ):
                    heap[i, 0], heap[i, 1], heap[i, 2] = f_c, heap[child, 1], heap[child, 2]
                    i = child
                else:
                    break
            heap[i, 0], heap[i, 1], heap[i, 2] = f_x, h_x, n_x
        if state[node] == 2:
            continue
        if node == target:
            break
        state[node] = 2
        g_node = g[node]
        # One division per expanded cell; its neighbours' rows and columns are offsets.
        node_r = node // width
        node_c = node - node_r * width
        for k in range(8):
            nxt = node + steps[k]
            if state[nxt] != 1:
                continue
            if (
                side_c[k] != 0
                and side_r[k] != 0
                and (state[node + side_r[k]] == 0 or state[node + side_c[k]] == 0)
            ):
                continue
            g_next = g_node + costs[k]
            if g_next < g[nxt]:
                g[nxt] = g_next
                parent[nxt] = node
                dr, dc = abs(node_r + move_r[k] - goal_r), abs(node_c + side_c[k] - goal_c)
                h = _STRAIGHT * max(dr, dc) + (_DIAGONAL - _STRAIGHT) * min(dr, dc)
                if length == heap.shape[0]:
                    grown = np.empty((2 * length, 3), dtype=np.int64)
                    grown[:length] = heap
                    heap = grown
                # Push: sift the new entry up from the end.
                f_x = g_next + h
                i = length
                length += 1
                while i > 0:
                    up = (i - 1) // 2
                    f_u = heap[up, 0]
                    if f_x < f_u or (
                        f_x == f_u and (h < heap[up, 1] or (h == heap[up, 1] and nxt < heap[up, 2]))
                    ):
                        heap[i, 0], heap[i, 1], heap[i, 2] = f_u, heap[up, 1], heap[up, 2]
                        i = up
                    else:
                        break
                heap[i, 0], heap[i, 1], heap[i, 2] = f_x, h, nxt
    if parent[target] < 0:
        return np.empty(0, dtype=np.int64)
    count = 1
    node = target
    while parent[node] >= 0:
        node = parent[node]
        count += 1
    path = np.empty(count, dtype=np.int64)
    node = target
    for i in range(count - 1, -1, -1):
        path[i] = node
        node = parent[node]
    return path


_ASTAR = jit.Kernel(_astar_cells)


def line_of_sight(blocked: np.ndarray, a: Cell, b: Cell, *, half_width: float = _SHORTCUT_HALF_WIDTH) -> bool:
    """Whether the straight segment between the centres of ``a`` and ``b``, widened by
    ``half_width`` cells on each side, crosses only free cells (and stays on the grid)."""
    (r0, c0), (r1, c1) = a, b
    lo_r, hi_r = min(r0, r1) - 1, max(r0, r1) + 1
    lo_c, hi_c = min(c0, c1) - 1, max(c0, c1) + 1
    rr, cc = np.mgrid[lo_r : hi_r + 1, lo_c : hi_c + 1]
    dr, dc = r1 - r0, c1 - c0
    length2 = dr * dr + dc * dc
    if length2 == 0:
        near = (rr == r0) & (cc == c0)
    else:
        s = np.clip(((rr - r0) * dr + (cc - c0) * dc) / length2, 0.0, 1.0)
        distance = np.hypot(rr - (r0 + s * dr), cc - (c0 + s * dc))
        # A cell is touched when the widened segment reaches into its square; its centre is
        # then within half_width plus half a diagonal (a slight over-approximation).
        near = distance <= half_width + _SQRT2 / 2 + 1e-9
    rows, cols = blocked.shape
    inside = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
    if (near & ~inside).any():
        return False
    return not bool(blocked[rr[near], cc[near]].any())


def simplify(path: Sequence[Cell], blocked: np.ndarray) -> list[Cell]:
    """Drop the vertices of ``path`` that a straight, free segment can skip.

    Collinear runs collapse first; then, from each kept vertex, the path runs straight to
    the last of the following turns it can see one after another (greedy string pulling).
    The ends are always kept.
    """
    if len(path) <= 2:
        return list(path)
    turns = [path[0]]
    for prev, here, nxt in zip(path, path[1:], path[2:], strict=False):
        if (here[0] - prev[0], here[1] - prev[1]) != (nxt[0] - here[0], nxt[1] - here[1]):
            turns.append(here)
    turns.append(path[-1])
    kept = [turns[0]]
    anchor = 0
    while anchor < len(turns) - 1:
        reach = anchor + 1
        while reach + 1 < len(turns) and line_of_sight(blocked, turns[anchor], turns[reach + 1]):
            reach += 1
        kept.append(turns[reach])
        anchor = reach
    return kept


def path_length(points: Sequence[Point]) -> float:
    """The length in metres of a polyline."""
    return float(sum(math.dist(a, b) for a, b in itertools.pairwise(points)))


def plan_path(
    grid: OccupancyGrid,
    start: Point,
    goal: Point,
    *,
    robot_radius: float,
    unknown_is_free: bool = False,
    blocked: np.ndarray | None = None,
) -> list[Point] | None:
    """A collision-free polyline in metres from ``start`` to ``goal`` on ``grid``, or None.

    The polyline begins at ``start`` exactly, ends at ``goal`` exactly and passes through the
    centres of the cells A* kept after :func:`simplify`. ``unknown_is_free`` plans through
    unknown cells (optimistic, for exploration); otherwise they are walls. ``blocked`` may
    pass an already inflated array for ``grid`` to save the inflation.
    """
    if blocked is None:
        blocked = inflate(solid_cells(grid, unknown_is_free=unknown_is_free), robot_radius, grid.resolution)
    start_cell, goal_cell = grid.to_cell(*start), grid.to_cell(*goal)
    cells = astar(blocked, start_cell, goal_cell)
    if cells is None:
        return None
    cells = simplify(cells, blocked)
    points = [start] + [grid.to_world(r, c) for r, c in cells[1:-1]] + [goal]
    return [(float(x), float(y)) for x, y in points]


# --- Following -------------------------------------------------------------------------


@dataclass(frozen=True)
class FollowerSettings:
    """How :func:`follow_path` drives. Limits are the robot's; the follower plans with a
    fraction (``accel_share``) of its accelerations so the base's ramps can keep up."""

    max_linear: float
    max_angular: float
    max_linear_accel: float
    max_angular_accel: float
    #: Metres from the goal that count as arrived.
    goal_tolerance: float = 0.05
    #: Radians from the goal yaw that count as aligned.
    yaw_tolerance: float = 0.05
    #: Metres from an intermediate vertex at which the next segment begins.
    vertex_tolerance: float = 0.03
    #: Pure-pursuit look-ahead along the segment, metres.
    lookahead: float = 0.3
    #: Heading error (rad) above which the robot stops and turns on the spot ...
    turn_above: float = 0.35
    #: ... until the error is below this.
    aligned_below: float = 0.02
    accel_share: float = 0.5
    #: Slowest speeds worth commanding, so the last centimetres and degrees do not crawl.
    min_linear: float = 0.03
    min_angular: float = 0.08


@dataclass(frozen=True)
class FollowState:
    """Where the follower is along the path: heading for ``path[index]``; ``turning`` while
    it turns on the spot; ``done`` once at the goal (and its yaw)."""

    index: int = 1
    turning: bool = True
    done: bool = False


def _wrap(angle: float) -> float:
    return math.remainder(angle, math.tau)


def _turn_rate(error: float, settings: FollowerSettings) -> float:
    """Angular speed toward ``error`` that can still stop on it."""
    alpha = settings.accel_share * settings.max_angular_accel
    rate = max(settings.min_angular, min(settings.max_angular, math.sqrt(2 * alpha * abs(error))))
    return math.copysign(rate, error)


def follow_path(
    pose: tuple[float, float, float],
    path: Sequence[Point],
    state: FollowState,
    settings: FollowerSettings,
    *,
    goal_yaw: float | None = None,
) -> tuple[float, float, FollowState]:
    """One control step: the (linear, angular) target for a robot at ``pose`` (x, y, yaw)
    following ``path`` (its first point is where it started), and the next state.

    Targets stay within the limits in ``settings``. Once ``done``, targets are zero.
    """
    x, y, yaw = pose
    if state.done or len(path) < 2:
        return 0.0, 0.0, FollowState(len(path) - 1, False, True)
    index, turning = state.index, state.turning
    last = len(path) - 1
    while index < last and math.dist((x, y), path[index]) < settings.vertex_tolerance:
        index += 1
    goal_distance = math.dist((x, y), path[last])
    if index == last and goal_distance < settings.goal_tolerance:
        if goal_yaw is None:
            return 0.0, 0.0, FollowState(index, False, True)
        error = _wrap(goal_yaw - yaw)
        if abs(error) < settings.yaw_tolerance:
            return 0.0, 0.0, FollowState(index, False, True)
        return 0.0, _turn_rate(error, settings), FollowState(index, True, False)

    # Pure pursuit toward a carrot on the current segment, never beyond its end vertex.
    (ax, ay), (bx, by) = path[index - 1], path[index]
    sx, sy = bx - ax, by - ay
    seg = math.hypot(sx, sy)
    vertex_distance = math.dist((x, y), (bx, by))
    if seg > 1e-9:
        along = ((x - ax) * sx + (y - ay) * sy) / seg
        carrot_along = min(seg, max(0.0, along) + settings.lookahead)
        carrot = (ax + sx * carrot_along / seg, ay + sy * carrot_along / seg)
    else:
        carrot = (bx, by)
    if math.dist((x, y), carrot) < 1e-6:
        carrot = (bx, by)
    error = _wrap(math.atan2(carrot[1] - y, carrot[0] - x) - yaw)
    if turning and abs(error) < settings.aligned_below:
        turning = False
    elif not turning and abs(error) > settings.turn_above:
        turning = True
    if turning:
        return 0.0, _turn_rate(error, settings), FollowState(index, True, False)

    accel = settings.accel_share * settings.max_linear_accel
    linear = min(settings.max_linear, max(settings.min_linear, math.sqrt(2 * accel * vertex_distance)))
    linear *= max(0.0, math.cos(error))
    reach = max(math.dist((x, y), carrot), 1e-6)
    angular = 2.0 * linear * math.sin(error) / reach
    angular = max(-settings.max_angular, min(settings.max_angular, angular))
    return linear, angular, FollowState(index, False, False)
