"""The byte layout of canonically encoded blocks, for checking runs of messages with numpy.

A block encoded as protobuf writes its fields in order: tag 1 and the time
varint, tag 2 and the rate double, then each packed float field with its
length. Messages laid out alike (the same varint and packed lengths) differ
only in the time varint's value, the rate and the samples, so for a run of
them one gather of the bytes that carry structure, time and rate checks the
structure and reads times and rates of every message at once
(:meth:`Layout.header`), and the samples are strided views into the chunk.
"""

from __future__ import annotations

import numpy as np


class Layout:
    """Byte layout of a canonically encoded block: tag 1 + varint time, tag 2 +
    double, then each packed float field with the same sample count ``n``.

    Messages with this layout differ only in the time varint's value, the rate
    and the samples, so a run of them is checked and decoded with numpy.
    """

    __slots__ = ("n", "fixed_cols", "fixed_values", "time_cols", "rate_cols", "field_offsets", "field_gap", "header_cols",
                 "time_shifts", "check_mask", "check_value")

    @staticmethod
    def of(data, start: int, length: int, n_fields: int) -> "Layout | None":
        """The layout of the message body ``data[start : start + length]`` (bytes) with
        ``n_fields`` packed float fields; None when it is not encoded canonically."""
        buf = memoryview(data)[start : start + length]
        if length < 12 or buf[0] != 0x08:
            return None
        pos = 1
        while pos < min(length, 11) and buf[pos] & 0x80:
            pos += 1
        time_len = pos  # bytes 1 .. time_len are the varint
        if pos >= length or buf[pos] & 0x80:
            return None
        pos += 1
        if pos + 9 > length or buf[pos] != 0x11:
            return None
        rate_at = pos + 1
        pos += 9
        fixed = [0, rate_at - 1]
        field_offsets = []
        n = None
        for k in range(n_fields):
            if pos >= length or buf[pos] != ((3 + k) << 3 | 2):
                return None
            fixed.append(pos)
            pos += 1
            size, shift, size_start = 0, 0, pos
            while pos < length:
                byte = buf[pos]
                size |= (byte & 0x7F) << shift
                pos += 1
                if byte < 0x80:
                    break
                shift += 7
            fixed.extend(range(size_start, pos))
            if size % 4 or size == 0 or pos + size > length or (n is not None and size // 4 != n):
                return None
            n = size // 4
            field_offsets.append(pos)
            pos += size
        if pos != length:
            return None
        layout = Layout()
        layout.n = n
        layout.fixed_cols = np.array(fixed, dtype=np.int64)
        layout.fixed_values = np.frombuffer(bytes(buf), dtype=np.uint8)[layout.fixed_cols]
        layout.time_cols = np.arange(1, time_len + 1, dtype=np.int64)
        layout.rate_cols = np.arange(rate_at, rate_at + 8, dtype=np.int64)
        layout.field_offsets = field_offsets
        gaps = {b - a for a, b in zip(field_offsets[:-1], field_offsets[1:])}
        layout.field_gap = gaps.pop() if len(gaps) == 1 else None  # fields evenly spaced: one 3-D view
        layout.header_cols = None
        return layout

    def header(self, u8: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        """The bytes that carry structure, time and rate of each message (rows), in
        one gather: the fixed bytes, then the time varint, then the rate double."""
        if self.header_cols is None:
            self.header_cols = np.concatenate([self.fixed_cols, self.time_cols, self.rate_cols])
            self.time_shifts = np.arange(len(self.time_cols), dtype=np.uint64) * np.uint64(7)
            # structure check as one masked comparison: the fixed bytes whole, and of
            # the time varint only the continuation bits (set, except on its last byte)
            t = len(self.time_cols)
            self.check_mask = np.concatenate([np.full(len(self.fixed_cols), 0xFF, np.uint8), np.full(t, 0x80, np.uint8)])
            self.check_value = np.concatenate([self.fixed_values.astype(np.uint8),
                                               np.array([0x80] * (t - 1) + [0], dtype=np.uint8)])
        return u8[offsets[:, None] + self.header_cols]

    def matches(self, head: np.ndarray) -> np.ndarray:
        """Rows of :meth:`header` laid out like this layout."""
        width = len(self.check_mask)
        return np.logical_and.reduce((head[:, :width] & self.check_mask) == self.check_value, axis=1)

    def times(self, head: np.ndarray) -> np.ndarray:
        f, t = len(self.fixed_cols), len(self.time_cols)
        time_bytes = head[:, f : f + t].astype(np.uint64) & np.uint64(0x7F)
        return np.bitwise_or.reduce(time_bytes << self.time_shifts, axis=1)

    def rates(self, head: np.ndarray) -> np.ndarray:
        f, t = len(self.fixed_cols), len(self.time_cols)
        return np.ascontiguousarray(head[:, f + t :]).view("<f8").ravel()

