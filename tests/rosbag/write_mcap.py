#!/usr/bin/env python3
"""Writes the KITTI scans of ../shared as an MCAP file, from the MCAP specification
(https://mcap.dev/spec) with struct, lz4.frame and zstandard: independent of lidarpr's
readers and of the mcap library.

The file: magic, Header, then in the data section a Metadata record, a private record
(opcode 0x80, which readers must skip), and the messages. Chunked (the default), each
Chunk holds the Schema and Channel records of the channels first seen in it and the
Messages, and is followed by one Message Index record per channel in it; --unchunked
writes Schema, Channel and Message records straight into the data section. Then Data End
(the CRC-32 of every byte before it), and, unless --no-summary, the summary section
(Schemas, Channels, Chunk Indexes, Statistics) and the Summary Offset section, the Footer
(its summary CRC) and the magic again. The content is write_db3.recording_content(): the
same topics, frames and poses as the ROS 2 and ROS 1 writers. --encoding ros1 serialises
the messages as ROS 1 does (little-endian, packed, strings without NUL, a header with a
seq), with ROS 1's type names and message definitions.
"""
import argparse
import struct
import sys
import zlib

import cdr_encode
import kitti_source
import write_db3

MAGIC = b"\x89MCAP0\r\n"
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, CHUNK_INDEX = range(1, 9)
STATISTICS, METADATA, SUMMARY_OFFSET, DATA_END = 0x0B, 0x0C, 0x0E, 0x0F
PRIVATE_RECORD = 0x80  # the spec reserves 0x80-0xFF for private records, skipped by readers

# The message definitions schemas carry (ROS 1: the type's definition, then each type it
# uses after a line of '=' and "MSG: <type>"; ROS 2's ros2msg the same with "/msg/").
HEADER_DEFINITION = {"ros1": "uint32 seq\ntime stamp\nstring frame_id\n",
                     "cdr": "builtin_interfaces/Time stamp\nstring frame_id\n"}
DEFINITIONS = {
    "PointCloud2": ("std_msgs/Header header\nuint32 height\nuint32 width\nsensor_msgs/PointField[] fields\n"
                    "bool is_bigendian\nuint32 point_step\nuint32 row_step\nuint8[] data\nbool is_dense\n",
                    [("sensor_msgs/PointField", "string name\nuint32 offset\nuint8 datatype\nuint32 count\n")]),
    "Odometry": ("std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
                 "geometry_msgs/TwistWithCovariance twist\n",
                 [("geometry_msgs/PoseWithCovariance", "geometry_msgs/Pose pose\nfloat64[36] covariance\n"),
                  ("geometry_msgs/TwistWithCovariance", "geometry_msgs/Twist twist\nfloat64[36] covariance\n"),
                  ("geometry_msgs/Twist", "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n"),
                  ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n")]),
    "PoseStamped": ("std_msgs/Header header\ngeometry_msgs/Pose pose\n", []),
    "PoseWithCovarianceStamped": ("std_msgs/Header header\ngeometry_msgs/PoseWithCovariance pose\n",
                                  [("geometry_msgs/PoseWithCovariance",
                                    "geometry_msgs/Pose pose\nfloat64[36] covariance\n")]),
    "TFMessage": ("geometry_msgs/TransformStamped[] transforms\n",
                  [("geometry_msgs/TransformStamped",
                    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n"),
                   ("geometry_msgs/Transform", "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"),
                   ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n")]),
}
POSE_DEFINITIONS = [("geometry_msgs/Pose", "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n"),
                    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
                    ("geometry_msgs/Quaternion", "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n")]


def ros_type(kind, encoding):
    package = write_db3.PACKAGES[kind]
    return f"{package}/{kind}" if encoding == "ros1" else f"{package}/msg/{kind}"


def message_definition(kind, encoding):
    text, used = DEFINITIONS[kind]
    used = list(used) + [("std_msgs/Header", HEADER_DEFINITION[encoding])]
    if kind != "PointCloud2":
        used += POSE_DEFINITIONS
    for name, definition in used:
        if encoding == "cdr":
            package, short = name.split("/")
            name = f"{package}/msg/{short}"
        text += "=" * 80 + f"\nMSG: {name}\n{definition}"
    return text.encode("utf-8")


class Ros1Writer:
    """One ROS 1 message: little-endian and packed; a string a u32 length and its bytes (no
    NUL); std_msgs/Header u32 seq, time (u32 sec, u32 nsec), frame_id. The methods of
    cdr_encode.CdrWriter, so the same message encoders write it."""

    def __init__(self, seq=0):
        self._body = bytearray()
        self._seq = seq

    def u8(self, value):
        self._body += struct.pack("<B", value)

    def boolean(self, value):
        self.u8(1 if value else 0)

    def u32(self, value):
        self._body += struct.pack("<I", value)

    def i32(self, value):
        self._body += struct.pack("<i", value)

    def f64(self, value):
        self._body += struct.pack("<d", float(value))

    def string(self, text):
        encoded = text.encode("utf-8")
        self.u32(len(encoded))
        self._body += encoded

    def sequence_length(self, count):
        self.u32(count)

    def uint8_sequence(self, data):
        self.u32(len(data))
        self._body += data

    def header(self, stamp_ns, frame_id):
        self.u32(self._seq)
        self.u32(stamp_ns // 1_000_000_000)
        self.u32(stamp_ns % 1_000_000_000)
        self.string(frame_id)

    def message(self):
        return bytes(self._body)


# --- the primitives of MCAP records: little-endian, strings and byte arrays length-prefixed


def u16(value):
    return struct.pack("<H", value)


def u32(value):
    return struct.pack("<I", value)


def u64(value):
    return struct.pack("<Q", value)


def string(text):
    encoded = text.encode("utf-8")
    return u32(len(encoded)) + encoded


def string_map(entries):
    """Map<string, string>: a u32 byte length, then key and value strings."""
    body = b"".join(string(key) + string(value) for key, value in entries)
    return u32(len(body)) + body


def record(opcode, content):
    return struct.pack("<BQ", opcode, len(content)) + content


def schema_record(schema_id, name, encoding, data):
    return record(SCHEMA, u16(schema_id) + string(name) + string(encoding) + u32(len(data)) + data)


def channel_record(channel_id, schema_id, topic, message_encoding):
    return record(CHANNEL, u16(channel_id) + u16(schema_id) + string(topic) + string(message_encoding)
                  + string_map([]))


def message_record(channel_id, sequence, log_time, data):
    return record(MESSAGE, u16(channel_id) + u32(sequence) + u64(log_time) + u64(log_time) + data)


def compress(compression, data):
    if compression == "lz4":
        import lz4.frame
        return lz4.frame.compress(data)
    if compression == "zstd":
        import zstandard
        return zstandard.ZstdCompressor().compress(data)
    return data


class McapWriter:
    def __init__(self, out, args):
        self.out = out
        self.args = args
        self.position = 0
        self.data_crc = 0  # of every byte written before Data End
        self.schemas = []  # (id, name, encoding, data)
        self.channels = []  # (id, schema id, topic, message encoding)
        self.chunk_indexes = []
        self.message_counts = {}
        self.times = []
        # the chunk being filled
        self.chunk = bytearray()
        self.chunk_times = []
        self.chunk_index = {}  # channel id -> [(log time, offset in the chunk)]

    def write(self, data):
        self.out.write(data)
        self.data_crc = zlib.crc32(data, self.data_crc)
        self.position += len(data)

    def add_channel(self, topic, kind, encoding):
        schema_id = len(self.schemas) + 1  # 0 means "no schema"
        schema = (schema_id, ros_type(kind, encoding), "ros1msg" if encoding == "ros1" else "ros2msg",
                  message_definition(kind, encoding))
        channel = (len(self.channels), schema_id, topic, encoding)
        self.schemas.append(schema)
        self.channels.append(channel)
        return schema, channel

    def add_message(self, channel_id, log_time, data, definitions):
        """Writes the message (and the definitions of its channel, the first time)."""
        sequence = self.message_counts.get(channel_id, 0)
        self.message_counts[channel_id] = sequence + 1
        self.times.append(log_time)
        if self.args.unchunked:
            self.write(definitions)
            self.write(message_record(channel_id, sequence, log_time, data))
            return
        self.chunk += definitions
        self.chunk_index.setdefault(channel_id, []).append((log_time, len(self.chunk)))
        self.chunk += message_record(channel_id, sequence, log_time, data)
        self.chunk_times.append(log_time)
        if len(self.chunk) >= self.args.chunk_size:
            self.close_chunk()

    def close_chunk(self):
        if not self.chunk:
            return
        compression = "" if self.args.compression == "none" else self.args.compression
        uncompressed = bytes(self.chunk)
        compressed = compress(self.args.compression, uncompressed)
        start = self.position
        self.write(record(CHUNK, u64(min(self.chunk_times)) + u64(max(self.chunk_times))
                          + u64(len(uncompressed)) + u32(zlib.crc32(uncompressed)) + string(compression)
                          + u64(len(compressed)) + compressed))
        chunk_length = self.position - start
        index_offsets = {}
        for channel_id in sorted(self.chunk_index):
            index_offsets[channel_id] = self.position
            entries = b"".join(u64(time) + u64(offset) for time, offset in self.chunk_index[channel_id])
            self.write(record(MESSAGE_INDEX, u16(channel_id) + u32(len(entries)) + entries))
        offsets = b"".join(u16(channel_id) + u64(offset) for channel_id, offset in index_offsets.items())
        self.chunk_indexes.append(
            u64(min(self.chunk_times)) + u64(max(self.chunk_times)) + u64(start) + u64(chunk_length)
            + u32(len(offsets)) + offsets + u64(self.position - start - chunk_length) + string(compression)
            + u64(len(compressed)) + u64(len(uncompressed)))
        self.chunk = bytearray()
        self.chunk_times = []
        self.chunk_index = {}

    def finish(self):
        self.close_chunk()
        self.write(record(DATA_END, u32(self.data_crc)))
        if self.args.no_summary:
            self.out.write(record(FOOTER, u64(0) + u64(0) + u32(0)) + MAGIC)
            return
        summary_start = self.position
        summary = bytearray()
        groups = []  # (opcode, start, length)

        def group(opcode, records):
            if records:
                groups.append((opcode, summary_start + len(summary), sum(len(r) for r in records)))
                summary.extend(b"".join(records))

        group(SCHEMA, [schema_record(*schema) for schema in self.schemas])
        group(CHANNEL, [channel_record(*channel) for channel in self.channels])
        group(CHUNK_INDEX, [record(CHUNK_INDEX, index) for index in self.chunk_indexes])
        counts = b"".join(u16(channel_id) + u64(count) for channel_id, count in sorted(self.message_counts.items()))
        group(STATISTICS, [record(STATISTICS, u64(len(self.times)) + u16(len(self.schemas)) + u32(len(self.channels))
                                  + u32(0) + u32(1) + u32(len(self.chunk_indexes))
                                  + u64(min(self.times)) + u64(max(self.times)) + u32(len(counts)) + counts)])
        summary_offset_start = summary_start + len(summary)
        for opcode, start, length in groups:
            summary += record(SUMMARY_OFFSET, struct.pack("<B", opcode) + u64(start) + u64(length))
        # The summary CRC covers the summary and summary offset sections and the footer up to
        # and including summary_offset_start.
        footer_head = struct.pack("<BQ", FOOTER, 20) + u64(summary_start) + u64(summary_offset_start)
        crc = zlib.crc32(bytes(summary) + footer_head)
        self.out.write(bytes(summary) + footer_head + u32(crc) + MAGIC)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--shared", required=True, help="the ../shared folder with data/kitti")
    parser.add_argument("--out", required=True, help="the .mcap file to write")
    parser.add_argument("--compression", default="zstd", choices=["none", "lz4", "zstd"])
    parser.add_argument("--no-summary", action="store_true", help="no summary section (footer of zeros)")
    parser.add_argument("--unchunked", action="store_true", help="messages outside chunks")
    parser.add_argument("--encoding", default="cdr", choices=["cdr", "ros1"])
    parser.add_argument("--endian", default="little", choices=["little", "big"], help="CDR's byte order")
    parser.add_argument("--layout", default="xyzi", choices=sorted(kitti_source.LAYOUTS))
    parser.add_argument("--poses", default="odom", choices=sorted(write_db3.POSE_TOPICS))
    parser.add_argument("--chunk-size", type=int, default=4 << 20,
                        help="a chunk is closed once its records reach this many bytes")
    parser.add_argument("--limit", type=int, default=None, help="only the first N frames")
    parser.add_argument("--points", type=int, default=None,
                        help="only the first N points of each scan (the fuzz seeds)")
    args = parser.parse_args()

    frames = kitti_source.read_kitti_frames(args.shared, args.limit, args.points)
    if not frames:
        sys.exit(f"{args.shared}: no KITTI frames")
    with open(args.out, "wb") as out:
        writer = McapWriter(out, args)
        writer.write(MAGIC)
        writer.write(record(HEADER, string("ros1" if args.encoding == "ros1" else "ros2")
                            + string("lidarpr tests/rosbag/write_mcap.py")))
        writer.write(record(METADATA, string("recording") + string_map([("source", "KITTI 00 of ../shared")])))
        writer.write(record(PRIVATE_RECORD, b"skipped by every reader"))
        channels = {}  # topic -> (channel id, its Schema and Channel records, not yet written)
        for topic, kind in write_db3.topics_of(args.poses):
            schema, channel = writer.add_channel(topic, kind, args.encoding)
            channels[topic] = [channel[0], schema_record(*schema) + channel_record(*channel)]
        sequence = 0
        for message in write_db3.recording_content(frames, args.layout, args.poses):
            if args.encoding == "ros1":
                encoder = Ros1Writer(sequence)
            else:
                encoder = cdr_encode.CdrWriter(args.endian == "big")
            data = cdr_encode.encode(encoder, message["kind"], message["content"])
            entry = channels[message["topic"]]
            writer.add_message(entry[0], message["stamp_ns"], data, entry[1])
            entry[1] = b""  # the definitions go with the channel's first message only
            sequence += 1
        writer.finish()


if __name__ == "__main__":
    main()
