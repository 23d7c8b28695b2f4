"""Run every benchmark of ``make bench`` and write issue 15's performance table.

    .venv/bin/python benchmarks/run_all.py [--quick] [--out out/bench] [--readme README.md ...]

Each benchmark runs as its own process, one after the other, with ``--json`` into
``--out``; its output streams through. Then the table of goals is made from those files:
each figure beside its baseline measured in the same run (a ratio where the goal is one),
with the machine, its load before and after, and the commit. It is written to
``<out>/table.md``, and with ``--readme`` between the ``<!-- bench-table -->`` markers
of each file given.

``--quick`` runs each benchmark in its quick mode (1 to 11 s each, under a minute in all on
2 cores; no goal is checked) so that a broken benchmark fails ``make test``; its table says "quick" and is
never written into a README. Exits 1 if a benchmark fails (in full mode, also if one
misses its goal: each exits 1 then), after running all of them.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
START, END = "<!-- bench-table:start -->", "<!-- bench-table:end -->"


@dataclass(frozen=True)
class Bench:
    """One benchmark script: its extra arguments in full and in quick mode."""

    name: str
    script: str
    full: tuple[str, ...] = ()
    quick: tuple[str, ...] = ("--quick",)


BENCHES = (
    Bench("pipeline", "bench_pipeline.py"),
    Bench("stage_gap", "bench_stage_gap.py"),
    Bench("startup", "bench_startup.py"),
    Bench("hands_peer", "bench_hands_peer.py"),
    Bench("hands", "bench_hands.py"),
    Bench("hand_detection", "eval_hand_detection.py"),
    Bench("templates", "bench_templates.py"),
    Bench("sequences", "bench_sequences.py"),
    Bench("dtw", "bench_dtw.py"),
    Bench("planner", "bench_planner.py"),
    Bench("dds_hops", "bench_dds_hops.py"),
    Bench("nodes", "bench_nodes.py"),
    # The full run also times the command on the wire (DDS, the videos at their own rate:
    # about 30 s more); the quick one stays without DDS.
    Bench("latency", "bench_latency.py", full=("--dds",)),
    Bench("filter_curve", "bench_filter_curve.py"),
)


@dataclass(frozen=True)
class Row:
    """One line of the table: a figure, wigwag's value and its baseline's, and the goal."""

    figure: str
    wigwag: str
    baseline: str
    ratio: float | None
    goal: str
    met: bool | None


def _machine() -> str:
    model = "unknown CPU"
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        found = re.search(r"^model name\s*:\s*(.+)$", cpuinfo.read_text(), re.MULTILINE)
        model = found.group(1).strip() if found else model
    memory = ""
    meminfo = Path("/proc/meminfo")
    if meminfo.exists():
        found = re.search(r"^MemTotal:\s*(\d+) kB", meminfo.read_text(), re.MULTILINE)
        memory = f", {int(found.group(1)) / 2**20:.0f} GiB" if found else ""
    return f"{model}, {os.cpu_count()} cores{memory}, Python {platform.python_version()}"


def _commit() -> str:
    try:
        rev = subprocess.run(
            ["git", "describe", "--always", "--dirty"], cwd=ROOT, capture_output=True, text=True, check=True
        )
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return rev.stdout.strip()


def _pipeline_rows(r: dict[str, Any]) -> list[Row]:
    rows = []
    for case, path in (("thumbs_up", "pose, thumbs_up.mp4"), ("open_hand", "hands, open_hand.mp4")):
        c = r["cases"][case]
        estimator = c["stages_ms"]["estimator"]["p50"]
        rows.append(
            Row(
                f"stages but the estimator, p50, {path}",
                f"{c['non_estimator_ms']:.3f} ms = {c['non_estimator_pct']:.2f} %",
                f"{estimator:.1f} ms (the estimator)",
                None,
                "≤ 1 % of the estimator",
                c["non_estimator_pct"] <= 1.0,
            )
        )
    return rows


def _startup_rows(r: dict[str, Any]) -> list[Row]:
    labels = {
        "run_wall": "whole `run`, thumbs_up.mp4, wall",
        "first_frame_cpu": "`run --max-frames 1`, CPU",
        "run_peak_rss": "whole `run`, peak RSS",
    }
    rows = []
    for name, label in labels.items():
        m = r["measures"][name]
        # The ratio is the median of the pairs' ratios, not the ratio of the medians.
        rows.append(
            Row(
                label,
                f"{m['wigwag']:.3g} {m['unit']}",
                f"{m['baseline']:.3g} {m['unit']} (bare cv2 + MediaPipe loop)",
                m["ratio"],
                f"≤ {m['goal']:g}",
                m["ratio"] <= m["goal"],
            )
        )
    return rows


def _hands_peer_rows(r: dict[str, Any]) -> list[Row]:
    rows = []
    for video, v in r["videos"].items():
        rows.append(
            Row(
                f"hands path, {video}.mp4, frames/s",
                f"{v['wigwag_fps']:.1f}",
                f"{v['peer_fps']:.1f} (Kazuhito00-style loop)",
                v["ratio"],
                f"≥ {r['goal']:g}",
                v["ratio"] >= r["goal"],
            )
        )
    # Issue 26's goal, on options that are not the default: two graphs change answers, and
    # the lite landmark model names fewer thumbs right (docs/latency.md).
    options = {"workers": f"--workers {r.get('workers')}", "lite": "--hands-model lite"}
    for kind, flags in options.items():
        for video, v in r["videos"].items():
            if f"ratio_{kind}" not in v:
                continue
            rows.append(
                Row(
                    f"hands path, {video}.mp4, frames/s with {flags} (not the default)",
                    f"{v[f'wigwag_{kind}_fps']:.1f}",
                    f"{v['peer_fps']:.1f} (Kazuhito00-style loop)",
                    v[f"ratio_{kind}"],
                    f"≥ {r['goal_workers']:g}",
                    v[f"ratio_{kind}"] >= r["goal_workers"],
                )
            )
    return rows


def _hand_detection_rows(r: dict[str, Any]) -> list[Row]:
    # Photos as wigwag reads them: each on its own (static image mode).
    found = {row["detection"]: row["found"] for row in r["hand_photos"] if row["static"]}
    default = r["default_detection"]
    other = next(d for d in found if d != default)
    count = r["hand_photo_count"]
    return [
        Row(
            "real photos holding a hand: hand found",
            f"{found[default]} / {count} at {default:g}",
            f"{found[other]} / {count} at {other:g}",
            None,
            f"≥ {other:g}'s on every source",
            r["default_finds_most"],
        )
    ]


def _templates_rows(r: dict[str, Any]) -> list[Row]:
    frame = r["one_frame"]
    rows = [
        Row(
            "angle templates, one frame",
            f"{frame['scalar_us']:.2f} µs",
            f"{frame['kernel_us']:.2f} µs (compiled kernel)",
            frame["scalar_us"] / frame["kernel_us"],
            "≤ 5 µs",
            frame["scalar_us"] <= 5.0,
        )
    ]
    for many in r["many_templates"]:
        rows.append(
            Row(
                f"angle templates, batch, {many['templates']} templates",
                f"{many['predict_rows_per_s']:,.0f} rows/s",
                f"{many['kernel_rows_per_s']:,.0f} rows/s (bare compiled kernel)",
                many["predict_over_kernel"],
                "≤ 2 (time)",
                many["predict_over_kernel"] <= 2.0,
            )
        )
    return rows


def _sequences_rows(r: dict[str, Any]) -> list[Row]:
    forward = r["hmm_forward"]
    ms = forward["ms"]
    return [
        Row(
            f"HMM forward, 6 classes, T = {forward['frames']}",
            f"{ms['compiled'] * 1e3:.1f} µs",
            f"{ms['kernel'] * 1e3:.1f} µs (bare kernel); hmmlearn {ms['hmmlearn'] * 1e3:.0f} µs",
            forward["over_kernel"],
            "≤ 2",
            forward["over_kernel"] <= 2.0,
        )
    ]


def _dtw_rows(r: dict[str, Any]) -> list[Row]:
    auto, serial, parallel = r["auto"], r["serial"], r["parallel"]
    return [
        Row(
            f"DTW 1-NN, {r['templates']} templates, one query (auto)",
            f"{auto['wall_ms']:.1f} ms",
            f"serial {serial['wall_ms']:.1f} ms, parallel {parallel['wall_ms']:.1f} ms",
            auto["wall_ms"] / min(serial["wall_ms"], parallel["wall_ms"]),
            "≤ 10 ms",
            auto["wall_ms"] < 10.0,
        )
    ]


def _planner_rows(r: dict[str, Any]) -> list[Row]:
    rows, cols = r["grid"]
    return [
        Row(
            f"A*, {rows} × {cols} grid",
            f"{r['compiled_ms']:.0f} ms",
            f"{r['python_ms']:.0f} ms (the Python reference)",
            r["compiled_ms"] / r["python_ms"],
            "≤ 150 ms",
            r["compiled_ms"] <= 150.0,
        )
    ]


def _dds_rows(r: dict[str, Any]) -> list[Row]:
    hop = r["pose_array_33"].get("added_per_hop_median_ms")
    cdr = r["cdr_us"]
    fast = cdr["33_fast"]["serialize"] + cdr["33_fast"]["deserialize"]
    generic = cdr["33_generic"]["serialize"] + cdr["33_generic"]["deserialize"]
    if hop is None:
        return [Row("DDS hop added, 33-point PoseArray", "no messages", "", None, "≤ 0.3 ms", False)]
    # The baseline is the CDR cost per message (encode + decode), steadier than the
    # difference of two chains' medians that the hop is.
    return [
        Row(
            "DDS hop added, 33-point PoseArray, median",
            f"{hop:.3f} ms; CDR {fast:.0f} µs",
            f"CDR {generic:.0f} µs (generic, encode + decode)",
            fast / generic,
            "≤ 0.3 ms",
            hop <= 0.3,
        )
    ]


def _latency_rows(r: dict[str, Any]) -> list[Row]:
    rows = []
    for kind, what, p50, p95 in (
        ("stop", "stop, open_hand.mp4 (real): palm shown → stop at the robot", 150.0, 250.0),
        (
            "static",
            "static hand, thumbs_up.mp4 and 10 held HaGRID photos (real), 21 instances: onset → first motion",
            300.0,
            500.0,
        ),
    ):
        got50, got95 = r[f"{kind}_ms_p50"], r[f"{kind}_ms_p95"]
        met = (
            None
            if r.get("quick")
            else got50 is not None and got95 is not None and got50 <= p50 and got95 <= p95
        )
        rows.append(Row(what, f"{got50} / {got95} ms (p50 / p95)", "", None, f"≤ {p50:g} / {p95:g} ms", met))
    rows += _wire_rows(r)
    after = r["dynamic_frames_after_end_p50"]
    rows.append(
        Row(
            "dynamic, Sequences_dev held apart (real): frames after the end, p50",
            f"{after} ({r['dynamic_found']} found)",
            "",
            None,
            "≤ 10 frames",
            None if r.get("quick") else after is not None and after <= 10.0,
        )
    )
    return rows


def _wire_rows(r: dict[str, Any]) -> list[Row]:
    """bench_latency --dds: onset to the Twist's arrival on rt/cmd_vel in another process."""
    if not r.get("dds"):
        return []
    rows = []
    for kind, what, p50, p95 in (
        (
            "stop",
            "stop, open_hand.mp4 (real, at its own rate): palm shown → zero Twist on rt/cmd_vel",
            150.0,
            250.0,
        ),
        (
            "static",
            "static hand, the same 21 instances (real, at their own rate): onset → Twist on rt/cmd_vel",
            300.0,
            500.0,
        ),
    ):
        got50, got95 = r[f"{kind}_wire_ms_p50"], r[f"{kind}_wire_ms_p95"]
        met = got50 is not None and got95 is not None and got50 <= p50 and got95 <= p95
        rows.append(Row(what, f"{got50} / {got95} ms (p50 / p95)", "", None, f"≤ {p50:g} / {p95:g} ms", met))
    rows.append(
        Row(
            "the wire's own delay: Twist published → read in another process (through the guard)",
            f"{r['wire_hop_ms_p50']} / {r['wire_hop_ms_p95']} ms (p50 / p95; {r['wire_twists']})",
            "",
            None,
            "",
            None,
        )
    )
    return rows


def _filter_curve_rows(r: dict[str, Any]) -> list[Row]:
    shipped, base = r["shipped"], r["baseline"]
    quiet = shipped["false_events"] <= base["false_events"] and shipped["street_false_motion_commands"] == 0
    delay = shipped["static_ms_p50"], shipped["static_ms_p95"]
    met = None if r.get("quick") else quiet and delay[0] <= 300.0 and delay[1] <= 500.0
    return [
        Row(
            "static hand through the shipped hand sets' filter (real): onset → first motion; false events",
            f"{delay[0]} / {delay[1]} ms; {shipped['false_events']} false",
            f"{base['static_ms_p50']} / {base['static_ms_p95']} ms; {base['false_events']} false "
            "(4 of 6, 0.3 s)",
            None,
            "≤ 300 / 500 ms, no more false events, 0 street motion",
            met,
        )
    ]


#: Benchmark name -> the rows it gives the table (benchmarks without one only must run).
ROWS: dict[str, Callable[[dict[str, Any]], list[Row]]] = {
    "hands_peer": _hands_peer_rows,
    "hand_detection": _hand_detection_rows,
    "startup": _startup_rows,
    "pipeline": _pipeline_rows,
    "templates": _templates_rows,
    "sequences": _sequences_rows,
    "dtw": _dtw_rows,
    "planner": _planner_rows,
    "dds_hops": _dds_rows,
    "latency": _latency_rows,
    "filter_curve": _filter_curve_rows,
}


def run(bench: Bench, out: Path, quick: bool) -> tuple[int, float]:
    """Run one benchmark, its output streaming through; its exit code and seconds."""
    command = [
        sys.executable,
        str(ROOT / "benchmarks" / bench.script),
        *(bench.quick if quick else bench.full),
    ]
    command += ["--json", str(out / f"{bench.name}.json")]
    print(f"\n=== {bench.name}: {' '.join(command[1:])}", flush=True)
    started = time.perf_counter()
    code = subprocess.run(command, cwd=ROOT, check=False).returncode
    return code, time.perf_counter() - started


def table(results: dict[str, dict[str, Any]], header: list[str]) -> str:
    """The markdown table of every goal whose benchmark wrote its figures."""
    lines = [
        *header,
        "",
        "| figure | wigwag | baseline, same run | ratio | goal | met |",
        "|---|---:|---:|---:|---|---|",
    ]
    for name, rows_of in ROWS.items():
        if name not in results:
            lines.append(f"| {name} | did not run | | | | |")
            continue
        try:
            rows = rows_of(results[name])
        except (KeyError, TypeError, ZeroDivisionError) as err:
            lines.append(f"| {name} | figures missing ({err!r}) | | | | |")
            continue
        for row in rows:
            ratio = "" if row.ratio is None else f"{row.ratio:.2f}"
            met = "" if row.met is None else ("yes" if row.met else "**no**")
            lines.append(f"| {row.figure} | {row.wigwag} | {row.baseline} | {ratio} | {row.goal} | {met} |")
    return "\n".join(lines) + "\n"


def write_readme(readme: Path, text: str) -> None:
    """Put ``text`` between the markers of ``readme``; raises SystemExit if they are missing."""
    content = readme.read_text(encoding="utf-8")
    if START not in content or END not in content:
        raise SystemExit(f"{readme}: no {START} ... {END} markers to put the table between")
    before, rest = content.split(START, 1)
    _, after = rest.split(END, 1)
    readme.write_text(f"{before}{START}\n{text}{END}{after}", encoding="utf-8")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="each benchmark's quick mode; no goal checked")
    parser.add_argument(
        "--out", type=Path, default=ROOT / "out" / "bench", help="folder for the JSON and table"
    )
    parser.add_argument(
        "--readme",
        type=Path,
        nargs="+",
        default=[],
        help="also put the table into these files (full mode only)",
    )
    parser.add_argument("--only", nargs="+", choices=[b.name for b in BENCHES], help="run only these")
    args = parser.parse_args()
    if args.quick and args.readme:
        parser.error("--readme takes a full run's table, not a quick one")
    args.out.mkdir(parents=True, exist_ok=True)
    started = datetime.datetime.now(datetime.timezone.utc)
    load_before = os.getloadavg()
    outcomes: dict[str, tuple[int, float]] = {}
    results: dict[str, dict[str, Any]] = {}
    for bench in BENCHES:
        if args.only and bench.name not in args.only:
            continue
        (args.out / f"{bench.name}.json").unlink(missing_ok=True)
        outcomes[bench.name] = run(bench, args.out, args.quick)
        written = args.out / f"{bench.name}.json"
        if written.exists():
            results[bench.name] = json.loads(written.read_text(encoding="utf-8"))
    load_after = os.getloadavg()
    minutes = (datetime.datetime.now(datetime.timezone.utc) - started).total_seconds() / 60
    mode = "quick mode: figures from a few frames, not to quote" if args.quick else "full"
    header = [
        f"`make bench` ({mode}), {started:%Y-%m-%d %H:%M} UTC, commit `{_commit()}`, {minutes:.0f} min.",
        f"Machine: {_machine()}. Load average (1 min) {load_before[0]:.2f} before, "
        f"{load_after[0]:.2f} after.",
    ]
    text = table(results, header)
    (args.out / "table.md").write_text(text, encoding="utf-8")
    print("\n" + text)
    failed = {name: code for name, (code, _) in outcomes.items() if code != 0}
    for name, (code, seconds) in outcomes.items():
        print(f"{name:<12} exit {code}  {seconds:6.1f} s")
    for readme in args.readme:
        write_readme(readme, text)
        print(f"table written into {readme}")
    if failed:
        print("failed (or missed a goal): " + ", ".join(failed))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
