"""Where a node's CPU goes: a sampling profiler switched on by an environment variable.

``QUADSTACK_PROFILE=<folder>`` makes every quadstack node (``run_node``, the recorder) sample its
Python stack every ``QUADSTACK_PROFILE_INTERVAL`` s of the process's CPU time (default 0.001 s,
``ITIMER_PROF``: CPU of all its threads, so time spent in the middleware's threads shows up on
the Python line the main thread runs when the signal is handled) and, when it stops, write
``<folder>/<node>-<pid>.txt`` (the first ``QUADSTACK_PROFILE_SKIP`` s, default 3, of start-up
and numba's cache loading left out): samples per function (self and cumulative, with the share of
all samples) and the CPU time of each of the process's threads (``/proc/self/task``), which
separates the Python thread's work from Fast DDS's receive and event threads.

    QUADSTACK_PROFILE=/tmp/prof python bench/bench_lockstep.py --repeats 1

Unlike cProfile this costs no time per call (the loop's functions are a few microseconds
each, which cProfile's hooks would double); the handler costs ~10 us per sample, about 1 % at
the default rate. Pure Python, no rclpy.
"""
from __future__ import annotations

import os
import signal
import time
from collections import Counter
from pathlib import Path

ENVIRONMENT_VARIABLE = 'QUADSTACK_PROFILE'
INTERVAL_VARIABLE = 'QUADSTACK_PROFILE_INTERVAL'
SKIP_VARIABLE = 'QUADSTACK_PROFILE_SKIP'


class StackSampler:
    """Counts the main thread's Python stack on every ITIMER_PROF tick (seconds of CPU time)."""

    def __init__(self, interval: float = 0.001, skip: float = 0.0):
        self.interval = interval
        self.skip = skip
        self.samples = 0
        self.self_counts: Counter = Counter()
        self.total_counts: Counter = Counter()
        self._previous = None
        self._started = None

    def _on_tick(self, signum, frame) -> None:
        if self._started is None:
            if time.monotonic() < self._counting_from:
                return
            self._started = (time.monotonic(), time.process_time())
        self.samples += 1
        seen = set()
        top = True
        while frame is not None:
            code = frame.f_code
            key = (code.co_filename, code.co_firstlineno, code.co_name)
            if top:
                self.self_counts[key] += 1
                top = False
            if key not in seen:
                seen.add(key)
                self.total_counts[key] += 1
            frame = frame.f_back

    def start(self) -> 'StackSampler':
        self._previous = signal.signal(signal.SIGPROF, self._on_tick)
        self._counting_from = time.monotonic() + self.skip
        signal.setitimer(signal.ITIMER_PROF, self.interval, self.interval)
        return self

    def stop(self) -> None:
        signal.setitimer(signal.ITIMER_PROF, 0.0, 0.0)
        if self._previous is not None:
            signal.signal(signal.SIGPROF, self._previous)

    def report(self, title: str, rows: int = 35) -> str:
        wall0, cpu0 = self._started or (time.monotonic(), time.process_time())
        wall, cpu = time.monotonic() - wall0, time.process_time() - cpu0
        lines = [f'{title}: {self.samples} samples every {self.interval * 1e3:g} ms of CPU after the first '
                 f'{self.skip:g} s; {cpu:.2f} s CPU in {wall:.2f} s wall ({100 * cpu / max(wall, 1e-9):.0f} % of a core)', '',
                 'threads (CPU s since the process started):']
        lines += [f'  {name:<24} {seconds:8.2f}' for name, seconds in thread_cpu_times()]
        total = max(self.samples, 1)
        for heading, counts in (('self', self.self_counts), ('cumulative', self.total_counts)):
            lines += ['', f'{heading:>10}  share  function']
            for (filename, line, name), n in counts.most_common(rows):
                lines.append(f'{n:>10}  {100 * n / total:4.1f}%  {name}  ({_short(filename)}:{line})')
        return '\n'.join(lines) + '\n'


def thread_cpu_times() -> list[tuple[str, float]]:
    """(thread name, user + system CPU s) of every thread of this process, busiest first."""
    ticks = os.sysconf('SC_CLK_TCK')
    found = []
    for task in Path('/proc/self/task').iterdir():
        try:
            name = (task / 'comm').read_text().strip()
            fields = (task / 'stat').read_text().rsplit(')', 1)[1].split()
        except (FileNotFoundError, ProcessLookupError):
            continue
        found.append((f'{name} ({task.name})', (int(fields[11]) + int(fields[12])) / ticks))
    return sorted(found, key=lambda item: -item[1])


def _short(filename: str) -> str:
    parts = Path(filename).parts
    return '/'.join(parts[-3:]) if len(parts) > 3 else filename


def start_from_environment() -> StackSampler | None:
    """A running sampler if ``QUADSTACK_PROFILE`` names a folder, else None."""
    if not os.environ.get(ENVIRONMENT_VARIABLE):
        return None
    return StackSampler(float(os.environ.get(INTERVAL_VARIABLE, '0.001')),
                        float(os.environ.get(SKIP_VARIABLE, '3.0'))).start()


def finish(sampler: StackSampler | None, name: str) -> Path | None:
    """Stop `sampler` and write its report into the ``QUADSTACK_PROFILE`` folder; the path."""
    if sampler is None:
        return None
    sampler.stop()
    folder = Path(os.environ[ENVIRONMENT_VARIABLE])
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f'{name}-{os.getpid()}.txt'
    path.write_text(sampler.report(f'{name} (pid {os.getpid()})'))
    return path
