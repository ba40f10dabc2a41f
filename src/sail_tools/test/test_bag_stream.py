"""The recorder's file without a graph: complete after every chunk (sail_tools.bag_stream),
so a recorder killed or stopped by a full disk leaves a bag that mcap's reader and
rosbags read up to its last chunk. Messages are serialized without a context."""

import errno
import os

import pytest
from mcap.reader import make_reader
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64

from sail_tools import bag_stream, recorder

TYPE = "std_msgs/msg/Float64"
QOS = {"offered_qos_profiles": "", "topic_type_hash": ""}


def sink_with_channel(path):
    sink = bag_stream.McapSink(path)
    return sink, sink.add_channel("/x", TYPE, recorder.full_definition(TYPE), QOS)


def write(sink, channel, first, last):
    """Messages first..last, logged at 1 ms each, the value their number; every 7th
    logged late (out of order, as a stamped message behind the clock is)."""
    for i in range(first, last + 1):
        t_ns = (i - 5) * 1_000_000 if i % 7 == 0 and i > 5 else i * 1_000_000
        sink.write(channel, t_ns, serialize_message(Float64(data=float(i))), i)


def read_both(bag_dir, path):
    """The values in the file, as mcap's reader and as rosbags (bag directory) read them."""
    from rosbags.highlevel import AnyReader

    with open(path, "rb") as f:
        by_mcap = sorted(_value(m.data)
                         for _, _, m in make_reader(f).iter_messages())
    with AnyReader([bag_dir]) as reader:
        by_rosbags = sorted(reader.deserialize(raw, c.msgtype).data
                            for c, _, raw in reader.messages())
    return by_mcap, by_rosbags


def _value(data: bytes) -> float:
    from rclpy.serialization import deserialize_message
    return deserialize_message(data, Float64).data


def test_a_recording_left_open_is_read_to_its_last_chunk_by_both_readers(tmp_path):
    path = tmp_path / "run" / "recording.mcap"
    sink, channel = sink_with_channel(path)
    write(sink, channel, 0, 999)
    sink.flush()                                   # a chunk and metadata.yaml
    write(sink, channel, 1000, 1009)               # still in the chunk being filled
    sink.abandon()                                 # as a kill -9 leaves it
    by_mcap, by_rosbags = read_both(path.parent, path)
    # Every message of the flushed chunks, none of the unflushed: 0..999.
    assert by_mcap == by_rosbags == [float(i) for i in range(1000)]


def test_full_chunks_are_written_without_a_flush(tmp_path):
    path = tmp_path / "recording.mcap"
    sink, channel = sink_with_channel(path)
    n = 3 * bag_stream.CHUNK_BYTES // 20           # a Float64 record is ~40 bytes: chunks
    write(sink, channel, 0, n)
    sink.abandon()
    by_mcap, by_rosbags = read_both(tmp_path, path)
    assert by_mcap == by_rosbags and len(by_mcap) > n // 2


def test_a_full_disk_leaves_the_file_whole_to_its_last_chunk(tmp_path, monkeypatch):
    path = tmp_path / "recording.mcap"
    sink, channel = sink_with_channel(path)
    write(sink, channel, 0, 499)
    sink.flush()
    real_pwrite = os.pwrite

    failed = []

    def disk_full(fd, data, offset):
        # The first write: half of it lands, then ENOSPC. Cutting the file back frees
        # what it took, so the next write (the last tail again) fits.
        if failed:
            return real_pwrite(fd, data, offset)
        failed.append(offset)
        real_pwrite(fd, bytes(data[:len(data) // 2]), offset)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(bag_stream.os, "pwrite", disk_full)
    write(sink, channel, 500, 599)
    with pytest.raises(OSError) as info:
        sink.flush()
    assert info.value.errno == errno.ENOSPC
    monkeypatch.setattr(bag_stream.os, "pwrite", real_pwrite)
    sink.abandon()
    by_mcap, by_rosbags = read_both(tmp_path, path)
    assert by_mcap == by_rosbags == [float(i) for i in range(500)]


def test_a_closed_recording_is_an_ordinary_indexed_file(tmp_path):
    path = tmp_path / "recording.mcap"
    sink, channel = sink_with_channel(path)
    write(sink, channel, 0, 99)
    sink.flush()
    write(sink, channel, 100, 199)
    sink.close()
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary.statistics.message_count == 200
    # Cut at its end: the opening magic and the closing one, no stale tail after it.
    assert path.read_bytes().count(b"\x89MCAP0\r\n") == 2
    by_mcap, by_rosbags = read_both(tmp_path, path)
    assert by_mcap == by_rosbags == [float(i) for i in range(200)]
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
