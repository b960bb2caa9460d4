"""The first run after an install compiles the kernels; kitewind says so instead of going
silent (``kernels_cached``)."""

from __future__ import annotations

import shutil

from kitewind.estimation import _compile


def test_kernels_cached_is_false_without_a_cache(tmp_path, monkeypatch):
    fresh = tmp_path / "_kernels.py"
    shutil.copy(_compile._kernels.__file__, fresh)
    cache = tmp_path / "__pycache__"
    monkeypatch.setattr(_compile._kernels, "__file__", str(fresh))
    monkeypatch.setattr(_compile, "_cache_folder", lambda: str(cache))
    assert _compile.kernels_cached() is False
    # an index older than the source does not count: numba would recompile
    cache.mkdir()
    for kernel in ("filter_chunk", "smooth_segment"):
        index = cache / f"_kernels.{kernel}-1.py311.nbi"
        index.write_bytes(b"")
    import os

    os.utime(fresh, (os.path.getmtime(index) + 10,) * 2)
    assert _compile.kernels_cached() is False
    os.utime(fresh, (os.path.getmtime(index) - 10,) * 2)
    assert _compile.kernels_cached() is True


def _index(path, version, stamp):
    import pickle

    with open(path, "wb") as handle:
        pickle.dump(version, handle)
        handle.write(pickle.dumps((stamp, {})))


def test_an_index_counts_when_numba_would_use_it(tmp_path, monkeypatch):
    # numba stamps the source's content: a source touched but not changed keeps its cache,
    # and the check must not then say "compiling" (it compared modification times)
    import os

    stamp = _compile._source_stamp()
    assert stamp is not None
    good, old, other = tmp_path / "good.nbi", tmp_path / "old.nbi", tmp_path / "other.nbi"
    _index(good, _compile.nb.__version__, stamp)
    _index(old, "0.1.0", stamp)
    _index(other, _compile.nb.__version__, b"another source")
    assert _compile._index_fresh(str(good), stamp) is True
    assert _compile._index_fresh(str(old), stamp) is False
    assert _compile._index_fresh(str(other), stamp) is False
    (tmp_path / "junk.nbi").write_bytes(b"not a pickle")
    assert _compile._index_fresh(str(tmp_path / "junk.nbi"), stamp) is None

    cache = tmp_path / "cache"
    cache.mkdir()
    for kernel in ("filter_chunk", "smooth_segment"):
        _index(cache / f"_kernels.{kernel}-1.py311.nbi", _compile.nb.__version__, stamp)
    monkeypatch.setattr(_compile, "_cache_folder", lambda: str(cache))
    real_getmtime = os.path.getmtime
    newer = real_getmtime(cache / "_kernels.filter_chunk-1.py311.nbi") + 100

    def getmtime(path):
        return newer if path == _compile._kernels.__file__ else real_getmtime(path)

    monkeypatch.setattr(os.path, "getmtime", getmtime)
    assert _compile.kernels_cached() is True  # the source looks newer, but is the same


def test_kernels_cached_looks_where_numba_caches(tmp_path):
    # with NUMBA_CACHE_DIR set numba caches only there, so kernels compiled next to the
    # module do not count (the check once looked there too, and stayed silent)
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    code = ("from kitewind.estimation import _compile; "
            "print(_compile._cache_folder()); print(_compile.kernels_cached())")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout.split()
    assert out[0].startswith(str(tmp_path / "cache"))
    assert out[1] == "False"


def test_estimate_cli_says_it_compiles_on_a_first_run(monkeypatch, tmp_path):
    from typer.testing import CliRunner

    from kitewind.cli.main import app
    from kitewind.data_formats.example import example_log_path

    monkeypatch.setattr(_compile, "kernels_cached", lambda: False)
    started = []
    monkeypatch.setattr(_compile, "compile_in_background", lambda **kw: started.append(kw))
    out = tmp_path / "est.parquet"
    result = CliRunner().invoke(app, ["estimate", str(example_log_path()), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "compiling kernels, first run only" in result.stderr
    assert started == [{}]  # and hands the kernels to a second process


def test_kernel_types_are_the_ones_the_estimator_compiles():
    # the background process compiles KERNEL_TYPES; if the estimator passed other types,
    # it would compile them again itself and the first run would gain nothing
    import warnings

    from kitewind.data_formats import read_log
    from kitewind.data_formats.example import example_log_path
    from kitewind.estimation import estimate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        estimate(read_log(example_log_path()), setup="ground")
    for name, arg_types in _compile.KERNEL_TYPES.items():
        assert (name, arg_types) in _compile._DISPATCHERS, name


def test_compile_in_background_fills_the_disk_cache(tmp_path):
    # the second process writes both kernels to numba's cache, where a new process finds them
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    check = "from kitewind.estimation import _compile; print(_compile.kernels_cached())"

    def cached() -> str:
        return subprocess.run([sys.executable, "-c", check], env=env, capture_output=True,
                              text=True, check=True).stdout.strip()

    assert cached() == "False"
    code = ("from kitewind.estimation import _compile; "
            "print(_compile.compile_in_background()); _compile.wait_for_background()")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True, timeout=600).stdout.strip()
    assert out == "True"
    assert cached() == "True"


def test_wait_for_background_waits_and_forgets(monkeypatch):
    class Proc:
        waited = 0
        killed = False

        def poll(self):
            return None if not self.waited else 0

        def wait(self, timeout=None):
            self.waited += 1
            if timeout is not None and timeout < 1:
                import subprocess

                raise subprocess.TimeoutExpired("compile", timeout)

        def kill(self):
            self.killed = True

    proc = Proc()
    monkeypatch.setattr(_compile, "_BACKGROUND", [proc])
    assert _compile.background_running()
    _compile.wait_for_background()
    assert proc.waited == 1 and not _compile._BACKGROUND and not _compile.background_running()
    # one that hangs is stopped after the timeout
    hung = Proc()
    monkeypatch.setattr(_compile, "_BACKGROUND", [hung])
    _compile.wait_for_background(timeout=0.1)
    assert hung.killed and not _compile._BACKGROUND
    # with a cache in place nothing is started
    monkeypatch.setattr(_compile, "kernels_cached", lambda: True)
    assert _compile.compile_in_background() is False and not _compile._BACKGROUND


def test_only_the_background_kernels_wait_for_it(monkeypatch):
    # a kernel of other types (the float32 storage of long logs) compiles without waiting
    # for a background process that does not compile it
    import numpy as np

    waits, built = [], []
    monkeypatch.setattr(_compile, "wait_for_background", lambda: waits.append(1))
    monkeypatch.setattr(_compile, "_compile_kernel", lambda name, t: built.append(t) or name)
    monkeypatch.setattr(_compile, "_DISPATCHERS", {})
    a1, a2, a3 = np.zeros(1), np.zeros((1, 1)), np.zeros((1, 1, 1))
    args = [0, 0, 0, a2, 0.0, 0.0, 0.0, a2, a3, a3, a2, a1, a2, a2, a2, np.zeros(1, np.int64)]
    assert _compile._get("smooth_segment", (), tuple(args)) == "smooth_segment"
    assert waits == [1] and built == [_compile.KERNEL_TYPES["smooth_segment"]]
    args[12] = args[13] = np.zeros((1, 1), np.float32)  # the smoothed outputs in float32
    _compile._get("smooth_segment", (), tuple(args))
    assert waits == [1] and len(built) == 2
