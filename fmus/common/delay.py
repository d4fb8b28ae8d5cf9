"""Pure transport delay of a sampled signal: a ring buffer (shared by actuators and sensors)."""
from __future__ import annotations

import math


class DelayLine:
    """y[k] = u(t_k - delay) for a signal sampled every `sample_time` seconds and held between samples.

    A delay that is a whole number of samples is exact. A fractional remainder is interpolated
    linearly between the two neighbouring samples (first-order accurate in the remainder).
    Before any sample has been pushed, the history is `initial` (the signal was at rest).
    """

    def __init__(self, delay: float, sample_time: float, initial: float = 0.0):
        if sample_time <= 0.0:
            raise ValueError(f"sample_time must be > 0, got {sample_time}")
        samples = delay / sample_time
        whole = round(samples)
        if math.isclose(samples, whole, rel_tol=0.0, abs_tol=1e-9):
            samples = float(whole)
        self.delay = delay
        self.sample_time = sample_time
        self._whole = int(math.floor(samples))
        self._fraction = samples - self._whole
        # Holds the last whole+1 samples; index of the oldest kept sample is self._head.
        self._buffer = [float(initial)] * (self._whole + 1)
        self._head = 0

    def push(self, value: float) -> float:
        """Store the newest sample and return the delayed one."""
        oldest: float; newer: float; fraction: float  # noqa: E702  C doubles where compiled (fmus/kernels.py)
        buffer = self._buffer
        # Oldest sample (u[k - whole - 1]) is overwritten by the newest u[k] after reading.
        oldest = buffer[self._head]
        buffer[self._head] = value
        self._head += 1  # the ring's next slot (a compare, not %: the index is a C integer where compiled)
        if self._head == len(buffer):
            self._head = 0
        # After the write, u[k - whole] is at the new head (or is `value` itself when whole == 0).
        newer = buffer[self._head] if self._whole > 0 else value
        fraction = self._fraction
        if fraction == 0.0:
            return newer
        return newer + fraction * (oldest - newer)
