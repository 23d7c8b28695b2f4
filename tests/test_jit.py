"""The compiled-kernel switch, its cache location and warm-up."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from wigwag import jit
from wigwag.errors import WigwagError


def test_the_cache_goes_to_the_users_numba_cache_dir_when_set(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("NUMBA_CACHE_DIR", "/somewhere/numba")
    assert jit.cache_dir() == Path("/somewhere/numba")


def test_the_cache_defaults_to_the_user_cache_folder(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert jit.cache_dir() == tmp_path / "wigwag" / "numba"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert jit.cache_dir() == Path.home() / ".cache" / "wigwag" / "numba"


def test_disabled_turns_the_jit_off_inside_the_block_only() -> None:
    before = jit.ENABLED
    with jit.disabled():
        assert jit.ENABLED is False
    assert jit.ENABLED is before


def test_warm_up_calls_the_stages_warm_up_and_skips_the_others() -> None:
    calls: list[str] = []

    class Stage:
        def warm_up(self) -> None:
            calls.append("warmed")

    jit.warm_up(Stage(), object(), None)
    assert calls == (["warmed"] if jit.ENABLED else [])
    with jit.disabled():
        jit.warm_up(Stage())
    assert len(calls) <= 1


def test_a_missing_numba_is_a_wigwag_error_naming_the_way_out(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(jit, "_numba", None)
    monkeypatch.setitem(sys.modules, "numba", None)  # import numba now raises ImportError
    with pytest.raises(WigwagError, match="WIGWAG_NO_JIT=1"):
        jit.Kernel(lambda: 0).compiled  # noqa: B018


def _run(code: str, **env: str) -> dict[str, object]:
    environment = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"} | env
    done = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True, env=environment
    )
    result: dict[str, object] = json.loads(done.stdout)
    return result


@pytest.mark.subprocess
def test_no_jit_runs_the_reference_path_without_importing_numba() -> None:
    code = (
        "import json, sys, numpy as np; from wigwag import jit; from wigwag.app import load_gestures\n"
        "t = load_gestures('marshalling'); t.warm_up(); t.predict(np.zeros((3, 4)))\n"
        "print(json.dumps({'enabled': jit.ENABLED, 'numba': 'numba' in sys.modules}))"
    )
    assert _run(code, WIGWAG_NO_JIT="1") == {"enabled": False, "numba": False}


@pytest.mark.subprocess
def test_numba_caches_under_the_wigwag_default_and_a_user_setting_wins(tmp_path: Path) -> None:
    code = (
        "import json, os; from wigwag import jit; jit._import_numba()\n"
        "import numba\n"
        "print(json.dumps({'env': os.environ['NUMBA_CACHE_DIR'], 'numba': numba.config.CACHE_DIR}))"
    )
    default = _run(code, XDG_CACHE_HOME=str(tmp_path))
    assert default == {"env": str(tmp_path / "wigwag" / "numba")} | {
        "numba": str(tmp_path / "wigwag" / "numba")
    }
    mine = _run(code, NUMBA_CACHE_DIR=str(tmp_path / "mine"))
    assert mine == {"env": str(tmp_path / "mine"), "numba": str(tmp_path / "mine")}


# A keypoint source of one MP_HAND21 hand per frame, for the hands path without MediaPipe.
_HAND_FRAMES = """
import json, sys
import numpy as np
from wigwag.skeletons import MP_HAND21
from wigwag.sources.base import SourceBase
from wigwag.types import Frame, Skeleton

class HandFrames(SourceBase):
    name, fps, keypoints = "hands", 15.0, True

    def __init__(self, count):
        self.rng, self.index, self.count = np.random.default_rng(0), 0, count

    def read(self):
        if self.index >= self.count:
            return None
        points = self.rng.normal(0.5, 0.1, (21, 3))
        hand = Skeleton(MP_HAND21, points, np.ones(21), handedness="right", image_size=(640, 480))
        self.index += 1
        return Frame(t=self.index / 15.0, index=self.index, skeletons=(hand,))
"""

_LOADED = "print(json.dumps(sorted(m for m in ('numba', 'llvmlite') if m in sys.modules)))"


def _loaded(code: str) -> list[str]:
    environment = {k: v for k, v in os.environ.items() if k != "WIGWAG_NO_JIT"}
    done = subprocess.run(
        [sys.executable, "-c", code + "\n" + _LOADED], capture_output=True, text=True, env=environment
    )
    assert done.returncode == 0, done.stderr
    loaded: list[str] = json.loads(done.stdout.splitlines()[-1])
    return loaded


@pytest.mark.subprocess
@pytest.mark.parametrize("gestures", ["marshalling", "cycling"])
def test_a_live_pose_run_with_templates_never_loads_numba(gestures: str) -> None:
    code = (
        "import json, sys\n"
        "from wigwag.app import build_pipeline\n"
        "from wigwag.sources.synthetic import SyntheticOperator\n"
        f"pipeline = build_pipeline(SyntheticOperator(), gestures={gestures!r}, robot='log')\n"
        "summary = pipeline.run(max_frames=30)\n"
        "assert summary.frames == 30, summary"
    )
    assert _loaded(code) == []


@pytest.mark.subprocess
def test_a_live_hands_run_never_loads_numba(tmp_path: Path) -> None:
    from wigwag.recognizers.static_hand import StaticHandClassifier

    rng = np.random.default_rng(1)
    points = rng.normal(0.5, 0.1, (60, 21, 2))
    labels = ["stop", "forward"] * 30
    model = StaticHandClassifier(features=("shape",), hidden=(4,), n_models=1).fit(points, labels)
    path = model.save(tmp_path / "shape_model")
    code = _HAND_FRAMES + (
        "from wigwag.app import build_pipeline\n"
        "from wigwag.recognizers.hands import HandGestureRecognizer\n"
        f"summary = build_pipeline(HandFrames(30), hands={str(path)!r}, robot='log').run()\n"
        "assert summary.frames == 30, summary\n"
        "codes = HandGestureRecognizer.from_spec('seed002', describe=True)\n"
        "for frame in HandFrames(20):\n"
        "    assert codes.recognize(frame.skeletons, None, frame.t)[0].payload['code']\n"
    )
    assert _loaded(code) == []


@pytest.mark.subprocess
@pytest.mark.jit
def test_building_a_pipeline_compiles_its_kernels_before_the_first_frame() -> None:
    code = (
        "import json, sys, time\n"
        "from wigwag.app import build_pipeline\n"
        "from wigwag.robots.navigation import _ASTAR\n"
        "from wigwag.sources.synthetic import SyntheticOperator\n"
        "teleop = build_pipeline(SyntheticOperator(), gestures='marshalling', robot='sim')\n"
        "after_teleop = {'numba': 'numba' in sys.modules, 'astar': bool(_ASTAR.signatures)}\n"
        "build_pipeline(SyntheticOperator(), automaton='warehouse', world='warehouse')\n"
        "frame = next(f for f in teleop.source if f.skeletons)\n"
        "started = time.perf_counter()\n"
        "teleop.perception.recognizer.recognize(frame.skeletons, frame.skeletons[0], 0.0)\n"
        "print(json.dumps({'teleop': after_teleop, 'automaton_astar': bool(_ASTAR.signatures),\n"
        "                  'first_frame_s': time.perf_counter() - started}))"
    )
    result = _run(code)
    # Teleop's templates and angles are scalar Python: nothing to compile, numba not loaded.
    # An automaton may send NavigateTo, so A* is compiled before its first frame.
    assert result["teleop"] == {"numba": False, "astar": False}
    assert result["automaton_astar"] is True
    assert isinstance(result["first_frame_s"], float) and result["first_frame_s"] < 0.1
