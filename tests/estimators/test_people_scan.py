"""MultiPose's tile sweep (people_scan.TileSweep): which tile the detector looks at next, and
the turns it skips because the tile can show nothing new (issue 27, cost)."""

from __future__ import annotations

import numpy as np
import pytest

from wigwag.estimators import MultiPose
from wigwag.estimators.people_scan import TileSweep, tile_views
from wigwag.skeletons import MP_POSE33
from wigwag.types import Frame, Skeleton

WIDTH, HEIGHT = 640, 360


def _frame(seed: int = 0) -> np.ndarray:
    """A textured synthetic frame (noise), so that any shift of its pixels shows."""
    return np.random.default_rng(seed).integers(0, 256, (HEIGHT, WIDTH, 3), dtype=np.uint8)


def _body(box: tuple[float, float, float, float]) -> Skeleton:
    """A synthetic skeleton whose seen points span ``box`` (pixels of the frame)."""
    points = np.zeros((len(MP_POSE33), 3))
    points[:, 0] = np.linspace(box[0], box[2], len(MP_POSE33)) / WIDTH
    points[:, 1] = np.linspace(box[1], box[3], len(MP_POSE33)) / HEIGHT
    return Skeleton(
        layout=MP_POSE33, points=points, scores=np.ones(len(MP_POSE33)), image_size=(WIDTH, HEIGHT)
    )


def _sweep(sweep: TileSweep, rgb: np.ndarray, turns: int, tracked: list[Skeleton] | None = None) -> list[int]:
    """The indices of the tiles looked at in ``turns`` turns."""
    looked = []
    for _ in range(turns):
        turn = sweep._turn % len(sweep.tiles)
        if sweep.next_due(rgb, tracked or []):
            looked.append(turn)
    return looked


def test_every_tile_is_looked_at_in_turn_while_the_frame_changes() -> None:
    sweep = TileSweep()
    first = _frame(0)
    assert sweep.all_tiles(first) == tile_views(WIDTH, HEIGHT)
    count = len(sweep.tiles)
    looked = [index for turn in range(2 * count) for index in _sweep(sweep, _frame(turn + 1), 1)]
    assert len(looked) == 2 * count and sweep.skipped_unchanged == 0


def test_a_tile_whose_pixels_did_not_change_is_skipped_and_a_changed_one_is_not() -> None:
    sweep = TileSweep()
    still = _frame(0)
    sweep.all_tiles(still)
    count = len(sweep.tiles)
    assert _sweep(sweep, still, count) == [] and sweep.skipped_unchanged == count
    # A newcomer walks into the first tile: a bright square a quarter of its side.
    moved = still.copy()
    left, top, side = sweep.tiles[0]
    moved[top : top + side // 4, left : left + side // 4] = 255
    looked = _sweep(sweep, moved, count)
    assert 0 in looked and all(_overlaps(sweep.tiles[index], (left, top, side // 4)) for index in looked), (
        looked
    )


def test_compression_noise_of_a_few_levels_is_not_a_change() -> None:
    sweep = TileSweep()
    still = _frame(0)
    sweep.all_tiles(still)
    noisy = np.clip(still.astype(int) + np.random.default_rng(9).integers(-6, 7, still.shape), 0, 255)
    assert _sweep(sweep, noisy.astype(np.uint8), len(sweep.tiles)) == []


def test_after_a_loss_every_tile_is_looked_at_again_changed_or_not() -> None:
    sweep = TileSweep()
    still = _frame(0)
    sweep.all_tiles(still)
    sweep.forget()
    assert len(_sweep(sweep, still, len(sweep.tiles))) == len(sweep.tiles)
    assert _sweep(sweep, still, len(sweep.tiles)) == []


def test_a_tile_inside_a_tracked_persons_seen_points_is_skipped() -> None:
    sweep = TileSweep()
    sweep.all_tiles(_frame(0))
    near = _body((0.0, 0.0, 400.0, 360.0))  # a person filling the frame's left part
    changed = _frame(1)
    looked = _sweep(sweep, changed, len(sweep.tiles), [near])
    covered = [i for i, (left, top, side) in enumerate(sweep.tiles) if left + side <= 400]
    assert covered and sweep.skipped_covered == len(covered)
    assert set(looked) == set(range(len(sweep.tiles))) - set(covered)


def test_a_new_frame_size_gives_its_own_tiles() -> None:
    sweep = TileSweep()
    sweep.all_tiles(_frame(0))
    wide = np.zeros((720, 1280, 3), np.uint8)
    assert sweep.next_due(wide, []) == [tile_views(1280, 720)[0]]
    assert TileSweep(()).next_due(wide, []) == []


def _overlaps(tile: tuple[int, int, int], square: tuple[int, int, int]) -> bool:
    (left, top, side), (x, y, size) = tile, square
    return left < x + size and x < left + side and top < y + size and y < top + side


def test_multipose_looks_at_no_tile_of_a_still_video_after_its_first_frame(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Synthetic: a still noise frame (nobody in it), given ten times as a video.
    estimator = MultiPose(max_people=2)
    tiles: list[int] = []
    detect_in = estimator._detect_in

    def counted(rgb: np.ndarray, threshold: float) -> object:
        tiles.append(int(threshold == estimator.scan_confidence))
        return detect_in(rgb, threshold)

    monkeypatch.setattr(estimator, "_detect_in", counted)
    still = _frame(0)
    try:
        for index in range(10):
            assert estimator.estimate(Frame(t=index / 30, index=index, image=still)) == []
            if index == 0:
                assert sum(tiles) == len(tile_views(WIDTH, HEIGHT))
                tiles.clear()
    finally:
        estimator.close()
    # The views still run on every frame while nobody is tracked; every tile's turn passed.
    assert len(tiles) == 9 and sum(tiles) == 0
