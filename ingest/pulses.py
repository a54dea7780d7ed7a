"""Wheel pulses on an inductive sensor channel (pure numpy).

A flange passing the sensor gives one pulse of a few volts lasting a few
milliseconds (docs/spec/recording-format.md rule 5). Detection is a two-level trigger
(hysteresis, as in seismic on/off triggers): a pulse is a run of samples above
``threshold_low_v`` whose peak reaches ``threshold_high_v``. Its time is the
centroid of ``v - threshold_low_v`` over the run: exact for any symmetric pulse
whatever its sampling phase, width (speed) or height, with sub-sample
resolution. Thresholds are raised above the noise when the channel is noisy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PulseDetector:
    """Thresholds (volts) and the noise factor used to raise them."""

    threshold_low_v: float = 0.4
    threshold_high_v: float = 1.0
    noise_factor_low: float = 6.0
    noise_factor_high: float = 12.0
    min_samples: int = 3

    def thresholds(self, volts: np.ndarray) -> tuple[float, float]:
        """Low and high thresholds for this stretch of signal (V)."""
        # Robust noise: MAD of about 1000 evenly spread samples (pulses are a small
        # share of the samples, so they barely move the median).
        sample = volts[:: max(1, len(volts) // 1000)]
        if len(sample) < 10:
            return self.threshold_low_v, self.threshold_high_v
        middle = len(sample) // 2  # the upper median, as sorting and taking [len // 2]
        # ndarray.partition in place on copies: np.partition without its Python layers
        ordered = sample.copy()
        ordered.partition(middle)
        median = ordered[middle]
        spread = np.abs(sample - median)
        spread.partition(middle)
        sigma = 1.4826 * float(spread[middle])
        return max(self.threshold_low_v, self.noise_factor_low * sigma), max(self.threshold_high_v, self.noise_factor_high * sigma)

    def detect(self, volts: np.ndarray, thresholds: tuple[float, float] | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Pulses of one channel.

        Returns ``(centre_index, peak_v, start_index, stop_index)``: the centroid as a
        fractional sample index, the peak value, and the run ``[start, stop)``. Runs
        touching either end of ``volts`` are returned too; callers drop them when
        the signal continues beyond the stretch.
        """
        low, high = thresholds or self.thresholds(volts)
        # Work on the few samples above the low threshold only.
        idx = (volts > np.float32(low)).nonzero()[0]
        return self.runs(idx, volts[idx], (low, high))

    def runs(self, idx: np.ndarray, values: np.ndarray, thresholds: tuple[float, float]
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`detect` from the indices (increasing) and values of the samples above
        the low threshold, so that a caller can find them piece by piece."""
        low, high = thresholds
        if len(idx) == 0:
            empty = np.empty(0)
            return empty, empty, np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
        starts, stops, moment, weight_sum, peak = _run_table(idx, values, low)
        keep = (peak >= high) & (stops - starts >= self.min_samples)
        centre = starts[keep] + moment[keep] / weight_sum[keep]
        return centre, peak[keep], starts[keep], stops[keep]

    def runs_of_pair(self, first: tuple[np.ndarray, np.ndarray], second: tuple[np.ndarray, np.ndarray],
                     thresholds: tuple[tuple[float, float], tuple[float, float]]
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`runs` of two channels in one set of array calls (the same numbers):
        ``(centre_index, start_index, stop_index, channel)`` of every pulse, those
        of the first channel (0) before those of the second (1)."""
        (idx0, values0), (idx1, values1) = first, second
        n0 = len(idx0)
        if n0 + len(idx1) == 0:
            return np.empty(0), np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
        # the second channel's indices shifted past the first's, so no run spans both
        shift = int(idx0[-1]) + 2 if n0 else 0
        idx = np.concatenate((idx0, idx1 + shift))
        low = np.empty(len(idx))  # each sample's channel's low threshold
        low[:n0] = thresholds[0][0]
        low[n0:] = thresholds[1][0]
        starts, stops, moment, weight_sum, peak = _run_table(idx, np.concatenate((values0, values1)), low)
        channel = (starts >= shift).astype(np.int64) if n0 else np.ones(len(starts), dtype=np.int64)
        high = np.array([thresholds[0][1], thresholds[1][1]])[channel]
        keep = (peak >= high) & (stops - starts >= self.min_samples)
        back = channel * shift  # integer, so the indices are exactly those of the channel
        starts, stops = starts - back, stops - back
        centre = starts[keep] + moment[keep] / weight_sum[keep]
        return centre, starts[keep], stops[keep], channel[keep]


def _run_table(idx: np.ndarray, values: np.ndarray, low) -> tuple[np.ndarray, ...]:
    """Runs of consecutive ``idx``: start, stop, the moment and weight of
    ``values - low`` about the start, and the peak (``low`` a number or one per sample)."""
    breaks = (idx[1:] - idx[:-1] != 1).nonzero()[0] + 1
    first = np.concatenate(([0], breaks))  # position in idx where each run starts
    last = np.concatenate((breaks, [len(idx)])) - 1
    starts = idx[first]
    stops = idx[last] + 1
    weights = values.astype(np.float64) - low
    weight_sum = np.add.reduceat(weights, first)
    moment = np.add.reduceat(weights * (idx - starts.repeat(last - first + 1)), first)
    peak = np.maximum.reduceat(values, first).astype(np.float64)
    return starts, stops, moment, weight_sum, peak
