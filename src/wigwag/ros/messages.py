"""ROS 2 Humble message types as Cyclone DDS IDL structs, under ROS 2's DDS type names.

Each class matches its ROS 2 Humble definition field for field (names, types, order,
nesting), carries the type name ROS 2 uses on the wire (``geometry_msgs::msg::dds_::Twist_``)
and serialises to plain little-endian CDR (XCDR1, ``00 01 00 00`` header), which is what
ROS 2 nodes exchange. Defaults are ROS 2's: zeros, empty strings and sequences. Sequences are
Python lists; ``float32`` fields hold floats and come back rounded to single precision.

Importing this module needs the ``cyclonedds`` package; nothing else in wigwag imports it.
"""

# No ``from __future__ import annotations``: cyclonedds resolves string annotations by
# looking names up in this module, which fails for builtins such as ``str``.
import difflib
import struct
import sys
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

try:
    import cyclonedds  # noqa: F401  # only to fail early with a clear message
except ImportError as err:
    raise ImportError(f"{__name__} needs the cyclonedds package: pip install cyclonedds") from err

from cyclonedds.idl import IdlStruct
from cyclonedds.idl._support import Buffer, Endianness
from cyclonedds.idl.types import float32, float64, int8, int32, uint8, uint32

from wigwag.errors import ConfigError
from wigwag.ros.names import ros_type_name
from wigwag.ros.pose_cdr import pack_pose_array, unpack_pose_array

if TYPE_CHECKING:
    # cyclonedds' own mypy plugin turns these into list types; without it mypy cannot read
    # their length arguments, so type checking sees the Python values instead.
    from typing import TypeAlias

    sequence = list
    Covariance: TypeAlias = list[float]
else:
    from cyclonedds.idl.types import array, sequence

    Covariance = array[float64, 36]

__all__ = [
    "MESSAGE_TYPES",
    "ColorRGBA",
    "CompressedImage",
    "Duration",
    "Header",
    "ImageMarker",
    "MapMetaData",
    "Marker",
    "MarkerArray",
    "MeshFile",
    "OccupancyGrid",
    "Odometry",
    "Path",
    "Point",
    "Pose",
    "PoseArray",
    "PoseStamped",
    "PoseWithCovariance",
    "Quaternion",
    "String",
    "Time",
    "Twist",
    "TwistStamped",
    "TwistWithCovariance",
    "UVCoordinate",
    "Vector3",
    "message_type",
]


def _zeros36() -> list[float]:
    return [0.0] * 36


# builtin_interfaces ------------------------------------------------------------------------


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Duration(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
    sec: int32 = 0
    nanosec: uint32 = 0


# std_msgs ----------------------------------------------------------------------------------


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class String(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str = ""


@dataclass
class ColorRGBA(IdlStruct, typename="std_msgs::msg::dds_::ColorRGBA_"):
    r: float32 = 0.0
    g: float32 = 0.0
    b: float32 = 0.0
    a: float32 = 0.0


# geometry_msgs -----------------------------------------------------------------------------


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    # ROS 2 defaults w to 1 (the identity rotation).
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@dataclass
class PoseArray(IdlStruct, typename="geometry_msgs::msg::dds_::PoseArray_"):
    """Serialises through :mod:`wigwag.ros.pose_cdr` (a skeleton a frame, so its cost
    counts), to the same bytes as the generic serialiser, which
    ``PoseArray.__idl__.serialize`` / ``.deserialize`` remain and which handles every
    other case (a buffer, big endian, XCDR2, a malformed message and its error)."""

    header: Header = field(default_factory=Header)
    poses: sequence[Pose] = field(default_factory=list)

    def serialize(
        self,
        buffer: Buffer | None = None,
        endianness: Endianness | None = None,
        use_version_2: bool | None = None,
    ) -> bytes:
        native_little = endianness is None and sys.byteorder == "little"
        if buffer is None and not use_version_2 and (native_little or endianness == Endianness.Little):
            try:
                stamp = self.header.stamp
                rows = [
                    (p.position.x, p.position.y, p.position.z,
                     p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w)
                    for p in self.poses
                ]  # fmt: skip
                return pack_pose_array(stamp.sec, stamp.nanosec, self.header.frame_id, rows)
            except (AttributeError, TypeError, ValueError, OverflowError, struct.error):
                pass  # the generic serialiser raises its own error for what it cannot write
        return super().serialize(buffer=buffer, endianness=endianness, use_version_2=use_version_2)

    @classmethod
    def deserialize(
        cls, data: bytes, has_header: bool = True, use_version_2: bool | None = None
    ) -> "PoseArray":
        parsed = unpack_pose_array(data) if has_header and not use_version_2 else None
        if parsed is None:
            return super().deserialize(data, has_header=has_header, use_version_2=use_version_2)
        sec, nanosec, frame_id, block = parsed
        poses = [
            Pose(Point(px, py, pz), Quaternion(qx, qy, qz, qw))
            for px, py, pz, qx, qy, qz, qw in block.tolist()
        ]
        return cls(header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=frame_id), poses=poses)


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    header: Header = field(default_factory=Header)
    twist: Twist = field(default_factory=Twist)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    """``covariance`` is the row-major 6x6 matrix over (x, y, z, roll, pitch, yaw): 36 floats."""

    pose: Pose = field(default_factory=Pose)
    covariance: Covariance = field(default_factory=_zeros36)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    """``covariance`` is the row-major 6x6 matrix over (x, y, z, roll, pitch, yaw): 36 floats."""

    twist: Twist = field(default_factory=Twist)
    covariance: Covariance = field(default_factory=_zeros36)


# sensor_msgs -------------------------------------------------------------------------------


@dataclass
class CompressedImage(IdlStruct, typename="sensor_msgs::msg::dds_::CompressedImage_"):
    """``format`` is e.g. ``"jpeg"`` or ``"png"``; ``data`` the encoded bytes as ints 0..255."""

    header: Header = field(default_factory=Header)
    format: str = ""
    data: sequence[uint8] = field(default_factory=list)


# visualization_msgs ------------------------------------------------------------------------


@dataclass
class UVCoordinate(IdlStruct, typename="visualization_msgs::msg::dds_::UVCoordinate_"):
    u: float32 = 0.0
    v: float32 = 0.0


@dataclass
class MeshFile(IdlStruct, typename="visualization_msgs::msg::dds_::MeshFile_"):
    filename: str = ""
    data: sequence[uint8] = field(default_factory=list)


@dataclass
class Marker(IdlStruct, typename="visualization_msgs::msg::dds_::Marker_"):
    """An RViz marker, as Humble defines it (with the texture and mesh-file fields).

    The class attributes are the message's constants: ``Marker.SPHERE_LIST``, ``Marker.ADD``.
    """

    ARROW = 0
    CUBE = 1
    SPHERE = 2
    CYLINDER = 3
    LINE_STRIP = 4
    LINE_LIST = 5
    CUBE_LIST = 6
    SPHERE_LIST = 7
    POINTS = 8
    TEXT_VIEW_FACING = 9
    MESH_RESOURCE = 10
    TRIANGLE_LIST = 11
    ADD = 0
    MODIFY = 0
    DELETE = 2
    DELETEALL = 3

    header: Header = field(default_factory=Header)
    ns: str = ""
    id: int32 = 0
    type: int32 = 0
    action: int32 = 0
    pose: Pose = field(default_factory=Pose)
    scale: Vector3 = field(default_factory=Vector3)
    color: ColorRGBA = field(default_factory=ColorRGBA)
    lifetime: Duration = field(default_factory=Duration)
    frame_locked: bool = False
    points: sequence[Point] = field(default_factory=list)
    colors: sequence[ColorRGBA] = field(default_factory=list)
    texture_resource: str = ""
    texture: CompressedImage = field(default_factory=CompressedImage)
    uv_coordinates: sequence[UVCoordinate] = field(default_factory=list)
    text: str = ""
    mesh_resource: str = ""
    mesh_file: MeshFile = field(default_factory=MeshFile)
    mesh_use_embedded_materials: bool = False


@dataclass
class MarkerArray(IdlStruct, typename="visualization_msgs::msg::dds_::MarkerArray_"):
    markers: sequence[Marker] = field(default_factory=list)


@dataclass
class ImageMarker(IdlStruct, typename="visualization_msgs::msg::dds_::ImageMarker_"):
    """A 2D marker drawn on an image (Foxglove's Image panel shows them), in pixels."""

    CIRCLE = 0
    LINE_STRIP = 1
    LINE_LIST = 2
    POLYGON = 3
    POINTS = 4
    ADD = 0
    REMOVE = 1

    header: Header = field(default_factory=Header)
    ns: str = ""
    id: int32 = 0
    type: int32 = 0
    action: int32 = 0
    position: Point = field(default_factory=Point)
    scale: float32 = 0.0
    outline_color: ColorRGBA = field(default_factory=ColorRGBA)
    filled: uint8 = 0
    fill_color: ColorRGBA = field(default_factory=ColorRGBA)
    lifetime: Duration = field(default_factory=Duration)
    points: sequence[Point] = field(default_factory=list)
    outline_colors: sequence[ColorRGBA] = field(default_factory=list)


# nav_msgs ----------------------------------------------------------------------------------


@dataclass
class Path(IdlStruct, typename="nav_msgs::msg::dds_::Path_"):
    header: Header = field(default_factory=Header)
    poses: sequence[PoseStamped] = field(default_factory=list)


@dataclass
class MapMetaData(IdlStruct, typename="nav_msgs::msg::dds_::MapMetaData_"):
    """``resolution`` in metres per cell; ``origin`` is the pose of cell (0, 0)'s corner."""

    map_load_time: Time = field(default_factory=Time)
    resolution: float32 = 0.0
    width: uint32 = 0
    height: uint32 = 0
    origin: Pose = field(default_factory=Pose)


@dataclass
class OccupancyGrid(IdlStruct, typename="nav_msgs::msg::dds_::OccupancyGrid_"):
    """``data`` is row-major, starting at the origin: occupancy 0..100, or -1 for unknown."""

    header: Header = field(default_factory=Header)
    info: MapMetaData = field(default_factory=MapMetaData)
    data: sequence[int8] = field(default_factory=list)


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


#: Every message type here by its ROS 2 name (``"geometry_msgs/msg/Twist"``).
MESSAGE_TYPES: dict[str, type[IdlStruct]] = {
    ros_type_name(cls.__idl_typename__): cls
    for cls in (
        Time,
        Duration,
        Header,
        String,
        ColorRGBA,
        Vector3,
        Point,
        Quaternion,
        Pose,
        PoseStamped,
        PoseArray,
        Twist,
        TwistStamped,
        PoseWithCovariance,
        TwistWithCovariance,
        CompressedImage,
        UVCoordinate,
        MeshFile,
        Marker,
        MarkerArray,
        ImageMarker,
        Path,
        MapMetaData,
        OccupancyGrid,
        Odometry,
    )
}


def message_type(name: str) -> type[IdlStruct]:
    """The message class for a ROS 2 type name: ``"geometry_msgs/msg/Twist"`` or
    ``"geometry_msgs/Twist"``. Unknown names raise ConfigError with the closest known ones."""
    parts = name.strip().split("/")
    full = f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else name.strip()
    try:
        return MESSAGE_TYPES[full]
    except KeyError:
        close = difflib.get_close_matches(full, MESSAGE_TYPES, n=3)
        hint = f"; did you mean {' or '.join(close)}?" if close else ""
        raise ConfigError(
            f"unknown ROS message type {name!r}{hint} (known: {', '.join(sorted(MESSAGE_TYPES))})"
        ) from None
