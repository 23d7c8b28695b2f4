"""Each event's delay: from the recognizer to the wire always, from its onset where one is labelled.

The **recognizer-to-wire** delay of a filter event runs from the first frame of the run of
frames in which the recognizer named the event's gesture to the moment the robot's
``execute`` returned for the command the controller sent for it. The recognizer *names* a
gesture when it is its top answer, as the filter's vote takes it (scored at least the
filter's ``min_score``); a run ends once the gesture has been absent for more than the
filter's window of ``n`` frames, since by then none of its votes is left in the window.
The delay is given in frames, and in milliseconds: the media time between the two frames
plus the wall time the command's frame took, from its arrival from the source to the
robot's ``execute`` returning (what a live camera at the source's rate would see).

wigwag's controllers answer an event on the frame it begins (teleop maps it at once, the
automaton takes onsets only), so the event's command is what the controller sent on that
frame. An event that gives no command says why: its gesture maps to nothing, the automaton
refused it, or there was nothing to send (a stop to a robot already at rest).

With labelled onsets (``wigwag run --onsets FILE``: the format of
``benchmarks/labels/onsets.yaml``, frame numbers per video), the event of a labelled
gesture that follows its onset also gets the delay from that onset to each stage:
recognized (the first frame at or after the onset naming it), event, command, and the
milliseconds to the wire, as ``benchmarks/bench_latency.py`` counts them.

The tracker is a pipeline's bookkeeping (:class:`~wigwag.pipeline.Pipeline` calls
:meth:`DelayTracker.observe` once per frame): a few dictionary updates a frame, and a
run's summary keeps only the latest :data:`LATEST_DELAYS` events' delays.
"""

from __future__ import annotations

import difflib
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, RootModel, field_validator

from wigwag.config import line_of, load_document, load_model
from wigwag.control.teleop import TeleopController
from wigwag.errors import ConfigError
from wigwag.filter import FilterConfig
from wigwag.stages import Actuated, Actuation, Perceived, Perception, StageClock
from wigwag.types import NOTHING, Event, Frame, Gesture

if TYPE_CHECKING:
    from wigwag.pipeline import RunOutputs

__all__ = [
    "LATEST_DELAYS",
    "DelayTracker",
    "EventDelay",
    "LabelledOnset",
    "NamingRun",
    "NamingRuns",
    "OnsetDelay",
    "OnsetLabel",
    "RunDelays",
    "load_onsets",
    "summary_rows",
    "unanswered",
    "without_wall_clock",
]

#: How many events' delays a run's summary keeps (the latest) and takes its percentiles over.
LATEST_DELAYS = 1000
#: The fields of a log line's ``latency`` (and of its ``onset``) measured on the wall clock:
#: never the same twice, where everything else of a log replays byte for byte.
WALL_CLOCK_FIELDS = ("processing_ms", "ms")


def without_wall_clock(line: Mapping[str, Any]) -> dict[str, Any]:
    """A ``--log`` line with its latency's wall-clock fields as None: what two runs of one
    recording must agree on."""
    copy = dict(line)
    latency = copy.get("latency")
    if isinstance(latency, dict):
        latency = {**latency, **dict.fromkeys(f for f in WALL_CLOCK_FIELDS if f in latency)}
        if isinstance(latency.get("onset"), dict):
            latency["onset"] = {**latency["onset"], "ms": None}
        copy["latency"] = latency
    return copy


# --- Labelled onsets -----------------------------------------------------------------------


class OnsetLabel(BaseModel):
    """One video's entry in an onsets file: the frame(s) where the gesture's shape is fully
    shown, and the name each gesture set gives it (or one name for all)."""

    model_config = ConfigDict(extra="forbid")

    kind: Literal["stop", "static", "arm", "dynamic"] | None = Field(
        default=None, description="What kind of gesture it is (bench_latency's kinds)."
    )
    onset: int | list[int] = Field(description="The onset's frame number (0 is the first frame), or several.")
    gesture: str | dict[str, str] = Field(
        description="The gesture's name, or its name in each gesture set (set name: gesture)."
    )
    curve_gesture: dict[str, str] = Field(
        default_factory=dict,
        description="Its name in gesture sets only bench_filter_curve.py measures here; a run "
        "takes them as it takes gesture's.",
    )
    held: int | None = Field(
        default=None,
        ge=1,
        description="For a photo: the frames it is held for in the clip the benchmarks make of it "
        "(a run of a video has no use for it).",
    )

    @field_validator("onset")
    @classmethod
    def _frames_exist(cls, value: int | list[int]) -> int | list[int]:
        frames = value if isinstance(value, list) else [value]
        if not frames:
            raise ValueError("give at least one frame number")
        if bad := [f for f in frames if f < 0]:
            raise ValueError(f"frame numbers start at 0, got {bad[0]}")
        return value

    @field_validator("gesture")
    @classmethod
    def _names_given(cls, value: str | dict[str, str]) -> str | dict[str, str]:
        names = list(value.values()) if isinstance(value, dict) else [value]
        if not names or not all(names):
            raise ValueError("name the gesture (a name, or set: name pairs)")
        return value

    def frames(self) -> list[int]:
        return sorted(self.onset) if isinstance(self.onset, list) else [self.onset]


class _OnsetsFile(RootModel[dict[str, OnsetLabel]]):
    """An onsets file: video path (as the end of the source's path) → its label."""


@dataclass(frozen=True)
class LabelledOnset:
    """An onset of the run's source: its frame and the names the run's recognizer may give it."""

    frame: int
    gestures: frozenset[str]


def load_onsets(
    path: Path, source: str, *, gesture_set: str | None = None, classes: Sequence[str] | None = None
) -> tuple[LabelledOnset, ...]:
    """The labelled onsets of ``source`` in the onsets file at ``path``.

    The entry is the one whose key is the end of the source's path (``videos/a.mp4`` for
    ``/data/media/videos/a.mp4``). A label that names the gesture per set gives the name of
    ``gesture_set`` (the run's ``--hands`` or ``--gestures``), or every name it lists when
    it has none for that set. Raises ConfigError naming file, line and field for a bad file,
    no entry for the source, or (given the recognizer's ``classes``) a gesture it cannot
    answer."""
    data, lines = load_document(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}:1: an onsets file maps video paths to labels, got {type(data).__name__}")
    _refuse_unknown_keys(path, data, lines)
    labels = load_model(_OnsetsFile, path, data, lines).root
    key = _entry_for(source, labels)
    if key is None:
        known = ", ".join(labels) or "none"
        raise ConfigError(f"{path}:1: no entry is the end of the source's path {source} (entries: {known})")
    label = labels[key]
    names = _names(label, gesture_set)
    if classes is not None and (unknown := sorted(names - set(classes))):
        line = line_of(lines, (key, "gesture"))
        raise ConfigError(
            f"{path}:{line}: {key}.gesture: {', '.join(unknown)} is not a gesture of this run's "
            f"recognizer (its gestures: {', '.join(sorted(classes))})"
        )
    return tuple(LabelledOnset(frame, names) for frame in label.frames())


def _refuse_unknown_keys(path: Path, data: Mapping[str, Any], lines: Mapping[Any, int]) -> None:
    """An unknown key of an entry, with a did-you-mean hint (the validation of a mapping of
    labels gives none)."""
    allowed = list(OnsetLabel.model_fields)
    for key, entry in data.items():
        for name in entry if isinstance(entry, dict) else ():
            if name not in allowed:
                close = difflib.get_close_matches(str(name), allowed, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ConfigError(
                    f"{path}:{line_of(dict(lines), (key, name))}: {key}.{name}: unknown key "
                    f"{name!r}{hint}; allowed: {', '.join(allowed)}"
                )


def _entry_for(source: str, labels: Mapping[str, OnsetLabel]) -> str | None:
    parts = Path(source).expanduser().resolve().parts
    for key in labels:
        wanted = Path(key).parts
        if wanted and parts[-len(wanted) :] == wanted:
            return key
    return None


def _names(label: OnsetLabel, gesture_set: str | None) -> frozenset[str]:
    if isinstance(label.gesture, str):
        return frozenset([label.gesture])
    per_set = {**label.curve_gesture, **label.gesture}
    if gesture_set is not None:
        for name in (gesture_set, Path(gesture_set).stem):
            if name in per_set:
                return frozenset([per_set[name]])
    return frozenset(per_set.values())


# --- Delays --------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class OnsetDelay:
    """From a labelled onset (``frame``) to each stage, in frames (None: never), and to the
    wire in milliseconds (None without a command)."""

    frame: int
    recognized: int | None
    event: int
    command: int | None
    ms: float | None

    def as_dict(self) -> dict[str, Any]:
        return {
            "frame": self.frame,
            "recognized": self.recognized,
            "event": self.event,
            "command": self.command,
            "ms": None if self.ms is None else round(self.ms, 2),
        }


@dataclass(frozen=True, kw_only=True)
class EventDelay:
    """One event's delay (see the module): its ``gesture``, ``frame`` and time ``t``; the
    first frame of the recognizer's run of it (None when the recognizer never named it:
    ``frames`` and ``media_ms`` are None then); ``frames`` and ``media_ms`` from there to
    this frame; ``processing_ms``, this frame's wall time from its arrival to the robot's
    ``execute`` returning; ``no_command``, why no command went out (None: one did); the
    delay from a labelled ``onset``, when one matched; ``stamped_ms``, in the split
    pipeline, the ``time.monotonic_ns()`` difference from the reading of the run's first
    frame to ``execute`` returning (it is then ``ms``)."""

    gesture: str
    frame: int
    t: float
    recognized_frame: int | None
    frames: int | None
    media_ms: float | None
    processing_ms: float
    no_command: str | None = None
    onset: OnsetDelay | None = None
    stamped_ms: float | None = None

    @property
    def commanded(self) -> bool:
        return self.no_command is None

    @property
    def ms(self) -> float | None:
        """Recognizer to wire in milliseconds: None without a command or a recognized frame."""
        if not self.commanded or self.media_ms is None:
            return None
        if self.stamped_ms is not None:
            return self.stamped_ms
        return self.media_ms + self.processing_ms

    @classmethod
    def since(
        cls, event: Event, frame: int, t: float, first: tuple[int, float] | None, **rest: Any
    ) -> EventDelay:
        """The delay of ``event``, beginning on ``frame`` at ``t``, from the ``first`` frame
        (index, time) of the recognizer's run of it (None: it never named it); ``rest`` are
        the other fields (``processing_ms``, ``no_command``, ...)."""
        return cls(
            gesture=event.name,
            frame=frame,
            t=t,
            recognized_frame=None if first is None else first[0],
            frames=None if first is None else frame - first[0],
            media_ms=None if first is None else (t - first[1]) * 1e3,
            **rest,
        )

    @classmethod
    def from_log(cls, line: Mapping[str, Any]) -> EventDelay | None:
        """The delay a ``--log`` line's ``latency`` gives (its ``onset`` is not rebuilt);
        None for a line without one. Raises ValueError for a malformed one."""
        latency, event = line.get("latency"), line.get("event")
        if not isinstance(latency, dict) or not isinstance(event, dict):
            return None
        try:
            return cls(
                gesture=str(event["name"]), frame=int(line["frame"]), t=float(line["t"]),
                recognized_frame=latency["recognized_frame"], frames=latency["frames"],
                media_ms=latency["media_ms"], processing_ms=float(latency["processing_ms"]),
                no_command=latency.get("no_command"), stamped_ms=latency["ms"],
            )  # fmt: skip
        except (KeyError, TypeError, ValueError) as err:
            raise ValueError(f"a log line's latency needs the fields EventDelay writes: {err!r}") from err

    def as_dict(self) -> dict[str, Any]:
        """The ``latency`` object of the event's log line (the line names the event)."""
        ms = self.ms
        line: dict[str, Any] = {
            "recognized_frame": self.recognized_frame,
            "frames": self.frames,
            "media_ms": None if self.media_ms is None else round(self.media_ms, 2),
            "processing_ms": round(self.processing_ms, 2),
            "ms": None if ms is None else round(ms, 2),
            "commanded": self.commanded,
        }
        if self.no_command is not None:
            line["no_command"] = self.no_command
        if self.onset is not None:
            line["onset"] = self.onset.as_dict()
        return line


def _percentiles(values: Sequence[float], unit: str) -> dict[str, float | None]:
    if not values:
        return {f"{unit}_p50": None, f"{unit}_p95": None}
    p50, p95 = np.percentile(np.asarray(values, dtype=float), [50, 95])
    return {f"{unit}_p50": round(float(p50), 2), f"{unit}_p95": round(float(p95), 2)}


@dataclass
class RunDelays:
    """A run's event delays for its summary: counts over every event, the latest
    :data:`LATEST_DELAYS` delays, and the labelled onsets given and matched."""

    latest: deque[EventDelay] = field(default_factory=lambda: deque(maxlen=LATEST_DELAYS))
    events: int = 0
    commanded: int = 0
    labelled_onsets: int = 0
    matched_onsets: int = 0

    def add(self, delay: EventDelay) -> None:
        self.latest.append(delay)
        self.events += 1
        self.commanded += delay.commanded
        self.matched_onsets += delay.onset is not None

    def as_dict(self) -> dict[str, Any]:
        """``recognizer_to_wire`` and ``onset_to_command`` p50 / p95 (frames, ms) over the
        latest events that sent a command (``onset_to_command`` None without labels), the
        counts, and each kept event's delay."""
        wired = [d for d in self.latest if d.ms is not None and d.frames is not None]
        onsets = [d.onset for d in self.latest if d.onset is not None and d.onset.ms is not None]
        onset_to_command = None
        if self.labelled_onsets:
            onset_to_command = {
                "labelled": self.labelled_onsets,
                "matched": self.matched_onsets,
                "commanded": len(onsets),
                **_percentiles([o.command for o in onsets if o.command is not None], "frames"),
                **_percentiles([o.ms for o in onsets if o.ms is not None], "ms"),
            }
        return {
            "events": self.events,
            "commanded": self.commanded,
            "without_command": self.events - self.commanded,
            "recognizer_to_wire": {
                **_percentiles([d.frames for d in wired if d.frames is not None], "frames"),
                **_percentiles([d.ms for d in wired if d.ms is not None], "ms"),
            },
            "onset_to_command": onset_to_command,
            "per_event": [
                {"t": round(d.t, 3), "frame": d.frame, "event": d.gesture, **d.as_dict()} for d in self.latest
            ],
        }


def summary_rows(latency: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The summary's rows (label, text) for a run's event delays (:meth:`RunDelays.as_dict`):
    ``wigwag run``'s, the controller node's and ``wigwag launch``'s."""
    if not latency["events"]:
        return [("recognizer → wire", "no event")]
    wire = latency["recognizer_to_wire"]
    without = latency["without_command"]
    said = f"{latency['commanded']} of {latency['events']} events sent a command"
    if wire["ms_p50"] is not None:
        said = (
            f"p50/p95 {wire['ms_p50']:.0f}/{wire['ms_p95']:.0f} ms, "
            f"{wire['frames_p50']:g}/{wire['frames_p95']:g} frames ({said})"
        )
    if without:
        reasons = sorted({e["no_command"] for e in latency["per_event"] if "no_command" in e})
        said += f"; {without} without: {'; '.join(reasons)}"
    rows = [("recognizer → wire", said)]
    onset = latency["onset_to_command"]
    if onset is not None:
        told = (
            f"{onset['matched']} of {onset['labelled']} labelled onsets gave an event, "
            f"{onset['commanded']} a command"
        )
        if onset["ms_p50"] is not None:
            told = (
                f"p50/p95 {onset['ms_p50']:.0f}/{onset['ms_p95']:.0f} ms, "
                f"{onset['frames_p50']:g}/{onset['frames_p95']:g} frames ({told})"
            )
        rows.append(("onset → command", told))
    return rows


# --- The tracker ---------------------------------------------------------------------------


@dataclass(slots=True)
class NamingRun:
    """A gesture's current run of naming frames: its first frame (index, time, and the
    ``time.monotonic_ns()`` stamp the frame was read at, when one was given) and the count
    of the frame that last named it."""

    frame: int
    t: float
    last_seen: int
    stamp_ns: int | None = None


class NamingRuns:
    """The current run of frames in which the recognizer names each gesture (see the
    module): ``window`` and ``min_score`` are the filter's ``n`` and ``min_score``. The
    in-process :class:`DelayTracker` and the split pipeline's recognizer node both follow
    a run with it."""

    def __init__(self, *, window: int, min_score: float = 0.0) -> None:
        self._window = window
        self._min_score = min_score
        self._runs: dict[str, NamingRun] = {}
        self._count = 0

    @classmethod
    def for_perception(cls, perception: Perception) -> NamingRuns:
        """The runs as ``perception``'s filter votes (the filter's defaults without one)."""
        config = perception.stability.config if perception.stability is not None else FilterConfig()
        return cls(window=config.n, min_score=config.min_score)

    def observe(
        self, gestures: Sequence[Gesture], index: int, t: float, stamp_ns: int | None = None
    ) -> str | None:
        """Follow one frame's answers (frame ``index`` at ``t``, read at ``stamp_ns``);
        returns the gesture they name (None: none)."""
        self._count += 1
        name = _named(gestures, self._min_score)
        if name is not None:
            run = self._runs.get(name)
            if run is None or self._count - run.last_seen > self._window:
                self._runs[name] = NamingRun(index, t, self._count, stamp_ns)
            else:
                run.last_seen = self._count
        return name

    def first(self, gesture: str) -> NamingRun | None:
        """The current run of ``gesture`` (None: the recognizer never named it)."""
        return self._runs.get(gesture)


@dataclass(slots=True)
class _OnsetWatch:
    label: LabelledOnset
    t: float | None = None  # the time of the onset's frame, once it came
    recognized: int | None = None  # frames from the onset to the first naming at or after it


def _named(gestures: Sequence[Gesture], min_score: float) -> str | None:
    """The gesture the filter's vote takes from a frame's answers (its top valid answer)."""
    best: Gesture | None = None
    for gesture in gestures:
        if (
            gesture.name != NOTHING
            and gesture.score >= min_score
            and (best is None or gesture.score > best.score)
        ):
            best = gesture
    return None if best is None else best.name


def unanswered(controller: object, event: Event, done: Actuated) -> str | None:
    """Why ``controller`` sent no command for ``event`` on its frame (None: it did)."""
    report = done.report
    if isinstance(controller, TeleopController) and event.name not in controller.profile.mappings:
        return "the teleop profile maps this gesture to nothing"
    # A sequencer's report says which input its automaton took (None: none was).
    if report is not None and getattr(report, "accepted", "") is None:
        return f"refused: {report.rejected}" if report.rejected else "the automaton did not take it"
    if not done.commands:
        if isinstance(controller, TeleopController):
            return "nothing to send: the robot was already stopped"
        return "the controller sent nothing for it"
    return None


class DelayTracker:
    """Follows one run frame by frame and gives each event's :class:`EventDelay`, added to
    ``into``. ``runs`` follows the recognizer's naming as the filter votes;
    ``controller`` is asked why an event sent nothing; ``onsets`` are the source's labels."""

    def __init__(
        self,
        *,
        runs: NamingRuns,
        controller: object = None,
        onsets: Sequence[LabelledOnset] = (),
        into: RunDelays | None = None,
    ) -> None:
        self._runs = runs
        self._controller = controller
        self._into = RunDelays() if into is None else into
        self._into.labelled_onsets = len(onsets)
        self._watching = [_OnsetWatch(label) for label in sorted(onsets, key=lambda o: o.frame)]

    @classmethod
    def for_run(
        cls, perception: Perception, actuation: Actuation, outputs: RunOutputs, into: RunDelays
    ) -> DelayTracker:
        """The tracker of a pipeline's run: its filter's window, its controller and the
        onsets of its ``outputs``."""
        runs = NamingRuns.for_perception(perception)
        return cls(runs=runs, controller=actuation.controller, onsets=outputs.onsets, into=into)

    @property
    def delays(self) -> RunDelays:
        return self._into

    def observe(
        self, frame: Frame, seen: Perceived, done: Actuated, clock: StageClock
    ) -> dict[str, Any] | None:
        """Follow one frame, just after the robot was sent its commands (the ``clock``'s
        last lap is the robot's). When an event begins on it, its :class:`EventDelay` is
        added to the run's delays and its log object returned (None otherwise). The
        bookkeeping is timed as the clock's ``latency`` stage."""
        processing = clock.last - clock.started
        name = self._runs.observe(seen.gestures, frame.index, frame.t)
        if self._watching:
            self._watch(frame, name)
        event, logged = seen.event, None
        if event is not None and event.is_onset:
            delay = self._delay(event, frame, done, processing * 1e3)
            self._into.add(delay)
            logged = delay.as_dict()
        clock.lap("latency")
        return logged

    def _watch(self, frame: Frame, name: str | None) -> None:
        for watch in self._watching:
            if frame.index < watch.label.frame:
                break  # sorted by frame: none later has come either
            if watch.t is None:
                watch.t = frame.t
            if watch.recognized is None and name in watch.label.gestures:
                watch.recognized = frame.index - watch.label.frame

    def _delay(self, event: Event, frame: Frame, done: Actuated, processing_ms: float) -> EventDelay:
        run = self._runs.first(event.name)
        no_command = unanswered(self._controller, event, done)
        onset = self._onset(event, frame, processing_ms if no_command is None else None)
        first = None if run is None else (run.frame, run.t)
        return EventDelay.since(
            event,
            frame.index,
            frame.t,
            first,
            processing_ms=processing_ms,
            no_command=no_command,
            onset=onset,
        )

    def _onset(self, event: Event, frame: Frame, processing_ms: float | None) -> OnsetDelay | None:
        """The delay from the latest labelled onset of the event's gesture at or before its
        frame; the earlier onsets of that gesture with no event are given up."""
        mine = [w for w in self._watching if w.label.frame <= frame.index and event.name in w.label.gestures]
        if not mine:
            return None
        watch = mine[-1]
        given_up = {id(w) for w in mine}
        self._watching = [w for w in self._watching if id(w) not in given_up]
        frames = frame.index - watch.label.frame
        start = frame.t if watch.t is None else watch.t
        return OnsetDelay(
            frame=watch.label.frame,
            recognized=watch.recognized,
            event=frames,
            command=None if processing_ms is None else frames,
            ms=None if processing_ms is None else (frame.t - start) * 1e3 + processing_ms,
        )
