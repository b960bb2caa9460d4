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
