"""The recorder's readiness protocol: its status message, and parsing it.

Readiness (for the orchestrator; no sleeps): the recorder publishes
``diagnostic_msgs/msg/DiagnosticStatus`` on ``/<node name>/status`` (``/recorder/status``),
RELIABLE + TRANSIENT_LOCAL depth 1, whenever its subscriptions or their matched publishers change
and every `status_period` seconds. ``message`` reads ``recording N topics``; ``values`` hold
``state``, ``output``, ``messages``, ``rejected`` (payloads that were no message of their topic's
type: counted, not written; see quad_util.cdr) and one entry per recorded topic, key the topic
name, value ``<type> matched_publishers=<n> messages=<n> rejected=<n>``; ``state`` is
``recording``, ``finished`` or ``failed`` (the file could not be written: ``message`` says why). RecorderStatus.from_message parses it and
RecorderStatus.covers(...) tells whether given topics are matched with enough publishers. The same
"recording N topics" line goes to the log.

Pure Python: the orchestrator and tests parse the status without importing the node.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable


def absolute_topic(topic: str) -> str:
    """The topic name with a leading '/' (the recorder and its status use absolute names)."""
    return topic if topic.startswith('/') else '/' + topic


@dataclass(frozen=True)
class TopicStatus:
    type_name: str
    matched_publishers: int
    messages: int
    rejected: int = 0


@dataclass(frozen=True)
class RecorderStatus:
    """A parsed /recorder/status message."""

    state: str                         # 'recording' | 'finished' | 'failed'
    output: str
    messages: int
    topics: dict[str, TopicStatus] = field(default_factory=dict)
    rejected: int = 0

    def to_key_values(self) -> list[tuple[str, str]]:
        pairs = [('state', self.state), ('output', self.output), ('messages', str(self.messages)),
                 ('rejected', str(self.rejected))]
        for topic in sorted(self.topics):
            t = self.topics[topic]
            pairs.append((topic, f'{t.type_name} matched_publishers={t.matched_publishers} '
                                 f'messages={t.messages} rejected={t.rejected}'))
        return pairs

    @classmethod
    def from_key_values(cls, pairs: Iterable[tuple[str, str]]) -> 'RecorderStatus':
        plain, topics = {}, {}
        for key, value in pairs:
            if key.startswith('/'):
                type_name, *fields = value.split()
                numbers = dict(f.split('=', 1) for f in fields)
                topics[key] = TopicStatus(type_name, int(numbers['matched_publishers']),
                                          int(numbers['messages']), int(numbers.get('rejected', 0)))
            else:
                plain[key] = value
        return cls(plain.get('state', ''), plain.get('output', ''), int(plain.get('messages', 0)),
                   topics, int(plain.get('rejected', 0)))

    @classmethod
    def from_message(cls, msg) -> 'RecorderStatus':
        """From a diagnostic_msgs/msg/DiagnosticStatus published by the recorder."""
        return cls.from_key_values((kv.key, kv.value) for kv in msg.values)

    def covers(self, topics: Iterable[str], min_publishers: dict[str, int] | None = None) -> bool:
        """True when recording and every topic is subscribed with at least `min_publishers[topic]`
        (default 1) publishers matched; the orchestrator checks this before starting a run."""
        need = min_publishers or {}
        return self.state == 'recording' and all(
            absolute_topic(t) in self.topics
            and self.topics[absolute_topic(t)].matched_publishers >= need.get(t, 1) for t in topics)
