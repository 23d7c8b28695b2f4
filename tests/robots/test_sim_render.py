"""The trajectory plot's event labels: readable, never on top of one another."""

from __future__ import annotations

import itertools
from typing import Any

import pytest
from matplotlib.text import Text

from wigwag.app import build_pipeline
from wigwag.robots.sim import SimRobot
from wigwag.robots.sim_render import EVENT_LABEL, trajectory_figure
from wigwag.sources.synthetic import SyntheticOperator
from wigwag.types import Velocity


@pytest.fixture(scope="module")
def demo_run() -> tuple[SimRobot, list[tuple[float, str]]]:
    """The embedded demo's drive (wigwag demo without its video): events crowd at its end."""
    pipeline = build_pipeline(SyntheticOperator(), robot="sim")
    summary = pipeline.run()
    assert isinstance(pipeline.actuation.robot, SimRobot)
    return pipeline.actuation.robot, list(summary.events)


def _labels(figure: Any) -> list[Text]:
    figure.canvas.draw()
    (axes,) = figure.axes
    return [text for text in axes.texts if text.get_gid() == EVENT_LABEL]


def _boxes(figure: Any) -> list[Any]:
    renderer = figure.canvas.get_renderer()
    # The text and its box only: the thin line to the point may cross other lines.
    return [Text.get_window_extent(label, renderer) for label in _labels(figure)]


@pytest.mark.slow
def test_the_demo_trajectorys_labels_do_not_overlap(
    demo_run: tuple[SimRobot, list[tuple[float, str]]],
) -> None:
    robot, events = demo_run
    figure = trajectory_figure(robot, title="robot trajectory", events=events)
    boxes = _boxes(figure)
    assert len(boxes) >= 5
    for (i, a), (j, b) in itertools.combinations(enumerate(boxes), 2):
        assert not a.overlaps(b), f"labels {i} and {j} overlap: {a} and {b}"


def test_every_demo_event_is_named_in_a_label_inside_the_axes(
    demo_run: tuple[SimRobot, list[tuple[float, str]]],
) -> None:
    robot, events = demo_run
    figure = trajectory_figure(robot, events=events)
    texts = "\n".join(label.get_text() for label in _labels(figure))
    for t, name in events:
        assert f"{name} ({t:.1f} s)" in texts or f"{name} \u00d7" in texts
    frame = figure.axes[0].get_window_extent()
    for box in _boxes(figure):
        assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1


def test_a_gesture_repeated_on_the_spot_is_one_label() -> None:
    robot = SimRobot()
    robot.execute(Velocity(linear=0.3, angular=0.0), 0.0)
    for step in range(1, 41):
        robot.update(step * 0.1)
    events = [(0.5, "forward"), (4.0, "left"), (4.05, "left"), (4.1, "left"), (4.15, "stop")]
    labels = [label.get_text() for label in _labels(trajectory_figure(robot, events=events))]
    assert labels == ["forward (0.5 s)", "left \u00d73 (4.0\u20134.1 s)\nstop (4.2 s)"]
