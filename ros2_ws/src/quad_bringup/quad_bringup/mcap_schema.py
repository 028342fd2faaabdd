"""MCAP "ros2" profile pieces that rosbag2 writes: message definitions and QoS channel metadata.

Pure Python (no rclpy), so the recorder's file format can be checked without a ROS graph.

Message definitions follow rosbag2's ``ros2msg`` encoding (rosbag2_cpp's local message
definition source, Jazzy): the top-level ``.msg`` text verbatim, then every dependency,
depth-first with each package's dependencies in sorted order, each introduced by a newline, a
line of 80 ``=`` and ``MSG: pkg/Type`` (the type as written in the referring ``.msg``). Files are
read from ``share/<pkg>/msg/<Type>.msg`` of the ament index, as rosbag2 does, so a definition
written here is byte-identical to one ``ros2 bag record`` writes on the same install.

The ``offered_qos_profiles`` channel metadata is the YAML list rosbag2 Jazzy (metadata version 9)
writes: policies as rmw's lower-case names, durations as ``{sec, nsec}``.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable, Iterable

import yaml

PROFILE = 'ros2'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
DELIMITER = '=' * 80 + '\n'

# rosbag2's list, plus wstring: rosbag2 would look for a package-relative type `wstring` and
# fall back to IDL; a primitive is what the field really is.
PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})

# A field's type at the start of a line, before an optional array suffix and the field name;
# comment lines start with '#', constants still name a primitive type first.
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_ROS_NAME = r'[a-zA-Z][a-zA-Z0-9_]*'
_TYPE_NAME = re.compile(rf'^({_ROS_NAME})/(?:({_ROS_NAME})/)?({_ROS_NAME})$')


@dataclass(frozen=True)
class MessageDefinition:
    """A complete message definition, as stored in an MCAP Schema record."""

    name: str       # schema name, 'pkg/msg/Type'
    encoding: str   # 'ros2msg'
    text: str       # top-level .msg, then the delimited dependencies

    @property
    def data(self) -> bytes:
        return self.text.encode('utf-8')


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """('pkg', 'msg', 'Type') from 'pkg/msg/Type' or 'pkg/Type'; ValueError otherwise."""
    match = _TYPE_NAME.match(type_name)
    if not match:
        raise ValueError(f"not a ROS interface type name: {type_name!r} (expected 'pkg/msg/Type' "
                         "or 'pkg/Type')")
    package, namespace, name = match.groups()
    return package, namespace or 'msg', name


def canonical_type_name(type_name: str) -> str:
    """'pkg/msg/Type' for 'pkg/Type' or 'pkg/msg/Type' (the form rclpy's graph reports)."""
    return '/'.join(split_type_name(type_name))


def msg_dependencies(text: str, package: str) -> list[str]:
    """Non-primitive field types of a .msg text, sorted, package-relative names qualified."""
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in PRIMITIVE_TYPES:
            continue
        found.add(field_type if '/' in field_type else f'{package}/{field_type}')
    return sorted(found)


def ament_share_directory(package: str) -> Path:
    """share/<package> of the first AMENT_PREFIX_PATH prefix that registers `package`."""
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix and (Path(prefix) / 'share' / 'ament_index' / 'resource_index' / 'packages'
                       / package).exists():
            return Path(prefix) / 'share' / package
    raise LookupError(f"package '{package}' is not in the ament index (AMENT_PREFIX_PATH="
                      f"{os.environ.get('AMENT_PREFIX_PATH', '')!r})")


def read_interface_file(package: str, namespace: str, name: str) -> str:
    """The text of share/<package>/<namespace>/<name>.msg."""
    path = ament_share_directory(package) / namespace / f'{name}.msg'
    try:
        return path.read_text(encoding='utf-8')
    except FileNotFoundError:
        raise LookupError(f'no .msg definition for {package}/{namespace}/{name} at {path}') from None


def build_message_definition(type_name: str,
                             read: Callable[[str, str, str], str] = read_interface_file
                             ) -> MessageDefinition:
    """The complete ros2msg definition of `type_name`, laid out as rosbag2 lays it out.

    `read(package, namespace, name)` returns one .msg text; the default reads the ament index.
    Raises LookupError when a definition file is missing.
    """
    root = split_type_name(type_name)
    seen: set[str] = set()

    def expand(package: str, namespace: str, name: str, depth: int) -> str:
        if depth <= 0:
            raise RecursionError(f'message definition of {type_name} nests too deeply')
        text = read(package, namespace, name)
        out = [text]
        for dependency in msg_dependencies(text, package):
            if dependency in seen:
                continue
            seen.add(dependency)
            out.append('\n' + DELIMITER + f'MSG: {dependency}\n')
            out.append(expand(*split_type_name(dependency), depth - 1))
        return ''.join(out)

    return MessageDefinition('/'.join(root), SCHEMA_ENCODING, expand(*root, depth=50))


@lru_cache(maxsize=None)
def message_definition(type_name: str) -> MessageDefinition:
    """build_message_definition from the ament index, cached per type."""
    return build_message_definition(canonical_type_name(type_name))


def parse_message_definition(text: str) -> dict[str, str]:
    """{'' : top-level text, 'pkg/Type': dependency text, ...} from a ros2msg definition."""
    parts = text.split('\n' + DELIMITER)
    out = {'': parts[0]}
    for part in parts[1:]:
        header, _, body = part.partition('\n')
        if not header.startswith('MSG: '):
            raise ValueError(f'malformed ros2msg delimiter line: {header!r}')
        out[header[len('MSG: '):]] = body
    return out


# --- QoS ------------------------------------------------------------------------------------

# rmw enum values (rmw/types.h) and the names rmw_qos_*_to_str gives them.
HISTORY_NAMES = {0: 'system_default', 1: 'keep_last', 2: 'keep_all', 3: 'unknown'}
RELIABILITY_NAMES = {0: 'system_default', 1: 'reliable', 2: 'best_effort', 3: 'unknown',
                     4: 'best_available'}
DURABILITY_NAMES = {0: 'system_default', 1: 'transient_local', 2: 'volatile', 3: 'unknown',
                    4: 'best_available'}
LIVELINESS_NAMES = {0: 'system_default', 1: 'automatic', 3: 'manual_by_topic', 4: 'unknown',
                    5: 'best_available'}
# RMW_DURATION_INFINITE: INT64_MAX ns, reported by rmw for "no deadline/lifespan/lease".
DURATION_INFINITE_NS = 2**63 - 1


def _policy_name(value, names: dict[int, str], what: str) -> str:
    if isinstance(value, str):
        if value not in names.values():
            raise ValueError(f'unknown {what} policy {value!r}; valid: {sorted(names.values())}')
        return value
    try:
        return names[int(value)]
    except (KeyError, TypeError, ValueError):
        raise ValueError(f'unknown {what} policy {value!r}; valid: {sorted(names)} '
                         f'({", ".join(names.values())})') from None


@dataclass(frozen=True)
class QosOffer:
    """One publisher's offered QoS as the graph reports it (rmw reports no history for remote
    endpoints: history 'unknown', depth 0). Durations in nanoseconds."""

    history: str = 'unknown'
    depth: int = 0
    reliability: str = 'reliable'
    durability: str = 'volatile'
    deadline_ns: int = DURATION_INFINITE_NS
    lifespan_ns: int = DURATION_INFINITE_NS
    liveliness: str = 'automatic'
    liveliness_lease_duration_ns: int = DURATION_INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self):
        # Validate the names so a typo cannot reach a file that `ros2 bag play` must read.
        _policy_name(self.history, HISTORY_NAMES, 'history')
        _policy_name(self.reliability, RELIABILITY_NAMES, 'reliability')
        _policy_name(self.durability, DURABILITY_NAMES, 'durability')
        _policy_name(self.liveliness, LIVELINESS_NAMES, 'liveliness')

    @classmethod
    def from_profile(cls, profile) -> 'QosOffer':
        """From an rclpy QoSProfile (duck-typed: enum-valued policies, Duration objects)."""
        return cls(
            history=_policy_name(profile.history, HISTORY_NAMES, 'history'),
            depth=int(profile.depth),
            reliability=_policy_name(profile.reliability, RELIABILITY_NAMES, 'reliability'),
            durability=_policy_name(profile.durability, DURABILITY_NAMES, 'durability'),
            deadline_ns=int(profile.deadline.nanoseconds),
            lifespan_ns=int(profile.lifespan.nanoseconds),
            liveliness=_policy_name(profile.liveliness, LIVELINESS_NAMES, 'liveliness'),
            liveliness_lease_duration_ns=int(profile.liveliness_lease_duration.nanoseconds),
            avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def _duration_yaml(ns: int, indent: str) -> str:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return f'\n{indent}  sec: {sec}\n{indent}  nsec: {nsec}'


def offered_qos_yaml(offers: Iterable[QosOffer]) -> str:
    """The `offered_qos_profiles` metadata value: a YAML block sequence in yaml-cpp's layout."""
    items = []
    for o in offers:
        items.append(
            f'- history: {o.history}\n'
            f'  depth: {o.depth}\n'
            f'  reliability: {o.reliability}\n'
            f'  durability: {o.durability}\n'
            f'  deadline:{_duration_yaml(o.deadline_ns, "  ")}\n'
            f'  lifespan:{_duration_yaml(o.lifespan_ns, "  ")}\n'
            f'  liveliness: {o.liveliness}\n'
            f'  liveliness_lease_duration:{_duration_yaml(o.liveliness_lease_duration_ns, "  ")}\n'
            f'  avoid_ros_namespace_conventions: {"true" if o.avoid_ros_namespace_conventions else "false"}')
    return '\n'.join(items) if items else '[]'


def parse_offered_qos_yaml(text: str) -> list[QosOffer]:
    """Inverse of offered_qos_yaml; also reads rosbag2's older integer-valued form."""
    data = yaml.safe_load(text) or []
    if not isinstance(data, list):
        raise ValueError('offered_qos_profiles must be a YAML sequence')

    def ns(value) -> int:
        return int(value['sec']) * 1_000_000_000 + int(value['nsec'])

    return [QosOffer(
        history=_policy_name(item['history'], HISTORY_NAMES, 'history'),
        depth=int(item['depth']),
        reliability=_policy_name(item['reliability'], RELIABILITY_NAMES, 'reliability'),
        durability=_policy_name(item['durability'], DURABILITY_NAMES, 'durability'),
        deadline_ns=ns(item['deadline']),
        lifespan_ns=ns(item['lifespan']),
        liveliness=_policy_name(item['liveliness'], LIVELINESS_NAMES, 'liveliness'),
        liveliness_lease_duration_ns=ns(item['liveliness_lease_duration']),
        avoid_ros_namespace_conventions=bool(item['avoid_ros_namespace_conventions']),
    ) for item in data]


def channel_metadata(offers: Iterable[QosOffer], type_hash: str = '') -> dict[str, str]:
    """Channel user data as rosbag2 Jazzy writes it (type hash 'RIHS01_…', empty if unknown)."""
    return {'offered_qos_profiles': offered_qos_yaml(offers), 'topic_type_hash': type_hash}
