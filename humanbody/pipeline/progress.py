"""Progress of a multi-step job on a stream: one line per step and, on a terminal only, a
progress bar (tqdm); in a log file only the step lines appear, no carriage-return updates.
Without a stream nothing is shown.

Examples:
    >>> import io
    >>> stream = io.StringIO()
    >>> progress = StepProgress(stream, n_steps=2)
    >>> since = progress.begin("building")
    >>> progress.close()
    >>> stream.getvalue()
    '[1/2] building …\\n'
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TextIO

__all__ = ["StepProgress"]


class StepProgress:
    """Numbered step lines (``[k/n] what …``), their durations and progress bars.

    Args:
        stream: Where the lines go (e.g. ``sys.stderr``); ``None``: nowhere.
        n_steps: The number of steps announced.
    """

    def __init__(self, stream: TextIO | None, n_steps: int) -> None:
        self.stream, self.n_steps, self.step = stream, n_steps, 0
        self.started = time.perf_counter()
        self._bars: list = []

    def say(self, line: str) -> None:
        """One line on the stream."""
        if self.stream is not None:
            print(line, file=self.stream, flush=True)

    def begin(self, what: str) -> float:
        """Announce the next step; returns its start time, for
        [`end`][humanbody.pipeline.progress.StepProgress.end]."""
        self.step += 1
        self.say(f"[{self.step}/{self.n_steps}] {what} …")
        return time.perf_counter()

    def end(self, since: float) -> None:
        """Close the step's bars and say how long it took."""
        self.close()
        self.say(f"      done in {time.perf_counter() - since:.1f} s")

    def bar(self, label: str) -> Callable[[int, int], None] | None:
        """A ``progress(done, total)`` callback drawing a bar (nothing off a terminal);
        ``None`` without a stream."""
        if self.stream is None:
            return None
        from tqdm import tqdm

        bar = tqdm(
            total=1,
            desc=f"      {label}",
            file=self.stream,
            disable=None,  # off when the stream is not a terminal
            leave=True,
            dynamic_ncols=True,
            bar_format="{desc} {bar} {n_fmt}/{total_fmt}",
        )
        self._bars.append(bar)

        def show(done: int, total: int) -> None:
            if bar.disable:
                return
            if bar.total != total:
                bar.total = total
            bar.n = min(done, total)
            bar.refresh()

        return show

    def close(self) -> None:
        """Close the open bars."""
        for bar in self._bars:
            bar.close()
        self._bars.clear()

    @property
    def wall_time_s(self) -> float:
        """Seconds since the job started [s]."""
        return time.perf_counter() - self.started
