"""One live progress display for long work (tqdm): runs done / total, simulated seconds, wall time
and ETA on a terminal; one summary line per finished run when the output is not a terminal (CI
logs), and nothing else while the runs go on."""

from __future__ import annotations

import sys

from tqdm import tqdm


class Progress:
    def __init__(self, runs: int, seconds: float, enabled: bool = True, stream=None, lines=None):
        self.stream = stream or sys.stderr
        self.lines = lines or sys.stdout
        self.runs, self.done = runs, 0
        self.live = enabled and self.stream.isatty()
        self.summaries = enabled and not self.live
        self.bar = tqdm(
            total=seconds,
            file=self.stream,
            disable=not self.live,
            desc=self._desc(),
            bar_format="{desc} {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} s simulated "
                       "[wall {elapsed}, ETA {remaining}]",
            mininterval=0.5,
            dynamic_ncols=True,
            leave=True,
        )
        self._seconds = 0.0

    def _desc(self):
        return f"runs {self.done}/{self.runs}"

    def advance(self, seconds: float):
        """``seconds`` more simulated seconds done (a callback for ``run_closed_loop``)."""
        self._seconds += seconds
        self.bar.update(seconds)

    def set_seconds(self, seconds: float):
        """The total simulated seconds done so far (from a counter the workers share)."""
        if seconds > self._seconds:
            self.advance(seconds - self._seconds)

    def run_done(self, line: str):
        self.done += 1
        if self.live:
            self.bar.set_description_str(self._desc(), refresh=True)
        elif self.summaries:
            print(f"[{self.done}/{self.runs}] {line}", file=self.lines, flush=True)

    def close(self):
        self.bar.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
