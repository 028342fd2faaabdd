"""Read an MCAP recording as raw CDR and decode it per topic, column-wise where the type allows.

Reading: messages are taken from the MCAP as raw CDR. Types without unbounded sequences (Odometry,
PoseStamped, Vector3Stamped, WrenchStamped, ThrustTorque, SimStatus, Clock …) are decoded
column-wise with numpy: messages of one layout are stacked into a byte matrix and each field is a
strided view at its offset, so decoding cost does not grow with per-message Python work. The
layout is computed from the schema stored in the file (ros2msg), for every group of messages
whose string and sequence lengths agree, and checked against every message. Types with
sequences (Path, MarkerArray, Log) are decoded per message with mcap_ros2.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from quad_bringup.mcap_schema import parse_message_definition, split_type_name

# --- ros2msg schema parsing ------------------------------------------------------------------

PRIMITIVE_DTYPES = {
    'bool': '?', 'byte': 'u1', 'char': 'u1', 'uint8': 'u1', 'int8': 'i1', 'int16': '<i2',
    'uint16': '<u2', 'int32': '<i4', 'uint32': '<u4', 'int64': '<i8', 'uint64': '<u8',
    'float32': '<f4', 'float64': '<f8'}
STRING_TYPES = ('string', 'wstring')
_FIELD = re.compile(r'^\s*([a-zA-Z0-9_/]+)(?:<=\d+)?(\[(<=)?(\d*)\])?\s+([a-zA-Z0-9_]+)\s*(=)?')


@dataclass(frozen=True)
class FieldSpec:
    name: str
    type: str                # primitive name, 'string', or 'pkg/Type'
    length: int | None       # None: scalar; n >= 0: fixed array of n; -1: sequence


def parse_schema(schema_name: str, text: str) -> dict[str, list[FieldSpec]]:
    """{'pkg/Type': fields} for the root type and every type its ros2msg definition embeds."""
    sections = parse_message_definition(text)
    package, _, name = split_type_name(schema_name)
    root = f'{package}/{name}'
    out = {}
    for key, body in sections.items():
        type_name = root if key == '' else key
        pkg = type_name.split('/')[0]
        fields = []
        for line in body.splitlines():
            line = line.split('#', 1)[0]
            match = _FIELD.match(line)
            if not match or match.group(6):      # no field, or a constant
                continue
            ftype, array, bounded, size, fname = match.group(1, 2, 3, 4, 5)
            if ftype not in PRIMITIVE_DTYPES and ftype not in STRING_TYPES:
                ftype = ftype if '/' in ftype else f'{pkg}/{ftype}'
                parts = ftype.split('/')
                if len(parts) == 3:
                    ftype = f'{parts[0]}/{parts[2]}'
            length = None if array is None else (-1 if bounded or not size else int(size))
            fields.append(FieldSpec(fname, ftype, length))
        out[type_name] = fields
    return out


def has_sequences(defs: dict[str, list[FieldSpec]], type_name: str) -> bool:
    """Whether any field, at any depth, is an unbounded or bounded sequence."""
    for f in defs[type_name]:
        if f.length == -1:
            return True
        if f.type in defs and has_sequences(defs, f.type):
            return True
    return False


# --- column-wise CDR decoding ----------------------------------------------------------------

class LayoutError(ValueError):
    """A message does not match the layout its schema implies (truncated, big-endian, …)."""


def _layout(defs, type_name: str, data: bytes):
    """Walk one CDR message: ([(path, offset, dtype, count)], [(path, offset, nbytes)], [prefix offsets])."""
    if len(data) < 4 or data[0] != 0 or data[1] != 0x01:
        raise LayoutError('only little-endian plain CDR is decoded column-wise')
    numeric, strings, prefixes = [], [], []
    end = len(data)

    def align(offset: int, size: int) -> int:
        return offset + (-(offset - 4)) % size

    def walk(tname: str, offset: int, prefix: str) -> int:
        for f in defs[tname]:
            path = f'{prefix}{f.name}'
            count = 1 if f.length is None else f.length
            if f.length == -1:
                raise LayoutError(f'{path} is a sequence')
            if f.type in PRIMITIVE_DTYPES:
                dtype = np.dtype(PRIMITIVE_DTYPES[f.type])
                offset = align(offset, dtype.itemsize)
                numeric.append((path, offset, dtype, None if f.length is None else count))
                offset += dtype.itemsize * count
            elif f.type in STRING_TYPES:
                for i in range(count):
                    offset = align(offset, 4)
                    if offset + 4 > end:
                        raise LayoutError('message ends inside a string length')
                    n = int.from_bytes(data[offset:offset + 4], 'little')
                    prefixes.append(offset)
                    strings.append((path if f.length is None else f'{path}[{i}]', offset + 4, n))
                    offset += 4 + n
            elif f.type in defs:
                for i in range(count):
                    offset = walk(f.type, offset,
                                  f'{path}.' if f.length is None else f'{path}[{i}].')
            else:
                raise LayoutError(f'no definition for {f.type}')
            if offset > end:
                raise LayoutError('message shorter than its layout')
        return offset

    walk(type_name, 4, '')
    return numeric, strings, prefixes


def decode_columns(defs: dict[str, list[FieldSpec]], type_name: str,
                   payloads: Sequence[bytes]) -> dict[str, np.ndarray]:
    """Decode messages of a sequence-free type into {field path: array with one row per message}.

    Fixed arrays give 2-D arrays, strings object arrays. Raises LayoutError if a message cannot
    be decoded this way (the caller then decodes per message).
    """
    n = len(payloads)
    if n == 0:
        return {}
    columns: dict[str, np.ndarray] = {}
    lengths = np.fromiter((len(p) for p in payloads), dtype=np.int64, count=n)
    pending = [np.flatnonzero(lengths == size) for size in np.unique(lengths)]
    while pending:
        rows = pending.pop()
        first = payloads[rows[0]]
        numeric, strings, prefixes = _layout(defs, type_name, first)
        size = len(first)
        mat = np.frombuffer(b''.join(payloads[i] for i in rows), dtype=np.uint8).reshape(len(rows), size)
        # Strings of different lengths inside equal-size messages move the later fields: keep the
        # rows whose length prefixes all agree with the first row, revisit the rest.
        same = np.ones(len(rows), dtype=bool)
        for off in prefixes:
            same &= (mat[:, off:off + 4] == mat[0, off:off + 4]).all(axis=1)
        if not same.all():
            pending.append(rows[~same])
            rows, mat = rows[same], mat[same]
        if not (mat[:, 1] == mat[0, 1]).all():
            raise LayoutError('mixed CDR encapsulations in one topic')
        for path, off, dtype, count in numeric:
            width = dtype.itemsize * (count or 1)
            block = np.ascontiguousarray(mat[:, off:off + width]).view(dtype)
            values = block.reshape(len(rows)) if count is None else block.reshape(len(rows), count)
            column = columns.get(path)
            if column is None:
                column = columns[path] = np.empty((n,) + values.shape[1:], dtype=dtype)
            column[rows] = values
        for path, off, nbytes in strings:
            raw = mat[:, off:off + max(nbytes - 1, 0)]
            column = columns.get(path)
            if column is None:
                column = columns[path] = np.empty(n, dtype=object)
            if (raw == raw[0]).all():
                column[rows] = bytes(raw[0]).decode('utf-8', 'replace')
            else:
                column[rows] = [bytes(r).decode('utf-8', 'replace') for r in raw]
    return columns


# --- reading a recording ---------------------------------------------------------------------

@dataclass
class TopicData:
    """All messages of one topic: log times and either columns or decoded objects."""

    topic: str
    type_name: str
    log_time: np.ndarray                       # int64 ns
    columns: dict[str, np.ndarray] | None = None
    messages: list | None = None               # mcap_ros2 objects, for types with sequences

    def __len__(self) -> int:
        return len(self.log_time)


def read_topics(path: str | Path, topics: Iterable[str] | None = None,
                notes: list[str] | None = None) -> dict[str, TopicData]:
    """Every topic of a recording (or the given ones), decoded as described in the module doc.

    ``path`` is a bag folder (rosbag2 layout, quad_bringup.recorder.bag; its MCAP files are read
    in order) or an MCAP file. A file without a summary (recorder killed) is read forward up to
    its last complete record; that is said in `notes` when a list is given.
    """
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from quad_bringup.recorder.bag import storage_files

    wanted = set(topics) if topics is not None else None
    raw: dict[str, list] = {}
    times: dict[str, list] = {}
    channels, schemas = {}, {}

    def take(records) -> None:
        for schema, channel, message in records:
            topic = channel.topic
            if wanted is not None and topic not in wanted:
                continue
            if topic not in raw:
                raw[topic], times[topic] = [], []
                channels[topic], schemas[topic] = channel, schema
            raw[topic].append(message.data)
            times[topic].append(message.log_time)

    for file in storage_files(path):
        truncated = None
        with open(file, 'rb') as stream:
            reader = make_reader(stream)
            try:
                summary = reader.get_summary()
            except Exception:  # a recording cut short has no footer/summary
                summary = None
            if summary is not None:
                take(reader.iter_messages(log_time_order=False))
            else:
                # A killed recorder leaves complete chunks and a torn last record: read forward to it.
                from mcap.reader import NonSeekingReader

                stream.seek(0)
                try:
                    take(NonSeekingReader(stream).iter_messages(log_time_order=False))
                except Exception as error:  # the torn record
                    truncated = f'{type(error).__name__}: {error}'
        if truncated is not None and notes is not None:
            notes.append(f'{file}: no summary, read up to the last complete record ({truncated})')
        elif summary is None and notes is not None:
            notes.append(f'{file}: no summary (recording not finalised)')
    factory = DecoderFactory()
    out = {}
    for cid, payloads in raw.items():
        channel, schema = channels[cid], schemas[cid]
        log_time = np.asarray(times[cid], dtype=np.int64)
        data = TopicData(channel.topic, schema.name if schema else '', log_time)
        defs = parse_schema(schema.name, schema.data.decode()) if schema else None
        root = '{}/{}'.format(*split_type_name(schema.name)[::2]) if schema else ''
        if defs is not None and root in defs and not has_sequences(defs, root):
            try:
                data.columns = decode_columns(defs, root, payloads)
            except LayoutError:
                data.columns = None
        if data.columns is None and schema is not None:
            decode = factory.decoder_for(channel.message_encoding, schema)
            data.messages = [decode(p) for p in payloads]
        out[channel.topic] = data
    return out
