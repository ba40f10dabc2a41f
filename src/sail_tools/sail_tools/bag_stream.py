"""An MCAP file that is complete after every chunk, so that a recorder killed (``kill
-9``, a crash) or stopped by a full disk leaves a bag of every chunk it wrote.

The MCAP writer (``mcap.writer.Writer``) writes to a :class:`TailedFile`, which holds
what the writer produces until :meth:`TailedFile.commit`. A commit writes it and after
it a *tail*: the summary section and footer that ``Writer.finish`` would write now (the
schemas, channels, statistics and chunk indexes so far), in one ``pwrite``. The file
then ends as a closed MCAP file does, and every reader opens it through its index:
mcap's, rosbags' (which reads an unindexed file only if its log times are in order,
``rosbags/rosbag2/storage_mcap.py``), Foxglove's. The next commit writes over the
tail. The tail is made by ``finish()`` on a deep copy of the writer whose stream is a
buffer, so the writer itself goes on untouched (public API only).

A write that fails (ENOSPC, EIO) cuts the file back to the last commit and writes the
last tail there again, so the file still ends on a whole chunk, then raises the
``OSError``.

:class:`McapSink` is the recorder's file: the writer on a :class:`TailedFile`, a commit
whenever a chunk is full and at every :meth:`McapSink.flush`, and ``metadata.yaml``
written beside it at the start, at every commit and at the close
(:func:`.bag.write_metadata`).
"""

from __future__ import annotations

import copy
import os
from pathlib import Path

from . import bag

CHUNK_BYTES = 256 * 1024
"""Uncompressed bytes of an MCAP chunk before it is written."""


class _Buffer:
    """A stream for the writer's copy: collects what it writes, at ``offset`` on."""

    def __init__(self, offset: int):
        self.offset, self.data = offset, bytearray()

    def write(self, data) -> int:
        self.data += data
        return len(data)

    def tell(self) -> int:
        return self.offset + len(self.data)


class TailedFile:
    """The binary stream an MCAP writer writes to, made durable chunk by chunk."""

    def __init__(self, path: "str | Path"):
        self.path = Path(path)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self.committed = 0            # bytes of the file that are final (the tail after)
        self._pending = bytearray()
        self._tail = b""

    # -- what the writer calls ------------------------------------------------------
    def write(self, data) -> int:
        self._pending += data
        return len(data)

    def tell(self) -> int:
        return self.committed + len(self._pending)

    def flush(self) -> None:
        """The writer's flush: nothing reaches the file before :meth:`commit`."""

    # -- what the sink calls --------------------------------------------------------
    @property
    def pending(self) -> int:
        """Bytes written by the writer and not committed yet."""
        return len(self._pending)

    def commit(self, writer) -> None:
        """Write what is pending, then ``writer``'s summary and footer as they would be
        now, in one write: the file is a complete MCAP file."""
        tail = _Buffer(self.tell())
        copy.deepcopy(writer, {id(self): tail}).finish()
        self._write(bytes(self._pending) + bytes(tail.data))
        self.committed += len(self._pending)
        self._pending.clear()
        self._tail = bytes(tail.data)

    def finish(self) -> None:
        """Write what is pending (the writer's own summary and footer, after its
        ``finish()``) with no tail, cut the file at its end, sync and close it."""
        self._write(bytes(self._pending))
        self.committed += len(self._pending)
        self._pending.clear()
        os.ftruncate(self._fd, self.committed)
        os.fsync(self._fd)
        self.close()

    def close(self) -> None:
        """Close the file as it is (complete up to the last commit)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def _write(self, data: bytes) -> None:
        offset = self.committed
        try:
            view = memoryview(data)
            while view:
                written = os.pwrite(self._fd, view, offset)
                view, offset = view[written:], offset + written
        except OSError:
            # Back to the last whole chunk: cutting frees what the failed write took,
            # where the last tail was, so the last tail fits again.
            try:
                os.ftruncate(self._fd, self.committed)
                os.pwrite(self._fd, self._tail, self.committed)
            except OSError:
                pass
            self._pending.clear()
            raise


class McapSink:
    """The MCAP file of a bag directory, as rosbag2's MCAP storage plugin writes it."""

    def __init__(self, output: Path):
        from mcap.writer import CompressionType, Writer

        self.output = Path(output)
        self.output.parent.mkdir(parents=True, exist_ok=True)
        self._file = TailedFile(self.output)
        self.writer = Writer(self._file, compression=CompressionType.ZSTD,
                             chunk_size=CHUNK_BYTES)
        self.writer.start(profile="ros2", library="sail_tools recorder")
        self.writer.add_metadata("rosbag2", {"ROS_DISTRO": bag.ROS_DISTRO})
        self._file.commit(self.writer)
        bag.write_metadata(self.output)       # a bag directory from the start
        self.schemas: dict = {}        # type name -> schema id
        self._messages = self._flushed = 0

    def add_channel(self, topic: str, type_name: str, definition: str, metadata: dict):
        if type_name not in self.schemas:
            self.schemas[type_name] = self.writer.register_schema(
                name=type_name, encoding="ros2msg", data=definition.encode("utf-8"))
        return self.writer.register_channel(topic=topic, message_encoding="cdr",
                                            schema_id=self.schemas[type_name],
                                            metadata=metadata)

    def write(self, channel, t_ns: int, data: bytes, sequence: int) -> None:
        self.writer.add_message(channel, log_time=t_ns, data=data, publish_time=t_ns,
                                sequence=sequence)
        self._messages += 1
        if self._file.pending:         # a chunk was finished: out to the file
            self._file.commit(self.writer)
            bag.write_metadata(self.output)

    def flush(self) -> None:
        """Write the chunk in progress, and ``metadata.yaml`` for what the file holds
        (nothing to do if no message came since the last flush)."""
        if self._messages == self._flushed:
            return
        self._flushed = self._messages
        self.writer.flush()
        self._file.commit(self.writer)
        bag.write_metadata(self.output)

    def close(self) -> None:
        self.writer.finish()
        self._file.finish()
        bag.write_metadata(self.output)

    def abandon(self) -> None:
        """Stop writing: the file stays as it is, complete up to its last chunk."""
        self._file.close()
