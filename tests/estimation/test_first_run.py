"""The first run after an install compiles the kernels; kitewind says so instead of going
silent (``kernels_cached``)."""

from __future__ import annotations

import shutil

from kitewind.estimation import _compile


def test_kernels_cached_is_false_without_a_cache(tmp_path, monkeypatch):
    fresh = tmp_path / "_kernels.py"
    shutil.copy(_compile._kernels.__file__, fresh)
    monkeypatch.setattr(_compile._kernels, "__file__", str(fresh))
    monkeypatch.setattr(_compile.nb.config, "CACHE_DIR", "")
    assert _compile.kernels_cached() is False
    # an index older than the source does not count: numba would recompile
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    for kernel in ("filter_chunk", "smooth_segment"):
        index = cache / f"_kernels.{kernel}-1.py311.nbi"
        index.write_bytes(b"")
    import os

    os.utime(fresh, (os.path.getmtime(index) + 10,) * 2)
    assert _compile.kernels_cached() is False
    os.utime(fresh, (os.path.getmtime(index) - 10,) * 2)
    assert _compile.kernels_cached() is True


def test_estimate_cli_says_it_compiles_on_a_first_run(monkeypatch, tmp_path):
    from typer.testing import CliRunner

    from kitewind.cli.main import app
    from kitewind.data_formats.example import example_log_path

    monkeypatch.setattr(_compile, "kernels_cached", lambda: False)
    out = tmp_path / "est.parquet"
    result = CliRunner().invoke(app, ["estimate", str(example_log_path()), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "compiling kernels, first run only" in result.stderr
