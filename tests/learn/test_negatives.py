"""The negatives library: build, save and load, which rows a model gets, and the CLI around it."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from tests.recognizers.test_finger_code import synthetic_hand
from wigwag.cli import app
from wigwag.errors import ConfigError, SourceError, WigwagError
from wigwag.learn.datasets import append_takahashi_rows, read_landmark_dataset
from wigwag.learn.negatives import NegativeLibrary, build_negatives, file_digest, select_negatives
from wigwag.learn.open_set import leave_out_groups
from wigwag.learn.training import train_model
from wigwag.recognizers.static_hand import StaticHandClassifier
from wigwag.types import NOTHING

#: The user's gestures, and other people's hands: "five" is an open hand (the user's open),
#: the rest are shapes the user never taught.
GESTURES = {"open": "11111", "fist": "00000", "point": "01000"}
OTHERS = {"five": "11111", "horns": "01001", "vee": "01100", "pinky": "00001"}


def _write(path: Path, shapes: dict[str, str], rows: int, seed: int) -> Path:
    rng = np.random.default_rng(seed)
    for label, code in shapes.items():
        hands = synthetic_hand(code)[None] + rng.normal(0.0, 0.02, (rows, 21, 2))
        append_takahashi_rows(path, label, hands - hands[:, :1])
    return path


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    return {
        "mine": _write(tmp_path / "mine.csv", GESTURES, 60, 0),
        "others": _write(tmp_path / "others.csv", OTHERS, 40, 1),
    }


@pytest.fixture
def library(files: dict[str, Path]) -> NegativeLibrary:
    return build_negatives([files["mine"], files["others"]])


def test_a_library_holds_every_row_with_its_source_and_class_and_survives_a_round_trip(
    library: NegativeLibrary, tmp_path: Path
) -> None:
    assert len(library) == 3 * 60 + 4 * 40
    assert [s.rows for s in library.sources] == [180, 160]
    assert [s.name.split("/")[-1] for s in library.sources] == ["mine.csv", "others.csv"]
    assert len(set(library.class_names().tolist())) == 7
    assert library.class_name(len(library) - 1) == f"{library.sources[1].name}:pinky"
    loaded = NegativeLibrary.load(library.save(tmp_path / "lib.npz"))
    assert loaded.labels.tolist() == library.labels.tolist()
    assert loaded.source_index.tolist() == library.source_index.tolist()
    assert np.allclose(loaded.points, library.points, atol=1e-6)
    assert loaded.sources == library.sources


def test_the_training_file_and_the_models_own_shapes_are_left_out(
    library: NegativeLibrary, files: dict[str, Path], tmp_path: Path
) -> None:
    mine = read_landmark_dataset(files["mine"])
    # A copy elsewhere is still the same file: its digest says so.
    copy = tmp_path / "elsewhere" / "copy.csv"
    copy.parent.mkdir()
    shutil.copy(files["mine"], copy)
    chosen = select_negatives(library, mine.points, mine.labels, exclude_digests=[file_digest(copy)], cap=10)
    assert chosen.dropped_sources == [library.sources[0].name]
    assert [name.split(":")[1] for name in chosen.dropped_own] == ["five"]
    assert list(chosen.dropped_own.values()) == [["open"]]
    assert sorted(name.split(":")[1] for name in chosen.classes) == ["horns", "pinky", "vee"]
    assert len(chosen.points) == 30  # capped at 10 rows a class
    by_name = select_negatives(
        library, mine.points, mine.labels, exclude_paths=[files["mine"]], keep_out=["vee"]
    )
    assert [name.split(":")[1] for name in by_name.kept_out] == ["vee"]
    assert by_name.summary()["rows"] == 2 * 40


def test_a_model_trained_with_negatives_says_nothing_to_a_shape_it_never_learnt(
    library: NegativeLibrary, files: dict[str, Path]
) -> None:
    mine = read_landmark_dataset(files["mine"])
    result = train_model(mine, split="all", negatives=library, n_models=1)
    assert result.negatives is not None and result.negatives.dropped_sources  # its own file
    model = result.model
    assert model.predict(synthetic_hand("01001")[None]).tolist() == [NOTHING]
    assert model.predict(synthetic_hand("11111")[None]).tolist() == ["open"]


def test_bad_inputs_give_a_clear_error(tmp_path: Path, files: dict[str, Path]) -> None:
    with pytest.raises(SourceError, match="no such file"):
        build_negatives([tmp_path / "absent.csv"])
    broken = tmp_path / "broken.csv"
    broken.write_text("0,1,2\n")
    with pytest.raises(SourceError, match="label names were looked for"):
        build_negatives([broken])
    with pytest.raises(WigwagError, match="no sources"):
        build_negatives([])
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(ConfigError, match=r"garbage\.npz"):
        NegativeLibrary.load(garbage)
    mine = read_landmark_dataset(files["mine"])
    model = (
        StaticHandClassifier(n_models=1, hidden=(4,)).fit(mine.points, mine.labels).save(tmp_path / "m.npz")
    )
    with pytest.raises(ConfigError, match="not a wigwag negatives library"):
        NegativeLibrary.load(model)


def test_a_library_whose_arrays_disagree_with_its_metadata_is_refused(
    library: NegativeLibrary, tmp_path: Path
) -> None:
    path = library.save(tmp_path / "lib.npz")
    with np.load(path, allow_pickle=False) as archive:
        arrays = dict(archive)
    arrays["source"] = np.zeros_like(arrays["source"])  # every row claims the first source
    np.savez(path, **arrays)
    with pytest.raises(ConfigError, match="declares 180 rows but holds 340"):
        NegativeLibrary.load(path)


def test_leave_out_groups_deal_classes_round_robin() -> None:
    assert leave_out_groups(["a", "b", "c"], 1) == [["a"], ["b"], ["c"]]
    assert leave_out_groups(list("abcde"), 2) == [["a", "d"], ["b", "e"], ["c"]]


# -- the commands ------------------------------------------------------------------------------


def test_negatives_build_then_train_reports_the_negatives_and_the_model_records_them(
    files: dict[str, Path], tmp_path: Path
) -> None:
    runner = CliRunner()
    lib = tmp_path / "lib.npz"
    built = runner.invoke(app, ["negatives", "build", "--out", str(lib), "--from", str(files["mine"]),
                                "--from", str(files["others"])])  # fmt: skip
    assert built.exit_code == 0, built.output
    # The console wraps at 80 columns, where the temporary paths' lengths put the breaks.
    assert "340 hands of 7 classes" in " ".join(built.output.split())
    model = tmp_path / "m.npz"
    trained = runner.invoke(app, ["train", str(files["mine"]), "--out", str(model), "--negatives", str(lib),
                                  "--keep-out", "pinky"])  # fmt: skip
    assert trained.exit_code == 0, trained.output
    said = " ".join(trained.output.split())
    assert "negatives: 80 rows of 2 classes" in said
    assert "left out as the training data's own file" in said
    assert "dropped as the model's own shapes" in said and "five" in said
    assert "kept out by name" in said
    meta = StaticHandClassifier.load(model).meta_["trained_on"]["negatives"]
    assert meta["rows"] == 80 and meta["library"] == str(lib)
    assert [name.split(":")[1] for name in meta["dropped_as_own_shape"]] == ["five"]


def test_train_without_a_library_of_ones_own_takes_the_shipped_one(
    files: dict[str, Path], tmp_path: Path
) -> None:
    result = CliRunner().invoke(app, ["train", str(files["mine"]), "--out", str(tmp_path / "m.npz")])
    assert result.exit_code == 0, result.output
    assert "from the shipped library" in " ".join(result.output.split())
    named = CliRunner().invoke(
        app, ["train", str(files["mine"]), "--out", str(tmp_path / "m.npz"), "--negatives", "hand_negatives"]
    )
    assert named.exit_code == 0 and "from the shipped library" in " ".join(named.output.split())
    off = CliRunner().invoke(
        app, ["train", str(files["mine"]), "--out", str(tmp_path / "m.npz"), "--no-negatives"]
    )
    assert "negatives: none (--no-negatives)" in off.output


def test_train_refuses_a_corrupt_library_without_a_traceback(files: dict[str, Path], tmp_path: Path) -> None:
    lib = tmp_path / "lib.npz"
    lib.write_bytes(b"not a library")
    result = CliRunner().invoke(app, ["train", str(files["mine"]), "--out", str(tmp_path / "m.npz"),
                                      "--negatives", str(lib)])  # fmt: skip
    assert result.exit_code == 2
    assert "lib.npz" in result.output and "Traceback" not in result.output
    both = CliRunner().invoke(app, ["train", str(files["mine"]), "--out", str(tmp_path / "m.npz"),
                                    "--negatives", str(lib), "--no-negatives"])  # fmt: skip
    assert both.exit_code == 2 and "contradict" in both.output


def test_eval_open_set_leaves_each_class_out_and_prints_json(files: dict[str, Path], tmp_path: Path) -> None:
    runner = CliRunner()
    lib = tmp_path / "lib.npz"
    assert runner.invoke(app, ["negatives", "build", "--out", str(lib), "--from", str(files["mine"]),
                               "--from", str(files["others"])]).exit_code == 0  # fmt: skip
    result = runner.invoke(app, ["eval", str(files["mine"]), "--open-set", "--negatives", str(lib), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.output)
    assert sorted(report["per_class"]) == ["fist", "open", "point"]
    for row in report["per_class"].values():
        assert 0.0 <= row["false_accept_rate"] <= 1.0 and 0.0 <= row["known_accuracy"] <= 1.0
        assert set(row["shape_duplicate_of"]) == {"same_finger_code", "closed_set_confusion"}
    # Negatives never come from the evaluated file: only the other source is used.
    for group in report["groups"]:
        assert group["negatives"]["dropped_sources"] == [
            report["groups"][0]["negatives"]["dropped_sources"][0]
        ]
    table = runner.invoke(app, ["eval", str(files["mine"]), "--open-set", "--negatives", str(lib)])
    assert table.exit_code == 0 and "false accepts" in table.output
    refused = runner.invoke(app, ["eval", str(files["mine"]), "--open-set", "--model", str(lib)])
    assert refused.exit_code == 2 and "leave out --model" in refused.output
    assert runner.invoke(app, ["eval", str(files["mine"])]).exit_code == 2
