"""Sessions recorded as ROS 2 bags (MCAP storage), read back and replayed.

One module per concern: :mod:`~wigwag.bags.writer` (:class:`BagRecorder`),
:mod:`~wigwag.bags.reader` (:func:`read_session`, :class:`Session`,
:class:`RecordedFrame`), :mod:`~wigwag.bags.topics` (the messages of a session, which the
Foxglove view sends too), :mod:`~wigwag.bags.bagdir` (the bag folder and its
``metadata.yaml``) and the MCAP file (:mod:`~wigwag.bags.mcap`,
:mod:`~wigwag.bags.mcap_writer`, :mod:`~wigwag.bags.mcap_reader`);
:mod:`~wigwag.bags.schema` holds the ROS 2 types they share. The main names are importable
from here. Replaying a bag is a source (:class:`~wigwag.sources.bag.BagSource`), and
comparing a run with a recording (commands against a ``--log``, a recognizer against the
recorded gestures) is evaluation (:mod:`wigwag.learn.agreement`).

:class:`BagRecorder` is a pipeline tap: it writes what every stage produced, frame by frame,
into a rosbag2 directory that ``ros2 bag info/play``, Foxglove and rosbags read as they are.
:func:`read_session` reads one back, and :class:`~wigwag.sources.bag.BagSource` replays its keypoints as a
wigwag source, so ``build_pipeline(BagSource(bag), estimator="passthrough", ...)`` re-runs
recognition and control on exactly the recorded skeletons and gives the same commands at
the same times.

**The path.** A path ending in ``.mcap`` names the MCAP file itself:
``BagRecorder("session.mcap")`` writes ``session.mcap``, complete on its own (schemas
included, and the rosbag2 metadata as an MCAP metadata record), which Foxglove, MCAP tools,
rosbags and ``ros2 bag`` open. Any other path names a bag *directory*, as
``ros2 bag record -o`` does: ``BagRecorder("session")`` creates ``session/`` holding
``session.mcap`` (the storage file is named after the directory, as rosbags does) and, when
closed, ``metadata.yaml``. The readers here accept either form, and any rosbag2 ``.mcap``
file (a directory made by an older wigwag for ``session.mcap`` holds
``session.mcap.mcap``).

**A killed recording.** The recorder keeps no more than about half a second of the
session in memory (:mod:`wigwag.bags.mcap_writer`), so a run killed by SIGKILL, a crash or a power
cut leaves a bag holding everything up to that moment: a valid MCAP file, which other
tools open as it is, without its summary (and a directory without ``metadata.yaml``).
:func:`read_session` and ``BagSource`` read such a bag (and a damaged one) record by
record (:mod:`wigwag.bags.bagdir`), keep every complete record and log one warning saying
what was wrong and how much was recovered; ``wigwag bag reindex``
(:func:`~wigwag.bags.bagdir.reindex`) rewrites it complete for ``ros2 bag`` and Foxglove.

**Topics** (``/wigwag`` is the ``namespace`` option; ``/cmd_vel`` and ``/goal_pose`` are
the robot's own topics and stay absolute):

======================== ============================== ===================================
topic                    type                           what
======================== ============================== ===================================
/wigwag/session          std_msgs/String                JSON header, once: format, options
/wigwag/skeletons        std_msgs/String                JSON per frame, lossless: every
                                                        skeleton (layout, points with NaN
                                                        as null, scores, world, handedness,
                                                        track_id, image_size), frame index,
                                                        which one is the operator
/wigwag/keypoints        geometry_msgs/PoseArray        per skeleton, operator first
/wigwag/markers          visualization_msgs/MarkerArray per frame, for RViz and Foxglove
/wigwag/gestures         std_msgs/String                JSON per frame: names and scores
/wigwag/events           std_msgs/String                JSON when the stable gesture starts,
                                                        changes or ends (name null)
/wigwag/automaton        std_msgs/String                JSON when the sequencer's report
                                                        says more than "still in state s"
/wigwag/commands         std_msgs/String                JSON per command, every one
/cmd_vel                 geometry_msgs/Twist            Velocity and Stop
/goal_pose               geometry_msgs/PoseStamped      NavigateTo with coordinates
(the command's topic)    std_msgs/String                Publish of a std_msgs/String
/wigwag/image/compressed sensor_msgs/CompressedImage    JPEG frames, with ``images=True``
======================== ============================== ===================================

Replay reads only the JSON topics, which carry the frame times as exact floats; the other
topics are for ROS tools. Keypoints and markers are in frame ``camera``: metric ``world``
points where the estimator gives them, else the image-normalised ones (x right, y down), as
in :mod:`wigwag.ros.codec`. **Timestamps** (bag time and header stamps) are ``start_ns`` plus
the frame time in nanoseconds; the default ``start_ns=0`` keeps recordings reproducible,
while ``time.time_ns()`` taken at the start of a live session gives stamps that ROS tools
show as dates.

Messages are built by :mod:`wigwag.ros.codec`, the functions the nodes and
:class:`~wigwag.robots.ros2.Ros2Robot` use (so marker ids are theirs: ``2 * track_id``, or
twice the position, operator first, of an untracked skeleton), and stored as their Cyclone
DDS CDR bytes, which are those of rosbags' ROS 2 Humble type store byte for byte
(``tests/ros/test_messages.py``). That type store supplies the definitions and type hashes
of the bag's schemas and reads messages back, so reading and replaying a bag need no Cyclone
DDS; recording does. The MCAP bytes are
wigwag's own (:mod:`wigwag.bags.mcap_writer`: neither rosbags' writer nor the `mcap`
library's leaves a killed file that opens as it is; the figures are there); the
metadata is rosbag2 version 8, as rosbags writes it (9 changed the QoS encoding, which
older rosbag2 releases cannot parse). Humble's ``ros2 bag`` also opens a lone storage file,
so pointing it at the ``.mcap`` inside sidesteps ``metadata.yaml`` altogether.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from wigwag.bags.bagdir import is_bag
from wigwag.bags.reader import RecordedFrame, Session, read_session
from wigwag.bags.schema import FORMAT

if TYPE_CHECKING:
    from wigwag.bags.writer import BagRecorder

__all__ = [
    "FORMAT",
    "BagRecorder",
    "RecordedFrame",
    "Session",
    "is_bag",
    "read_session",
]


def __getattr__(name: str) -> Any:
    # The recorder builds Cyclone DDS messages; imported on first use, so that reading and
    # replaying a bag (the sources registry imports BagSource) do not load Cyclone DDS.
    if name == "BagRecorder":
        from wigwag.bags.writer import BagRecorder

        return BagRecorder
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
