"""From an esahm/1 file to passages and wheels, streaming.

:func:`process_file` feeds the validated blocks of :func:`ingest.reader.iter_blocks`
to a :class:`StreamProcessor`, which keeps only what the current passage needs:
the inductive samples not yet searched for pulses (at most ``flush_s``), the
pulse times of the open passage, and the acceleration from the earliest time a
pending or future wheel can still be in the crossing zone. Results are returned
only after the whole file has been validated, so an invalid file yields nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import schema as sch
from .aligned import DEFAULT_WINDOW_S as ALIGNED_WINDOW_S
from .aligned import AlignedHistories, align
from .framing import source_name
from .impacts import CROSSING_ZONE_M, LATERAL_WINDOW_S, Impacts, _nans, impacts_joined, zone_windows
from .kinematics import MIN_SPEED_KMH, WheelKinematics, axle_spacings_m, pair_wheels
from .model import Installation, Passage, RecordingResult, wheels_from_rows
from .pulses import PulseDetector
from .reader import iter_blocks, read_installation

#: A pause in wheel pulses longer than this ends a passage (s); docs/spec/recording-format.md
#: says "a few seconds". Axles 25 m apart at 30 km/h are 3 s apart.
PASSAGE_GAP_S = 4.0
#: ... or, for slow trains, longer than the time to run this far (m): the longest
#: axle gap inside a train is ~20 m (bogie centres of a 27 m car less a wheelbase).
PASSAGE_GAP_M = 30.0
#: Upper bound on that pause (s): a train standing still over the sensors is split.
MAX_PASSAGE_GAP_S = 30.0
#: Passages whose impacts are computed together (their acceleration windows are
#: copies of ~2 x 20 000 samples each, so this holds ~3 MB at most).
STAGED_PASSAGES = 16
#: Samples per field the staging buffers start with (grown when a batch needs more).
STAGE_SAMPLES = 1 << 19


def validate_file(path) -> Installation:
    """Check every rule of docs/spec/recording-format.md; return the installation.

    Raises :class:`ingest.exceptions.RecordingError` naming the first rule broken.
    """
    installation = read_installation(path)
    for _ in iter_blocks(path, installation):
        pass
    return installation


def process_file(path, *, keep_aligned: bool = False, detector: PulseDetector | None = None,
                 passage_gap_s: float = PASSAGE_GAP_S) -> RecordingResult:
    """Validate and process one recording (a path, or a seekable binary file object).

    With ``keep_aligned`` each passage carries :class:`~ingest.aligned.AlignedHistories`
    of its regular, unclipped wheels in ``Passage.aligned``.
    """
    installation = read_installation(path)
    processor = StreamProcessor(installation, keep_aligned=keep_aligned, detector=detector, passage_gap_s=passage_gap_s)
    for block in iter_blocks(path, installation):
        processor.feed(block)
    passages = processor.finish()
    return RecordingResult(source_name(path), installation, tuple(passages))


def _copy_rows(part: np.ndarray, lo: int, hi: int, out: np.ndarray) -> None:
    """Copy flat samples [lo, hi) of a (rows, n) view into ``out``: the partial
    first row, the whole rows, the partial last row."""
    n = part.shape[1]
    r0, c0 = divmod(lo, n)
    r1, c1 = divmod(hi, n)
    if r0 == r1:
        out[:] = part[r0, c0:c1]
        return
    pos = n - c0
    out[:pos] = part[r0, c0:]
    whole = r1 - r0 - 1
    if whole:
        out[pos : pos + whole * n].reshape(whole, n)[...] = part[r0 + 1 : r1]
        pos += whole * n
    if c1:
        out[pos:] = part[r1, :c1]


def _last_quiet(a: np.ndarray, b: np.ndarray, low_a: float, low_b: float) -> int | None:
    """Index of the last sample where both channels are below their low threshold."""
    n = len(a)
    width = 1024
    while True:
        lo = max(0, n - width)
        quiet = ((a[lo:] <= low_a) & (b[lo:] <= low_b)).nonzero()[0]
        if len(quiet):
            return lo + int(quiet[-1])
        if lo == 0:
            return None
        width *= 8


@dataclass
class _Segment:
    """Contiguous samples of one channel: chunks of arrays from ``start_ns``."""

    start_ns: int
    arrays: list = field(default_factory=list)  # list of tuples of arrays
    first_index: list = field(default_factory=list)  # sample index of each chunk in the segment
    n: int = 0
    dropped: int = 0  # samples removed from the front

    def append(self, arrays: tuple) -> None:
        self.arrays.append(arrays)
        self.first_index.append(self.n)
        self.n += arrays[0].size

    def take(self, k: int, start: int, stop: int, out: np.ndarray | None = None) -> np.ndarray:
        """Samples ``[start, stop)`` of field ``k`` (indices from the first kept
        sample) as one 1-D array (``out`` when given), copying only the chunks that overlap."""
        base = self.first_index[0] if self.first_index else 0
        start, stop = start + base, stop + base
        if out is None:
            out = np.empty(max(0, stop - start), dtype=np.float32)
        for first, arrays in zip(self.first_index, self.arrays):
            part = arrays[k]
            size = part.size
            if first + size <= start or first >= stop:
                continue
            lo, hi = max(start, first), min(stop, first + size)
            if part.ndim == 1:
                out[lo - start : hi - start] = part[lo - first : hi - first]
            else:  # rows of a (blocks, samples) view: one copy, row by row
                _copy_rows(part, lo - first, hi - first, out[lo - start : hi - start])
        return out

    def take_every(self, k: int, stop: int, step: int) -> np.ndarray:
        """``take(k, 0, stop)[::step]``, without copying the samples in between when
        the first chunk holds them all (rows of a whole number of steps)."""
        if self.arrays:
            part = self.arrays[0][k]
            if part.size >= stop:
                if part.ndim == 1:
                    return part[:stop:step]
                width = part.shape[1]
                if width % step == 0:
                    return part[: -(-stop // width), ::step].ravel()[: -(-stop // step)]
        return self.take(k, 0, stop)[::step]

    def above(self, k: int, low: float) -> tuple[np.ndarray, np.ndarray]:
        """Indices (from the first kept sample) and values of field ``k`` above ``low``."""
        base = self.first_index[0] if self.first_index else 0
        low32 = np.float32(low)
        idx_parts, val_parts = [], []
        for first, arrays in zip(self.first_index, self.arrays):
            part = arrays[k]
            if part.ndim > 1:
                # Threshold-gated: one max per row (a cheap pass, or the reader's)
                # finds the rows holding a pulse; only those are searched sample by sample.
                row_max = arrays[2 + k] if len(arrays) > 2 else np.maximum.reduce(part, axis=1)
                rows = (row_max > low32).nonzero()[0]
                if not len(rows):
                    continue
                width = part.shape[1]
                sub = part[rows]
                flat = (sub > low32).ravel().nonzero()[0]
                values = sub.ravel()[flat]
                row_of, col = np.divmod(flat, width)
                flat = rows[row_of] * width + col
            else:
                flat = (part > low32).nonzero()[0]
                values = part[flat]
            if len(flat):
                idx_parts.append(flat + (first - base))
                val_parts.append(values)
        if not idx_parts:
            return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.float32)
        return np.concatenate(idx_parts), np.concatenate(val_parts)

    @property
    def kept(self) -> int:
        return self.n - (self.first_index[0] if self.first_index else self.n)

    def concatenated(self, k: int) -> np.ndarray:
        """Field ``k`` of every chunk as one 1-D array (chunks may be 2-D views)."""
        parts = [a[k] for a in self.arrays]
        if len(parts) == 1 and parts[0].ndim == 1:
            return parts[0]
        out = np.empty(sum(p.size for p in parts), dtype=np.float32)
        pos = 0
        for part in parts:
            out[pos : pos + part.size].reshape(part.shape)[...] = part
            pos += part.size
        return out


def _split_impacts(every: Impacts, counts: list[int]) -> list[Impacts]:
    """Per job views of the impacts of several jobs' wheels one after the other."""
    out = []
    a = 0
    for c in counts:
        b = a + c
        out.append(Impacts(every.valid[a:b], every.sample_index[a:b], every.impact_g[a:b], every.lateral_g[a:b],
                           every.lateral_peak_g[a:b], every.clipped[a:b], every.contact[a:b]))
        a = b
    return out


@dataclass
class _PendingPassage:
    kin: WheelKinematics
    t_enter_s: np.ndarray
    t_leave_s: np.ndarray
    needed_from_s: float
    needed_until_s: float


class StreamProcessor:
    """Turns validated blocks, in file order, into passages.

    Finished passages reach ``passages`` in batches of up to ``STAGED_PASSAGES``
    (their impacts are computed together); :meth:`finish` completes them all
    and returns the list.
    """

    def __init__(self, installation: Installation, *, keep_aligned: bool = False, detector: PulseDetector | None = None,
                 passage_gap_s: float = PASSAGE_GAP_S, flush_s: float = 10.0):
        self.inst = installation
        self.rate = installation.sample_rate_hz
        self.period_ns = 1e9 / self.rate
        self.keep_aligned = keep_aligned
        self.detector = detector or PulseDetector()
        self.passage_gap_s = passage_gap_s
        self.flush_samples = int(flush_s * self.rate)
        self.epoch_ns: int | None = None
        reach = max(abs(s - z) for s in (installation.inductive_a_x_m, installation.inductive_b_x_m) for z in CROSSING_ZONE_M)
        self.max_lead_s = reach / (MIN_SPEED_KMH / 3.6) + 0.1
        self.ind: _Segment | None = None
        self.ind_next_ns: float | None = None
        self.acc_segments: list[_Segment] = []
        self.acc_next_ns: float | None = None
        self.acc_until_s = -np.inf
        self.open_a: list[float] = []
        self.open_b: list[float] = []
        self.last_pulse_s: float | None = None
        self.pending: list[_PendingPassage] = []
        self.passages: list[Passage] = []
        self.staged: list = []  # passages whose acceleration is copied, impacts not yet computed
        self.next_passage_index = 0
        # their acceleration (z, y), end to end; reused batch after batch (fresh memory costs page faults)
        self.stage_z = self.stage_y = np.zeros(0, dtype=np.float32)  # allocated at the first passage
        self.stage_used = 0

    # -- time helpers -------------------------------------------------------------
    def _s(self, ns: int) -> float:
        return (ns - self.epoch_ns) / 1e9

    def _ns(self, s: float) -> int:
        return self.epoch_ns + int(round(s * 1e9))

    def _ns_array(self, s: np.ndarray) -> list[int]:
        # the epoch (~1.8e18 ns) plus a few hours of ns stays far inside int64
        return (np.rint(np.asarray(s) * 1e9).astype(np.int64) + self.epoch_ns).tolist()

    # -- feeding ------------------------------------------------------------------
    def feed(self, block) -> None:
        if self.epoch_ns is None:
            self.epoch_ns = block.first_sample_time_ns
        if block.topic == sch.INDUCTIVE_TOPIC:
            self._feed_inductive(block)
        else:
            self._feed_acceleration(block)
            if self.pending and self.acc_until_s >= self.pending[0].needed_until_s + 1.0 / self.rate:
                self._complete_pending(final=False)
            elif len(self.acc_segments[-1].arrays) > 256:
                self._trim_acceleration()

    def _feed_inductive(self, block) -> None:
        first = block.first_sample_time_ns
        if self.ind is not None and abs(first - self.ind_next_ns) > 0.5 * self.period_ns:
            self._flush_inductive(final=True)
            self._close_open_passage()
            self.ind = None
        if self.ind is None:
            self.ind = _Segment(first)
        row_max = block.row_max
        self.ind.append((block.arrays["a"], block.arrays["b"]) if row_max is None else
                        (block.arrays["a"], block.arrays["b"], row_max["a"], row_max["b"]))
        self.ind_next_ns = self.ind.start_ns + self.ind.n * self.period_ns
        if self.ind.kept >= self.flush_samples:
            self._flush_inductive(final=False)

    def _feed_acceleration(self, block) -> None:
        first = block.first_sample_time_ns
        if not self.acc_segments or abs(first - self.acc_next_ns) > 0.5 * self.period_ns:
            self.acc_segments.append(_Segment(first))
        seg = self.acc_segments[-1]
        seg.append((block.arrays["y"], block.arrays["z"]))
        self.acc_next_ns = seg.start_ns + seg.n * self.period_ns
        self.acc_until_s = self._s(seg.start_ns) + (seg.n - 1) / self.rate

    # -- inductive: pulses and passages -----------------------------------------
    def _flush_inductive(self, final: bool) -> None:
        seg = self.ind
        if seg is None or seg.kept == 0:
            return
        n = seg.kept
        # noise thresholds from the start of the stretch (MAD: pulses barely matter)
        head = min(n, 4096)
        thresholds = (self.detector.thresholds(seg.take_every(0, head, 4)),
                      self.detector.thresholds(seg.take_every(1, head, 4)))
        if final:
            cut = n
        else:
            # keep the samples from the last quiet one on: a pulse may be in progress
            quiet = None
            width = 8192
            while quiet is None:
                lo = max(0, n - width)
                q = _last_quiet(seg.take(0, lo, n), seg.take(1, lo, n), thresholds[0][0], thresholds[1][0])
                if q is not None:
                    quiet = lo + q
                elif lo == 0:
                    break
                width *= 8
            cut = n if quiet is None else quiet
        start_s = self._s(seg.start_ns) + seg.first_index[0] / self.rate
        found = []
        for channel in (0, 1):
            idx, values = seg.above(channel, thresholds[channel][0])
            if cut < n:
                inside = idx < cut
                idx, values = idx[inside], values[inside]
            found.append((idx, values))
        centre, starts, stops, channels = self.detector.runs_of_pair(found[0], found[1], thresholds)
        # a run from sample 0 may have begun before the segment; at the end of a
        # segment a run reaching the last sample may be cut short
        complete = starts > 0
        if final:
            complete &= stops < n
        self._add_pulses(start_s + centre[complete] / self.rate, channels[complete])
        processed_until_s = start_s + (cut - 1) / self.rate
        if self.last_pulse_s is not None and processed_until_s - self.last_pulse_s > self._gap_limit_s():
            self._close_open_passage()
        # keep the unsearched tail as the segment's only chunk
        first_kept = seg.first_index[0] + cut
        rest = (seg.take(0, cut, n), seg.take(1, cut, n)) if cut < n else ()
        seg.arrays = [rest] if rest else []
        seg.first_index = [first_kept] if rest else []
        seg.dropped = first_kept

    def _add_pulses(self, times_s: np.ndarray, channels: np.ndarray) -> None:
        """Add pulses (any order) to the open passage in time order (A before B at
        equal times), closing it first at a pause longer than the gap limit."""
        order = np.lexsort((channels, times_s))
        times_s, channels = times_s[order], channels[order]
        previous = np.concatenate(([np.nan if self.last_pulse_s is None else self.last_pulse_s], times_s[:-1]))
        # only a pause longer than passage_gap_s can end a passage (the limit is never shorter)
        pauses = (times_s - previous > self.passage_gap_s).nonzero()[0].tolist()
        done = 0
        for k in pauses + [len(times_s)]:
            self._extend_open(times_s[done:k], channels[done:k])
            done = k
            if k < len(times_s) and times_s[k] - self.last_pulse_s > self._gap_limit_s():
                self._close_open_passage()

    def _extend_open(self, times_s: np.ndarray, channels: np.ndarray) -> None:
        if not len(times_s):
            return
        self.open_a.extend(times_s[channels == 0].tolist())
        self.open_b.extend(times_s[channels == 1].tolist())
        self.last_pulse_s = float(times_s[-1])

    def _gap_limit_s(self) -> float:
        """Pause that ends the open passage: PASSAGE_GAP_S, or longer for a slow
        train, the time it needs for PASSAGE_GAP_M at the last wheel's speed."""
        if self.open_a and self.open_b:
            dt = abs(self.open_a[-1] - self.open_b[-1])
            if dt > 0:
                speed = self.inst.sensor_spacing_m / dt
                return min(MAX_PASSAGE_GAP_S, max(self.passage_gap_s, PASSAGE_GAP_M / speed))
        return self.passage_gap_s

    def _close_open_passage(self) -> None:
        if not self.open_a and not self.open_b:
            return
        inst = self.inst
        kin = pair_wheels(np.array(self.open_a), np.array(self.open_b), inst.inductive_a_x_m, inst.inductive_b_x_m)
        self.open_a, self.open_b, self.last_pulse_s = [], [], None
        if len(kin) == 0:
            return
        t_enter = kin.time_at_x_s(CROSSING_ZONE_M[0], inst.inductive_a_x_m)
        t_leave = kin.time_at_x_s(CROSSING_ZONE_M[1], inst.inductive_a_x_m)
        lo = min(np.minimum.reduce(t_enter), np.minimum.reduce(t_leave))
        hi = max(np.maximum.reduce(t_enter), np.maximum.reduce(t_leave))
        self.pending.append(_PendingPassage(kin, t_enter, t_leave, lo, hi))

    # -- acceleration: impacts ----------------------------------------------------
    def _complete_pending(self, final: bool) -> None:
        while self.pending and (final or self.acc_until_s >= self.pending[0].needed_until_s + 1.0 / self.rate):
            self._finish_passage(self.pending.pop(0))
        self._trim_acceleration()

    def _trim_acceleration(self) -> None:
        if self.epoch_ns is None:
            return
        keep_from = np.inf
        if self.pending:
            keep_from = min(p.needed_from_s for p in self.pending)
        candidates = [keep_from]
        if self.open_a or self.open_b:
            candidates.append(min(self.open_a[:1] + self.open_b[:1]) - self.max_lead_s)
        if self.ind is not None:
            first_kept = self.ind.first_index[0] if self.ind.first_index else self.ind.n
            candidates.append(self._s(self.ind.start_ns) + first_kept / self.rate - self.max_lead_s)
        keep_from = min(candidates) - 1.0 / self.rate
        if not np.isfinite(keep_from):
            return
        kept = []
        for seg in self.acc_segments:
            seg_start_s = self._s(seg.start_ns)
            if seg_start_s + (seg.n - 1) / self.rate < keep_from and seg is not self.acc_segments[-1]:
                continue
            while len(seg.arrays) > 1 and seg_start_s + (seg.first_index[1] - 1) / self.rate < keep_from:
                seg.arrays.pop(0)
                seg.first_index.pop(0)
                seg.dropped = seg.first_index[0]
            kept.append(seg)
        self.acc_segments = kept

    def _finish_passage(self, p: _PendingPassage) -> None:
        """Copy the acceleration the passage's wheels need into the staging buffers
        (then the blocks may be trimmed) and stage the passage; its impacts are
        computed with those of the next few (:meth:`_finish_staged`)."""
        margin = int(np.ceil(max(sum(ALIGNED_WINDOW_S), 2 * LATERAL_WINDOW_S) * self.rate)) + 2
        spans = []  # per acceleration segment holding some of the zones
        for seg in self.acc_segments:
            if not seg.arrays:
                continue
            n_kept = seg.kept
            start_s = self._s(seg.start_ns) + seg.first_index[0] / self.rate
            if start_s + (n_kept - 1) / self.rate < p.needed_from_s or start_s > p.needed_until_s:
                continue
            lo, hi, covered = zone_windows(p.t_enter_s, p.t_leave_s, start_s, self.rate, n_kept)
            if not np.logical_or.reduce(covered):
                continue
            # copy only the stretch the wheels' zones need, with room for the windows around impacts
            r0 = max(0, int(np.minimum.reduce(lo[covered])) - margin)
            r1 = min(n_kept, int(np.maximum.reduce(hi[covered])) + margin + 1)
            spans.append((seg, start_s, r0, r1, lo - r0, hi - r0, covered))
        need = sum(r1 - r0 for _, _, r0, r1, *_ in spans)
        # the zone rows of the last job may run past its end: room for the longest zone after it
        slack = int(np.ceil((CROSSING_ZONE_M[1] - CROSSING_ZONE_M[0]) / (MIN_SPEED_KMH / 3.6) * self.rate)) + 2
        if self.stage_used + need + slack > len(self.stage_z):
            self._finish_staged()
            if need + slack > len(self.stage_z):
                self.stage_z = np.zeros(max(2 * len(self.stage_z), STAGE_SAMPLES, need + slack), dtype=np.float32)
                self.stage_y = np.zeros(len(self.stage_z), dtype=np.float32)
        jobs = []
        for seg, start_s, r0, r1, lo, hi, covered in spans:
            at, size = self.stage_used, r1 - r0
            z = seg.take(1, r0, r1, out=self.stage_z[at : at + size])
            y = seg.take(0, r0, r1, out=self.stage_y[at : at + size])
            jobs.append((start_s, r0, at, z, y, lo, hi, covered))
            self.stage_used += size
        self.staged.append((p, self.next_passage_index, jobs))
        self.next_passage_index += 1
        if len(self.staged) >= STAGED_PASSAGES:
            self._finish_staged()

    def _finish_staged(self) -> None:
        """Impacts of every staged passage in one set of array calls, then the passages."""
        staged, self.staged = self.staged, []
        jobs = [job for _, _, passage_jobs in staged for job in passage_jobs]
        impacts: list = []
        if jobs:
            every = impacts_joined(self.stage_z, self.stage_y, [job[2] for job in jobs], [len(job[3]) for job in jobs],
                                   [job[5:] for job in jobs], self.rate, self.inst.accelerometer_range_g)
            if all(len(passage_jobs) == 1 for _, _, passage_jobs in staged):
                self._build_passages_together(staged, every)
                staged = []
            else:
                impacts = _split_impacts(every, [len(job[5]) for job in jobs])
        done = 0
        for p, passage_index, passage_jobs in staged:
            self._build_passage(p, passage_index, passage_jobs, impacts[done : done + len(passage_jobs)])
            done += len(passage_jobs)
        self.stage_used = 0  # nothing refers to the staged samples any more

    def _build_passages_together(self, staged: list, imp) -> None:
        """:meth:`_build_passage` of passages whose zones each lie in one acceleration
        segment (the usual case), with one set of array calls for all their wheels:
        the same element-wise operations, so the same numbers."""
        inst, rate = self.inst, self.rate
        kins = [p.kin for p, _, _ in staged]
        counts = [len(kin) for kin in kins]
        time_a = np.concatenate([kin.time_a_s for kin in kins])
        time_b = np.concatenate([kin.time_b_s for kin in kins])
        speed = np.concatenate([kin.speed_m_per_s for kin in kins])
        sign = np.array([float(kin.direction_sign) for kin in kins]).repeat(counts)
        start_s = np.array([jobs[0][0] for _, _, jobs in staged]).repeat(counts)
        r0 = np.array([jobs[0][1] for _, _, jobs in staged], dtype=np.int64).repeat(counts)
        ok = imp.valid
        impact_t = _nans(len(ok))
        impact_t[ok] = start_s[ok] + (imp.sample_index[ok] + r0[ok]) / rate
        # as WheelKinematics.x_at_time_m and time_at_x_s(0.0), term by term
        x_impact = inst.inductive_a_x_m + (sign * speed) * (impact_t - time_a)
        t_tp = time_a + (sign * (0.0 - inst.inductive_a_x_m)) / speed
        speed_kmh = speed * 3.6
        has = np.isfinite(imp.impact_g)
        n = len(ok)
        all_ns = self._ns_array(np.concatenate([np.where(has, impact_t, 0.0), t_tp, time_a, time_b]))
        impact_ns, tp_ns, a_ns, b_ns = all_ns[:n], all_ns[n : 2 * n], all_ns[2 * n : 3 * n], all_ns[3 * n :]
        impact_list, lateral_list, x_list = imp.impact_g.tolist(), imp.lateral_g.tolist(), x_impact.tolist()
        if not np.logical_and.reduce(has):  # wheels whose zone no sample covers: no impact fields
            missing = (~has).nonzero()[0].tolist()
            for values in (impact_ns, impact_list, lateral_list, x_list):
                for i in missing:
                    values[i] = None
        directions = ["facing" if kin.direction_sign > 0 else "trailing" for kin in kins]
        index_in_passage = [i for c in counts for i in range(c)]
        direction_of = [d for d, c in zip(directions, counts) for _ in range(c)]
        passage_of = [index for (_, index, _), c in zip(staged, counts) for _ in range(c)]
        clipped = imp.clipped.tolist()
        wheels = wheels_from_rows(zip(index_in_passage, impact_ns, speed_kmh.tolist(), impact_list, lateral_list, x_list,
                                      imp.contact, clipped, direction_of, passage_of, tp_ns, a_ns, b_ns))
        # axle spacings as axle_spacings_m, over all wheels; pairs across two passages dropped below
        mid = 0.5 * (time_a + time_b)
        spacings = ((mid[1:] - mid[:-1]) * (0.5 * (speed[1:] + speed[:-1]))).tolist()
        a = 0
        for (p, passage_index, jobs), kin, c, direction in zip(staged, kins, counts, directions):
            b = a + c
            times = np.concatenate([kin.time_a_s, kin.time_b_s, p.t_enter_s, p.t_leave_s])
            aligned = None
            if self.keep_aligned:
                _, r0_p, _, z, y, *_ = jobs[0]
                chosen = [i for i in range(c) if ok[a + i] and imp.contact[a + i] == "regular" and not clipped[a + i]]
                part = align(z, y, imp.sample_index[a:b][chosen], rate, wheel_ids=[(passage_index, i) for i in chosen])
                aligned = AlignedHistories.concatenate([part])
            self.passages.append(Passage(
                index=passage_index,
                start_time_ns=self._ns(np.minimum.reduce(times)),
                end_time_ns=self._ns(np.maximum.reduce(times)),
                direction=direction,
                speed_kmh=float(np.add.reduce(speed_kmh[a:b]) / c),  # np.mean without its Python layers
                wheels=tuple(wheels[a:b]),
                axle_spacings_m=tuple(spacings[a : b - 1]) if c > 1 else (),
                aligned=aligned,
            ))
            a = b

    def _build_passage(self, p: _PendingPassage, passage_index: int, jobs: list, impacts: list) -> None:
        inst = self.inst
        kin = p.kin
        n = len(kin)
        impact_g, lateral_g, impact_t = _nans(n), _nans(n), _nans(n)
        clipped = np.zeros(n, dtype=bool)
        contact: list = [None] * n
        aligned_parts = []
        for (start_s, r0, _at, z, y, _lo, _hi, _covered), imp in zip(jobs, impacts):
            ok = imp.valid.nonzero()[0]
            impact_g[ok] = imp.impact_g[ok]
            lateral_g[ok] = imp.lateral_g[ok]
            impact_t[ok] = start_s + (imp.sample_index[ok] + r0) / self.rate
            clipped[ok] = imp.clipped[ok]
            for i in ok.tolist():
                contact[i] = imp.contact[i]
            if self.keep_aligned:
                chosen = [i for i in ok.tolist() if contact[i] == "regular" and not clipped[i]]
                aligned_parts.append(align(z, y, imp.sample_index[chosen], self.rate,
                                           wheel_ids=[(passage_index, int(i)) for i in chosen]))
        direction = "facing" if kin.direction_sign > 0 else "trailing"
        x_impact = kin.x_at_time_m(impact_t, inst.inductive_a_x_m)
        t_tp = kin.time_at_x_s(0.0, inst.inductive_a_x_m)
        speed_kmh = (kin.speed_m_per_s * 3.6).tolist()
        has = np.isfinite(impact_g)
        # the four per-wheel times in ns in one conversion: impact, at the TP, at A, at B
        all_ns = self._ns_array(np.concatenate([np.where(has, impact_t, 0.0), t_tp, kin.time_a_s, kin.time_b_s]))
        impact_ns, tp_ns, a_ns, b_ns = all_ns[:n], all_ns[n : 2 * n], all_ns[2 * n : 3 * n], all_ns[3 * n :]
        impact_list, lateral_list, x_list = impact_g.tolist(), lateral_g.tolist(), x_impact.tolist()
        if not np.logical_and.reduce(has):  # wheels whose zone no sample covers: no impact fields
            missing = (~has).nonzero()[0].tolist()
            for values in (impact_ns, impact_list, lateral_list, x_list):
                for i in missing:
                    values[i] = None
        # in Wheel's field order (index, time_ns, speed_kmh, impact_g, lateral_g, x_m, contact, clipped,
        # direction, passage_index, time_at_tp_ns, sensor_a_time_ns, sensor_b_time_ns)
        wheels = wheels_from_rows(zip(range(n), impact_ns, speed_kmh, impact_list, lateral_list, x_list, contact,
                                      clipped.tolist(), [direction] * n, [passage_index] * n, tp_ns, a_ns, b_ns))
        times = np.concatenate([kin.time_a_s, kin.time_b_s, p.t_enter_s, p.t_leave_s])
        aligned = None
        if self.keep_aligned:
            aligned = AlignedHistories.concatenate(aligned_parts) if aligned_parts else align(
                np.zeros(1), np.zeros(1), np.empty(0, dtype=np.int64), self.rate)
        self.passages.append(Passage(
            index=passage_index,
            start_time_ns=self._ns(np.minimum.reduce(times)),
            end_time_ns=self._ns(np.maximum.reduce(times)),
            direction=direction,
            speed_kmh=float(np.add.reduce(kin.speed_m_per_s * 3.6) / n),  # np.mean without its Python layers
            wheels=tuple(wheels),
            axle_spacings_m=tuple(axle_spacings_m(kin).tolist()),
            aligned=aligned,
        ))

    def finish(self) -> list[Passage]:
        self._flush_inductive(final=True)
        self._close_open_passage()
        self._complete_pending(final=True)
        self._finish_staged()
        return self.passages
