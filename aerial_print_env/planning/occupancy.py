"""How many chunks a schedule prints at once: the step function over time and its summary figures.

A fleet environment is only as parallel as its schedule: on the dome one chunk prints at a time
(every pair of chunks is closer than the separation D), on the ring four. These figures say so,
for the CLI's plan report, the concurrent print's test and the benchmarks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .taskgraph import Schedule

__all__ = ["Occupancy", "occupancy"]


@dataclass(frozen=True)
class Occupancy:
    """The number of chunks printing from ``times[i]`` until ``times[i + 1]`` is ``counts[i]``
    (the last count, 0, holds from the last print's end on); times in s."""

    times: tuple[float, ...]
    counts: tuple[int, ...]

    @property
    def most(self) -> int:
        """The most chunks printing at once."""
        return max(self.counts, default=0)

    @property
    def print_time_s(self) -> float:
        """Time during which at least one chunk prints, s."""
        return self.time_at_least(1)

    def time_at_least(self, k: int) -> float:
        """Time during which at least ``k`` chunks print at once, s."""
        t, c = np.asarray(self.times), np.asarray(self.counts)
        return float(np.sum(np.diff(t) * (c[:-1] >= k))) if len(t) > 1 else 0.0

    def share_at_least(self, k: int) -> float:
        """Share of the print time (some chunk printing) with at least ``k`` chunks printing at once."""
        busy = self.print_time_s
        return self.time_at_least(k) / busy if busy > 0 else 0.0

    def summary(self, k: int) -> str:
        return (f"at most {self.most} chunks printing at once; {k} or more for {100 * self.share_at_least(k):.0f} %"
                f" of the print time ({self.time_at_least(k) / 60:.1f} of {self.print_time_s / 60:.1f} min)")


def occupancy(schedule: Schedule) -> Occupancy:
    """The schedule's chunks-printing-at-once step function (a print ending as another starts: one step)."""
    events = sorted([(s.start_s, 1) for s in schedule.slots] + [(s.end_s, -1) for s in schedule.slots])
    times, counts, now = [0.0], [0], 0
    for t, d in events:
        now += d
        if t - times[-1] <= 1e-6 * max(1.0, t):
            counts[-1] = now
        else:
            times.append(t)
            counts.append(now)
    return Occupancy(tuple(times), tuple(counts))
