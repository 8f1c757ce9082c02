"""glibc malloc tuning of the long-running nodes (analyser, recorder), so their resident
memory stays level. Plain Python (ctypes); without glibc both calls do nothing."""

from __future__ import annotations

import ctypes
import ctypes.util
from typing import Any

# glibc malloc: blocks from MMAP_THRESHOLD bytes up are mapped and unmapped on their own;
# at most ARENA_MAX heaps. By default glibc raises the threshold each time a mapped block is
# freed, after which the window's and the classifier's arrays (about 1 MB each, allocated
# and freed twice a second) come from heaps whose freed space is not returned, and the
# resident memory keeps rising.
MALLOC_SETTINGS = ((-3, 128 * 1024), (-8, 2))   # (M_MMAP_THRESHOLD, bytes), (M_ARENA_MAX, n)


def _libc() -> Any:
    try:
        return ctypes.CDLL(ctypes.util.find_library('c') or 'libc.so.6')
    except OSError:
        return None


LIBC = _libc()


def bound_native_heap() -> bool:
    """Apply MALLOC_SETTINGS to this process (glibc only); False where it cannot."""
    try:
        return all(LIBC.mallopt(option, value) == 1 for option, value in MALLOC_SETTINGS)
    except AttributeError:
        return False


def trim_native_heap() -> None:
    """Return the heap's free pages to the system (glibc malloc_trim; about 1 ms). The
    middleware's message buffers (8 to 24 kB, below the mmap threshold) come and go in the
    heap, and its free space between live blocks is otherwise kept resident."""
    trim = getattr(LIBC, 'malloc_trim', None)
    if trim is not None:
        trim(0)
