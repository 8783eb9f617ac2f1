"""Writes the KITTI 00 scans of ../shared into a ROS 1 bag with Debian's python3-rosbag.

The bag is written by ROS's own writer, not by lidarpr, so that the reader is tested
against the format as ROS writes it (chunks of --chunk-threshold bytes, compressed by
python's bz2 or by roslz4's LZ4 frames; connection, chunk info and index data records).

Content, every message's log time equal to its header stamp:
  /points      sensor_msgs/PointCloud2, frame "velodyne", one per frame at frame.stamp_ns,
               fields and data from kitti_source.pack_cloud(frame, --layout).
  --poses odom nav_msgs/Odometry on /odom ("odom" -> child "velodyne") = T_world_velo;
  --poses pose geometry_msgs/PoseStamped on /pose ("odom") = T_world_velo;
  --poses pose_cov
               geometry_msgs/PoseWithCovarianceStamped on /pose_cov ("odom") = T_world_velo,
               covariance diag(0.01, 0.01, 0.01, 0.001, 0.001, 0.001);
  --poses tf   tf2_msgs/TFMessage on /tf: odom -> base_link = T_world_velo * inv(T_base_velo),
               and one latched message on /tf_static (at the first stamp): base_link ->
               velodyne = T_base_velo, translation (0.8, 0, 1.7), yaw 2 degrees; so only the
               chain of both gives the scan's pose.
Each pose is written twice per frame: at the frame's stamp (= T_world_velo) and 50 ms later,
the motion to the next frame interpolated there (translation linearly, rotation by slerp;
the last frame's pose is held). A scan's stamp is thus always one of the samples, and the
samples between scans exercise interpolation without changing any scan's pose.
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kitti_source  # noqa: E402

import genpy  # noqa: E402
import rosbag  # noqa: E402
from geometry_msgs.msg import (PoseStamped, PoseWithCovarianceStamped,  # noqa: E402
                               TransformStamped)
from nav_msgs.msg import Odometry  # noqa: E402
from sensor_msgs.msg import PointCloud2, PointField  # noqa: E402
from tf2_msgs.msg import TFMessage  # noqa: E402

def ros_time(stamp_ns):
    return genpy.Time(stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000)


def fill_pose(pose, T):
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in T[:3, 3])
    q = kitti_source.quaternion_xyzw(T[:3, :3])
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = (
        float(v) for v in q)


def fill_transform(transform, T):
    transform.translation.x, transform.translation.y, transform.translation.z = (
        float(v) for v in T[:3, 3])
    q = kitti_source.quaternion_xyzw(T[:3, :3])
    (transform.rotation.x, transform.rotation.y, transform.rotation.z,
     transform.rotation.w) = (float(v) for v in q)


def cloud_message(frame, layout):
    packed = kitti_source.pack_cloud(frame, layout)
    msg = PointCloud2()
    msg.header.stamp = ros_time(frame.stamp_ns)
    msg.header.frame_id = "velodyne"
    msg.height, msg.width = packed["height"], packed["width"]
    msg.fields = [PointField(name=name, offset=offset, datatype=datatype, count=count)
                  for name, offset, datatype, count in packed["fields"]]
    msg.is_bigendian = packed["is_bigendian"]
    msg.point_step, msg.row_step = packed["point_step"], packed["row_step"]
    msg.data = packed["data"]
    msg.is_dense = packed["is_dense"]
    return msg


def transform_stamped(stamp_ns, parent, child, T):
    edge = TransformStamped()
    edge.header.stamp = ros_time(stamp_ns)
    edge.header.frame_id = parent
    edge.child_frame_id = child
    fill_transform(edge.transform, T)
    return edge


def pose_messages(kind, stamp_ns, T_world_velo):
    """[(topic, message)] for one pose sample."""
    stamp = ros_time(stamp_ns)
    if kind == "odom":
        msg = Odometry()
        msg.header.stamp, msg.header.frame_id, msg.child_frame_id = stamp, "odom", "velodyne"
        fill_pose(msg.pose.pose, T_world_velo)
        return [("/odom", msg)]
    if kind == "pose":
        msg = PoseStamped()
        msg.header.stamp, msg.header.frame_id = stamp, "odom"
        fill_pose(msg.pose, T_world_velo)
        return [("/pose", msg)]
    if kind == "pose_cov":
        msg = PoseWithCovarianceStamped()
        msg.header.stamp, msg.header.frame_id = stamp, "odom"
        fill_pose(msg.pose.pose, T_world_velo)
        msg.pose.covariance = list(np.diag([0.01, 0.01, 0.01, 0.001, 0.001, 0.001]).ravel())
        return [("/pose_cov", msg)]
    if kind == "tf":
        T_odom_base = T_world_velo @ np.linalg.inv(kitti_source.T_base_velo())
        return [("/tf", TFMessage(transforms=[
            transform_stamped(stamp_ns, "odom", "base_link", T_odom_base)]))]
    raise ValueError(f"unknown --poses {kind}")


def write_latched(bag, topic, msg, stamp_ns):
    header = {"topic": topic, "type": msg._type, "md5sum": msg._md5sum,
              "message_definition": msg._full_text, "callerid": "/write_ros1_bag",
              "latching": "1"}
    bag.write(topic, msg, ros_time(stamp_ns), connection_header=header)


def lap_messages(frames, layout, poses):
    """(stamp_ns, order, topic, message) of the frames' clouds and poses, in time order (a
    cloud before a pose of its stamp)."""
    timed = [(frame.stamp_ns, 0, "/points", cloud_message(frame, layout)) for frame in frames]
    if poses != "none":
        for stamp_ns, T in kitti_source.pose_samples(frames):
            timed.extend((stamp_ns, 1, topic, msg) for topic, msg in pose_messages(poses, stamp_ns, T))
    timed.sort(key=lambda item: (item[0], item[1]))
    return timed


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", required=True, help="the ../shared folder")
    parser.add_argument("--out", required=True, help="the .bag file to write")
    parser.add_argument("--compression", default="none", choices=["none", "bz2", "lz4"])
    parser.add_argument("--layout", default="xyzi", choices=sorted(kitti_source.LAYOUTS))
    parser.add_argument("--poses", default="odom",
                        choices=["odom", "tf", "pose", "pose_cov", "none"])
    parser.add_argument("--limit", type=int, default=None, help="write the first N frames")
    parser.add_argument("--points", type=int, default=None,
                        help="only the first N points of each scan (the fuzz seeds)")
    parser.add_argument("--repeat", type=int, default=1,
                        help="the frames N times over, each lap after the last (a large bag)")
    parser.add_argument("--chunk-threshold", type=int, default=768 * 1024,
                        help="uncompressed bytes after which a chunk is closed")
    args = parser.parse_args()

    frames = kitti_source.read_kitti_frames(args.shared, args.limit, args.points)
    if not frames:
        sys.exit(f"{args.shared}: no KITTI 00 frames")
    with rosbag.Bag(args.out, "w", compression=args.compression,
                    chunk_threshold=args.chunk_threshold) as bag:
        if args.poses == "tf":
            static = TFMessage(transforms=[
                transform_stamped(frames[0].stamp_ns, "base_link", "velodyne", kitti_source.T_base_velo())])
            write_latched(bag, "/tf_static", static, frames[0].stamp_ns)
        # One lap of the frames at a time, so a --repeat bag never sits in memory.
        lap_ns = frames[-1].stamp_ns - frames[0].stamp_ns + 1_000_000_000
        for lap in range(args.repeat):
            lap_frames = [kitti_source.shifted(frame, lap * lap_ns) for frame in frames]
            for stamp_ns, _, topic, msg in lap_messages(lap_frames, args.layout, args.poses):
                bag.write(topic, msg, ros_time(stamp_ns))

if __name__ == "__main__":
    main()
