"""The filter problem: everything the square-root UKF needs, assembled from a log and the spec.

:func:`build_problem` turns a :class:`~kitewind.data_formats.timeline.Timeline` (the flying
part), a sensor-setup selection, a :class:`~kitewind.data_formats.systems.System` and a
:class:`~kitewind.estimation.tuning.Tuning` into one immutable :class:`FilterProblem`
(inputs ``u``, measurements ``z``, parameters ``p``, noise ``Qs``/``Rs``, angle mask, state
bounds and layout), the way dynamax passes ``params`` and ``hyperparams``. The start-up
(:mod:`kitewind.estimation.startup`) then supplies ``x0, S0``.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import model as kite_model
from ..data_formats.systems import System
from ..data_formats.timeline import Timeline
from ..exceptions import EstimationError
from ..model import spec
from ._memory import release_freed_memory
from .converged import moving_sum
from .flying import fill_gaps
from .setups import SOURCE_VARIABLE
from .tuning import Tuning

__all__ = ["FilterProblem", "INPUT_STREAMS", "MODEL_FUNCTIONS", "build_inputs",
           "build_measurement_columns", "build_measurements", "build_problem",
           "problem_streams"]

#: The timeline streams :func:`build_inputs` reads (it refuses any other).
INPUT_STREAMS: tuple[str, ...] = ("steering_input", "tether_length", "kite_distance",
                                  "tether_reelout_speed", "winch_torque", "tether_force_main",
                                  "tether_force", "depower_input", "ground_wind_speed")

#: The centred moving mean [s] of the ground anemometer's speed that the one-wind model's
#: line takes its power law through (``U_ANEMOMETER``; the line integrates the wind over
#: minutes of drag, not the anemometer's gusts).
ANEMOMETER_WINDOW = 120.0

#: The model functions handed to the filter: the allocation-free variants, and ``fx`` takes
#: the inputs at the time of the state it returns (:mod:`kitewind.model`).
MODEL_FUNCTIONS: dict[str, Any] = dict(fx=kite_model.fx, hx=kite_model.hx,
                                       fx_into=kite_model.fx_into,
                                       hx_into=kite_model.hx_into, fx_next_input=True)


@dataclass(frozen=True)
class FilterProblem:
    """One run's filter inputs (the flying part, on the filter clock).

    Attributes
    ----------
    layout : spec.Layout
        State vector of the run.
    u : ndarray, shape (N, NU)
        Model inputs (``U_*`` of :mod:`kitewind.model.pointmass`).
    z : ndarray, shape (N, len(z_columns))
        Measurements of the channels ``z_columns`` (the used ones, in the spec's order);
        NaN where not available. :meth:`channel` and :meth:`full_z` give them in the
        spec's channel order.
    p : ndarray, shape (NP,)
        Model parameters (:func:`kitewind.model.pack_parameters`).
    Qs : ndarray, shape (n, n)
        Square root of the per-step process noise.
    Rs : ndarray, shape (NZ,)
        Sensor standard deviations.
    angle_mask : ndarray of bool, shape (NZ,)
        Channels whose residuals wrap.
    x_min, x_max : ndarray, shape (n,)
        Box for the mean (NaN: unbounded).
    dt : float
        Filter step. [s]
    mode : {"torque", "reel-speed"}
        Winch mode of the model.
    noise_from : ndarray of int, shape (NZ,)
        Model-std outputs added to each channel's noise (``-1``: none).
    offset_from : ndarray of int, shape (NZ,)
        Frozen corrections added to each channel at the prior mean (``-1``: none).
    noise_scale_from : ndarray of int, shape (NZ,)
        Factors on each channel's sensor noise from the model (``-1``: none).
    used : tuple of str
        Channels that are measurements (inputs excluded).
    as_inputs : tuple of str
        Channels the model takes as inputs instead (reel-speed mode).
    z_columns : ndarray of int, shape (mz,)
        The spec channel of each column of ``z``.
    """

    layout: spec.Layout
    u: np.ndarray
    z: np.ndarray
    p: np.ndarray
    Qs: np.ndarray
    Rs: np.ndarray
    angle_mask: np.ndarray
    x_min: np.ndarray
    x_max: np.ndarray
    noise_from: np.ndarray
    offset_from: np.ndarray
    noise_scale_from: np.ndarray
    dt: float
    mode: str
    used: tuple[str, ...]
    as_inputs: tuple[str, ...]
    z_columns: np.ndarray

    @property
    def n_steps(self) -> int:
        """Number of filter steps."""
        return self.z.shape[0]

    def channel(self, index: int | slice) -> np.ndarray:
        """Spec channel(s) ``index`` over all steps: a view of ``z``'s column(s) where they
        are stored side by side, else a copy with NaN where a channel is not measured."""
        cols, which = self.positions(index)
        if np.ndim(np.arange(spec.NZ)[index]) == 0:
            if cols.size:
                return self.z[:, cols[0]]
            return np.full(self.n_steps, np.nan, dtype=self.z.dtype)
        k = np.arange(spec.NZ)[index].size
        if which.size == k and k and np.array_equal(cols, np.arange(cols[0], cols[0] + k)):
            return self.z[:, cols[0]:cols[0] + k]
        out = np.full((self.n_steps, k), np.nan, dtype=self.z.dtype)
        out[:, which] = self.z[:, cols]
        return out

    def positions(self, index: int | slice) -> tuple[np.ndarray, np.ndarray]:
        """Where spec channel(s) ``index`` are stored: the columns of ``z``, and which of
        the channels asked for each one is (``0 .. k - 1``); unmeasured ones are left out.
        """
        wanted = np.atleast_1d(np.arange(spec.NZ)[index])
        which = np.flatnonzero(np.isin(wanted, self.z_columns))
        where = {int(j): i for i, j in enumerate(self.z_columns)}
        return (np.array([where[int(j)] for j in wanted[which]], dtype=np.int64),
                which.astype(np.int64))

    def full_z(self, n: int | None = None) -> np.ndarray:
        """The first ``n`` steps (all by default) of ``z`` in the spec's channel order
        (NaN where a channel is not measured), in ``z``'s dtype."""
        rows = self.z if n is None else self.z[:n]
        out = np.full((rows.shape[0], spec.NZ), np.nan, dtype=self.z.dtype)
        out[:, self.z_columns] = rows
        return out

    def filter_kwargs(self, *, alpha: float, beta: float, kappa: float) -> dict[str, Any]:
        """Keyword arguments of :func:`~kitewind.estimation.srukf.run_filter` (no x0, S0)."""
        return dict(u=self.u, z=self.z, z_columns=self.z_columns, Qs=self.Qs, Rs=self.Rs,
                    p=self.p, dt=self.dt,
                    angle_mask=self.angle_mask, alpha=alpha, beta=beta, kappa=kappa,
                    x_min=self.x_min, x_max=self.x_max, noise_from=self.noise_from,
                    offset_from=self.offset_from, noise_scale_from=self.noise_scale_from,
                    **MODEL_FUNCTIONS)

    def head(self, n: int) -> FilterProblem:
        """The first ``n`` steps (the start-up window), with the inputs in float64."""
        return _replace(self, u=np.asarray(self.u[:n], dtype=np.float64), z=self.z[:n])


def _replace(problem: FilterProblem, **changes: Any) -> FilterProblem:
    data = {k: getattr(problem, k) for k in problem.__dataclass_fields__}
    data.update(changes)
    return FilterProblem(**data)


def _smooth(values: np.ndarray, window: int) -> np.ndarray:
    if window <= 1:
        return values
    kernel = np.ones(window) / window
    pad = window // 2
    padded = np.pad(values, (pad, window - 1 - pad), mode="edge")
    return np.convolve(padded, kernel, mode="valid")


def _moving_mean(values: np.ndarray, window: int) -> np.ndarray:
    """:func:`_smooth`'s centred mean (edges padded with the end values) by
    :func:`~kitewind.estimation.converged.moving_sum`: O(n) for the long windows (minutes at
    100 Hz) where a convolution is O(n w).

    :func:`_smooth` (1-s and 0.5-s windows) stays a convolution: its prefix sums run over
    the whole series, so on a 10-hour day a tether length of 300 m (sums of 1e9) would come
    out smoothed to a few 1e-9 m, about 3e-5 m/s^2 after the two differentiations to the
    reel-out acceleration, where the convolution is exact to the local values' rounding. The
    change is small, but it would move every estimate in its last digits and ask for the
    accuracy tables to be measured again.
    """
    if window <= 1:
        return values
    pad = window // 2
    padded = np.pad(np.asarray(values, dtype=float), (pad, window - 1 - pad), mode="edge")
    return moving_sum(padded, window)[pad:pad + len(values)] / window


def build_inputs(timeline: Timeline, seg: slice, *, mode: str,
                 kcu_distance: float = 0.0, dtype: Any = np.float64,
                 anemometer_window: float = 0.0) -> np.ndarray:
    """Model inputs ``u`` (N, NU) in the layout of :mod:`kitewind.model` (``U_*``).

    Inputs are interpolated over gaps (they drive the model, they are not measurements):
    steering, tether length and reel-out speed (and its derivative), winch torque. When the
    log has the kite's GPS distance (``kite_distance``, Kitepower logs) the model's line
    length is that distance less ``kcu_distance`` [m], so that ``|x|`` is the measured
    distance: on a sagging or slack line the drum length differs from it by metres (+17.6 m
    mean, 2.1 m std on a 2025 V3 flight, Kitepower's own analysis), and pinning the kite to
    the drum length would put it on the wrong sphere.

    With ``anemometer_window > 0`` [s] the ground anemometer's speed, as a centred moving mean
    over that window, is the input ``U_ANEMOMETER`` (NaN without one, or with the window 0).

    Each column is computed in float64 and stored in ``dtype`` (float32 for a long log: half
    the memory; the filter computes in float64), one column at a time, so that no more than
    a few float64 series are alive at once.

    Raises
    ------
    EstimationError
        If the log has no tether length.
    """
    v = timeline.values
    n = seg.stop - seg.start
    dt = timeline.dt

    def get(name: str) -> np.ndarray | None:
        if name not in INPUT_STREAMS:  # problem_streams() would not keep it
            raise AssertionError(f"{name} is not in INPUT_STREAMS")
        if timeline.available(name):
            return fill_gaps(v[name][seg])
        return None

    length = get("tether_length")
    distance = get("kite_distance")
    if distance is not None:
        length = distance - kcu_distance
    del distance
    speed = get("tether_reelout_speed")
    if length is None and speed is None:
        raise EstimationError("the log has neither tether_length nor tether_reelout_speed")
    if length is None:
        # integrating the speed gives the length only up to an unknown constant, and a wrong
        # radius puts the kite on the wrong sphere: say so instead
        raise EstimationError("the log has no tether_length: the estimator needs it to place "
                              "the kite (reel-out speed alone fixes it only up to a constant)")
    u = np.empty((n, kite_model.NU), dtype=dtype)
    if speed is None:
        speed = np.gradient(_smooth(length, max(int(1.0 / dt), 1)), dt)
    u[:, kite_model.U_LENGTH] = length
    del length
    u[:, kite_model.U_REELOUT_ACCELERATION] = np.gradient(
        _smooth(speed, max(int(0.5 / dt), 1)), dt)
    u[:, kite_model.U_REELOUT_SPEED] = speed
    del speed
    steering = get("steering_input")
    u[:, kite_model.U_STEERING] = 0.0 if steering is None else steering
    del steering
    torque = get("winch_torque")
    u[:, kite_model.U_TORQUE] = 0.0 if torque is None else torque
    del torque
    u[:, kite_model.U_MODE] = (kite_model.MODE_TORQUE if mode == "torque"
                               else kite_model.MODE_REEL_SPEED)
    # tension of the line whose ground angles are measured: its own load cell on a multi-line
    # system, else the total; smoothed over a second, because the sag it sets is
    # deflection = load / tension and a raw 100 N noise on a 250 N reel-in tension would put
    # degrees of noise on the predicted angles
    angle_tension = get("tether_force_main")
    if angle_tension is None:
        angle_tension = get("tether_force")
    u[:, kite_model.U_ANGLE_TENSION] = (
        np.nan if angle_tension is None
        else _smooth(angle_tension, max(int(round(1.0 / dt)), 1)))
    del angle_tension
    u[:, kite_model.U_DEPOWER] = depower_fraction(get("depower_input"))
    u[:, kite_model.U_SAG_ELEVATION] = np.nan
    u[:, kite_model.U_SAG_AZIMUTH] = np.nan
    u[:, kite_model.U_ANGLE_STD] = np.nan
    anemometer = get("ground_wind_speed") if anemometer_window > 0.0 else None
    u[:, kite_model.U_ANEMOMETER] = (
        np.nan if anemometer is None
        else _moving_mean(anemometer, max(int(round(anemometer_window / dt)), 1)))
    del anemometer
    return u


def depower_fraction(depower: np.ndarray | None) -> np.ndarray | float:
    """The depower input mapped to 0 (powered) .. 1 (fully depowered).

    Logs differ in scale (kitewind: 0..1; Kitepower: 22..42 % of the actuator range): the
    2nd and 98th percentiles of the flying part become 0 and 1, clipped. NaN when the log
    has no depower input or it never changes (then the depower states are left out).
    """
    if depower is None or not np.isfinite(depower).any():
        return np.nan
    lo, hi = np.nanpercentile(depower, [2.0, 98.0])
    if not hi - lo > 1e-9:
        return np.nan
    return np.clip((depower - lo) / (hi - lo), 0.0, 1.0)


def build_measurements(timeline: Timeline, seg: slice, used: tuple[str, ...], *,
                       dtype: Any = np.float64) -> np.ndarray:
    """Measurement matrix (N, NZ) in the spec's channel order; NaN where not available.

    ``dtype`` float32 halves its memory (a long log's; the filter reads it as it is). The
    filter problem stores only the used columns (:func:`build_measurement_columns`).
    """
    z, columns = build_measurement_columns(timeline, seg, used, dtype=dtype)
    full = np.full((z.shape[0], spec.NZ), np.nan, dtype=dtype)
    full[:, columns] = z
    return full


def build_measurement_columns(timeline: Timeline, seg: slice, used: tuple[str, ...], *,
                              dtype: Any = np.float64,
                              release: Collection[str] = ()) -> tuple[np.ndarray, np.ndarray]:
    """The columns of :func:`build_measurements` that are ``used`` only, and the spec
    channel of each (a ground setup measures 3-5 of the spec's 21 channels: the rest of a
    long log's matrix would be NaN).

    The timeline's streams in ``release`` are let go of (:meth:`StreamValues.discard`)
    once their channel is built, and the freed pages given back to the system: a long
    log's memory, when the caller hands them over.
    """
    columns = np.array([j for j, ch in enumerate(spec.CHANNELS) if ch.name in used],
                       dtype=np.int64)
    sources = [SOURCE_VARIABLE[spec.CHANNELS[j].name] for j in columns]
    n = seg.stop - seg.start
    z = np.empty((n, columns.size), dtype=dtype)
    for i, j in enumerate(columns):
        ch = spec.CHANNELS[j]
        src = timeline.values[sources[i]][seg]
        z[:, i] = src**2 if ch.transform == "square" else src
        del src
        if sources[i] in release and sources[i] not in sources[i + 1:]:
            timeline.values.discard((sources[i],))
            release_freed_memory()  # the log's arrays sit in a heap that keeps freed pages
    return z, columns


def problem_streams(used: tuple[str, ...]) -> frozenset[str]:
    """The timeline streams :func:`build_problem` reads for the channels ``used``."""
    return frozenset(INPUT_STREAMS) | {SOURCE_VARIABLE[c] for c in used}


def build_problem(timeline: Timeline, seg: slice, *, used: tuple[str, ...], mode: str,
                  system: System, tuning: Tuning, layout: spec.Layout,
                  model_options: dict[str, Any] | None = None,
                  dtype: Any = np.float64, keep: Collection[str] | None = None,
                  ) -> FilterProblem:
    """Assemble the filter problem of the flying part ``seg`` of a timeline.

    Parameters
    ----------
    timeline : Timeline
        The log on the filter clock.
    seg : slice
        The flying part.
    used : tuple of str
        Channels of the resolved setup.
    mode : {"torque", "reel-speed"}
        Winch mode.
    system : System
        Hardware.
    tuning : Tuning
        Process and sensor noise.
    layout : spec.Layout
        State vector.
    model_options : dict, optional
        Keyword options of :func:`kitewind.model.pack_parameters` (angle and force
        models, profile law and reference height, all lines).
    dtype : numpy dtype
        Of the inputs ``u`` and measurements ``z`` (float32 for a long log: half the
        memory; the filter computes in float64).
    keep : collection of str, optional
        When given, the caller hands the timeline over: every stream not in ``keep`` is let
        go of (:meth:`~kitewind.data_formats.timeline.StreamValues.discard`) as soon as the
        problem is done with it, so that a long log's streams do not all stay in memory
        while the measurements are built (a 10-hour, 100 Hz day's peak).
    """
    as_inputs: tuple[str, ...] = ()
    if mode == "reel-speed":
        # the model holds |x| = L and r.v = dL/dt exactly from these inputs: as
        # measurements they would carry no information (and fake NIS degrees of freedom)
        as_inputs = tuple(c for c in ("tether_length", "tether_reelout_speed") if c in used)
        used = tuple(c for c in used if c not in as_inputs)
    line_anemometer = float((model_options or {}).get("line_anemometer_height", 0.0)) > 0.0
    u = build_inputs(timeline, seg, mode=mode,
                     kcu_distance=float(getattr(system, "kcu_distance", 0.0)), dtype=dtype,
                     anemometer_window=ANEMOMETER_WINDOW if line_anemometer else 0.0)
    release: frozenset[str] = frozenset()
    if keep is not None:
        release = frozenset(timeline.values) - frozenset(keep)
        # the inputs' streams that no channel reads
        timeline.values.discard(release - {SOURCE_VARIABLE[c] for c in used})
        release_freed_memory()
    z, z_columns = build_measurement_columns(timeline, seg, used, dtype=dtype,
                                             release=release)
    options = dict(model_options or {})
    p = kite_model.pack_parameters(system, layout=layout, **options)
    # the filter adds the line's turn at the prior mean only for the frozen line model; in
    # every other angle model the model applies (or ignores) it itself
    frozen_line = (options.get("angle_model", "chord") == "line"
                   and options.get("angle_model_frozen", True))
    offset_from = spec.OFFSET_FROM.copy() if frozen_line else np.full(spec.NZ, -1)
    x_min, x_max = layout.bounds()
    return FilterProblem(layout=layout, u=u, z=z, p=p,
                         Qs=tuning.process_noise_sqrt(layout, rate=timeline.rate),
                         Rs=tuning.measurement_std(), angle_mask=spec.ANGLE_MASK.copy(),
                         x_min=x_min, x_max=x_max, noise_from=spec.NOISE_FROM.copy(),
                         offset_from=offset_from,
                         noise_scale_from=spec.NOISE_SCALE_FROM.copy(),
                         dt=timeline.dt, mode=mode, used=used,
                         as_inputs=as_inputs, z_columns=z_columns)
