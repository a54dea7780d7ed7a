"""Keeping freed chunk buffers for reuse (glibc's malloc).

Each decompressed chunk is a fresh ~1 MiB buffer. glibc's defaults hand such a
buffer back to the kernel when it is freed (unmapped, or trimmed from the top
of the heap), so the next chunk's buffer is new memory and the kernel
zero-fills and maps it page by page: ~29 000 page faults and ~30 ms of CPU for
the 150 MB lz4 benchmark file, 13 % of its whole ingest (measured with
``getrusage`` minor faults; docs/ingest.md, "Performance"). Asking glibc to
serve buffers up to a few MiB from the heap and to keep up to 16 MiB of freed
heap before returning it lets the next chunk reuse the pages of an earlier
one: no fault, the same bytes.

The setting is process-wide and stays (glibc has no getter to restore the
previous one): at most 16 MiB of freed memory is kept resident, a few chunks'
worth. Environment variables ``MALLOC_MMAP_THRESHOLD_`` / ``MALLOC_TRIM_THRESHOLD_``
set by the user win: nothing is changed then. Other C libraries: nothing is done.
"""

from __future__ import annotations

import os
import sys

#: Allocations up to this size come from the heap, whose freed memory is reused (bytes).
MMAP_THRESHOLD_BYTES = 2 << 20
#: Freed memory kept at the top of the heap before it is returned to the kernel (bytes).
TRIM_THRESHOLD_BYTES = 16 << 20

_M_TRIM_THRESHOLD = -1  # glibc malloc.h
_M_MMAP_THRESHOLD = -3
_done = False


def keep_freed_chunk_buffers() -> bool:
    """Apply the setting once per process; True when glibc accepted it."""
    global _done
    if _done:
        return False
    _done = True
    if not sys.platform.startswith("linux") or any(
            k in os.environ for k in ("MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_")):
        return False
    try:
        import ctypes

        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # pragma: no cover - not glibc
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    return bool(mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)) and bool(mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES))
