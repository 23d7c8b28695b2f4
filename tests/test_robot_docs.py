"""The robot options page is made from the options models, and says what each option means."""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Annotated

import pytest

from wigwag import robot_docs
from wigwag.robot_docs import GENERATED_BEGIN, GENERATED_END, robot_options_markdown, update_page
from wigwag.robots import LogRobot, base
from wigwag.robots.base import Option
from wigwag.robots.kinds import robot_option_meanings, robot_options_model

PAGE = Path(__file__).resolve().parents[1] / "docs" / "robot_options.md"


def test_the_shipped_page_is_what_the_models_give(tmp_path: Path) -> None:
    copy = tmp_path / "robot_options.md"
    copy.write_text(PAGE.read_text(encoding="utf-8"), encoding="utf-8")
    changed = update_page(copy)
    assert not changed, (
        'docs/robot_options.md is out of date: run python -c "from wigwag.robot_docs import '
        "update_page; update_page('docs/robot_options.md')\""
    )


@pytest.mark.parametrize("robot", ["sim", "log", "ros2"])
def test_every_option_of_every_robot_is_on_the_page(robot: str) -> None:
    text = robot_options_markdown()
    section = text.split(f"## `{robot}`", 1)[1].split("\n## ", 1)[0]
    for name in robot_options_model(robot).model_fields:
        assert f"| `{name}` |" in section


def test_the_table_gives_type_and_default() -> None:
    assert "| `waypoints` | `Mapping[str, Sequence[float]] or null` | `null` |" in robot_options_markdown()
    assert '| `namespace` | `str` | `"/"` |' in robot_options_markdown()


class UnexplainedRobot(LogRobot):
    """A back end whose second option says no meaning."""

    def __init__(self, *, history: Annotated[int, Option("Commands kept.")] = 10, speed: float = 1.0) -> None:
        super().__init__(history=history)


def test_an_option_without_a_meaning_is_an_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(base, "ROBOTS", base.ROBOTS.copy())
    base.ROBOTS.register("unexplained", UnexplainedRobot)
    monkeypatch.setitem(robot_docs.ROBOT_SUMMARIES, "unexplained", "A robot that says too little.")
    with pytest.raises(ValueError, match=r"out of date: unexplained\.speed: no meaning written$"):
        robot_options_markdown()


def test_the_meanings_are_the_back_ends_own() -> None:
    from wigwag.robots.sim import SimRobot

    assert robot_option_meanings("sim")["max_linear"] == "Clamp on the forward speed (m/s)."
    # The simulator declares its options in its options dataclass, which its class names.
    assert "Option('Clamp on the forward speed (m/s).')" in str(inspect.signature(SimRobot.options_type))


def test_a_page_without_the_markers_is_refused(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text("# nothing here\n", encoding="utf-8")
    with pytest.raises(ValueError, match="missing"):
        update_page(page)


def test_update_page_keeps_the_hand_written_parts(tmp_path: Path) -> None:
    page = tmp_path / "page.md"
    page.write_text(f"intro\n{GENERATED_BEGIN}\nSTALE TEXT\n{GENERATED_END}\noutro\n", encoding="utf-8")
    assert update_page(page)
    text = page.read_text(encoding="utf-8")
    assert text.startswith("intro\n") and text.endswith(f"{GENERATED_END}\noutro\n")
    assert "STALE TEXT" not in text and "## `ros2`" in text
