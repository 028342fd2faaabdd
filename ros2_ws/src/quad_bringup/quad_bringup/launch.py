"""Start ROS 2 nodes as separate processes with `ros2 run` semantics and stop them cleanly.

Each node runs in its own session (process group) so that a signal reaches the node and the
`ros2 run` wrapper together: a non-interactive shell's background jobs ignore SIGINT, and
`ros2 run` keeps the node as a child. Stopping sends SIGINT to the group (rclpy turns it into
ExternalShutdownException, nodes finalise), then SIGTERM, then SIGKILL after timeouts.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

# Domain IDs handed out by DomainLease; 0 and the default 42 of scripts/env.sh stay free for users.
DOMAIN_RANGE = range(120, 230)
#: The largest ROS_DOMAIN_ID that works on Linux: DDS's port arithmetic (7400 + 250 x domain + ...)
#: leaves the 16-bit port space above it ("Calculated port number is too high").
MAX_DOMAIN_ID = 232
_LOCK_DIR = Path(os.environ.get('QUADSTACK_LOCK_DIR', '/tmp/quadstack-domains'))


class DomainLease:
    """An exclusive ROS_DOMAIN_ID on this machine, held by a lock file until released.

    Parallel test workers, benchmarks and CI runs each lease their own domain, so their DDS
    traffic never meets. Locks are flock()-based: a crashed holder releases its domain.
    """

    def __init__(self, preferred: int | None = None):
        _LOCK_DIR.mkdir(parents=True, exist_ok=True)
        order = list(DOMAIN_RANGE)
        if preferred is not None and preferred in DOMAIN_RANGE:
            order.remove(preferred)
            order.insert(0, preferred)
        else:
            start = os.getpid() % len(order)
            order = order[start:] + order[:start]
        for domain in order:
            fd = os.open(_LOCK_DIR / f'{domain}.lock', os.O_CREAT | os.O_RDWR, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                continue
            self.domain_id, self._fd = domain, fd
            return
        raise RuntimeError(f'no free ROS_DOMAIN_ID in {DOMAIN_RANGE.start}..{DOMAIN_RANGE.stop - 1}')

    def release(self) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> 'DomainLease':
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def ros_environment(domain_id: int, base: dict | None = None) -> dict:
    """The environment for a node process: loopback-only DDS on `domain_id`."""
    env = dict(os.environ if base is None else base)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.pop('ROS_STATIC_PEERS', None)
    env['PYTHONUNBUFFERED'] = '1'
    # Keep node log lines in one stream, in order, for the tail shown when a node dies.
    env.setdefault('RCUTILS_LOGGING_BUFFERED_STREAM', '0')
    env.setdefault('RCUTILS_COLORIZED_OUTPUT', '0')
    return env


@dataclass
class NodeProcess:
    """One `ros2 run PACKAGE EXECUTABLE ...` process in its own process group, logging to a file."""

    name: str
    command: list[str]
    log_path: Path
    env: dict
    process: subprocess.Popen | None = field(default=None, repr=False)

    @classmethod
    def ros2_run(cls, name: str, package: str, executable: str, args: list[str], log_dir: Path,
                 env: dict) -> 'NodeProcess':
        return cls(name, ['ros2', 'run', package, executable, *args], Path(log_dir) / f'{name}.log', env)

    def start(self) -> 'NodeProcess':
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        log = open(self.log_path, 'ab', buffering=0)
        try:
            self.process = subprocess.Popen(self.command, stdout=log, stderr=subprocess.STDOUT,
                                            stdin=subprocess.DEVNULL, env=self.env,
                                            start_new_session=True)
        finally:
            log.close()
        return self

    @property
    def pid(self) -> int:
        return self.process.pid

    def node_pid(self) -> int:
        """The pid of the node itself: `ros2 run` runs the executable as its child, so this is
        the innermost descendant of the started process (that process when it has no child)."""
        pid = self.process.pid
        while True:
            try:
                children = (Path('/proc') / str(pid) / 'task' / str(pid) / 'children').read_text().split()
            except (FileNotFoundError, ProcessLookupError):
                return pid
            if not children:
                return pid
            pid = int(children[-1])

    def poll(self) -> int | None:
        return None if self.process is None else self.process.poll()

    def alive(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def log_tail(self, lines: int = 20) -> str:
        try:
            return '\n'.join(self.log_path.read_text(errors='replace').splitlines()[-lines:])
        except FileNotFoundError:
            return ''

    def signal(self, sig: int) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.process.pid, sig)

    def stop(self, timeout: float = 10.0) -> int | None:
        """SIGINT the group, then SIGTERM, then SIGKILL; returns the wrapper's exit code."""
        if self.process is None:
            return None
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            if self.process.poll() is None or group_alive(self.process.pid):
                self.signal(sig)
                deadline = time.monotonic() + wait
                while time.monotonic() < deadline:
                    if self.process.poll() is not None and not group_alive(self.process.pid):
                        break
                    time.sleep(0.02)
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.process.wait(timeout=1.0)
        return self.process.returncode


def group_alive(pgid: int) -> bool:
    """Whether any process of process group `pgid` still exists (zombies excluded)."""
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / 'stat').read_text().rsplit(')', 1)[1].split()
        except (FileNotFoundError, ProcessLookupError, IndexError):
            continue
        # fields[0] is the state, fields[2] the process group id
        if fields[2] == str(pgid) and fields[0] != 'Z':
            return True
    return False


def exit_reason(code: int) -> str:
    """A node's exit code in words: `ros2 run` exits with 256 - N when its node died of signal N
    (ros2run returns the negative code, the shell's status wraps it)."""
    for number in (-code, 256 - code):
        if 0 < number < 65 and number in signal.valid_signals():
            return f'killed by {signal.Signals(number).name}'
    return f'exit code {code}'


def processes_on_domain(domain: int, exclude: tuple[int, ...] = ()) -> list[str]:
    """Command lines of live processes started with ROS_DOMAIN_ID=domain (zombies and
    `exclude` pids left out): what a run must not leave behind."""
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) in exclude:
            continue
        try:
            environ = (entry / 'environ').read_bytes().split(b'\0')
            if f'ROS_DOMAIN_ID={domain}'.encode() not in environ:
                continue
            if (entry / 'stat').read_text().rsplit(')', 1)[1].split()[0] == 'Z':
                continue
            found.append((entry / 'cmdline').read_bytes().replace(b'\0', b' ').decode(errors='replace'))
        except (FileNotFoundError, ProcessLookupError, PermissionError):
            continue
    return found


def stop_all(nodes: list[NodeProcess], timeout: float = 10.0) -> None:
    """Stop every node: SIGINT all groups at once, then escalate per node."""
    for node in nodes:
        if node.process is not None and node.process.poll() is None:
            node.signal(signal.SIGINT)
    for node in nodes:
        node.stop(timeout)
