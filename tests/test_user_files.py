"""A pipe, a device or an oversized file given as any kind of input is refused before a
byte of it is read: exit 2, naming the file, within seconds, from every command that reads
that kind (issue 23: a FIFO or ``/dev/zero`` hung every command, a 112 MB OpenPose frame
took over 20 s and a 3.8 GB one ran out of memory as an "internal error")."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from wigwag.config import MAX_CONFIG_BYTES
from wigwag.control.macros import MAX_MACRO_BYTES
from wigwag.errors import SourceError, WigwagError
from wigwag.image_files import MAX_IMAGE_FILE_BYTES
from wigwag.modelfile import MAX_TOTAL_BYTES
from wigwag.skeletons import BODY25
from wigwag.sources.openpose import MAX_FRAME_BYTES
from wigwag.user_files import (
    MAX_DATASET_BYTES,
    check_user_file,
    file_problem,
    first_line,
    open_user_file,
    read_user_bytes,
    read_user_text,
)

#: Longest a refusal may take. Each case is a process of its own; a reader that waits on the
#: pipe or reads the device never ends within it.
SECONDS = 60.0


#: Stand-ins in a command for the file under test, the folder holding it, and a valid
#: one-frame OpenPose source (for the commands that need a source to get to the file).
FILE, FOLDER, FRAMES = "{file}", "{folder}", "{frames}"
RUN = ("run", "--source", FRAMES, "--robot", "log")


@dataclass(frozen=True)
class Kind:
    """One kind of input: the file's name, the command that reads it, and the largest
    size it may have (None: a session bag, mapped rather than read, has none)."""

    name: str
    command: tuple[str, ...]
    limit: int | None

    def argv(self, file: Path, frames: Path) -> list[str]:
        given = {FILE: str(file), FOLDER: str(file.parent), FRAMES: str(frames)}
        return [given.get(part, part) for part in self.command]


KINDS = {
    "gesture set": Kind("my_set.yaml", (*RUN, "--gestures", FILE), MAX_CONFIG_BYTES),
    "teleop profile": Kind("profile.yaml", (*RUN, "--teleop", FILE), MAX_CONFIG_BYTES),
    "finger-code table": Kind("codes.yaml", (*RUN, "--hands", FILE), MAX_CONFIG_BYTES),
    "automaton": Kind("warehouse.json", (*RUN, "--automaton", FILE), MAX_CONFIG_BYTES),
    "world": Kind("world.yaml", ("run", "--source", FRAMES, "--world", FILE), MAX_CONFIG_BYTES),
    "robot options": Kind("sim.yaml", (*RUN, "--robot-options", FILE), MAX_CONFIG_BYTES),
    "pipeline spec": Kind("pipeline.yaml", ("run", "--config", FILE), MAX_CONFIG_BYTES),
    "macro": Kind("fetch.txt", ("macro", "run", FILE), MAX_MACRO_BYTES),
    "model": Kind("model.npz", (*RUN, "--gestures", FILE), MAX_TOTAL_BYTES),
    "model, checked": Kind("hands.npz", ("check", FILE), MAX_TOTAL_BYTES),
    "recording": Kind("recording.csv", ("spot", FILE, "--model", "m.npz"), MAX_DATASET_BYTES),
    "session": Kind("session.mcap", ("replay", FILE), None),
    "OpenPose frame": Kind("000000000000_keypoints.json", ("run", "--source", FOLDER), MAX_FRAME_BYTES),
    "GIF": Kind("clip.gif", ("run", "--source", FILE, "--robot", "log"), MAX_IMAGE_FILE_BYTES),
    "dataset": Kind("keypoint.csv", ("train", FILE, "--out", "m.npz"), MAX_DATASET_BYTES),
    "sequences": Kind("signals.ts", ("train", FILE, "--out", "m.npz"), MAX_DATASET_BYTES),
}


def _fifo(path: Path, kind: Kind) -> None:
    os.mkfifo(path)  # nothing ever writes to it: opening it to read would wait for ever


def _device(path: Path, kind: Kind) -> None:
    path.symlink_to("/dev/zero")  # endless: reading it to the end never ends


def _oversized(path: Path, kind: Kind) -> None:
    assert kind.limit is not None
    with path.open("wb") as handle:
        handle.truncate(kind.limit + 1)  # sparse: no disk, and no reading needed to refuse it


SPECIAL = {"a FIFO": _fifo, "/dev/zero": _device, "an oversized file": _oversized}
#: What the refusal says, for each kind of file.
REASON = {
    "a FIFO": lambda kind: "not a regular file but a named pipe (FIFO)",
    "/dev/zero": lambda kind: "not a regular file but a character device",
    "an oversized file": lambda kind: f"larger than the limit of {kind.limit} bytes",
}
CASES = [
    pytest.param(kind, special, id=f"{kind} as {special}")
    for kind in KINDS
    for special in SPECIAL
    if not (special == "an oversized file" and KINDS[kind].limit is None)
]


def _openpose_folder(folder: Path) -> Path:
    """A valid one-frame OpenPose source (a person standing, arms down), for the commands
    that need one to get as far as the file under test."""
    folder.mkdir()
    pose = [[640.0, 200.0 + 20.0 * j, 0.9] for j in range(len(BODY25))]
    frame = {"version": 1.3, "people": [{"pose_keypoints_2d": [v for point in pose for v in point]}]}
    (folder / "000000000000_keypoints.json").write_text(json.dumps(frame))
    return folder


#: ``python -m wigwag ARGV`` for each case, one process each, all forked from one process
#: that has imported what ``python -m wigwag`` imports before it calls ``main()``: each case
#: starts where a fresh ``python -m wigwag`` would, without its second of imports (40 cases
#: took 37 s as 40 fresh processes). Reads ``[{"argv", "cwd"}]`` as JSON on stdin; writes
#: each case's exit code (null: killed after SECONDS) as JSON on stdout, its stderr to
#: ``cwd/stderr.txt``.
_FORKED_COMMANDS = f"""
import json, logging, os, sys, time, traceback
from wigwag.cli import main

def run(argv):
    sys.argv = ["wigwag", *argv]
    try:
        main()
    except SystemExit as stop:  # as the interpreter turns it into an exit code
        if stop.code is None or isinstance(stop.code, int):
            return stop.code or 0
        print(stop.code, file=sys.stderr)
        return 1
    except BaseException:
        traceback.print_exc()
        return 1
    return 0

codes = []
for case in json.load(sys.stdin):
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            os.chdir(case["cwd"])
            os.dup2(os.open("stderr.txt", os.O_WRONLY | os.O_CREAT | os.O_TRUNC), 2)
            os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
            code = run(case["argv"])
            logging.shutdown()
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)
    deadline = time.monotonic() + {SECONDS}
    while (done := os.waitpid(pid, os.WNOHANG))[0] == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    if done[0] == 0:
        os.kill(pid, 9)
        os.waitpid(pid, 0)
        codes.append(None)
    else:
        codes.append(os.waitstatus_to_exitcode(done[1]))
print(json.dumps(codes))
"""


@dataclass(frozen=True)
class _Refusal:
    command: list[str]
    code: int | None
    stderr: str


@pytest.fixture(scope="module")
def refusals(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str], _Refusal]:
    """Each case of CASES given to its command: a folder of its own as the working directory,
    with the special file and a valid one-frame OpenPose source."""
    cases: list[dict[str, Any]] = []
    commands = []
    for param in CASES:
        kind, special = param.values
        folder = tmp_path_factory.mktemp("case")
        frames = _openpose_folder(folder / "frames")
        given = KINDS[str(kind)]
        (folder / "given").mkdir()
        path = folder / "given" / given.name
        SPECIAL[str(special)](path, given)
        argv = given.argv(path, frames)
        cases.append({"argv": argv, "cwd": str(folder)})
        commands.append(["python", "-m", "wigwag", *argv])
    done = subprocess.run(
        [sys.executable, "-c", _FORKED_COMMANDS],
        input=json.dumps(cases), capture_output=True, text=True, timeout=SECONDS * len(cases) + 60,
        env=os.environ | {"OPENBLAS_NUM_THREADS": "1"},  # a fork copies no BLAS thread pool
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    codes = json.loads(done.stdout)
    return {
        (str(param.values[0]), str(param.values[1])): _Refusal(
            command, code, (Path(case["cwd"]) / "stderr.txt").read_text(encoding="utf-8", errors="replace")
        )
        for param, case, command, code in zip(CASES, cases, commands, codes, strict=True)
    }


@pytest.mark.subprocess
@pytest.mark.parametrize(("kind", "special"), CASES)
def test_a_special_or_oversized_file_is_refused_with_exit_2_naming_it(
    kind: str, special: str, refusals: dict[tuple[str, str], _Refusal]
) -> None:
    given, refusal = KINDS[kind], refusals[kind, special]
    if refusal.code is None:
        pytest.fail(f"{' '.join(refusal.command[3:])}: still running after {SECONDS} s")
    said = " ".join(refusal.stderr.split())
    assert refusal.code == 2, refusal.stderr
    assert given.name in said and REASON[special](given) in said, said


# -- the helper itself ---------------------------------------------------------------------


def test_a_regular_file_within_the_limit_is_read_whole(tmp_path: Path) -> None:
    path = tmp_path / "a.txt"
    path.write_bytes(b"\xef\xbb\xbfline one\nline two\n")
    assert check_user_file(path, max_bytes=100) == 21
    assert read_user_bytes(path, max_bytes=21) == path.read_bytes()
    assert read_user_text(path, max_bytes=100) == "line one\nline two\n"
    assert first_line(path) == "line one"
    assert file_problem(path, max_bytes=21) is None
    with open_user_file(path) as handle:
        assert handle.read(4) == b"\xef\xbb\xbfl"


def test_each_problem_is_said_in_the_error_the_reader_asks_for(tmp_path: Path) -> None:
    fifo = tmp_path / "frames.json"
    os.mkfifo(fifo)
    with pytest.raises(
        SourceError,
        match=r"Could not read OpenPose frame .*frames\.json: not a regular file but a named pipe",
    ):
        read_user_bytes(fifo, what="OpenPose frame", max_bytes=10, error=SourceError)
    with pytest.raises(WigwagError, match=r"Could not read .*: not a regular file but a directory"):
        first_line(tmp_path)
    with pytest.raises(WigwagError, match=r"null: not a regular file but a character device"):
        check_user_file("/dev/null")
    with pytest.raises(WigwagError, match=r"Could not read .*absent\.yaml: No such file or directory"):
        read_user_text(tmp_path / "absent.yaml", max_bytes=10)
    large = tmp_path / "large.csv"
    large.write_bytes(b"x" * 11)
    with pytest.raises(
        ValueError, match=r"large\.csv: dataset file larger than the limit of 10 bytes \(11 bytes\)"
    ):
        read_user_bytes(large, what="dataset", max_bytes=10, error=ValueError)
    assert file_problem(large, max_bytes=10) == "file larger than the limit of 10 bytes (11 bytes)"
    assert file_problem(fifo) is not None and "named pipe" in str(file_problem(fifo))


def test_text_that_is_not_utf8_is_refused_naming_the_line(tmp_path: Path) -> None:
    path = tmp_path / "history.csv"
    path.write_bytes(b"0,0.0,0.0\n1,0.5,\xff\n")
    with pytest.raises(
        SourceError, match=r"history\.csv:2: point-history CSV file is not UTF-8 text \(byte 16"
    ):
        read_user_text(path, what="point-history CSV", max_bytes=100, error=SourceError)
