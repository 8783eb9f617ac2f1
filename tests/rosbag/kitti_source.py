"""The real KITTI 00 scans of ../shared as a recording's content, for the bag writers.

Independent of lidarpr's readers: the scans are read with numpy from the .bin files and the
poses are the KITTI camera poses turned into the Velodyne's frame from calib.txt's Tr, as
KITTI's development kit defines them (T_world_velo = Tr^-1 * T_world_cam0 * Tr). Stamps are
times.txt plus a base epoch (KITTI 00 was recorded on 2011-10-03), so they look like a
robot's UNIX times.
"""
import os

import numpy as np

BASE_EPOCH_S = 1317646000  # 2011-10-03, the day KITTI 00 was driven


class Frame:
    def __init__(self, frame_id, stamp_ns, points, T_world_velo):
        self.frame_id = frame_id        # the KITTI file number
        self.stamp_ns = stamp_ns        # int, ns since the UNIX epoch
        self.points = points            # (N, 4) float32: x, y, z, reflectance
        self.T_world_velo = T_world_velo  # (4, 4) float64


def shifted(frame, offset_ns):
    """`frame` `offset_ns` later: the same scan and pose, a later stamp."""
    return Frame(frame.frame_id, frame.stamp_ns + offset_ns, frame.points, frame.T_world_velo)


def _read_calib_tr(path):
    with open(path) as f:
        for line in f:
            if line.startswith("Tr:"):
                values = [float(v) for v in line.split()[1:]]
                T = np.eye(4)
                T[:3, :4] = np.array(values).reshape(3, 4)
                return T
    raise ValueError(f"{path}: no Tr line")


def read_kitti_frames(shared_dir, limit=None, points=None):
    """The frames of <shared>/data/kitti sequence 00, in frame order (the first `limit`
    frames, each with its first `points` points, when given)."""
    root = os.path.join(shared_dir, "data", "kitti")
    sequence = os.path.join(root, "sequences", "00")
    times = np.loadtxt(os.path.join(sequence, "times.txt"), dtype=np.float64)
    poses = np.loadtxt(os.path.join(root, "poses", "00.txt"), dtype=np.float64)
    tr = _read_calib_tr(os.path.join(sequence, "calib.txt"))
    tr_inv = np.linalg.inv(tr)
    files = sorted(f for f in os.listdir(os.path.join(sequence, "velodyne")) if f.endswith(".bin"))
    frames = []
    for name in files[:limit]:
        frame_id = int(name[:-4])
        cloud = np.fromfile(os.path.join(sequence, "velodyne", name), dtype=np.float32)
        T_cam = np.eye(4)
        T_cam[:3, :4] = poses[frame_id].reshape(3, 4)
        stamp_ns = BASE_EPOCH_S * 1_000_000_000 + int(round(times[frame_id] * 1e9))
        frames.append(Frame(frame_id, stamp_ns, cloud.reshape(-1, 4)[:points], tr_inv @ T_cam @ tr))
    return frames


def quaternion_xyzw(R):
    """Unit quaternion (x, y, z, w) of a rotation matrix, w >= 0 (Shepperd's method)."""
    t = np.trace(R)
    if t > 0:
        s = np.sqrt(t + 1.0) * 2
        q = [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2
        q = [0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
    elif R[1, 1] > R[2, 2]:
        s = np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2
        q = [(R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
    else:
        s = np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2
        q = [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s, (R[1, 0] - R[0, 1]) / s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return q if q[3] >= 0 else -q


# sensor_msgs/PointField datatypes
INT8, UINT8, INT16, UINT16, INT32, UINT32, FLOAT32, FLOAT64 = 1, 2, 3, 4, 5, 6, 7, 8
_NUMPY = {INT8: "i1", UINT8: "u1", INT16: "i2", UINT16: "u2", INT32: "i4", UINT32: "u4",
          FLOAT32: "f4", FLOAT64: "f8"}

# How the writers lay a KITTI scan out as a PointCloud2, after the drivers they imitate.
# Each entry: (fields as (name, offset, datatype), point_step, organised rows (0 =
# unorganised), big-endian). Synthetic per-point values, so a reader's result can be
# recomputed from the KITTI file alone:
#   ring[i] = i % 64;
#   azimuth fraction a[i] = (atan2(-y, x) mod 2 pi) / (2 pi), the scan's 0.1 s sweep:
#   ouster t (uint32 ns from the stamp) = round(a * 1e8); velodyne time (float32 s from the
#   stamp) = a * 0.1; hesai timestamp (float64 absolute s) = stamp_s + a * 0.1; livox
#   timestamp (float64 absolute ns) = stamp_ns + round(a * 1e8).
LAYOUTS = {
    # KITTI's own record: x, y, z, intensity float32, packed
    "xyzi": ([("x", 0, FLOAT32), ("y", 4, FLOAT32), ("z", 8, FLOAT32), ("intensity", 12, FLOAT32)],
             16, 0, False),
    # ouster_ros: padding after z, intensity float32, t uint32 ns, reflectivity / ring /
    # ambient uint16, range uint32, point_step 48; organised 64 rows, the last row padded
    # with NaN points (is_dense false)
    "ouster": ([("x", 0, FLOAT32), ("y", 4, FLOAT32), ("z", 8, FLOAT32), ("intensity", 16, FLOAT32),
                ("t", 20, UINT32), ("reflectivity", 24, UINT16), ("ring", 26, UINT16),
                ("ambient", 28, UINT16), ("range", 32, UINT32)], 48, 64, False),
    # velodyne_pointcloud PointXYZIRT: x, y, z, (pad), intensity, ring uint16, time float32
    "velodyne": ([("x", 0, FLOAT32), ("y", 4, FLOAT32), ("z", 8, FLOAT32), ("intensity", 16, FLOAT32),
                  ("ring", 20, UINT16), ("time", 24, FLOAT32)], 32, 0, False),
    # hesai_ros_driver: x, y, z, intensity float32, ring uint16, timestamp float64 absolute s
    "hesai": ([("x", 0, FLOAT32), ("y", 4, FLOAT32), ("z", 8, FLOAT32), ("intensity", 12, FLOAT32),
               ("ring", 16, UINT16), ("timestamp", 18, FLOAT64)], 26, 0, False),
    # livox_ros_driver2: x, y, z, intensity float32, tag, line uint8, timestamp float64 ns
    "livox": ([("x", 0, FLOAT32), ("y", 4, FLOAT32), ("z", 8, FLOAT32), ("intensity", 12, FLOAT32),
               ("tag", 16, UINT8), ("line", 17, UINT8), ("timestamp", 18, FLOAT64)], 26, 0, False),
    # float64 coordinates and a uint16 intensity (reflectance * 65535, rounded)
    "xyz64": ([("x", 0, FLOAT64), ("y", 8, FLOAT64), ("z", 16, FLOAT64), ("intensity", 24, UINT16)],
              26, 0, False),
    # KITTI's record, big-endian (is_bigendian true)
    "xyzi_be": ([("x", 0, FLOAT32), ("y", 4, FLOAT32), ("z", 8, FLOAT32), ("intensity", 12, FLOAT32)],
                16, 0, True),
}


def pack_cloud(frame, layout):
    """A PointCloud2's content for `frame` in `layout`, as a dict: height, width, fields
    [(name, offset, datatype, count)], is_bigendian, point_step, row_step, data (bytes),
    is_dense."""
    fields, point_step, rows, big_endian = LAYOUTS[layout]
    points = frame.points
    n = len(points)
    if rows:
        width = -(-n // rows)
        height = rows
    else:
        width, height = n, 1
    total = width * height
    order = ">" if big_endian else "<"
    dtype = np.dtype({"names": [f[0] for f in fields],
                      "formats": [order + _NUMPY[f[2]] for f in fields],
                      "offsets": [f[1] for f in fields], "itemsize": point_step})
    cloud = np.zeros(total, dtype=dtype)
    x, y, z, reflectance = (points[:, i] for i in range(4))
    fraction = np.mod(np.arctan2(-y.astype(np.float64), x.astype(np.float64)), 2 * np.pi) / (2 * np.pi)
    stamp_s = frame.stamp_ns / 1e9
    values = {
        "x": x, "y": y, "z": z, "intensity": reflectance,
        "ring": np.arange(n) % 64, "line": np.arange(n) % 64,
        "t": np.round(fraction * 1e8), "time": (fraction * 0.1).astype(np.float32),
        "reflectivity": np.zeros(n), "ambient": np.zeros(n), "range": np.zeros(n), "tag": np.zeros(n),
    }
    if layout == "hesai":
        values["timestamp"] = stamp_s + fraction * 0.1
    if layout == "livox":
        values["timestamp"] = frame.stamp_ns + np.round(fraction * 1e8)
    if layout == "xyz64":
        values["intensity"] = np.round(reflectance.astype(np.float64) * 65535)
    for name, _, _ in fields:
        cloud[name][:n] = values[name]
    if total > n:
        for name in ("x", "y", "z"):
            cloud[name][n:] = np.nan
    return {
        "height": height, "width": width,
        "fields": [(name, offset, datatype, 1) for name, offset, datatype in fields],
        "is_bigendian": big_endian, "point_step": point_step, "row_step": point_step * width,
        "data": cloud.tobytes(), "is_dense": total == n,
    }


# The poses every writer records (write_ros1_bag.py, write_db3.py, write_mcap.py).
POSE_OFFSET_NS = 50_000_000  # the second pose sample of each frame, after its stamp


def T_base_velo():
    """The Velodyne on the car: 0.8 m ahead of base_link, 1.7 m up, turned 2 degrees left:
    the /tf_static edge base_link -> velodyne of the writers' --poses tf."""
    yaw = np.radians(2.0)
    T = np.eye(4)
    T[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    T[:3, 3] = [0.8, 0.0, 1.7]
    return T


def slerp(q0, q1, fraction):
    """Shortest-arc interpolation of unit quaternions (x, y, z, w)."""
    dot = float(np.dot(q0, q1))
    if dot < 0.0:
        q1, dot = -q1, -dot
    if dot > 0.9995:  # nearly equal: linear, renormalised
        q = q0 + fraction * (q1 - q0)
        return q / np.linalg.norm(q)
    theta = np.arccos(dot)
    return (np.sin((1 - fraction) * theta) * q0 + np.sin(fraction * theta) * q1) / np.sin(theta)


def rotation_of_quaternion(q):
    """The rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def pose_samples(frames):
    """(stamp_ns, T_world_velo) at each frame's stamp and 50 ms after it, in time order. The
    later sample is the motion to the next frame interpolated there (translation linearly,
    rotation by slerp; the last frame's pose is held): a scan's stamp is always a sample,
    and the samples between scans exercise a reader's interpolation."""
    samples = []
    for i, frame in enumerate(frames):
        samples.append((frame.stamp_ns, frame.T_world_velo))
        T = frame.T_world_velo
        if i + 1 < len(frames):
            following = frames[i + 1]
            fraction = POSE_OFFSET_NS / (following.stamp_ns - frame.stamp_ns)
            q = slerp(quaternion_xyzw(frame.T_world_velo[:3, :3]),
                      quaternion_xyzw(following.T_world_velo[:3, :3]), fraction)
            T = np.eye(4)
            T[:3, :3] = rotation_of_quaternion(q)
            T[:3, 3] = (1 - fraction) * frame.T_world_velo[:3, 3] + fraction * following.T_world_velo[:3, 3]
        samples.append((frame.stamp_ns + POSE_OFFSET_NS, T))
    return samples
