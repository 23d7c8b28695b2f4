"""The compiled-kernel switch, its cache location and warm-up."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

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


def test_no_jit_runs_the_reference_path_without_importing_numba() -> None:
    code = (
        "import json, sys, numpy as np; from wigwag import jit; from wigwag.app import load_gestures\n"
        "t = load_gestures('marshalling'); t.warm_up(); t.predict(np.zeros((3, 4)))\n"
        "print(json.dumps({'enabled': jit.ENABLED, 'numba': 'numba' in sys.modules}))"
    )
    assert _run(code, WIGWAG_NO_JIT="1") == {"enabled": False, "numba": False}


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


@pytest.mark.skipif(not jit.ENABLED, reason="WIGWAG_NO_JIT is set: nothing is compiled")
def test_building_a_pipeline_compiles_its_kernels_before_the_first_frame() -> None:
    code = (
        "import json, time\n"
        "from wigwag.app import build_pipeline\n"
        "from wigwag.features.arm_angles import _ARM_ANGLES\n"
        "from wigwag.recognizers.angle_templates import _TEMPLATE_RULE\n"
        "from wigwag.robots.navigation import _ASTAR\n"
        "from wigwag.sources.synthetic import SyntheticOperator\n"
        "teleop = build_pipeline(SyntheticOperator(), gestures='marshalling', robot='sim')\n"
        "after_teleop = {k: bool(v.signatures) for k, v in "
        "{'angles': _ARM_ANGLES, 'templates': _TEMPLATE_RULE, 'astar': _ASTAR}.items()}\n"
        "build_pipeline(SyntheticOperator(), automaton='warehouse', world='warehouse')\n"
        "frame = next(f for f in teleop.source if f.skeletons)\n"
        "started = time.perf_counter()\n"
        "teleop.recognizer.recognize(frame.skeletons, frame.skeletons[0], 0.0)\n"
        "print(json.dumps({'teleop': after_teleop, 'automaton_astar': bool(_ASTAR.signatures),\n"
        "                  'first_frame_s': time.perf_counter() - started}))"
    )
    result = _run(code)
    # Teleop never plans a path, so A* is left alone; an automaton may send NavigateTo.
    assert result["teleop"] == {"angles": True, "templates": True, "astar": False}
    assert result["automaton_astar"] is True
    assert isinstance(result["first_frame_s"], float) and result["first_frame_s"] < 0.1  # compiling: seconds
