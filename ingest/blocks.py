"""Sample blocks: as they are stored in an esahm/1 file (one message each), and
as the reader hands them on (:class:`DecodedBlock`, one or more messages)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class AccelerationBlock:
    """Consecutive accelerometer samples, m/s^2, starting at ``first_sample_time_ns``."""

    first_sample_time_ns: int
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray

    def arrays(self) -> list[np.ndarray]:
        return [self.x, self.y, self.z]


@dataclass
class InductiveBlock:
    """Consecutive inductive sensor samples, volts, starting at ``first_sample_time_ns``."""

    first_sample_time_ns: int
    a: np.ndarray
    b: np.ndarray

    def arrays(self) -> list[np.ndarray]:
        return [self.a, self.b]


@dataclass
class DecodedBlock:
    """Validated consecutive samples of one channel from ``first_sample_time_ns``.

    ``topic`` is one of the two esahm topics; arrays are float32, either 1-D or
    2-D (blocks, samples) views into the file's buffer, to be read in C order;
    ``n`` is the number of samples. Several contiguous messages may be merged
    into one DecodedBlock.
    """

    topic: str
    first_sample_time_ns: int
    n: int
    arrays: dict[str, np.ndarray]
    #: for 2-D inductive arrays, each row's largest sample by field (the pulse
    #: search's first pass, made by the NaN/inf check's pass over the samples); or None
    row_max: dict[str, np.ndarray] | None = None


def as_acceleration_block(item) -> AccelerationBlock:
    if isinstance(item, AccelerationBlock):
        return item
    first, x, y, z = item
    return AccelerationBlock(int(first), x, y, z)


def as_inductive_block(item) -> InductiveBlock:
    if isinstance(item, InductiveBlock):
        return item
    first, a, b = item
    return InductiveBlock(int(first), a, b)


def split_series(first_sample_time_ns: int, sample_rate_hz: float, arrays: list[np.ndarray], block_sizes) -> list[tuple]:
    """Cut equally long arrays into blocks of the given sizes.

    ``block_sizes`` is an int (all blocks that long, the last one shorter) or a
    sequence of sizes used in turn (cycled). Returns ``(first_ns, *arrays)`` tuples
    whose first sample times are on the series' own sample grid.
    """
    n = len(arrays[0])
    sizes = [int(block_sizes)] if np.isscalar(block_sizes) else [int(s) for s in block_sizes]
    if not sizes or min(sizes) < 1:
        raise ValueError("block sizes must be >= 1")
    out = []
    start = 0
    k = 0
    while start < n:
        stop = min(n, start + sizes[k % len(sizes)])
        first = int(first_sample_time_ns) + round(start * 1e9 / sample_rate_hz)
        out.append((first, *[a[start:stop] for a in arrays]))
        start = stop
        k += 1
    return out
