"""A rosbag2 bag folder: the recorder's MCAP file plus the ``metadata.yaml`` rosbag2 reads.

Layout (as ``ros2 bag record -s mcap -o <folder>`` writes it in Jazzy)::

    <folder>/metadata.yaml          rosbag2 metadata, version 9 (ros_distro jazzy)
    <folder>/<folder name>_0.mcap   the messages (quad_bringup.recorder.mcap_writer)

so ``ros2 bag info <folder>``, ``ros2 bag play <folder>`` and other rosbag2 readers (the
``rosbags`` library) open the folder, not only the file.

metadata.yaml follows rosbag2_storage's YAML encoding for version 9: ``duration`` and
``starting_time`` of the messages' log times (ns), per topic its name, type, ``cdr``, the
publishers' offered QoS profiles (a YAML sequence, policies by name) and the type hash
(``RIHS01_...``), no compression of files or messages, one file with its own times and count.
The MCAP also carries the same metadata in a ``rosbag2`` metadata record (what
``ros2 bag reindex`` and rosbag2's MCAP storage read back).

Crash recovery: metadata.yaml is written when the bag opens, whenever a topic is added and
after every chunk reaches the disk (at most ``max_chunk_age`` s after a message arrives), each
time atomically (a temporary file renamed over the old one), with the counts of what is in the
file. A recorder killed with SIGKILL therefore leaves a folder whose metadata matches its
complete chunks; rosbag2 reads such an MCAP without its summary (fallback scan), and
``ros2 bag reindex <folder> -s mcap`` rebuilds the metadata from the file alone.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import yaml

from quad_bringup.mcap_schema import QosOffer
from quad_bringup.recorder.mcap_writer import McapRecording, RecordingSummary

METADATA_FILE = 'metadata.yaml'
METADATA_VERSION = 9
ROS_DISTRO = 'jazzy'
STORAGE_IDENTIFIER = 'mcap'
SERIALIZATION_FORMAT = 'cdr'


class BagError(ValueError):
    """A folder that is not (or cannot become) a bag; the message says why."""


def storage_file_name(folder: str | Path) -> str:
    """rosbag2's name of a bag's first storage file: ``<folder name>_0.mcap``."""
    return f'{Path(folder).resolve().name}_0.mcap'


def _qos_dict(offer: QosOffer) -> dict:
    def duration(ns: int) -> dict:
        sec, nsec = divmod(int(ns), 1_000_000_000)
        return {'sec': sec, 'nsec': nsec}

    return {'history': offer.history, 'depth': offer.depth, 'reliability': offer.reliability,
            'durability': offer.durability, 'deadline': duration(offer.deadline_ns),
            'lifespan': duration(offer.lifespan_ns), 'liveliness': offer.liveliness,
            'liveliness_lease_duration': duration(offer.liveliness_lease_duration_ns),
            'avoid_ros_namespace_conventions': offer.avoid_ros_namespace_conventions}


def bag_metadata(recording: McapRecording, offers: dict[str, Sequence[QosOffer]],
                 type_hashes: dict[str, str]) -> dict:
    """The ``rosbag2_bagfile_information`` mapping of what ``recording`` holds now."""
    topics = list(recording.topics.values())
    written = [t for t in topics if t.messages]
    start = min((t.first_log_time for t in written), default=0)
    end = max((t.last_log_time for t in written), default=0)
    count = sum(t.messages for t in topics)

    def timing() -> dict:   # fresh mappings each time: PyYAML would write shared ones as aliases
        return {'starting_time': {'nanoseconds_since_epoch': int(start)},
                'duration': {'nanoseconds': int(end - start)}}

    name = recording.path.name
    return {'rosbag2_bagfile_information': {
        'version': METADATA_VERSION,
        'storage_identifier': STORAGE_IDENTIFIER,
        'duration': timing()['duration'],
        'starting_time': timing()['starting_time'],
        'message_count': count,
        'topics_with_message_count': [
            {'topic_metadata': {'name': t.topic, 'type': t.type_name,
                                'serialization_format': SERIALIZATION_FORMAT,
                                'offered_qos_profiles': [_qos_dict(o) for o in offers.get(t.topic, ())],
                                'type_description_hash': type_hashes.get(t.topic, '')},
             'message_count': t.messages}
            for t in topics],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [name],
        'files': [{'path': name, **timing(), 'message_count': count}],
        'custom_data': {},
        'ros_distro': ROS_DISTRO,
    }}


def write_metadata(folder: Path, metadata: dict) -> None:
    """Write ``folder/metadata.yaml`` atomically (a reader never sees half a file)."""
    target = Path(folder) / METADATA_FILE
    temporary = target.with_name(f'.{METADATA_FILE}.tmp')
    temporary.write_text(yaml.safe_dump(metadata, sort_keys=False, default_flow_style=False), encoding='utf-8')
    os.replace(temporary, target)


def read_metadata(folder: str | Path) -> dict:
    """The ``rosbag2_bagfile_information`` of a bag folder; BagError if it is none."""
    path = Path(folder) / METADATA_FILE
    try:
        data = yaml.safe_load(path.read_text(encoding='utf-8'))
    except FileNotFoundError:
        raise BagError(f'{folder} is no bag folder: it has no {METADATA_FILE}') from None
    except yaml.YAMLError as exc:
        raise BagError(f'{path}: not valid YAML: {exc}') from None
    info = (data or {}).get('rosbag2_bagfile_information')
    if not isinstance(info, dict):
        raise BagError(f'{path}: no rosbag2_bagfile_information mapping')
    return info


#: The 8 bytes every MCAP file starts with (and ends with, once finished): 0x89 "MCAP" "0" CR LF.
MCAP_MAGIC = b'\x89MCAP0\r\n'


def check_mcap(path: str | Path) -> Path:
    """``path`` if it starts with the MCAP magic; BagError ``<path>: not an MCAP file (why)`` if not.

    Only the leading magic is checked: a file cut short by a killed recorder still starts with
    it, and the readers take such a file up to its last complete record.
    """
    path = Path(path)
    try:
        with open(path, 'rb') as fh:
            head = fh.read(len(MCAP_MAGIC))
    except OSError as exc:
        raise BagError(f'{path}: cannot read it ({exc.strerror or exc})') from None
    if head != MCAP_MAGIC:
        why = ('an empty file' if not head else
               f'{len(head)} bytes, shorter than the {len(MCAP_MAGIC)}-byte MCAP magic' if len(head) < len(MCAP_MAGIC)
               else f'it starts with {head!r} instead of the MCAP magic {MCAP_MAGIC!r}')
        raise BagError(f'{path}: not an MCAP file ({why})')
    return path


def storage_files(path: str | Path) -> list[Path]:
    """The MCAP file(s) of a recording given as a bag folder or as an ``.mcap`` file.

    BagError (the message names the path and why) for a folder that is no bag, a storage file
    that is missing, or a file that is not MCAP (:func:`check_mcap`).
    """
    path = Path(path)
    if path.is_dir():
        info = read_metadata(path)
        if info.get('storage_identifier') != STORAGE_IDENTIFIER:
            raise BagError(f'{path}: storage {info.get("storage_identifier")!r}, only mcap is read here')
        files = [path / Path(p).name for p in info.get('relative_file_paths') or []]
        missing = [str(f) for f in files if not f.is_file()]
        if not files or missing:
            raise BagError(f'{path}: storage file(s) missing: {missing or "none listed"}')
        return [check_mcap(f) for f in files]
    if path.is_file():
        return [check_mcap(path)]
    raise BagError(f'{path}: no such bag folder or MCAP file')


class BagRecording:
    """A bag folder being written: an McapRecording whose metadata.yaml is kept current.

    Args:
        folder: the bag folder; created, and refused if it already holds anything unless
            ``overwrite`` (which replaces only a previous bag's metadata.yaml and .mcap files).
        compression, chunk_size: of the MCAP chunks (McapRecording).
    """

    def __init__(self, folder: str | Path, compression: str = 'zstd', chunk_size: int = 1024 * 1024,
                 overwrite: bool = False):
        self.folder = Path(folder)
        if self.folder.exists() and not self.folder.is_dir():
            raise BagError(f'{self.folder} exists and is not a folder')
        if self.folder.is_dir() and any(self.folder.iterdir()):
            if not overwrite:
                raise BagError(f'{self.folder} exists and is not empty (use --overwrite to replace a bag there)')
            others = [p.name for p in self.folder.iterdir()
                      if p.name != METADATA_FILE and p.suffix != '.mcap']
            if others:
                raise BagError(f'{self.folder} holds more than a bag ({", ".join(sorted(others))}); not replaced')
            for p in self.folder.iterdir():
                p.unlink()
        self.folder.mkdir(parents=True, exist_ok=True)
        self.recording = McapRecording(self.folder / storage_file_name(self.folder), compression,
                                       chunk_size, overwrite=True)
        self._offers: dict[str, tuple[QosOffer, ...]] = {}
        self._hashes: dict[str, str] = {}
        self.write_metadata()

    # the McapRecording interface the recorder node uses
    @property
    def path(self) -> Path:
        return self.recording.path

    @property
    def topics(self):
        return self.recording.topics

    @property
    def messages(self) -> int:
        return self.recording.messages

    @property
    def durable_messages(self) -> int:
        return self.recording.durable_messages

    def add_channel(self, topic: str, type_name: str, offers: Sequence[QosOffer] = (),
                    type_hash: str = '') -> int:
        channel = self.recording.add_channel(topic, type_name, offers, type_hash)
        self._offers[topic], self._hashes[topic] = tuple(offers), type_hash
        self.write_metadata()
        return channel

    def write(self, channel_id: int, data: bytes, log_time: int, publish_time: int) -> None:
        self.recording.write(channel_id, data, log_time, publish_time)

    def channel_topic(self, channel_id: int) -> str:
        return self.recording.channel_topic(channel_id)

    def flush_if_older(self, max_age: float) -> bool:
        flushed = self.recording.flush_if_older(max_age)
        if flushed:
            self.write_metadata()
        return flushed

    def abandon(self) -> None:
        """Stop after an I/O error (McapRecording.abandon); metadata.yaml keeps the counts of its
        last rewrite, which never exceed what the file holds (it may itself be unwritable)."""
        self.recording.abandon()

    def metadata(self) -> dict:
        return bag_metadata(self.recording, self._offers, self._hashes)

    def write_metadata(self) -> None:
        write_metadata(self.folder, self.metadata())

    def close(self, message: str = 'finished') -> RecordingSummary:
        """Finish the MCAP (with the rosbag2 metadata record) and write the final metadata.yaml."""
        if self.recording.closed is None:
            metadata = self.metadata()
            self.recording.add_metadata('rosbag2', {'serialized_metadata': yaml.safe_dump(
                metadata['rosbag2_bagfile_information'], sort_keys=False)})
        summary = self.recording.close(message)
        self.write_metadata()
        return summary
