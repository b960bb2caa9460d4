"""Lazy, disk-cached compilation of the filter kernels for first-class model functions.

On the first run after an install the kernels compile (15-30 s). The command line can hand
that to a second process (:func:`compile_in_background`) while it reads the log and the model
compiles here: the kernels are typed on the model contract, not on the model, so the two
compile independently, and :func:`_get` waits for the other process before it looks for one
of that process's kernels in the disk cache.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba as nb
from numba import types
from numba.core.registry import CPUDispatcher

from . import _kernels

# Model-function contract, as numba first-class function types. Typing the kernels with these
# (rather than with the concrete model dispatcher) lets numba cache them on disk once for all
# models; the model itself is compiled for exactly this signature when it is first passed in.
_vec = types.float64[::1]
FX_SIGNATURE = _vec(_vec, _vec, _vec, types.float64)
HX_SIGNATURE = _vec(_vec, _vec, _vec)
FX_TYPE = types.FunctionType(FX_SIGNATURE)
HX_TYPE = types.FunctionType(HX_SIGNATURE)
# Optional allocation-free variants: fx_into(x, u, p, dt, out) -> out, hx_into(x, u, p, out) -> out
FX_INTO_SIGNATURE = _vec(_vec, _vec, _vec, types.float64, _vec)
HX_INTO_SIGNATURE = _vec(_vec, _vec, _vec, _vec)
FX_INTO_TYPE = types.FunctionType(FX_INTO_SIGNATURE)
HX_INTO_TYPE = types.FunctionType(HX_INTO_SIGNATURE)


@nb.njit(cache=True)
def _no_fx_into(x, u, p, dt, out):  # pragma: no cover - placeholder, never called
    return out


@nb.njit(cache=True)
def _no_hx_into(x, u, p, out):  # pragma: no cover - placeholder, never called
    return out


_DISPATCHERS: dict[tuple[str, tuple[Any, ...]], Any] = {}
_BACKGROUND: list[Any] = []  # the process compiling the kernels, while it runs

_f64 = types.float64
_i64 = types.int64
_a1, _a2, _a3 = types.float64[::1], types.float64[:, ::1], types.float64[:, :, ::1]
_i1 = types.int64[::1]
#: The argument types the estimator passes the kernels on logs up to ``low_memory_steps``
#: (float64 storage); a test checks them against a real run. Longer logs store in float32
#: and compile their own variants.
KERNEL_TYPES: dict[str, tuple[Any, ...]] = {
    "filter_chunk": (
        FX_TYPE, HX_TYPE, FX_INTO_TYPE, HX_INTO_TYPE, types.boolean,
        _a1, _a2, _a2, _a2, _i1, _a2, _a1, _a1, _f64,  # x S u z zcols Qs Rs p dt
        types.boolean[::1], _i1, _i1, _i1, _f64, _f64, _f64, _f64,  # angle .. gate
        _a1, _a1, _i64, _i64, _i64, _i64, _i64,  # xmin xmax fx_off k0 k1 n_total out_off
        _a2, _a2, _a1, types.int32[::1], _i1, _i1, _i1,  # out_x .. stats
        _i64, _a2, _a3, _a2, _a3, _a3, _a2),  # ck_every ck_x ck_S seg_xf seg_Sf seg_Xp seg_xpr
    "smooth_segment": (
        _i64, _i64, _i64, _a2, _f64, _f64, _f64, _a2, _a3, _a3, _a2, _a1, _a2, _a2, _a2, _i1),
}


def check_model_function(func: Callable[..., Any], name: str) -> None:
    """Raise ``TypeError`` unless ``func`` is a numba ``@njit`` function."""
    if not isinstance(func, CPUDispatcher):
        raise TypeError(
            f"{name} must be a numba @njit function (got {type(func).__name__}); the filter "
            "loop is compiled and calls the model without Python")


def _compile_kernel(name: str, arg_types: tuple[Any, ...]) -> Any:
    func = getattr(_kernels, name)
    return nb.njit(types.void(*arg_types), cache=True, fastmath=_kernels.FASTMATH)(func)


def _get(name: str, first: tuple[Any, ...], args: tuple[Any, ...]) -> Any:
    arg_types = first + tuple(nb.typeof(a) for a in args)
    key = (name, arg_types)
    disp = _DISPATCHERS.get(key)
    if disp is None:
        if KERNEL_TYPES.get(name) == arg_types:
            wait_for_background()  # it may be writing this kernel to the disk cache
        disp = _compile_kernel(name, arg_types)
        _DISPATCHERS[key] = disp
    return disp


def call_filter_chunk(fx: Any, hx: Any, fx_into: Any, hx_into: Any, *args: Any) -> None:
    """Run :func:`kitewind.estimation._kernels.filter_chunk` compiled for these types.

    ``fx_into``/``hx_into`` may be None (then the allocating ``fx``/``hx`` are called).
    """
    use_into = fx_into is not None
    if (hx_into is None) != (fx_into is None):
        raise TypeError("give both fx_into and hx_into, or neither")
    fxi = fx_into if use_into else _no_fx_into
    hxi = hx_into if use_into else _no_hx_into
    _get("filter_chunk", (FX_TYPE, HX_TYPE, FX_INTO_TYPE, HX_INTO_TYPE, types.boolean),
         args)(fx, hx, fxi, hxi, use_into, *args)


def call_smooth_segment(*args: Any) -> None:
    """Run :func:`kitewind.estimation._kernels.smooth_segment` compiled for these types."""
    _get("smooth_segment", (), args)(*args)


def _cache_folder() -> str:
    """The folder numba caches the kernels module in (its own locator's choice)."""
    import os

    try:
        return str(_kernels.tria_split._cache._cache_path)
    except AttributeError:  # pragma: no cover - a numba without this private attribute
        if nb.config.CACHE_DIR:
            return str(nb.config.CACHE_DIR)
        return os.path.join(os.path.dirname(_kernels.__file__), "__pycache__")


def _source_stamp() -> Any:
    """numba's freshness stamp of the kernels' source (a content hash in numba >= 0.59)."""
    try:
        return _kernels.tria_split._cache._impl.locator.get_source_stamp()
    except AttributeError:  # pragma: no cover - a numba without these private attributes
        return None


def _index_fresh(index: str, stamp: Any) -> bool | None:
    """Whether a numba cache index was written for this numba and this source stamp.

    ``None`` when the file is not an index numba 0.5x-0.6x would read (then the caller
    falls back to comparing modification times).
    """
    import pickle

    try:
        with open(index, "rb") as handle:
            version = pickle.load(handle)
            saved, _overloads = pickle.loads(handle.read())
    except Exception:  # noqa: BLE001 - any unreadable index: say "unknown"
        return None
    return version == nb.__version__ and saved == stamp


def kernels_cached() -> bool:
    """Whether numba's disk cache already holds the filter kernels.

    ``False`` on the first run after an install or an update (the kernels then compile, for
    15-30 s); the CLI says so instead of going silent. The check looks for the filter and
    smoother kernels' cache index in the folder numba itself caches this module in (next to
    the module, under ``NUMBA_CACHE_DIR`` when that is set, or in the user's cache folder
    when the package folder is read-only), and asks whether numba would use it: written by
    this numba for the source as it is now (numba stamps the source's content, so a file
    touched but not changed keeps its cache). An index it cannot read counts when it is
    newer than the source.
    """
    import glob
    import os

    folder = _cache_folder()
    stamp = _source_stamp()
    mtime = os.path.getmtime(_kernels.__file__)
    for kernel in ("filter_chunk", "smooth_segment"):
        indexes = glob.glob(os.path.join(folder, "**", f"_kernels.{kernel}-*.nbi"),
                            recursive=True)
        fresh = False
        for index in indexes:
            known = _index_fresh(index, stamp) if stamp is not None else None
            if known or (known is None and os.path.getmtime(index) >= mtime):
                fresh = True
                break
        if not fresh:
            return False
    return True


def compile_in_background(*, model: bool = False, setup: str = "ground") -> bool:
    """Compile the kernels into numba's disk cache in a second process, when they are not there.

    Returns whether a process was started. The filter and smoother kernels compile there
    (for :data:`KERNEL_TYPES`) while this process goes on (reading the log, compiling the
    model on its first use); the first call here of a kernel of those types waits for it
    and then loads the kernel from the cache (other types, such as the float32 storage of
    long logs, compile here without waiting). With ``model=True`` the process also runs a
    short estimate of the embedded example log in ``setup`` (``airborne`` for ``gps``: the
    log has no GPS), which compiles the model functions and everything else the estimator
    calls (for a caller that is busy with other work meanwhile: the demo simulates). A
    process that fails costs nothing but its time: this one then compiles what it needs
    itself.
    """
    import subprocess
    import sys

    if _BACKGROUND or kernels_cached():
        return False
    code = ("from kitewind.estimation._compile import _compile_main; "
            f"_compile_main(model={bool(model)}, setup={setup!r})")
    try:
        proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except OSError:
        return False
    _BACKGROUND.append(proc)
    import atexit

    atexit.register(_stop_background)
    return True


def _stop_background() -> None:
    """At exit: stop a background compile this process no longer waits for."""
    while _BACKGROUND:
        proc = _BACKGROUND.pop()
        if proc.poll() is None:
            proc.terminate()


def background_running() -> bool:
    """Whether the process of :func:`compile_in_background` is still compiling."""
    return any(proc.poll() is None for proc in _BACKGROUND)


def wait_for_background(timeout: float = 600.0) -> None:
    """Wait for the process of :func:`compile_in_background`, if one runs.

    A process still running after ``timeout`` seconds is stopped (this process then
    compiles what it needs itself). [s]
    """
    import subprocess

    while _BACKGROUND:
        proc = _BACKGROUND.pop()
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
        except KeyboardInterrupt:
            proc.kill()
            raise


def _compile_main(*, model: bool = False, setup: str = "ground") -> None:
    """Entry point of the background process (see :func:`compile_in_background`)."""
    import warnings

    for name, arg_types in KERNEL_TYPES.items():
        _compile_kernel(name, arg_types)
    if model:
        from ..data_formats import read_log
        from ..data_formats.example import example_log_path
        from .estimator import estimate

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            # the example log has no GPS; every setup compiles the same model functions
            estimate(read_log(example_log_path()),
                     setup="airborne" if setup == "gps" else setup)
