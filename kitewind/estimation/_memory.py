"""Give freed memory back to the operating system (glibc's ``malloc_trim``).

Reading a long log makes many small and mid-sized allocations (the MCAP messages, the
per-stream lists) that glibc's allocator keeps in its heap after they are freed: a 10-hour,
100 Hz log left 0.36 GB resident after the log was deleted, which ``malloc_trim(0)``
returned (docs/performance.md). Elsewhere (macOS, Windows, musl) this does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import sys

__all__ = ["release_freed_memory"]


@functools.cache
def _malloc_trim():  # noqa: ANN202 - a ctypes function or None
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        trim = libc.malloc_trim
    except (OSError, AttributeError):  # not glibc
        return None
    trim.argtypes = [ctypes.c_size_t]
    trim.restype = ctypes.c_int
    return trim


def release_freed_memory() -> bool:
    """Return the allocator's free heap pages to the system; True if it could try."""
    trim = _malloc_trim()
    if trim is None:
        return False
    trim(0)
    return True
