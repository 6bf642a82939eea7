"""Running statistics over a sliding time window (means and amplitudes the documents quote per period).

Samples are taken once per communication step; a window of ``duration`` seconds keeps the last
n = round(duration / h) samples (h the step of the first sample). With the window equal to whole periods of
a periodic signal sampled uniformly, the mean is the period mean and the amplitude the peak |value|.
Each sample costs O(width): a running sum gives the mean, a monotonic queue per column the peak.

The window is not traceable (its length is set by the first step, its queues by the data): for the native FMUs
it is a primitive of the C runtime (``biouuv/native/runtime/window.h``, the same algorithm: the running sum
adds and removes the same samples in the same order, so the two agree to the last bit). When the native
generator traces a component, :meth:`RunningWindow.add` only records the symbolic sample it is given and the
generator supplies the mean and amplitude as symbols (:mod:`biouuv.native.trace`).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from biouuv.components import backend as xp


class RunningWindow:
    """Sliding window of sample vectors with the mean and the peak |value| of each column."""

    def __init__(self, duration: float, width: int):
        if not xp.is_symbolic(duration) and duration <= 0:
            raise ValueError(f"window duration must be positive, got {duration}")
        self.duration = xp.scalar(duration)
        self.width = int(width)
        self.size = 0  # n, fixed by the first sample's step
        self.samples: deque[np.ndarray] = deque()
        self.total = np.zeros(self.width)
        self.peaks: list[deque[tuple[int, float]]] = [deque() for _ in range(self.width)]
        self.counter = 0

    def add(self, sample: np.ndarray, h: float) -> None:
        """Append one sample taken over a step of ``h`` seconds (symbols: recorded for the native generator)."""
        if xp.is_symbolic(sample, h, self.duration):
            self.traced_sample = xp.asarray(sample)
            return
        sample = np.asarray(sample, dtype=float)
        if self.size == 0:
            self.size = max(1, round(self.duration / h))
        index = self.counter
        self.counter += 1
        self.samples.append(sample)
        self.total += sample
        if len(self.samples) > self.size:
            self.total -= self.samples.popleft()
        oldest = index - self.size
        for queue, value in zip(self.peaks, np.abs(sample).tolist(), strict=True):
            while queue and queue[-1][1] <= value:
                queue.pop()
            queue.append((index, value))
            while queue[0][0] <= oldest:
                queue.popleft()

    def mean(self) -> np.ndarray:
        """Mean of each column over the samples held (zeros before the first sample)."""
        if not self.samples:
            return np.zeros(self.width)
        return self.total / len(self.samples)

    def amplitude(self) -> np.ndarray:
        """Peak |value| of each column over the samples held."""
        return np.array([q[0][1] if q else 0.0 for q in self.peaks])
