"""wigwag's types as ROS 2 messages, and back: the one place they are built.

The nodes (:mod:`wigwag.nodes`), :class:`~wigwag.robots.ros2.Ros2Robot` and the
recorder (:mod:`wigwag.bags`, which stores these messages' CDR bytes) all build their
messages here, so a Twist, a goal or a skeleton's markers are the same on every wire.

Times are frame timestamps in seconds passed in by the caller (never the wall clock), so a
recording replays to the same messages; where a caller has an exact stamp (a recording's
``start_ns`` plus the frame time), it passes a :class:`Time` instead
(:func:`time_from_ns`). Missing joints stay NaN on the wire, never 0.

Importing this module needs the ``cyclonedds`` package (through ``wigwag.ros.messages``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from wigwag.codec.jsonl import decode, encode
from wigwag.ros.messages import (
    ColorRGBA,
    CompressedImage,
    Duration,
    Header,
    ImageMarker,
    MapMetaData,
    Marker,
    MarkerArray,
    OccupancyGrid,
    Path,
    Point,
    Pose,
    PoseArray,
    PoseStamped,
    Quaternion,
    String,
    Time,
    Twist,
    TwistStamped,
    Vector3,
)
from wigwag.types import NavigateTo, Skeleton, Stop, Velocity

__all__ = [
    "BONE_COLOR",
    "JOINT_COLOR",
    "compressed_image",
    "header",
    "image_marker_from_skeletons",
    "json_from_string",
    "marker_array_from_skeleton",
    "marker_array_from_skeletons",
    "navigate_from_pose_stamped",
    "occupancy_grid",
    "path_from_poses",
    "points_from_pose_array",
    "pose_array_from_skeleton",
    "pose_stamped_from_navigate",
    "pose_stamped_from_pose",
    "quaternion_from_yaw",
    "seconds_from_time",
    "string_from_json",
    "time_from_ns",
    "time_from_seconds",
    "twist_from_command",
    "twist_stamped_from_command",
    "velocity_from_twist",
    "yaw_from_quaternion",
]

_INT32 = 2**31

#: RViz colours (RGBA 0-1): joints orange, bones cyan.
JOINT_COLOR = (1.0, 0.5, 0.0, 1.0)
BONE_COLOR = (0.0, 0.75, 1.0, 1.0)


def time_from_ns(total_ns: int) -> Time:
    """A ``builtin_interfaces/Time`` for ``total_ns`` nanoseconds (exact)."""
    sec, nanosec = divmod(int(total_ns), 1_000_000_000)
    if not -_INT32 <= sec < _INT32:
        raise ValueError(f"time {total_ns} ns does not fit builtin_interfaces/Time (int32 seconds)")
    return Time(sec=sec, nanosec=nanosec)


def time_from_seconds(t: float) -> Time:
    """A ``builtin_interfaces/Time`` for ``t`` seconds, to the nearest nanosecond."""
    if not math.isfinite(t):
        raise ValueError(f"time must be finite, got {t}")
    try:
        return time_from_ns(round(t * 1e9))
    except ValueError:
        raise ValueError(f"time {t} s does not fit builtin_interfaces/Time (int32 seconds)") from None


def seconds_from_time(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _duration_from_seconds(t: float) -> Duration:
    stamp = time_from_seconds(t)
    return Duration(sec=stamp.sec, nanosec=stamp.nanosec)


def header(t: float | Time, frame_id: str) -> Header:
    """A header stamped ``t`` (seconds, or an exact :class:`Time`) in ``frame_id``."""
    stamp = t if isinstance(t, Time) else time_from_seconds(t)
    return Header(stamp=stamp, frame_id=frame_id)


def quaternion_from_yaw(yaw: float) -> Quaternion:
    """The rotation by ``yaw`` radians about +z (counter-clockwise seen from above)."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def yaw_from_quaternion(q: Quaternion) -> float:
    """The heading (rotation about z) of ``q`` in (-pi, pi]; roll and pitch are ignored."""
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


# --- Commands ------------------------------------------------------------------------------


def twist_from_command(command: Velocity | Stop) -> Twist:
    """``cmd_vel`` for a command: forward speed (m/s) on linear.x, turn rate (rad/s, CCW
    positive) on angular.z; Stop is the all-zero Twist. Non-finite speeds raise ValueError,
    so a NaN never reaches a robot."""
    if isinstance(command, Stop):
        return Twist()
    if not (math.isfinite(command.linear) and math.isfinite(command.angular)):
        raise ValueError(f"velocity must be finite, got {command}")
    return Twist(linear=Vector3(x=float(command.linear)), angular=Vector3(z=float(command.angular)))


def twist_stamped_from_command(command: Velocity | Stop, t: float | Time, *, frame_id: str) -> TwistStamped:
    """:func:`twist_from_command` with a header (``t`` as in :func:`header`), for robots that
    take ``geometry_msgs/TwistStamped`` on ``cmd_vel``."""
    return TwistStamped(header=header(t, frame_id), twist=twist_from_command(command))


def velocity_from_twist(message: Twist) -> Velocity:
    """The command of a Twist: linear.x and angular.z (the rest is not wigwag's to set)."""
    return Velocity(linear=float(message.linear.x), angular=float(message.angular.z))


def pose_stamped_from_navigate(command: NavigateTo, t: float | Time, *, frame_id: str = "map") -> PoseStamped:
    """``goal_pose`` for a NavigateTo with coordinates (metres in ``frame_id``); no yaw means
    heading 0. A waypoint name must be resolved to x, y by the caller first; no coordinates
    or non-finite ones raise ValueError."""
    if command.x is None or command.y is None:
        what = f"waypoint {command.waypoint!r}" if command.waypoint is not None else "no coordinates"
        raise ValueError(f"NavigateTo with {what} needs x and y to become a PoseStamped")
    yaw = 0.0 if command.yaw is None else command.yaw
    if not all(math.isfinite(v) for v in (command.x, command.y, yaw)):
        raise ValueError(f"goal must be finite, got {command}")
    pose = Pose(position=Point(x=float(command.x), y=float(command.y)), orientation=quaternion_from_yaw(yaw))
    return PoseStamped(header=header(t, frame_id), pose=pose)


def navigate_from_pose_stamped(message: PoseStamped) -> NavigateTo:
    """The NavigateTo of a goal: position x, y and the heading of its orientation."""
    position = message.pose.position
    return NavigateTo(
        x=float(position.x), y=float(position.y), yaw=yaw_from_quaternion(message.pose.orientation)
    )


# --- Skeletons -----------------------------------------------------------------------------


def _positions(skeleton: Skeleton, use_world: bool) -> np.ndarray:
    if use_world and skeleton.world is not None:
        return np.asarray(skeleton.world, dtype=float)
    return np.asarray(skeleton.points, dtype=float)


def pose_array_from_skeleton(
    skeleton: Skeleton, t: float | Time, *, frame_id: str = "camera", use_world: bool = True
) -> PoseArray:
    """One pose per joint, in layout order, orientation identity (as the finger-code paper's
    ``/hand_joints``). Positions are the metric ``world`` points when the skeleton has them
    and ``use_world`` is set, else the image-normalised ``points`` (x right, y down, relative
    depth). Missing joints are NaN."""
    xyz = _positions(skeleton, use_world)
    # tolist gives the same Python floats as float() of each element, in one call.
    poses = [Pose(position=Point(x=x, y=y, z=z)) for x, y, z in xyz.tolist()]
    return PoseArray(header=header(t, frame_id), poses=poses)


def points_from_pose_array(message: PoseArray) -> np.ndarray:
    """The (J, 3) positions of a PoseArray, in order; the inverse of ``pose_array_from_skeleton``."""
    if not message.poses:
        return np.empty((0, 3))
    return np.array([(p.position.x, p.position.y, p.position.z) for p in message.poses], dtype=float)


def marker_array_from_skeleton(
    skeleton: Skeleton,
    t: float | Time,
    *,
    frame_id: str = "camera",
    use_world: bool = True,
    ns: str = "wigwag",
    joint_size: float = 0.02,
    bone_width: float = 0.01,
    joint_color: tuple[float, float, float, float] = JOINT_COLOR,
    bone_color: tuple[float, float, float, float] = BONE_COLOR,
    lifetime: float = 0.5,
) -> MarkerArray:
    """RViz markers for a skeleton: a SPHERE_LIST of the present joints and a LINE_LIST of
    the layout's bones whose two ends are present. Positions as in
    ``pose_array_from_skeleton``; sizes in the same units. Marker ids are ``2 * track_id``
    and ``2 * track_id + 1`` so several tracked people do not overwrite each other; the
    markers vanish after ``lifetime`` seconds unless refreshed, so a lost operator leaves no
    stale skeleton behind."""
    xyz = _positions(skeleton, use_world)
    present = np.isfinite(xyz).all(axis=1)
    base_id = 2 * (skeleton.track_id or 0)

    def point(i: int) -> Point:
        return Point(x=float(xyz[i, 0]), y=float(xyz[i, 1]), z=float(xyz[i, 2]))

    joints = Marker(
        header=header(t, frame_id),
        ns=ns,
        id=base_id,
        type=Marker.SPHERE_LIST,
        action=Marker.ADD,
        scale=Vector3(x=joint_size, y=joint_size, z=joint_size),
        color=ColorRGBA(*joint_color),
        lifetime=_duration_from_seconds(lifetime),
        points=[point(i) for i in np.flatnonzero(present)],
    )
    bone_points: list[Point] = []
    for a, b in skeleton.layout.bones:
        i, j = skeleton.layout.index(a), skeleton.layout.index(b)
        if present[i] and present[j]:
            bone_points += [point(i), point(j)]
    bones = Marker(
        header=header(t, frame_id),
        ns=ns,
        id=base_id + 1,
        type=Marker.LINE_LIST,
        action=Marker.ADD,
        scale=Vector3(x=bone_width),
        color=ColorRGBA(*bone_color),
        lifetime=_duration_from_seconds(lifetime),
        points=bone_points,
    )
    return MarkerArray(markers=[joints, bones])


def marker_array_from_skeletons(
    skeletons: Sequence[Skeleton],
    t: float | Time,
    *,
    frame_id: str = "camera",
    other_color: tuple[float, float, float, float] | None = None,
    delete_all: bool = False,
    lifetime: float = 0.5,
) -> MarkerArray:
    """The markers of several skeletons in one array (:func:`marker_array_from_skeleton`
    each). Ids come from track ids; an untracked skeleton is told apart by its position in
    ``skeletons``. With ``other_color`` every skeleton but the first (the operator) has its
    joints in that colour; with ``delete_all`` the array starts with a DELETEALL marker,
    so nobody from an earlier array lingers."""
    markers: list[Marker] = []
    if delete_all:
        markers.append(
            Marker(
                header=header(t, frame_id),
                ns="wigwag",
                type=Marker.ARROW,
                action=Marker.DELETEALL,
                lifetime=_duration_from_seconds(lifetime),
            )
        )
    for i, skeleton in enumerate(skeletons):
        tracked = skeleton if skeleton.track_id is not None else replace(skeleton, track_id=i)
        color = JOINT_COLOR if other_color is None or i == 0 else other_color
        markers += marker_array_from_skeleton(
            tracked, t, frame_id=frame_id, joint_color=color, lifetime=lifetime
        ).markers
    return MarkerArray(markers=markers)


def image_marker_from_skeletons(
    skeletons: Sequence[Skeleton],
    t: float | Time,
    *,
    size: tuple[int, int],
    frame_id: str = "camera",
    other_color: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0),
    width: float = 3.0,
) -> ImageMarker:
    """One ``visualization_msgs/ImageMarker`` LINE_LIST of every skeleton's bones in pixels
    of an image of ``size`` (width, height), the first skeleton (the operator) in the joint
    colour and the others in ``other_color``: what Foxglove's Image panel draws over the
    camera image. One marker a frame, so an empty list of skeletons clears the drawing."""
    w, h = size
    points: list[Point] = []
    colors: list[ColorRGBA] = []
    for i, skeleton in enumerate(skeletons):
        color = ColorRGBA(*(JOINT_COLOR if i == 0 else other_color))
        xy = skeleton.points[:, :2]
        for a, b in skeleton.layout.bones:
            ends = xy[[skeleton.layout.index(a), skeleton.layout.index(b)]]
            if not np.isfinite(ends).all():
                continue
            for x, y in ends:
                points.append(Point(x=float(x) * w, y=float(y) * h, z=0.0))
                colors.append(color)
    return ImageMarker(
        header=header(t, frame_id),
        ns="wigwag",
        id=0,
        type=ImageMarker.LINE_LIST,
        action=ImageMarker.ADD,
        scale=width,
        outline_color=ColorRGBA(*JOINT_COLOR),
        points=points,
        outline_colors=colors,
    )


# --- The robot and its world ---------------------------------------------------------------


def pose_stamped_from_pose(
    x: float, y: float, yaw: float, t: float | Time, *, frame_id: str = "map"
) -> PoseStamped:
    """A ``geometry_msgs/PoseStamped`` of a robot at (``x``, ``y``) metres heading ``yaw``."""
    return PoseStamped(
        header=header(t, frame_id),
        pose=Pose(position=Point(x=float(x), y=float(y), z=0.0), orientation=quaternion_from_yaw(yaw)),
    )


def path_from_poses(
    poses: Sequence[tuple[float, float, float]], t: float | Time, *, frame_id: str = "map"
) -> Path:
    """A ``nav_msgs/Path`` through (x, y, yaw) poses, each stamped ``t``."""
    stamp = t if isinstance(t, Time) else time_from_seconds(t)
    return Path(
        header=header(stamp, frame_id),
        poses=[pose_stamped_from_pose(x, y, yaw, stamp, frame_id=frame_id) for x, y, yaw in poses],
    )


def occupancy_grid(
    cells: np.ndarray,
    *,
    resolution: float,
    origin: tuple[float, float],
    t: float | Time,
    frame_id: str = "map",
) -> OccupancyGrid:
    """A ``nav_msgs/OccupancyGrid`` of ``cells`` (rows, cols) int8 (0 free, 100 occupied,
    -1 unknown), row 0 at ``origin``'s y (south) as wigwag's grids and ROS 2 store them."""
    rows, cols = cells.shape
    stamp = t if isinstance(t, Time) else time_from_seconds(t)
    info = MapMetaData(
        map_load_time=stamp,
        resolution=float(resolution),
        width=cols,
        height=rows,
        origin=Pose(position=Point(x=float(origin[0]), y=float(origin[1]), z=0.0), orientation=Quaternion()),
    )
    data = np.asarray(cells, dtype=np.int8).reshape(-1).tolist()
    return OccupancyGrid(header=header(stamp, frame_id), info=info, data=data)


# --- Other messages ------------------------------------------------------------------------


def compressed_image(jpeg: bytes, t: float | Time, *, frame_id: str = "camera") -> CompressedImage:
    """A ``sensor_msgs/CompressedImage`` of JPEG bytes."""
    return CompressedImage(header=header(t, frame_id), format="jpeg", data=list(jpeg))


def string_from_json(message: Mapping[str, Any], *, strict: bool = True) -> String:
    """A ``std_msgs/String`` carrying ``message`` as compact JSON (:func:`wigwag.codec.jsonl.encode`)."""
    return String(data=encode(message, strict=strict))


def json_from_string(message: String) -> dict[str, Any]:
    """The JSON object a ``std_msgs/String`` carries; ValueError for anything else."""
    return decode(message.data)
