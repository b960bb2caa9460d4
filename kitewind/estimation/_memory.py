"""Give freed memory back to the operating system (glibc's ``malloc_trim``, Arrow's pool).

Reading a long log makes many small and mid-sized allocations (the MCAP messages, the
per-stream lists) that glibc's allocator keeps in its heap after they are freed: a 10-hour,
100 Hz log left 0.36 GB resident after the log was deleted, which ``malloc_trim(0)``
returned (docs/performance.md). Elsewhere (macOS, Windows, musl) that part does nothing.

pandas keeps its string columns in Arrow, whose default pool (mimalloc or jemalloc) keeps
what it freed too: 160 MiB on the same day once the log was read and let go of. When
pyarrow is loaded, its pool is asked to give that back as well.

:func:`scratch_array` keeps an array in a file instead (a long log's result states), whose
pages :func:`release_mapped` drops from memory once written or read.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import errno
import functools
import mmap
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["paged_rows", "release_freed_memory", "release_mapped", "scratch_array"]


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
    """Return the allocators' free pages to the system; True if glibc's could be asked."""
    pyarrow = sys.modules.get("pyarrow")  # never imported for this
    if pyarrow is not None:
        try:
            pyarrow.default_memory_pool().release_unused()
        except (AttributeError, NotImplementedError):  # an old pyarrow, a pool without it
            pass
    trim = _malloc_trim()
    if trim is None:
        return False
    trim(0)
    return True


#: What ``posix_fallocate`` says on a system or file system that cannot reserve space (the
#: file is then only sized, as a sparse file).
_NO_FALLOCATE = frozenset({errno.EOPNOTSUPP, errno.EINVAL, errno.ENOSYS})


def scratch_array(shape: tuple[int, ...], dtype: Any, folder: str | Path) -> np.ndarray:
    """A NaN-filled array kept in a file of ``folder`` instead of in memory.

    The file is a :func:`tempfile.TemporaryFile`: on POSIX systems unlinked at once, so
    nothing is left behind even if the process dies (on Windows it is deleted when closed).
    It is mapped shared, so what is written goes to the file and its pages can leave this
    process's memory (:func:`release_mapped`) and come back from the file when read. The
    array lives as long as any view of it. Its disk space is reserved first where the
    system can (``posix_fallocate``), so a full disk is an ``OSError`` here, not a crash
    when a page is first written. On a memory-backed folder (tmpfs) nothing is saved.

    Raises
    ------
    OSError
        If the folder cannot hold the file.
    """
    dtype = np.dtype(dtype)
    size = max(int(np.prod(shape)) * dtype.itemsize, 1)
    with tempfile.TemporaryFile(dir=folder, prefix="kitewind-states-") as f:
        try:
            os.posix_fallocate(f.fileno(), 0, size)
        except (AttributeError, OSError) as exc:  # not POSIX, or a file system without it
            if isinstance(exc, OSError) and exc.errno not in _NO_FALLOCATE:
                raise
            f.truncate(size)
        mapping = mmap.mmap(f.fileno(), size)  # keeps its own descriptor
    arr = np.frombuffer(mapping, dtype=dtype, count=int(np.prod(shape))).reshape(shape)
    flat = arr.reshape(-1)
    block = max(1, (64 << 20) // dtype.itemsize)
    for a in range(0, flat.size, block):
        flat[a:a + block] = np.nan
        release_mapped(arr)
    return arr


def _mapping(arr: Any) -> mmap.mmap | None:
    base = arr
    while base is not None:
        if isinstance(base, mmap.mmap):
            return base
        base = getattr(base, "base", getattr(base, "obj", None))
    return None


def release_mapped(*arrays: Any) -> None:
    """Drop the pages of file-backed arrays (:func:`scratch_array`) from this process's
    memory; their contents stay in the file. Does nothing to other arrays."""
    for arr in arrays:
        mapping = _mapping(arr) if arr is not None else None
        if mapping is not None and hasattr(mmap, "MADV_DONTNEED"):
            try:
                mapping.madvise(mmap.MADV_DONTNEED)
            except OSError:  # only memory, never the data: go on without it
                pass


class _PagedRows:
    """Row blocks of a file-backed array, copied out; the pages read leave memory after
    each block (for readers that go through a long array block by block)."""

    def __init__(self, arr: np.ndarray) -> None:
        self._arr = arr
        self.shape = arr.shape
        self.dtype = arr.dtype

    def __len__(self) -> int:
        return self.shape[0]

    def __getitem__(self, key: Any) -> np.ndarray:
        out = np.array(self._arr[key])
        release_mapped(self._arr)
        return out


def paged_rows(*arrays: np.ndarray) -> tuple[Any, ...]:
    """Each array as it is, or, if it is file-backed (:func:`scratch_array`), as a reader of
    row blocks whose pages leave memory after each read."""
    return tuple(_PagedRows(a) if _mapping(a) is not None else a for a in arrays)
