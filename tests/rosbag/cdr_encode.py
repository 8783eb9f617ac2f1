"""OMG CDR (XCDR1, ROS 2's default serialisation) and the ROS 2 messages the rosbag tests
record, written from the specifications and independent of lidarpr's readers.

CDR as rmw (Fast DDS, Cyclone DDS) writes it: a 4-byte encapsulation header (00 01 00 00
for CDR_LE, 00 00 00 00 for CDR_BE), then each primitive aligned to a multiple of its own
size counted from the byte after that header; a string is a u32 length that counts a
terminating NUL, the bytes and the NUL; a sequence a u32 element count and the elements;
a fixed array only its elements. The message layouts follow ROS 2's common_interfaces.

The message encoders take any writer with the methods of CdrWriter, so write_mcap.py's
ROS 1 writer reuses them with ROS 1's own header and packing.
"""
import struct

import numpy as np

from kitti_source import quaternion_xyzw


class CdrWriter:
    """One CDR message, little- or big-endian."""

    def __init__(self, big_endian=False):
        self.big_endian = big_endian
        self._order = ">" if big_endian else "<"
        self._body = bytearray()  # after the encapsulation header: alignment counts from here

    def _align(self, size):
        self._body += b"\0" * (-len(self._body) % size)

    def _primitive(self, code, size, value):
        self._align(size)
        self._body += struct.pack(self._order + code, value)

    def u8(self, value):
        self._primitive("B", 1, value)

    def boolean(self, value):
        self._primitive("B", 1, 1 if value else 0)

    def u32(self, value):
        self._primitive("I", 4, value)

    def i32(self, value):
        self._primitive("i", 4, value)

    def f64(self, value):
        self._primitive("d", 8, float(value))

    def string(self, text):
        encoded = text.encode("utf-8") + b"\0"
        self.u32(len(encoded))
        self._body += encoded

    def sequence_length(self, count):
        self.u32(count)

    def uint8_sequence(self, data):
        self.u32(len(data))
        self._body += data

    def header(self, stamp_ns, frame_id):
        """std_msgs/msg/Header: builtin_interfaces/Time (int32 sec, uint32 nanosec), frame_id."""
        self.i32(stamp_ns // 1_000_000_000)
        self.u32(stamp_ns % 1_000_000_000)
        self.string(frame_id)

    def message(self):
        encapsulation = b"\x00\x00\x00\x00" if self.big_endian else b"\x00\x01\x00\x00"
        return encapsulation + bytes(self._body)


def quaternion_of(T):
    """(x, y, z, w) of the rotation of a 4x4 transform."""
    return quaternion_xyzw(np.asarray(T)[:3, :3])


def _pose(writer, T):
    """geometry_msgs/Pose: Point position (x, y, z), Quaternion orientation (x, y, z, w)."""
    for value in np.asarray(T)[:3, 3]:
        writer.f64(value)
    for value in quaternion_of(T):
        writer.f64(value)


# The covariance of the PoseWithCovarianceStamped poses (x, y, z [m^2], rotations about
# x, y, z [rad^2]), as write_ros1_bag.py writes them; Odometry's are left zero, as there.
POSE_COVARIANCE_DIAGONAL = (0.01, 0.01, 0.01, 0.001, 0.001, 0.001)


def _covariance(writer, diagonal):
    """float64[36], row-major 6x6, `diagonal` (6 values) on its diagonal."""
    for value in np.diag(diagonal).reshape(-1):
        writer.f64(value)


def write_point_cloud2(writer, stamp_ns, frame_id, cloud):
    """sensor_msgs/PointCloud2 from kitti_source.pack_cloud's dict."""
    writer.header(stamp_ns, frame_id)
    writer.u32(cloud["height"])
    writer.u32(cloud["width"])
    writer.sequence_length(len(cloud["fields"]))
    for name, offset, datatype, count in cloud["fields"]:  # sensor_msgs/PointField
        writer.string(name)
        writer.u32(offset)
        writer.u8(datatype)
        writer.u32(count)
    writer.boolean(cloud["is_bigendian"])
    writer.u32(cloud["point_step"])
    writer.u32(cloud["row_step"])
    writer.uint8_sequence(cloud["data"])
    writer.boolean(cloud["is_dense"])


def write_odometry(writer, stamp_ns, frame_id, child_frame_id, T):
    """nav_msgs/Odometry: header, child_frame_id, PoseWithCovariance, TwistWithCovariance
    (a zero twist; zero covariances)."""
    writer.header(stamp_ns, frame_id)
    writer.string(child_frame_id)
    _pose(writer, T)
    _covariance(writer, [0.0] * 6)
    for _ in range(6):  # Twist: Vector3 linear, Vector3 angular
        writer.f64(0.0)
    _covariance(writer, [0.0] * 6)


def write_pose_stamped(writer, stamp_ns, frame_id, T):
    """geometry_msgs/PoseStamped."""
    writer.header(stamp_ns, frame_id)
    _pose(writer, T)


def write_pose_with_covariance_stamped(writer, stamp_ns, frame_id, T):
    """geometry_msgs/PoseWithCovarianceStamped."""
    writer.header(stamp_ns, frame_id)
    _pose(writer, T)
    _covariance(writer, POSE_COVARIANCE_DIAGONAL)


def write_tf_message(writer, transforms):
    """tf2_msgs/TFMessage: a sequence of geometry_msgs/TransformStamped, each given as
    (stamp_ns, parent frame, child frame, T_parent_child)."""
    writer.sequence_length(len(transforms))
    for stamp_ns, parent, child, T in transforms:
        writer.header(stamp_ns, parent)
        writer.string(child)
        for value in np.asarray(T)[:3, 3]:  # Transform: Vector3 translation
            writer.f64(value)
        for value in quaternion_of(T):  # Quaternion rotation
            writer.f64(value)


def encode(writer, kind, content):
    """The message of `kind` (a recording_content() entry's type) written with `writer`,
    as bytes."""
    if kind == "PointCloud2":
        write_point_cloud2(writer, content["stamp_ns"], content["frame_id"], content["cloud"])
    elif kind == "Odometry":
        write_odometry(writer, content["stamp_ns"], content["frame_id"], content["child"], content["T"])
    elif kind == "PoseStamped":
        write_pose_stamped(writer, content["stamp_ns"], content["frame_id"], content["T"])
    elif kind == "PoseWithCovarianceStamped":
        write_pose_with_covariance_stamped(writer, content["stamp_ns"], content["frame_id"], content["T"])
    elif kind == "TFMessage":
        write_tf_message(writer, content["transforms"])
    else:
        raise ValueError(f"no encoder for {kind}")
    return writer.message()
