"""OrientedHandClassifier: a shape class renamed by where a finger points in the image."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wigwag.errors import ConfigError
from wigwag.learn.negatives import finger_code_strings
from wigwag.recognizers.oriented_hand import DirectionSplit, ExtremeRule, OrientedHandClassifier
from wigwag.recognizers.static_hand import StaticHandClassifier
from wigwag.skeletons import MP_HAND21
from wigwag.types import NOTHING

THUMB = DirectionSplit("thumb", "thumb_mcp", "thumb_tip", {"up": "thumb_up", "down": "thumb_down"})


def _hands(n: int, seed: int, *, thumb: bool) -> np.ndarray:
    """Rough hands (n, 21, 2), y down: a fist, or a fist whose thumb sticks out upwards."""
    rng = np.random.default_rng(seed)
    base = np.zeros((21, 2))
    base[MP_HAND21.index("middle_finger_mcp")] = (0.0, -1.0)
    for i, name in enumerate(MP_HAND21.joints):
        if name != "wrist" and name != "middle_finger_mcp":
            base[i] = (0.1 * (i % 5) - 0.2, -0.6 - 0.02 * i)
    if thumb:
        for j, name in enumerate(("thumb_cmc", "thumb_mcp", "thumb_ip", "thumb_tip")):
            base[MP_HAND21.index(name)] = (0.4, -0.5 - 0.4 * j)
    return base + rng.normal(0, 0.01, (n, 21, 2))


@pytest.fixture(scope="module")
def model() -> OrientedHandClassifier:
    points = np.concatenate([_hands(40, 0, thumb=False), _hands(40, 1, thumb=True)])
    labels = ["fist"] * 40 + ["thumb"] * 40
    base = StaticHandClassifier(hidden=(8,), n_models=1, max_iter=500, early_stopping=False).fit(
        points, labels
    )
    return OrientedHandClassifier(base, [THUMB])


def test_split_names_a_thumb_by_its_direction_in_the_image(model: OrientedHandClassifier) -> None:
    up = _hands(3, 2, thumb=True)
    down = up * np.array([1.0, -1.0])  # upside down: the same shape
    sideways = up[..., ::-1] * np.array([1.0, -1.0])  # a quarter turn
    assert model.predict(up).tolist() == ["thumb_up"] * 3
    assert model.predict(down).tolist() == ["thumb_down"] * 3
    assert model.predict(sideways).tolist() == [NOTHING] * 3
    assert model.predict(_hands(2, 3, thumb=False)).tolist() == ["fist"] * 2


def test_classes_replace_the_split_class_by_its_names(model: OrientedHandClassifier) -> None:
    assert model.classes_.tolist() == ["fist", "thumb_up", "thumb_down", "none"]
    proba = model.predict_proba(_hands(4, 4, thumb=True))
    assert proba.shape == (4, 4)
    assert np.allclose(proba.sum(axis=1), 1.0)


def test_rule_names_its_shape_whatever_the_model_says(model: OrientedHandClassifier) -> None:
    hands = _hands(2, 5, thumb=True)
    (code,) = set(finger_code_strings(hands).tolist())  # whatever the angle rule reads here
    ruled = OrientedHandClassifier(model.base, [THUMB], [ExtremeRule("fist", code, "thumb_tip", 0.3)])
    assert ruled.predict(hands).tolist() == ["fist"] * 2
    other = "1" + code[1:] if code[0] == "0" else "0" + code[1:]
    unruled = OrientedHandClassifier(model.base, [THUMB], [ExtremeRule("fist", other, "thumb_tip", 0.3)])
    assert unruled.predict(hands).tolist() == ["thumb_up"] * 2


def test_oriented_model_round_trips_through_its_file(model: OrientedHandClassifier, tmp_path: Path) -> None:
    ruled = OrientedHandClassifier(model.base, [THUMB], [ExtremeRule("thumb", "10000", "thumb_tip", 0.4)])
    copy = OrientedHandClassifier.load(ruled.save(tmp_path / "m.npz"))
    hands = np.concatenate([_hands(3, 6, thumb=True), _hands(3, 7, thumb=False)])
    assert copy.predict(hands).tolist() == ruled.predict(hands).tolist()
    assert copy.classes_.tolist() == ruled.classes_.tolist()


def test_split_of_an_unknown_class_or_joint_is_refused(model: OrientedHandClassifier) -> None:
    with pytest.raises(ConfigError, match="does not have"):
        OrientedHandClassifier(model.base, [DirectionSplit("palm", "thumb_mcp", "thumb_tip", {"up": "x"})])
    with pytest.raises(ConfigError, match="unknown hand joint"):
        DirectionSplit("thumb", "thumb_mcp", "thumb_nail", {"up": "x"}).validate()
    with pytest.raises(ConfigError, match="one finger"):
        DirectionSplit("thumb", "thumb_tip", "thumb_mcp", {"up": "x"}).validate()
    with pytest.raises(ConfigError, match="tolerance"):
        DirectionSplit("thumb", "thumb_mcp", "thumb_tip", {"up": "x"}, tolerance=120.0).validate()


def test_damaged_oriented_model_file_names_the_file(model: OrientedHandClassifier, tmp_path: Path) -> None:
    path = model.save(tmp_path / "m.npz")
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files if k != "base.mean"}
    np.savez(tmp_path / "broken.npz", **arrays)
    with pytest.raises(ConfigError, match=r"broken\.npz"):
        OrientedHandClassifier.load(tmp_path / "broken.npz")


def _index_hand(hooked: bool) -> np.ndarray:
    """One hand (1, 21, 2) with the index finger pointing up, straight or hooked at its PIP."""
    hand = _hands(1, 8, thumb=False)[0]
    mcp = hand[MP_HAND21.index("index_finger_mcp")]
    for j, name in enumerate(("index_finger_pip", "index_finger_dip", "index_finger_tip"), start=1):
        step = (0.0, -0.4 * j) if not hooked or j == 1 else (0.3 * (j - 1), -0.4)
        hand[MP_HAND21.index(name)] = mcp + np.array(step)
    return hand[None]


def test_split_with_max_bend_names_a_straight_finger_only() -> None:
    split = DirectionSplit(
        "pointing", "index_finger_mcp", "index_finger_tip", {"up": "pointing_up"}, max_bend=30.0
    )
    straight, hooked = _index_hand(False), _index_hand(True)
    assert split.direction_names(split.columns(straight)).tolist() == ["pointing_up"]
    assert split.direction_names(split.columns(hooked)).tolist() == [""]


def test_split_limits_on_shape_features_withhold_the_name() -> None:
    hand = _index_hand(False)
    strict = DirectionSplit(
        "pointing",
        "index_finger_mcp",
        "index_finger_tip",
        {"up": "pointing_up"},
        limits={"index_finger_tip_to_wrist": 0.1},
    )
    assert strict.direction_names(strict.columns(hand)).tolist() == [""]


def test_codes_make_a_class_answered_with_another_finger_code_nothing(model: OrientedHandClassifier) -> None:
    hands = _hands(3, 9, thumb=False)
    (code,) = set(finger_code_strings(hands).tolist())
    other = "11111" if code != "11111" else "00000"
    assert (
        OrientedHandClassifier(model.base, [THUMB], codes={"fist": [code]}).predict(hands).tolist()
        == ["fist"] * 3
    )
    gated = OrientedHandClassifier(model.base, [THUMB], codes={"fist": [other]})
    assert gated.predict(hands).tolist() == [NOTHING] * 3
