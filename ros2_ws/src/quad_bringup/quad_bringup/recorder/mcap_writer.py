"""McapRecording: the recorder's MCAP file, and summaries of what a finished one holds.

File format (MCAP "ros2" profile, as rosbag2_storage_mcap writes it in Jazzy):
  - schemas: name ``pkg/msg/Type``, encoding ``ros2msg``, full definition (quad_bringup.mcap_schema);
  - channels: message encoding ``cdr``; metadata ``offered_qos_profiles`` (the publishers' QoS
    as the graph reports them, YAML) and ``topic_type_hash`` (``RIHS01_…``);
  - messages: the serialised CDR bytes as received (raw subscriptions, never re-encoded);
    ``log_time`` = DDS reception time and ``publish_time`` = DDS source timestamp (the
    publisher's wall clock at publish), both ns since the Unix epoch, exactly the pair rosbag2
    records. Simulated time lives in the messages' header stamps; ``sequence`` is the recorder's
    per-channel count (1, 2, …), so a gap can never hide in it;
  - chunked (1 MiB), zstd-compressed, with message indexes, statistics and summary offsets.

Durability: a chunk is closed and written at most `max_chunk_age` seconds after its first
message, with a provisional footer behind it (see _UnbufferedFile); a recorder killed with
SIGKILL leaves a file that MCAP readers (the mcap library, rosbags) read up to its last complete
chunk: every message older than `max_chunk_age` at the kill, and the recorder's lag. SIGINT/SIGTERM
drain the queues, close the chunk and write the summary.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from quad_bringup.mcap_schema import (MESSAGE_ENCODING, PROFILE, QosOffer, channel_metadata,
                                      canonical_type_name, message_definition)

COMPRESSIONS = ('zstd', 'lz4', 'none')
LIBRARY = 'quadstack-recorder'


# An MCAP footer without a summary (opcode 0x02, length 20, summary start 0, summary offset
# start 0, CRC 0) and the closing magic: what the file ends with between two writes.
_PROVISIONAL_FOOTER = b'\x02' + (20).to_bytes(8, 'little') + bytes(20) + b'\x89MCAP0\r\n'


class _UnbufferedFile:
    """A write-through file for mcap.Writer that is a complete MCAP file after every write.

    Every record the writer emits (a whole chunk and its message indexes) reaches the OS at
    once, together with a provisional footer (no summary) in the same system call, so SIGKILL
    cannot leave half of a chunk in a Python buffer, and the file it leaves ends like a finished
    MCAP: seeking readers that scan a file without a summary (rosbags, rosbag2) read it as well
    as non-seeking ones. The next write starts over the provisional footer; close() cuts the file
    at the real end. mcap.Writer wraps RawIOBase objects in a BufferedWriter, hence no subclassing.
    """

    def __init__(self, path: Path, overwrite: bool):
        flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if overwrite else os.O_EXCL)
        self._fd = os.open(path, flags, 0o644)
        self._offset = 0

    def write(self, data) -> int:
        if self._fd is None:
            raise OSError('write to a closed recording')
        block = memoryview(bytes(data) + _PROVISIONAL_FOOTER)
        start = written = self._offset
        try:
            while block:
                n = os.pwrite(self._fd, block, written)
                block = block[n:]
                written += n
        except OSError:
            # A full disk mid-record: cut the partial record off and end the file where it ended
            # before (the freed space takes the footer back), so every reader stops cleanly.
            self.truncate(start)
            raise
        self._offset = start + len(data)
        return len(data)

    def truncate(self, offset: int) -> None:
        if self._fd is not None:
            try:
                os.ftruncate(self._fd, offset)
                os.pwrite(self._fd, _PROVISIONAL_FOOTER, offset)
            except OSError:
                pass   # the file is as good as the OS lets it be; the caller reports the error
            self._offset = offset

    def tell(self) -> int:
        return self._offset

    def flush(self) -> None:
        pass

    def close(self, keep_provisional_footer: bool = False) -> None:
        if self._fd is not None:
            try:
                if not keep_provisional_footer:   # the writer's own footer ends the file
                    os.ftruncate(self._fd, self._offset)
            finally:
                os.close(self._fd)
                self._fd = None


@dataclass
class TopicStats:
    topic: str
    type_name: str
    channel_id: int
    messages: int = 0
    bytes: int = 0
    first_log_time: int = 0   # ns
    last_log_time: int = 0    # ns


@dataclass(frozen=True)
class RecordingSummary:
    """What a finished recording holds (a value; format_summary renders it)."""

    path: str
    messages: int
    bytes_written: int           # message payload bytes
    file_size: int               # B on disk
    wall_duration: float         # s from open to close
    topics: tuple[TopicStats, ...]
    success: bool
    message: str


class McapRecording:
    """An MCAP file being written with the ROS 2 profile; one channel per topic."""

    def __init__(self, path: str | Path, compression: str = 'zstd', chunk_size: int = 1024 * 1024,
                 overwrite: bool = False):
        from mcap.writer import CompressionType, Writer

        if compression not in COMPRESSIONS:
            raise ValueError(f'unknown compression {compression!r}; valid: {", ".join(COMPRESSIONS)}')
        self.path = Path(path)
        self._file = _UnbufferedFile(self.path, overwrite)
        kind = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                'none': CompressionType.NONE}[compression]
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=kind)
        self._writer.start(profile=PROFILE, library=_library_string())
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, TopicStats] = {}
        self._by_channel: dict[int, TopicStats] = {}
        self.messages = 0
        self.bytes = 0
        self.durable_messages = 0   # messages in complete chunks on disk: what SIGKILL cannot take
        self._unflushed_since: float | None = None   # monotonic time of the oldest unflushed message
        self._opened = time.monotonic()
        self.closed: RecordingSummary | None = None

    def add_channel(self, topic: str, type_name: str, offers: Sequence[QosOffer] = (),
                    type_hash: str = '') -> int:
        """Register `topic`; returns its channel id. The schema is shared per type."""
        if topic in self.topics:
            raise ValueError(f'topic {topic} already has a channel')
        type_name = canonical_type_name(type_name)
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            definition = message_definition(type_name)
            schema_id = self._writer.register_schema(definition.name, definition.encoding,
                                                     definition.data)
            self._schemas[type_name] = schema_id
        channel_id = self._writer.register_channel(topic, MESSAGE_ENCODING, schema_id,
                                                   channel_metadata(offers, type_hash))
        stats = TopicStats(topic, type_name, channel_id)
        self.topics[topic] = stats
        self._by_channel[channel_id] = stats
        return channel_id

    def write(self, channel_id: int, data: bytes, log_time: int, publish_time: int) -> None:
        """Append one serialised message; times in ns since the Unix epoch. An OSError (a full
        disk) leaves the file ending on its last complete record; call abandon() then."""
        if self.closed is not None:
            return
        stats = self._by_channel[channel_id]
        stats.messages += 1
        stats.bytes += len(data)
        if stats.messages == 1:
            stats.first_log_time = log_time
        stats.last_log_time = log_time
        self.messages += 1
        self.bytes += len(data)
        before = self._file.tell()
        self._writer.add_message(channel_id, log_time, data, publish_time, sequence=stats.messages)
        if self._file.tell() != before:   # the writer closed a full chunk, this message included
            self.durable_messages = self.messages
            self._unflushed_since = None
            return
        if self._unflushed_since is None:
            self._unflushed_since = time.monotonic()

    def flush_if_older(self, max_age: float) -> bool:
        """Close the chunk in progress if its oldest message waited `max_age` s; True if it did."""
        if self._unflushed_since is None or time.monotonic() - self._unflushed_since < max_age:
            return False
        self.flush()
        return True

    def flush(self) -> None:
        """Write the chunk in progress now (a SIGKILL after this loses nothing written so far)."""
        if self.closed is not None:
            return
        self._writer.flush()
        self._unflushed_since = None
        self.durable_messages = self.messages

    def channel_topic(self, channel_id: int) -> str:
        return self._by_channel[channel_id].topic

    def abandon(self) -> None:
        """Stop writing after an I/O error: close the file as it is (no summary; a non-seeking
        reader reads every complete chunk). Later writes and close() do nothing."""
        self._file.close(keep_provisional_footer=True)
        if self.closed is None:
            self.closed = RecordingSummary(
                path=str(self.path), messages=self.messages, bytes_written=self.bytes,
                file_size=self.path.stat().st_size if self.path.exists() else 0,
                wall_duration=time.monotonic() - self._opened, topics=tuple(self.topics.values()),
                success=False, message='abandoned after a write error')

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """An MCAP Metadata record (written with the file's end, indexed in its summary)."""
        self._writer.add_metadata(name, data)

    def close(self, message: str = 'finished') -> RecordingSummary:
        """Write the summary section and close the file; idempotent."""
        if self.closed is None:
            self._writer.finish()
            self._file.close()
            self.closed = RecordingSummary(
                path=str(self.path), messages=self.messages, bytes_written=self.bytes,
                file_size=self.path.stat().st_size, wall_duration=time.monotonic() - self._opened,
                topics=tuple(self.topics.values()), success=True, message=message)
        return self.closed


def _library_string() -> str:
    try:
        from importlib.metadata import version
        return f'{LIBRARY}; mcap {version("mcap")}'
    except Exception:  # metadata missing in an unusual install; the string is informative only
        return LIBRARY


def format_summary(summary: RecordingSummary) -> str:
    """A per-topic table: messages, bytes and mean receive rate over wall time."""
    rows = [f'{"topic":<28} {"type":<36} {"messages":>9} {"kB":>9} {"wall Hz":>8}']
    for t in sorted(summary.topics, key=lambda s: s.topic):
        span = (t.last_log_time - t.first_log_time) * 1e-9
        rate = (t.messages - 1) / span if t.messages > 1 and span > 0 else 0.0
        rows.append(f'{t.topic:<28} {t.type_name:<36} {t.messages:>9} {t.bytes / 1e3:>9.1f} {rate:>8.1f}')
    rows.append(f'{"total":<28} {len(summary.topics):>3} topics{"":<25} {summary.messages:>9} '
                f'{summary.bytes_written / 1e3:>9.1f}')
    rows.append(f'{summary.path}: {summary.file_size / 1e3:.1f} kB on disk, '
                f'{summary.wall_duration:.1f} s, {summary.message}')
    return '\n'.join(rows)
