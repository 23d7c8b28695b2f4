"""The models wigwag ships: loaded by name, carded, licensed, small, and rebuilt from the
shared data to the same answers (the rebuild tests skip without ../shared/data)."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from wigwag.checks import gesture_vocabulary
from wigwag.cli import app
from wigwag.learn.shipped import FIGURE_KINDS, build, models_page, recipes
from wigwag.models import (
    NEGATIVES_LIBRARY,
    is_model,
    model_card,
    models_folder,
    resolve_model,
    shipped_models,
    shipped_negatives,
)

ROOT = Path(__file__).resolve().parents[2]
#: Licences under which a model trained on the data may ship (the project's rule).
SHIPPABLE = {"Apache-2.0", "MIT", "CC-BY-4.0"}
#: Data with no licence file, or one whose terms bind what is derived: never trained on.
NOT_SHIPPABLE = ("asl_jjocram", "sfinge3d", "natops", "hagrid_photos", "coco_people", "street_multi_person")


def _shipped() -> dict[str, Path]:
    library = shipped_negatives()
    return shipped_models() | ({} if library is None else {NEGATIVES_LIBRARY: library})


def test_every_recipe_has_its_file_in_the_package_and_every_file_a_recipe() -> None:
    assert set(_shipped()) == set(recipes())


@pytest.mark.parametrize("name", sorted(recipes()))
def test_each_shipped_model_has_a_card_of_licensed_inputs_and_marked_figures(name: str) -> None:
    card = model_card(_shipped()[name])
    assert card["name"] == name and card["summary"] and card["command"].startswith("make models")
    assert card["inputs"], "a card names the data the model came from"
    for item in card["inputs"]:
        assert item["licence"] in SHIPPABLE, item
        assert not any(banned in item["path"] for banned in NOT_SHIPPABLE), item
        assert len(item["sha256"]) == 64
    assert card["figures"], "a card gives the model's figures"
    assert {figure["kind"] for figure in card["figures"]} <= set(FIGURE_KINDS)
    assert any(figure["kind"] == "unseen" for figure in card["figures"]), "measured on data it never saw"


def test_shipped_models_load_by_name_as_run_loads_them() -> None:
    for name in shipped_models():
        assert is_model(name)
        assert Path(resolve_model(name)).is_file()
        assert gesture_vocabulary(name) == model_card(shipped_models()[name])["recognises"]


def test_a_name_with_a_suffix_is_a_path_never_a_shipped_model(tmp_path: Path) -> None:
    assert not is_model("marshalling") and not is_model("seed002")
    assert is_model(tmp_path / "mine.npz")
    for name in shipped_models():
        assert resolve_model(f"{name}.npz") == f"{name}.npz"


def test_all_shipped_models_together_stay_well_under_10_mb() -> None:
    total = sum(path.stat().st_size for path in _shipped().values())
    assert total < 10 * 2**20 / 2, f"{total} bytes"


def test_the_models_page_is_what_the_cards_say() -> None:
    page = (ROOT / "docs" / "models.md").read_text(encoding="utf-8")
    assert page == models_page(models_folder()), "docs/models.md differs from the cards: run `make models`"


def test_notice_attributes_every_source_a_shipped_model_trained_on() -> None:
    notice = (ROOT / "NOTICE").read_text(encoding="utf-8")
    for path in _shipped().values():
        for item in model_card(path)["inputs"]:
            folder = "/".join(item["path"].split("/")[:2])
            assert folder in notice, f"NOTICE does not attribute {folder}"


def test_list_shows_the_models_and_show_prints_a_card() -> None:
    listed = CliRunner().invoke(app, ["list", "models"])
    assert listed.exit_code == 0
    flat = " ".join(listed.output.split())
    for name in shipped_models():
        assert name in flat
    assert "not shipped" in flat and "asl_jjocram" in flat
    for name in _shipped():
        shown = CliRunner().invoke(app, ["show", name])
        assert shown.exit_code == 0, shown.output
        assert "SHA-256" in shown.output and "unseen" in shown.output


@pytest.mark.realdata
@pytest.mark.parametrize("name", sorted(recipes()))
def test_a_rebuild_from_the_shared_data_answers_as_the_shipped_file(
    name: str, shared_data: Path, tmp_path: Path
) -> None:
    root = shared_data
    recipe = recipes()[name]
    rebuilt = build(recipe, root, tmp_path / f"{name}.npz", measure=False)
    shipped = _shipped()[name]
    assert recipe.sample(root, rebuilt) == recipe.sample(root, shipped)
    assert model_card(rebuilt)["inputs"] == model_card(shipped)["inputs"], "the data changed since a build"


@pytest.mark.parametrize("name", sorted(recipes()))
def test_check_by_name_builds_each_shipped_model_as_run_would(name: str) -> None:
    result = CliRunner().invoke(app, ["check", name])
    assert result.exit_code == 0, result.output
    assert f"models/{name}.npz: valid" in " ".join(result.output.split()).replace("/ ", "/")
