"""Progress lines for long work (scenes, sweeps): at most one a second, on stderr, with the
fraction done, the time elapsed and an estimate of the time left."""

import sys
import time


class Progress:
    """Reports `done` of `total` (any unit) as `label: 45 % (done/total unit), 12 s, ~15 s
    left`. `stream=None` reports nothing (the callers' default is quiet unless asked)."""

    def __init__(self, label, total, unit="", stream=sys.stderr, every=1.0):
        self.label, self.total, self.unit = label, total, unit
        self.stream, self.every = stream, every
        self.start = time.monotonic()
        self.last = -float("inf")
        self.extra = ""

    def update(self, done, extra=""):
        """Reports if a second has passed since the last line (or at the end)."""
        if self.stream is None:
            return
        now = time.monotonic()
        if now - self.last < self.every and done < self.total:
            return
        self.last = now
        elapsed = now - self.start
        frac = done / self.total if self.total else 1.0
        left = f", ~{elapsed * (1 - frac) / frac:.0f} s left" if 0 < frac < 1 else ""
        unit = f" {self.unit}" if self.unit else ""
        extra = f"; {extra}" if extra else ""
        end = "\n" if done >= self.total else ""
        self.stream.write(f"\r{self.label}: {100 * frac:3.0f} % ({done:g}/{self.total:g}{unit}), "
                          f"{elapsed:.0f} s{left}{extra}   {end}")
        self.stream.flush()


def make(progress, label, total, unit=""):
    """A Progress from a caller's `progress` argument: True (stderr), a stream, or a Progress
    (returned as is); False or None gives a silent one."""
    if isinstance(progress, Progress):
        return progress
    if progress is True:
        return Progress(label, total, unit)
    if progress:
        return Progress(label, total, unit, stream=progress)
    return Progress(label, total, unit, stream=None)
