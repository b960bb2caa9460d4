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
    out = tmp_path / "est.parquet"
    result = CliRunner().invoke(app, ["estimate", str(example_log_path()), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "compiling kernels, first run only" in result.stderr
