"""How DTW distances are computed (one thread or all cores) never changes the answers."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from wigwag.errors import ConfigError
from wigwag.recognizers.sequence import DTWNearestNeighbor, create_sequence_recognizer, dtw_distance_matrix
from wigwag.recognizers.sequence.dtw import PARALLEL_MIN_CELLS, choose_parallel


def _sequences(n: int, seed: int, width: int = 3) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.normal(size=(int(rng.integers(20, 40)), width)) for _ in range(n)]


@pytest.mark.parametrize("dependent", [True, False])
@pytest.mark.parametrize("window", [None, 4])
def test_serial_parallel_and_auto_distances_are_identical(dependent: bool, window: int | None) -> None:
    a, b = _sequences(5, 0), _sequences(40, 1)
    serial = dtw_distance_matrix(a, b, window=window, dependent=dependent, parallel="serial")
    for choice in ("parallel", "auto"):
        other = dtw_distance_matrix(a, b, window=window, dependent=dependent, parallel=choice)
        np.testing.assert_array_equal(other, serial)


def test_auto_gives_the_serial_labels_and_probabilities() -> None:
    train, query = _sequences(60, 2), _sequences(12, 3)
    labels = [f"g{i % 4}" for i in range(len(train))]
    X, lengths = np.vstack(train), [len(s) for s in train]
    Xq, lq = np.vstack(query), [len(s) for s in query]
    serial = DTWNearestNeighbor(parallel="serial").fit(X, labels, lengths)
    auto = DTWNearestNeighbor(parallel="auto").fit(X, labels, lengths)
    assert auto.scale_ == serial.scale_
    np.testing.assert_array_equal(auto.predict_proba(Xq, lq), serial.predict_proba(Xq, lq))
    assert list(auto.predict(Xq, lq)) == list(serial.predict(Xq, lq))


def test_small_work_or_a_loaded_machine_stays_on_one_thread() -> None:
    big = 10 * PARALLEL_MIN_CELLS
    assert choose_parallel(big, cores=2, load=0.5)
    assert not choose_parallel(big, cores=2, load=4.0)  # busy: threads would only queue
    assert not choose_parallel(PARALLEL_MIN_CELLS / 2, cores=2, load=0.0)  # too little work
    assert not choose_parallel(big, cores=1, load=0.0)


def test_the_automatic_choice_is_logged_at_debug(caplog: pytest.LogCaptureFixture) -> None:
    import wigwag.recognizers.sequence.dtw as dtw

    dtw._last_auto = None
    with caplog.at_level(logging.DEBUG, logger="wigwag.recognizers.sequence.dtw"):
        dtw_distance_matrix(_sequences(1, 4), _sequences(3, 5))
    assert any("DTW distances on one thread" in r.getMessage() for r in caplog.records)


def test_an_unknown_parallel_choice_is_a_config_error() -> None:
    X, lengths = np.vstack(_sequences(4, 6)), [len(s) for s in _sequences(4, 6)]
    with pytest.raises(ConfigError, match="parallel must be one of auto, serial, parallel"):
        create_sequence_recognizer("dtw", parallel="threads").fit(X, ["a", "b", "a", "b"], lengths)


def test_auto_on_an_idle_machine_uses_all_cores_and_gives_the_same_distances(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    import wigwag.recognizers.sequence.dtw as dtw

    monkeypatch.setattr(dtw, "_usable_cores", lambda: 4)
    monkeypatch.setattr(dtw, "_load", lambda: 0.2)
    monkeypatch.setattr(dtw, "PARALLEL_MIN_CELLS", 1)
    dtw._last_auto = None
    a, b = _sequences(3, 7), _sequences(30, 8)
    with caplog.at_level(logging.DEBUG, logger="wigwag.recognizers.sequence.dtw"):
        auto = dtw_distance_matrix(a, b, parallel="auto")
    assert any("DTW distances on all cores" in r.getMessage() for r in caplog.records)
    np.testing.assert_array_equal(auto, dtw_distance_matrix(a, b, parallel="serial"))
