"""How much the progress bars cost a run: ``run`` on OpenPose JSON of the synthetic operator
(keypoints: no pose model and no image, so the loop is as fast as it gets and the bars'
share the largest), with and without a rich reporter drawing on a (forced) terminal.
Prints both rates and their ratio::

    .venv/bin/python benchmarks/progress_overhead.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import io
import tempfile
import time
from pathlib import Path

from rich.console import Console

from golden_logs import synthetic_folder
from wigwag import progress
from wigwag.app import build_pipeline
from wigwag.cli.progress import RichReporter
from wigwag.sources.openpose import OpenPoseSource


def frames_per_second(folder: Path, with_bars: bool) -> float:
    pipeline = build_pipeline(OpenPoseSource(folder, fps=15.0), gestures="marshalling", robot="sim")
    started = time.perf_counter()
    if with_bars:
        reporter = RichReporter(Console(file=io.StringIO(), force_terminal=True, width=100))
        with progress.reporting(reporter):
            summary = pipeline.run()
    else:
        summary = pipeline.run()
    return summary.frames / (time.perf_counter() - started)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    repeat = parser.parse_args().repeat
    with tempfile.TemporaryDirectory() as scratch:
        folder = synthetic_folder(Path(scratch))
        rates: dict[bool, list[float]] = {False: [], True: []}
        # Interleaved, best of each: the machine's other load hits both alike.
        for _ in range(repeat):
            for with_bars in (False, True):
                rates[with_bars].append(frames_per_second(folder, with_bars))
    quiet, shown = max(rates[False]), max(rates[True])
    print(f"without bars {quiet:.0f} fps, with bars {shown:.0f} fps: ratio {shown / quiet:.3f}")


if __name__ == "__main__":
    main()
