#!/usr/bin/env python3
"""Writes the KITTI scans of ../shared as a ROS 2 bag in rosbag2's sqlite3 storage, with
Python's sqlite3 and the CDR encoder beside this file: independent of lidarpr's readers.

The tables are the ones rosbag2_storage_default_plugins creates (schema, metadata, topics
with offered_qos_profiles, messages with a timestamp index); messages.timestamp is the
message's header stamp [ns]. --folder writes a bag folder instead: metadata.yaml
(rosbag2_bagfile_information, version 5) and the messages split by time into <name>_0.db3
and <name>_1.db3 at the middle frame, as `ros2 bag record --max-bag-duration` splits; the
second file's topics table lists the topics in the opposite order, so their ids differ.

recording_content() is what every writer of these tests records (write_mcap.py imports it):
  /points      the scan as sensor_msgs/PointCloud2 in frame "velodyne" (--layout)
  --poses odom      /odom nav_msgs/Odometry, "odom" -> child "velodyne", T_world_velo
  --poses pose      /pose geometry_msgs/PoseStamped in "odom", T_world_velo
  --poses pose_cov  /pose_cov geometry_msgs/PoseWithCovarianceStamped in "odom"
  --poses tf        /tf tf2_msgs/TFMessage "odom" -> "base_link" = T_world_velo * T_base_velo^-1,
                    and once, at the first frame, /tf_static "base_link" -> "velodyne" = T_base_velo
each pose at the frame's stamp and at the stamp + 50 ms (pose_samples(): interpolated
toward the next frame), the content write_ros1_bag.py writes into ROS 1 bags.
"""
import argparse
import os
import sqlite3
import sys

import numpy as np

import cdr_encode
import kitti_source


# The package of each message type: ROS 2 names a type <package>/msg/<Name>.
PACKAGES = {
    "PointCloud2": "sensor_msgs",
    "Odometry": "nav_msgs",
    "PoseStamped": "geometry_msgs",
    "PoseWithCovarianceStamped": "geometry_msgs",
    "TFMessage": "tf2_msgs",
}

POSE_TOPICS = {
    "odom": [("/odom", "Odometry")],
    "pose": [("/pose", "PoseStamped")],
    "pose_cov": [("/pose_cov", "PoseWithCovarianceStamped")],
    "tf": [("/tf", "TFMessage"), ("/tf_static", "TFMessage")],
    "none": [],
}


def ros2_type(kind):
    return f"{PACKAGES[kind]}/msg/{kind}"


def topics_of(poses):
    """[(topic, kind)] a recording with `poses` carries, /points first."""
    return [("/points", "PointCloud2")] + POSE_TOPICS[poses]


def _pose_message(poses, stamp_ns, T):
    """The message of one pose sample, as a recording_content() entry."""
    if poses == "odom":
        return {"stamp_ns": stamp_ns, "topic": "/odom", "kind": "Odometry",
                "content": {"stamp_ns": stamp_ns, "frame_id": "odom", "child": "velodyne", "T": T}}
    if poses == "pose":
        return {"stamp_ns": stamp_ns, "topic": "/pose", "kind": "PoseStamped",
                "content": {"stamp_ns": stamp_ns, "frame_id": "odom", "T": T}}
    if poses == "pose_cov":
        return {"stamp_ns": stamp_ns, "topic": "/pose_cov", "kind": "PoseWithCovarianceStamped",
                "content": {"stamp_ns": stamp_ns, "frame_id": "odom", "T": T}}
    T_odom_base = T @ np.linalg.inv(kitti_source.T_base_velo())
    return {"stamp_ns": stamp_ns, "topic": "/tf", "kind": "TFMessage",
            "content": {"transforms": [(stamp_ns, "odom", "base_link", T_odom_base)]}}


def recording_content(frames, layout, poses):
    """Every message of the recording in time order (a cloud before a pose of the same
    stamp): dicts of stamp_ns, topic, kind (the type's name without package) and content
    (the encoder's arguments)."""
    messages = []
    if poses == "tf" and frames:
        messages.append({"stamp_ns": frames[0].stamp_ns, "topic": "/tf_static", "kind": "TFMessage",
                         "content": {"transforms": [(frames[0].stamp_ns, "base_link", "velodyne",
                                                     kitti_source.T_base_velo())]}})
    for frame in frames:
        messages.append({"stamp_ns": frame.stamp_ns, "topic": "/points", "kind": "PointCloud2",
                         "content": {"stamp_ns": frame.stamp_ns, "frame_id": "velodyne",
                                     "cloud": kitti_source.pack_cloud(frame, layout)}})
    if poses != "none":
        messages += [_pose_message(poses, stamp_ns, T) for stamp_ns, T in kitti_source.pose_samples(frames)]
    # sorted() is stable: equal stamps keep the order above (/tf_static, the cloud, its pose).
    return sorted(messages, key=lambda message: message["stamp_ns"])


def qos_profiles(topic):
    """offered_qos_profiles as rosbag2 writes it (YAML); /tf_static is latched."""
    durability = 1 if topic == "/tf_static" else 2  # transient local, volatile
    return ("- history: 3\n  depth: 0\n  reliability: 1\n"
            f"  durability: {durability}\n  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n"
            "  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n  liveliness: 1\n"
            "  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n"
            "  avoid_ros_namespace_conventions: false")


def write_db3_file(path, topics, messages, big_endian):
    """One sqlite3 file: `topics` [(name, kind)] in that order (ids 1, 2, ...), `messages`."""
    if os.path.exists(path):
        os.remove(path)
    db = sqlite3.connect(path)
    db.executescript("""
        CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
        CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL,
                              metadata TEXT NOT NULL);
        CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                            serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
        CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
                              timestamp INTEGER NOT NULL, data BLOB NOT NULL);
        CREATE INDEX timestamp_idx ON messages (timestamp ASC);
    """)
    db.execute("INSERT INTO schema VALUES (3, 'humble')")
    ids = {}
    for topic_id, (name, kind) in enumerate(topics, start=1):
        db.execute("INSERT INTO topics VALUES (?, ?, ?, 'cdr', ?)",
                   (topic_id, name, ros2_type(kind), qos_profiles(name)))
        ids[name] = topic_id
    for message in messages:
        data = cdr_encode.encode(cdr_encode.CdrWriter(big_endian), message["kind"], message["content"])
        db.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)",
                   (ids[message["topic"]], message["stamp_ns"], data))
    db.commit()
    db.close()


def metadata_yaml(files, topics, messages_per_file):
    """rosbag2's metadata.yaml (version 5) for the split files."""
    all_messages = [m for part in messages_per_file for m in part]
    start = min(m["stamp_ns"] for m in all_messages)
    end = max(m["stamp_ns"] for m in all_messages)
    lines = ["rosbag2_bagfile_information:", "  version: 5", "  storage_identifier: sqlite3",
             "  duration:", f"    nanoseconds: {end - start}",
             "  starting_time:", f"    nanoseconds_since_epoch: {start}",
             f"  message_count: {len(all_messages)}", "  topics_with_message_count:"]
    for name, kind in topics:
        count = sum(1 for m in all_messages if m["topic"] == name)
        lines += ["    - topic_metadata:", f"        name: {name}", f"        type: {ros2_type(kind)}",
                  "        serialization_format: cdr", '        offered_qos_profiles: ""',
                  f"      message_count: {count}"]
    lines += ['  compression_format: ""', '  compression_mode: ""', "  relative_file_paths:"]
    lines += [f"    - {name}" for name in files]
    lines += ["  files:"]
    for name, part in zip(files, messages_per_file):
        stamps = [m["stamp_ns"] for m in part]
        lines += [f"    - path: {name}", "      starting_time:",
                  f"        nanoseconds_since_epoch: {min(stamps)}", "      duration:",
                  f"        nanoseconds: {max(stamps) - min(stamps)}", f"      message_count: {len(part)}"]
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--shared", required=True, help="the ../shared folder with data/kitti")
    parser.add_argument("--out", required=True, help="the .db3 file, or the bag folder with --folder")
    parser.add_argument("--layout", default="xyzi", choices=sorted(kitti_source.LAYOUTS))
    parser.add_argument("--poses", default="odom", choices=sorted(POSE_TOPICS))
    parser.add_argument("--endian", default="little", choices=["little", "big"],
                        help="the CDR encapsulation of every message")
    parser.add_argument("--limit", type=int, default=None, help="only the first N frames")
    parser.add_argument("--points", type=int, default=None,
                        help="only the first N points of each scan (the fuzz seeds)")
    parser.add_argument("--folder", action="store_true",
                        help="a bag folder: metadata.yaml and two .db3 files split at the middle frame")
    args = parser.parse_args()

    frames = kitti_source.read_kitti_frames(args.shared, args.limit, args.points)
    if not frames:
        sys.exit(f"{args.shared}: no KITTI frames")
    topics = topics_of(args.poses)
    messages = recording_content(frames, args.layout, args.poses)
    big_endian = args.endian == "big"
    if not args.folder:
        write_db3_file(args.out, topics, messages, big_endian)
        return
    os.makedirs(args.out, exist_ok=True)
    name = os.path.basename(os.path.normpath(args.out))
    split_ns = frames[len(frames) // 2].stamp_ns
    parts = [[m for m in messages if m["stamp_ns"] < split_ns],
             [m for m in messages if m["stamp_ns"] >= split_ns]]
    files = [f"{name}_0.db3", f"{name}_1.db3"]
    write_db3_file(os.path.join(args.out, files[0]), topics, parts[0], big_endian)
    write_db3_file(os.path.join(args.out, files[1]), list(reversed(topics)), parts[1], big_endian)
    with open(os.path.join(args.out, "metadata.yaml"), "w") as f:
        f.write(metadata_yaml(files, topics, parts))


if __name__ == "__main__":
    main()
