"""Malformed inputs made from valid ones, and the check each must pass.

Every fuzz test takes a valid file (a config, a model, an OpenPose frame, a bag), damages it
in many seeded ways and feeds each copy to the code that reads it. Each case must end in
one of two ways, within a few seconds: the input is accepted, or a ``WigwagError`` is
raised whose message names the file. Anything else (another exception, which the CLI would
show as a traceback, or a hang) fails the test with the case that caused it.

Every reader also gets the files that are no input at all (:func:`fuzz_special_files`): a
FIFO nobody writes to, ``/dev/zero``, and a file one byte over the kind's size limit. Each
must be refused, naming the file, without being read.

The number of cases per kind is ``WIGWAG_FUZZ_CASES`` (200 by default, as in CI);
``benchmarks/fuzz_inputs.py`` runs the same tests with thousands, and collects the
outcome of every case from ``WIGWAG_FUZZ_REPORT`` (a JSON-lines file).
"""

from __future__ import annotations

import json
import os
import random
import signal
from collections import Counter
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import FrameType

from wigwag.errors import WigwagError

__all__ = [
    "FUZZ_CASES",
    "Case",
    "CaseHung",
    "byte_mutations",
    "check_case",
    "fuzz_file",
    "fuzz_special_files",
    "yaml_mutations",
]

#: Cases per input kind; CI runs the default, the fuzz benchmark many more.
FUZZ_CASES = int(os.environ.get("WIGWAG_FUZZ_CASES", "200"))
#: Longest a single case may take before it counts as a hang.
CASE_SECONDS = float(os.environ.get("WIGWAG_FUZZ_SECONDS", "5"))


@dataclass(frozen=True)
class Case:
    """One damaged copy of an input: what was done to it, and its bytes."""

    name: str
    data: bytes


class CaseHung(BaseException):
    """A case ran past its time limit (a BaseException, so no ``except Exception`` eats it)."""


def _flip_bits(data: bytes, rng: random.Random) -> tuple[str, bytes]:
    out = bytearray(data)
    count = rng.choice((1, 1, 2, 4, 16))
    for _ in range(count):
        position = rng.randrange(len(out))
        out[position] ^= 1 << rng.randrange(8)
    return f"{count} bit flip(s)", bytes(out)


def _truncate(data: bytes, rng: random.Random) -> tuple[str, bytes]:
    end = rng.randrange(len(data))
    return f"truncated at byte {end}", data[:end]


def _insert(data: bytes, rng: random.Random) -> tuple[str, bytes]:
    position = rng.randrange(len(data) + 1)
    junk = rng.choice(
        (
            b"\x00",
            b"\xff\xfe",
            b"\xc3\x28",  # invalid UTF-8
            bytes(rng.randrange(256) for _ in range(rng.randrange(1, 64))),
            b"\n" * 3,
            b"{[",
        )
    )
    return f"{len(junk)} byte(s) inserted at {position}", data[:position] + junk + data[position:]


def _delete(data: bytes, rng: random.Random) -> tuple[str, bytes]:
    start = rng.randrange(len(data))
    end = min(len(data), start + rng.randrange(1, 64))
    return f"bytes {start}:{end} deleted", data[:start] + data[end:]


def _duplicate(data: bytes, rng: random.Random) -> tuple[str, bytes]:
    start = rng.randrange(len(data))
    end = min(len(data), start + rng.randrange(1, 256))
    return f"bytes {start}:{end} repeated", data[:end] + data[start:end] + data[end:]


def _overwrite(data: bytes, rng: random.Random) -> tuple[str, bytes]:
    start = rng.randrange(len(data))
    length = min(len(data) - start, rng.randrange(1, 32))
    fill = rng.choice((b"\x00", b"\xff", b"9"))
    mutated = data[:start] + fill * length + data[start + length :]
    return f"bytes {start}:{start + length} set to {fill!r}", mutated


_BYTE_MUTATIONS = (_flip_bits, _truncate, _insert, _delete, _duplicate, _overwrite)


def byte_mutations(data: bytes, *, seed: int, count: int = FUZZ_CASES) -> Iterator[Case]:
    """``count`` damaged copies of ``data``: bit flips, truncations, insertions (NUL bytes,
    invalid UTF-8, random junk), deletions, repeats and overwrites; the same for a seed."""
    if not data:
        raise ValueError("byte_mutations needs a non-empty input")
    rng = random.Random(seed)
    for index in range(count):
        name, mutated = rng.choice(_BYTE_MUTATIONS)(data, rng)
        yield Case(f"#{index}: {name}", mutated)


#: Whole documents that are valid YAML (or nearly) but hostile: alias bombs, recursion,
#: deep nesting, unhashable keys, huge and odd numbers, wrong top-level types.
HOSTILE_YAML: tuple[tuple[str, bytes], ...] = (
    (
        "alias bomb",
        b'a: &a ["x","x","x","x","x","x","x","x","x"]\n'
        b"b: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]\n"
        b"c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]\n"
        b"d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]\n"
        b"e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]\n"
        b"f: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]\n"
        b"g: &g [*f,*f,*f,*f,*f,*f,*f,*f,*f]\n"
        b"h: &h [*g,*g,*g,*g,*g,*g,*g,*g,*g]\n"
        b"i: &i [*h,*h,*h,*h,*h,*h,*h,*h,*h]\n",
    ),
    ("recursive alias", b"a: &a [*a]\n"),
    ("recursive mapping alias", b"&a {b: *a}\n"),
    ("deep nesting", b"a: " + b"[" * 5000 + b"]" * 5000 + b"\n"),
    ("deep mapping nesting", b"".join(b"  " * i + b"k:\n" for i in range(300)) + b"  " * 300 + b"v\n"),
    ("unhashable key", b"? [1, 2]\n: 3\n"),
    ("mapping key", b"{a: 1}: 2\n"),
    ("huge integer", b"n: " + b"9" * 5000 + b"\n"),
    ("nan and inf", b"a: .nan\nb: -.inf\n"),
    ("top-level list", b"- 1\n- 2\n"),
    ("top-level scalar", b"42\n"),
    ("empty", b""),
    ("only a comment", b"# nothing\n"),
    ("NUL bytes", b"a: 1\x00\x00\n"),
    ("invalid UTF-8", b"a: \xff\xfe\xc3\x28\n"),
    ("UTF-16 BOM", b"\xff\xfea\x00:\x00 \x001\x00\n\x00"),
    ("binary tag", b"a: !!binary AAAA\n"),
    ("python tag", b"a: !!python/object/apply:os.system ['true']\n"),
    ("timestamp", b"a: 2001-12-14t21:59:43.10-05:00\n"),
    ("set", b"a: !!set {x, y}\n"),
    ("two documents", b"a: 1\n---\nb: 2\n"),
    ("tab indentation", b"a:\n\tb: 1\n"),
    ("merge key", b"base: &b {x: 1}\nother:\n  <<: *b\n"),
)

#: Values swapped in for a scalar of a valid document, one at a time.
_HOSTILE_SCALARS = (
    b"null", b"true", b"false", b"-1", b"0", b"1e308", b"-1e308", b"1e-320", b".nan", b".inf",
    b"-.inf", b"99999999999999999999999999999999", b"[]", b"{}", b"[1, [2, [3]]]", b"''",
    b"'\\x00'", b"\"\\u0000\"", b"~", b"1e30", b"-0.0", b"\"a\\nb\"", b"*undefined_alias",
)  # fmt: skip


def _json_hostile(data: bytes) -> list[tuple[str, bytes]]:
    return [
        ("JSON huge integer", b'{"n": ' + b"9" * 5000 + b"}"),
        ("JSON deep nesting", b"[" * 100000 + b"]" * 100000),
        ("JSON NaN", b'{"a": NaN, "b": Infinity}'),
        ("JSON top-level list", b"[1, 2]"),
        ("JSON invalid UTF-8", b'{"a": "\xff\xfe"}'),
        ("JSON NUL", data.replace(b'"', b'"\x00', 1)),
    ]


def yaml_mutations(data: bytes, *, seed: int, count: int = FUZZ_CASES, json: bool = False) -> Iterator[Case]:
    """Damaged copies of a valid YAML (or JSON) document: every hostile document above once,
    then seeded mixes of scalar swaps (a value replaced by null, a huge number, NaN, a list,
    an undefined alias ...) and byte mutations, ``count`` cases in all."""
    rng = random.Random(seed)
    fixed = list(HOSTILE_YAML) + (_json_hostile(data) if json else [])
    for name, document in fixed[:count]:
        yield Case(name, document)
    scalars = _scalar_spans(data)
    for index in range(len(fixed), count):
        if scalars and rng.random() < 0.5:
            start, end = rng.choice(scalars)
            value = rng.choice(_HOSTILE_SCALARS)
            if json:
                value = rng.choice((b"null", b"true", b"-1", b"1e999", b"[]", b"{}", b'"x"', b"1" * 400))
            yield Case(
                f"#{index}: {data[start:end].decode(errors='replace')!r} → {value.decode(errors='replace')}",
                data[:start] + value + data[end:],
            )
        else:
            name, mutated = rng.choice(_BYTE_MUTATIONS)(data, rng)
            yield Case(f"#{index}: {name}", mutated)


def _scalar_spans(data: bytes) -> list[tuple[int, int]]:
    """Where the values after ``key:`` (or after ``- ``) are, to swap them for others."""
    spans: list[tuple[int, int]] = []
    offset = 0
    for line in data.splitlines(keepends=True):
        body = line.rstrip(b"\r\n")
        for marker in (b": ", b"- "):
            at = body.find(marker)
            if at >= 0 and body[at + 2 :].strip() and not body[at + 2 :].lstrip().startswith(b"#"):
                start = offset + at + 2
                spans.append((start, offset + len(body)))
                break
        offset += len(line)
    return spans


def _on_alarm(signum: int, frame: FrameType | None) -> None:
    raise CaseHung


def check_case(call: Callable[[], object], *, path: Path, case: Case, seconds: float = CASE_SECONDS) -> str:
    """Run ``call`` on one case: returns "accepted", or "refused" for a WigwagError naming
    ``path``. Raises AssertionError, naming the case, for any other exception, for an error
    that does not name the file, and for a run past ``seconds``."""
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        call()
    except CaseHung:
        raise AssertionError(f"{path.name}, case {case.name}: still running after {seconds} s") from None
    except WigwagError as err:
        if path.name not in str(err):
            raise AssertionError(
                f"{path.name}, case {case.name}: the error does not name the file: {err}"
            ) from err
        _report(path, "refused")
        return "refused"
    except Exception as err:
        raise AssertionError(
            f"{path.name}, case {case.name}: {type(err).__name__} escaped instead of a clean error: {err}"
        ) from err
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    _report(path, "accepted")
    return "accepted"


def _report(path: Path, outcome: str) -> None:
    """One line per case in ``WIGWAG_FUZZ_REPORT``, when set: the test, the input, the outcome."""
    report = os.environ.get("WIGWAG_FUZZ_REPORT")
    if not report:
        return
    test = Path(os.environ.get("PYTEST_CURRENT_TEST", "?").split("::")[0]).name
    with open(report, "a", encoding="utf-8") as out:
        out.write(json.dumps({"test": test, "input": path.name, "outcome": outcome}) + "\n")


def fuzz_file(
    cases: Iterable[Case], read: Callable[[Path], object], *, folder: Path, name: str
) -> Counter[str]:
    """Write each case to ``folder/name`` and check ``read`` on it (see ``check_case``);
    returns how many were accepted and refused. Fails on the first bad case."""
    path = folder / name
    outcomes: Counter[str] = Counter()
    for case in cases:
        path.write_bytes(case.data)
        outcomes[check_case(lambda: read(path), path=path, case=case)] += 1
    return outcomes


def _fifo(path: Path, limit: int | None) -> None:
    os.mkfifo(path)  # nothing writes to it: an open to read would wait for ever


def _device(path: Path, limit: int | None) -> None:
    path.symlink_to("/dev/zero")  # endless


def _oversized(path: Path, limit: int | None) -> None:
    assert limit is not None
    with path.open("wb") as handle:
        handle.truncate(limit + 1)  # sparse: one byte over the limit, and nothing to read


#: The files that are no input: how each is made at a path (given the kind's size limit).
SPECIAL_FILES: dict[str, Callable[[Path, int | None], None]] = {
    "a FIFO": _fifo,
    "/dev/zero": _device,
    "one byte over the size limit": _oversized,
}


def fuzz_special_files(
    read: Callable[[Path], object], *, folder: Path, name: str, limit: int | None
) -> Counter[str]:
    """``read`` on each of :data:`SPECIAL_FILES` made at ``folder/name`` (the oversized one
    only given the kind's ``limit``): each must be refused with a WigwagError naming the
    file, within the case time (see ``check_case``). Returns the outcomes."""
    path = folder / name
    outcomes: Counter[str] = Counter()
    for label, make in SPECIAL_FILES.items():
        if make is _oversized and limit is None:
            continue
        path.unlink(missing_ok=True)
        make(path, limit)
        case = Case(label, b"")
        outcome = check_case(lambda: read(path), path=path, case=case)
        if outcome != "refused":
            raise AssertionError(f"{name}, case {label}: accepted, not refused")
        outcomes[outcome] += 1
    path.unlink(missing_ok=True)
    return outcomes
