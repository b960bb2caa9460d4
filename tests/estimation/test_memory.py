"""``release_freed_memory``: the heap that freed arrays leave behind goes back to the system."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

from kitewind.estimation._memory import _malloc_trim, release_freed_memory


def _rss() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not sys.platform.startswith("linux") or _malloc_trim() is None,
                    reason="glibc's malloc_trim only")
def test_freed_heap_memory_is_returned():
    # many mid-sized arrays (16 kB: below glibc's mmap threshold, so on its heap), then one
    # small allocation above them, so that free() alone cannot shrink the heap from its top:
    # the pattern reading a long log leaves (docs/performance.md)
    base = _rss()
    arrays = [np.ones(2000) for _ in range(20_000)]  # 0.32 GB
    pin = np.ones(10)
    grown = _rss() - base
    del arrays
    kept = _rss() - base  # measured 0.32 GB of 0.32 GB still resident after free()
    assert release_freed_memory() is True
    left = _rss() - base
    assert grown > 0.1 * 2**30  # the heap may have had free room already
    assert left < 0.2 * grown, (grown, kept, left)
    assert pin.sum() == 10.0


def test_elsewhere_it_does_nothing(monkeypatch):
    import kitewind.estimation._memory as memory

    monkeypatch.setattr(memory, "_malloc_trim", lambda: None)
    assert memory.release_freed_memory() is False


def test_arrows_pool_is_asked_to_give_back_what_it_keeps(monkeypatch):
    # pandas keeps string columns in Arrow, whose pool keeps what it freed (160 MiB on a
    # 10-hour day's log); the pool is asked only when pyarrow is already loaded
    import types

    calls = []
    pool = types.SimpleNamespace(release_unused=lambda: calls.append("released"))
    fake = types.SimpleNamespace(default_memory_pool=lambda: pool)
    monkeypatch.setitem(sys.modules, "pyarrow", fake)
    release_freed_memory()
    assert calls == ["released"]
    monkeypatch.delitem(sys.modules, "pyarrow")
    release_freed_memory()  # not loaded: not imported for this
    assert calls == ["released"] and "pyarrow" not in sys.modules


def test_the_real_arrow_pool_has_the_call_and_works_after_it():
    # the fake above stands in for this pyarrow: its pool must really offer the call
    # (else the release would silently do nothing)
    pa = pytest.importorskip("pyarrow")
    import pyarrow.compute as pc

    assert callable(getattr(pa.default_memory_pool(), "release_unused", None))
    big = pc.add(pa.array(np.ones(1_000_000)), 1.0)  # a buffer from the pool
    del big
    release_freed_memory()
    again = pc.add(pa.array(np.ones(10)), 1.0)
    assert again[0].as_py() == 2.0


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc/self/statm")
def test_a_scratch_array_lives_in_its_file_and_leaves_memory(tmp_path):
    from kitewind.estimation._memory import paged_rows, release_mapped, scratch_array

    base = _rss()
    a = scratch_array((2_000_000, 16), np.float32, tmp_path)  # 122 MiB
    assert list(tmp_path.iterdir()) == []  # unlinked as it is made
    assert _rss() - base < 30 * 2**20  # filled block by block, each block let go of
    assert np.isnan(a[::997]).all() and np.isnan(a[-1]).all()
    a[:] = 2.0
    written = _rss() - base
    release_mapped(a[5:10])  # a view's release reaches the whole file
    assert written > 100 * 2**20 and _rss() - base < 30 * 2**20, written
    assert float(a[123_456, 7]) == 2.0  # back from the file
    # a block reader copies each block out and lets the pages go
    (rows,) = paged_rows(a)
    assert len(rows) == 2_000_000 and rows.shape == a.shape
    total = sum(float(rows[k:k + 65536, 3].sum(dtype=np.float64))
                for k in range(0, len(rows), 65536))
    assert total == 4_000_000.0 and _rss() - base < 30 * 2**20
    plain = np.ones(3)
    assert paged_rows(plain)[0] is plain
    release_mapped(plain, None)  # nothing to do


@pytest.mark.skipif(not hasattr(os, "posix_fallocate"), reason="posix_fallocate")
def test_a_scratch_file_that_does_not_fit_is_an_error_not_a_crash(tmp_path, monkeypatch):
    # the space is reserved before the file is mapped: on a full disk a page written through
    # the mapping would kill the process (SIGBUS) instead
    import errno

    from kitewind.estimation import _memory

    def full(fd, offset, length):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(_memory.os, "posix_fallocate", full)
    with pytest.raises(OSError, match="No space"):
        _memory.scratch_array((1000, 4), np.float32, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_a_file_system_that_cannot_reserve_space_gets_a_sized_file(tmp_path, monkeypatch):
    import errno

    from kitewind.estimation import _memory

    def unsupported(fd, offset, length):
        raise OSError(errno.EOPNOTSUPP, "Operation not supported")

    monkeypatch.setattr(_memory.os, "posix_fallocate", unsupported, raising=False)
    a = _memory.scratch_array((1000, 4), np.float32, tmp_path)
    assert a.shape == (1000, 4) and np.isnan(a).all()
    a[:] = 3.0
    assert float(a.sum()) == 12000.0
