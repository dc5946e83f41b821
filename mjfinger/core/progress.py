"""Progress of a long stage, on stderr.

On a terminal: a tqdm bar with rate and ETA, shown once the stage has taken DELAY_S (a
short stage stays quiet). Elsewhere (a log file, CI): one line when the stage starts and
one when it ends, with its count and time, so a log shows where a run spends its time.
"""

from __future__ import annotations

import os
import sys
import time

DELAY_S = 2.0  # a bar appears only for a stage longer than this


class StageProgress:
    """Progress of one stage of `total` units (frames, cases). Use as a context manager,
    or call close(); update(n) after each n units; done(k) to jump to k units done."""

    def __init__(self, stage: str, total: int, unit: str, *, stream=None):
        self.stage, self.total, self.unit = stage, int(total), unit
        self.stream = stream if stream is not None else sys.stderr
        self.count, self.start, self.bar = 0, time.perf_counter(), None
        if getattr(self.stream, "isatty", lambda: False)():
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, unit=unit, desc=stage, file=self.stream, dynamic_ncols=True,
                            delay=DELAY_S, smoothing=0.1)
        else:
            print(f"{stage}: {self.total} {unit}s ...", file=self.stream, flush=True)

    def update(self, n: int = 1) -> None:
        """Count n more units done (the bar, on a terminal, moves on)."""
        self.count += n
        if self.bar is not None:
            self.bar.update(n)

    def done(self, k: int) -> None:
        """k units done in all (a chunked stage reports its running total)."""
        self.update(k - self.count)

    def close(self) -> None:
        """End the stage: close the bar, or (not a terminal) print its count and time [s]; a second call does nothing."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        elif self.start is not None:
            print(f"{self.stage}: {self.count} {self.unit}s in {time.perf_counter() - self.start:.1f} s",
                  file=self.stream, flush=True)
        self.start = None

    def __enter__(self) -> StageProgress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _ReaderMayLeave:
    """A text stream whose reader may go away (`mjfinger run ... 2>&1 | head -1`): on a
    broken pipe its file descriptor is pointed at /dev/null, so the command goes on and
    ends with its own exit status. Before, the first progress line after the reader left
    ended the command: exit 0, and no results."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._to_devnull()
            return len(text)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._to_devnull()

    def _to_devnull(self) -> None:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, self._stream.fileno())
        os.close(devnull)

    def __getattr__(self, name):
        return getattr(self._stream, name)


def outputs_outlive_their_reader() -> None:
    """Make the process's own stdout and stderr survive a reader that leaves (a pipe into
    `head`): output goes on into /dev/null, the work and its exit status are kept."""
    if sys.stdout is sys.__stdout__ and sys.stdout is not None:
        sys.stdout = _ReaderMayLeave(sys.stdout)
    if sys.stderr is sys.__stderr__ and sys.stderr is not None:
        sys.stderr = _ReaderMayLeave(sys.stderr)
