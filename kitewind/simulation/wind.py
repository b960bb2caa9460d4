"""Synthetic wind field: sheared, veering mean wind, 3-D frozen turbulence, steps and ramps.

One :class:`WindField` describes the wind a simulator flies in. It is evaluated at any
position of the ground frame and any time, vectorised (:meth:`WindField.velocity`), or from
inside a numba-compiled simulation loop through :func:`velocity_kernel` and
:meth:`WindField.kernel_args`. Both paths run the same compiled code.

Conventions
-----------
* Time ``t`` is seconds since the start of the simulation. [s]
* Positions and velocities are in the ground frame: origin at the tether exit, ``x``, ``y``
  horizontal, ``z`` up, right-handed. The true-north azimuth of ``+x`` is
  ``x_axis_azimuth`` (clockwise from north; ``pi/2`` means x east, y north).
* ``direction`` is meteorological: where the wind comes FROM, clockwise from true north,
  in radians. A wind FROM north (``direction = 0``) blows TOWARD south. In the ground frame
  the wind vector of speed ``U`` and direction ``delta`` is

  ``w = U * (-cos(delta - beta), sin(delta - beta), 0)``,  ``beta = x_axis_azimuth``

  and the inverse (:func:`speed_direction`) is
  ``delta = beta + pi - atan2(w_y, w_x)`` wrapped to ``[0, 2 pi)``.

Mean wind
---------
Reference speed ``U_r(t)`` and direction ``delta_r(t)`` at ``reference_height`` follow the
initial values and the :class:`WindChange` events (a step, or a linear ramp of speed and
direction over ``ramp`` seconds; the direction takes the short way round). With height:

* shear ``"power"``: ``U(z) = U_r (z / z_r) ** alpha`` (``shear_exponent``, default 0.14);
  ``"log"``: ``U(z) = U_r ln(z / z0) / ln(z_r / z0)`` (``roughness_length``);
  ``"none"``: uniform. Heights below ``minimum_height`` are clamped to it.
* veer: ``delta(z) = delta_r + veer * (z - z_r)`` (positive veer turns the FROM-direction
  clockwise with height, as in the northern-hemisphere Ekman spiral). [rad/m]

Turbulence
----------
A periodic 3-D box of frozen turbulence (Taylor's hypothesis), synthesised once per seed
with an FFT from the isotropic von Karman spectral tensor (Mann 1998 with zero shear
distortion)::

    E(k) ~ (k L)^4 / (1 + (k L)^2)^(17/6),   Phi_ij(k) = E(k) / (4 pi k^4) (k^2 d_ij - k_i k_j)

``L`` is ``length_scale`` (the von Karman length; the longitudinal integral length scale is
about ``0.75 L``; IEC 61400-1 uses ``L = 3.5 * 42 m = 147 m`` above 60 m). The box is scaled
so that the *expected* variance of each component is ``(ratio_i * I * U)**2`` at a uniformly
random point of the trilinearly interpolated field (interpolation damps the modes near the
grid scale; the scaling compensates, so grid nodes carry slightly more variance than points
between them), with ``I = turbulence_intensity`` and component ratios ``turbulence_ratios``
(default ``(1, 0.8, 0.5)`` as in IEC 61400-1 for u, v, w). A realised field therefore
differs from the request by sampling error only. The box is advected by the mean reference
wind, ``u'(p, t) = box(p - D(t))`` with ``D(t) = int_0^t w_r(t') dt'``, and is laid out
along the initial wind direction. Its three components are read as (along the local mean
wind, lateral to the left, vertical) and scaled by the local mean speed, so the intensity is
the same at every height. Interpolation is trilinear and periodic.

The box costs ``3 * nx * ny * nz * 4`` bytes (38 MB for the default 2048 x 48 x 32) and about
a second to build; it is built lazily on first use and cached on the instance. With
``turbulence_intensity = 0`` no box is built.

References
----------
Mann, J. (1998). Wind field simulation. Probabilistic Engineering Mechanics 13(4), 269-282.
https://doi.org/10.1016/S0266-8920(97)00036-2
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numba
import numpy as np
import scipy.fft

from ..exceptions import ConfigurationError

__all__ = [
    "WindChange",
    "WindField",
    "speed_direction",
    "velocity_kernel",
    "wind_vector",
]

_SHEAR_CODES = {"none": 0, "power": 1, "log": 2}
_TWO_PI = 2.0 * math.pi


def wind_vector(speed: np.ndarray | float, direction: np.ndarray | float, *,
                x_axis_azimuth: float = 0.0) -> np.ndarray:
    """Horizontal ground-frame wind vector from speed and meteorological direction.

    Parameters
    ----------
    speed : float or array
        Horizontal wind speed. [m/s]
    direction : float or array
        Where the wind comes FROM, clockwise from true north. [rad]
    x_axis_azimuth : float
        True-north azimuth of the ground frame's ``+x`` axis. [rad]

    Returns
    -------
    ndarray, shape (..., 2)
        ``(w_x, w_y)`` in the ground frame. [m/s]
    """
    speed = np.asarray(speed, dtype=float)
    rel = np.asarray(direction, dtype=float) - x_axis_azimuth
    return np.stack([-speed * np.cos(rel), speed * np.sin(rel)], axis=-1)


def speed_direction(vec: np.ndarray, *,
                    x_axis_azimuth: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal speed and meteorological direction of ground-frame wind vectors.

    Parameters
    ----------
    vec : array, shape (..., 2) or (..., 3)
        Wind vectors in the ground frame; a third (vertical) component is ignored. [m/s]
    x_axis_azimuth : float
        True-north azimuth of the ground frame's ``+x`` axis. [rad]

    Returns
    -------
    speed : ndarray
        Horizontal speed ``hypot(w_x, w_y)``. [m/s]
    direction : ndarray
        Where the wind comes FROM, clockwise from true north, in ``[0, 2 pi)``. [rad]
    """
    vec = np.asarray(vec, dtype=float)
    wx, wy = vec[..., 0], vec[..., 1]
    speed = np.hypot(wx, wy)
    direction = np.mod(x_axis_azimuth + math.pi - np.arctan2(wy, wx), _TWO_PI)
    return speed, direction


@dataclass(frozen=True)
class WindChange:
    """A change of the reference wind at a given time.

    Parameters
    ----------
    time : float
        Start of the change, seconds since the simulation start. [s]
    speed : float or None
        New reference speed; ``None`` keeps the current one. [m/s]
    direction : float or None
        New reference direction (FROM, clockwise from north); ``None`` keeps it. [rad]
    ramp : float
        Duration of a linear ramp from the old to the new values; 0 is a step. [s]
    """

    time: float
    speed: float | None = None
    direction: float | None = None
    ramp: float = 0.0


@dataclass(frozen=True)
class WindField:
    """A deterministic (given ``seed``) wind field over the ground frame.

    Parameters
    ----------
    speed : float
        Mean horizontal wind speed at ``reference_height`` at ``t = 0``. [m/s]
    direction : float
        Mean direction at ``reference_height`` at ``t = 0``, FROM, clockwise from north. [rad]
    reference_height : float
        Height of ``speed`` and ``direction`` above the ground station. [m]
    x_axis_azimuth : float
        True-north azimuth of the ground frame's ``+x`` axis; must equal the site's. [rad]
    shear : {"power", "log", "none"}
        Vertical profile of the mean speed.
    shear_exponent : float
        Power-law exponent ``alpha``. [-]
    roughness_length : float
        Log-law roughness length ``z0``. [m]
    veer : float
        Change of the FROM-direction with height (positive: clockwise going up). [rad/m]
    turbulence_intensity : float
        Standard deviation of the along-wind component over the local mean speed. [-]
    length_scale : float
        Von Karman length scale ``L`` of the spectrum. [m]
    turbulence_ratios : tuple of 3 floats
        Standard deviations of the (along, lateral, vertical) components relative to the
        along-wind one. [-]
    grid_shape : tuple of 3 ints
        Turbulence box points (along-wind, lateral, vertical); powers of two are fastest.
    grid_spacing : tuple of 3 floats
        Turbulence box spacing. [m]
    changes : tuple of WindChange
        Steps and ramps of the reference wind, in any order.
    minimum_height : float
        Heights below this are clamped for the shear law. [m]
    seed : int
        Seed of the turbulence box.

    Raises
    ------
    ConfigurationError
        On a negative speed or intensity, an unknown shear law or a bad grid.
    """

    speed: float = 8.0
    direction: float = 0.0
    reference_height: float = 100.0
    x_axis_azimuth: float = 0.0
    shear: str = "power"
    shear_exponent: float = 0.14
    roughness_length: float = 0.03
    veer: float = 0.0
    turbulence_intensity: float = 0.05
    length_scale: float = 100.0
    turbulence_ratios: tuple[float, float, float] = (1.0, 0.8, 0.5)
    grid_shape: tuple[int, int, int] = (2048, 48, 32)
    grid_spacing: tuple[float, float, float] = (10.0, 15.0, 15.0)
    changes: tuple[WindChange, ...] = field(default_factory=tuple)
    minimum_height: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not (self.speed >= 0.0 and math.isfinite(self.speed)):
            raise ConfigurationError(f"wind speed must be >= 0, got {self.speed!r}")
        if self.shear not in _SHEAR_CODES:
            raise ConfigurationError(
                f"unknown shear law {self.shear!r}; choose one of {sorted(_SHEAR_CODES)}")
        if not self.turbulence_intensity >= 0.0:
            raise ConfigurationError("turbulence_intensity must be >= 0")
        if self.reference_height <= 0 or self.minimum_height <= 0:
            raise ConfigurationError("reference_height and minimum_height must be > 0")
        if self.shear == "log" and not (0 < self.roughness_length < self.reference_height):
            raise ConfigurationError("roughness_length must be in (0, reference_height)")
        if len(self.grid_shape) != 3 or min(self.grid_shape) < 4:
            raise ConfigurationError("grid_shape needs three sizes >= 4")
        if len(self.grid_spacing) != 3 or min(self.grid_spacing) <= 0:
            raise ConfigurationError("grid_spacing needs three positive spacings")
        for ch in self.changes:
            if ch.ramp < 0 or (ch.speed is not None and ch.speed < 0):
                raise ConfigurationError(f"bad wind change {ch!r}")
        object.__setattr__(self, "changes", tuple(self.changes))

    # ------------------------------------------------------------------ schedule
    @cached_property
    def _knots(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Knots ``(time, speed, direction (unwrapped), cumulative displacement (k,2))``."""
        times = [0.0]
        speeds = [float(self.speed)]
        dirs = [float(self.direction)]
        for ch in sorted(self.changes, key=lambda c: c.time):
            t0 = max(float(ch.time), times[-1])
            s_old, d_old = speeds[-1], dirs[-1]
            s_new = s_old if ch.speed is None else float(ch.speed)
            d_new = d_old if ch.direction is None else (
                d_old + (float(ch.direction) - d_old + math.pi) % _TWO_PI - math.pi)
            times += [t0, t0 + float(ch.ramp)]
            speeds += [s_old, s_new]
            dirs += [d_old, d_new]
        t = np.array(times)
        s = np.array(speeds)
        d = np.array(dirs)
        vec = wind_vector(s, d, x_axis_azimuth=self.x_axis_azimuth)
        disp = np.zeros((len(t), 2))
        for i in range(1, len(t)):
            disp[i] = disp[i - 1] + 0.5 * (t[i] - t[i - 1]) * (vec[i] + vec[i - 1])
        return t, s, d, disp

    def reference(self, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Mean reference speed and direction at ``reference_height``.

        Parameters
        ----------
        t : float or array
            Time since the simulation start. [s]

        Returns
        -------
        speed : ndarray
            [m/s]
        direction : ndarray
            FROM, clockwise from north, in ``[0, 2 pi)``. [rad]
        """
        kt, ks, kd, _ = self._knots
        t = np.asarray(t, dtype=float)
        # np.interp takes the right-hand value at duplicate knots, which is a step
        speed = np.interp(t, kt, ks)
        direction = np.interp(t, kt, kd)
        return speed, np.mod(direction, _TWO_PI)

    # ------------------------------------------------------------------ turbulence
    @cached_property
    def turbulence_box(self) -> np.ndarray:
        """Unit-intensity turbulence box, shape ``(3, nx, ny, nz)``, float32. [-]

        Components (along, lateral, vertical), scaled so that the expected standard
        deviation of component ``i`` is ``turbulence_ratios[i]``; the velocity is this times
        ``turbulence_intensity`` times the local mean speed.
        """
        if self.turbulence_intensity == 0.0:
            return np.zeros((3, 2, 2, 2), dtype=np.float32)
        return _synthesise_box(self.grid_shape, self.grid_spacing, self.length_scale,
                               self.turbulence_ratios, self.seed)

    # ------------------------------------------------------------------ kernels
    def kernel_args(self, *, turbulence: bool = True) -> tuple:
        """Arguments for :func:`velocity_kernel` (arrays and scalars, numba-friendly).

        Parameters
        ----------
        turbulence : bool
            ``False`` gives the arguments of the turbulence-free mean wind.

        Use inside a compiled loop::

            args = wind.kernel_args()
            wx, wy, wz = velocity_kernel(t, px, py, pz, *args)
        """
        kt, ks, kd, disp = self._knots
        box = self.turbulence_box if turbulence else np.zeros((3, 2, 2, 2), dtype=np.float32)
        u0 = wind_vector(1.0, self.direction, x_axis_azimuth=self.x_axis_azimuth)
        return (
            kt, ks, kd, np.ascontiguousarray(disp[:, 0]), np.ascontiguousarray(disp[:, 1]),
            float(self.x_axis_azimuth), float(self.reference_height), _SHEAR_CODES[self.shear],
            float(self.shear_exponent), float(self.roughness_length), float(self.veer),
            float(self.minimum_height),
            float(self.turbulence_intensity) if turbulence else 0.0, box,
            float(self.grid_spacing[0]), float(self.grid_spacing[1]), float(self.grid_spacing[2]),
            float(u0[0]), float(u0[1]),
        )

    def velocity(self, t: np.ndarray | float, positions: np.ndarray) -> np.ndarray:
        """Wind velocity (mean + turbulence) at positions and times.

        Parameters
        ----------
        t : float or array, shape (k,)
            Time(s) since the simulation start; a scalar applies to all positions. [s]
        positions : array, shape (k, 3) or (3,)
            Ground-frame positions. [m]

        Returns
        -------
        ndarray, shape (k, 3) (or (3,) for a single position)
            Wind velocity in the ground frame, including the vertical turbulence part. [m/s]
        """
        pos = np.asarray(positions, dtype=float)
        single = pos.ndim == 1
        pos = np.atleast_2d(pos)
        times = np.broadcast_to(np.asarray(t, dtype=float), (pos.shape[0],))
        out = np.empty((pos.shape[0], 3))
        _velocity_many(np.ascontiguousarray(times), np.ascontiguousarray(pos), out,
                       *self.kernel_args())
        return out[0] if single else out

    def mean_velocity(self, t: np.ndarray | float, heights: np.ndarray | float) -> np.ndarray:
        """Turbulence-free wind velocity at heights and times.

        Parameters
        ----------
        t : float or array, shape (k,)
            Time(s) since the simulation start. [s]
        heights : float or array, shape (k,)
            Heights above the ground station. [m]

        Returns
        -------
        ndarray, shape (k, 3)
            Mean wind in the ground frame (vertical component zero). [m/s]
        """
        h = np.atleast_1d(np.asarray(heights, dtype=float))
        times = np.broadcast_to(np.asarray(t, dtype=float), h.shape)
        pos = np.zeros((h.size, 3))
        pos[:, 2] = h.ravel()
        out = np.empty((h.size, 3))
        _velocity_many(np.ascontiguousarray(times.ravel()), pos, out,
                       *self.kernel_args(turbulence=False))
        return out

    def speed_direction(self, vec: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Speed and FROM-direction of ground-frame vectors (see :func:`speed_direction`)."""
        return speed_direction(vec, x_axis_azimuth=self.x_axis_azimuth)


def _synthesise_box(shape: tuple[int, int, int], spacing: tuple[float, float, float],
                    length_scale: float, ratios: tuple[float, float, float],
                    seed: int) -> np.ndarray:
    """FFT synthesis of isotropic von Karman turbulence (see the module docstring)."""
    nx, ny, nz = (int(n) for n in shape)
    kx = (2 * np.pi * np.fft.fftfreq(nx, spacing[0])).astype(np.float32)[:, None, None]
    ky = (2 * np.pi * np.fft.fftfreq(ny, spacing[1])).astype(np.float32)[None, :, None]
    kz = (2 * np.pi * np.fft.fftfreq(nz, spacing[2])).astype(np.float32)[None, None, :]
    k2 = kx * kx + ky * ky + kz * kz
    k2[0, 0, 0] = 1.0
    kl2 = k2 * np.float32(length_scale**2)
    # E(k) (kL)^4/(1+(kL)^2)^(17/6); amplitude sqrt(E / (4 pi)) / k^2 (constant factors dropped)
    amp = np.sqrt(kl2 * kl2 / (1.0 + kl2) ** (17.0 / 6.0)) / k2
    amp[0, 0, 0] = 0.0
    amp = amp.astype(np.float32)
    rng = np.random.default_rng(seed)
    noise = []
    for _ in range(3):
        n = rng.standard_normal((nx, ny, nz), dtype=np.float32).astype(np.complex64)
        n += 1j * rng.standard_normal((nx, ny, nz), dtype=np.float32)
        n *= np.float32(math.sqrt(0.5))
        noise.append(n)
    n1, n2, n3 = noise
    # C(k) = amp * [[0, k3, -k2], [-k3, 0, k1], [k2, -k1, 0]]; Phi = C C^H
    specs = (
        (kz * n2 - ky * n3, ky * ky + kz * kz),
        (kx * n3 - kz * n1, kx * kx + kz * kz),
        (ky * n1 - kx * n2, kx * kx + ky * ky),
    )
    interp_gain = ((2.0 + np.cos(kx * spacing[0])) / 3.0 * (2.0 + np.cos(ky * spacing[1])) / 3.0
                   * (2.0 + np.cos(kz * spacing[2])) / 3.0).astype(np.float32)
    box = np.empty((3, nx, ny, nz), dtype=np.float32)
    count = nx * ny * nz
    for i, (u_hat, kperp2) in enumerate(specs):
        u_hat = (amp * u_hat).astype(np.complex64)
        # expected variance of Re(sum_k u_k e^{ikx}), trilinearly interpolated at a uniformly
        # random point: 1/2 sum_k amp^2 (k^2 - k_i^2) prod_d g(k_d h_d), g = (2 + cos)/3
        expected = 0.5 * float(np.sum((amp * amp * kperp2 * interp_gain).astype(np.float64)))
        field_i = scipy.fft.ifftn(u_hat, workers=1, overwrite_x=True).real * count
        box[i] = (field_i * (ratios[i] / math.sqrt(expected))).astype(np.float32)
    return box


@numba.njit(cache=True, inline="always")
def _trilinear(box, c, i0, i1, j0, j1, k0, k1, ax, ay, az):
    v000 = box[c, i0, j0, k0]
    v100 = box[c, i1, j0, k0]
    v010 = box[c, i0, j1, k0]
    v110 = box[c, i1, j1, k0]
    v001 = box[c, i0, j0, k1]
    v101 = box[c, i1, j0, k1]
    v011 = box[c, i0, j1, k1]
    v111 = box[c, i1, j1, k1]
    c00 = v000 + ax * (v100 - v000)
    c10 = v010 + ax * (v110 - v010)
    c01 = v001 + ax * (v101 - v001)
    c11 = v011 + ax * (v111 - v011)
    c0 = c00 + ay * (c10 - c00)
    c1 = c01 + ay * (c11 - c01)
    return c0 + az * (c1 - c0)


@numba.njit(cache=True)
def velocity_kernel(t, px, py, pz, kt, ks, kd, dispx, dispy, beta, zref, shear_code, alpha,
                    z0, veer, zmin, intensity, box, dx, dy, dz, u0x, u0y):
    """Wind velocity at one position and time (compiled; see :meth:`WindField.kernel_args`).

    Returns
    -------
    (float, float, float)
        Ground-frame wind ``(w_x, w_y, w_z)``. [m/s]
    """
    n = kt.shape[0]
    # reference speed, direction and advection displacement at t (piecewise linear knots)
    if t <= kt[0]:
        s_r = ks[0]
        d_r = kd[0]
        c = math.cos(d_r - beta)
        sn = math.sin(d_r - beta)
        ddx = dispx[0] + (t - kt[0]) * (-s_r * c)
        ddy = dispy[0] + (t - kt[0]) * (s_r * sn)
    elif t >= kt[n - 1]:
        s_r = ks[n - 1]
        d_r = kd[n - 1]
        c = math.cos(d_r - beta)
        sn = math.sin(d_r - beta)
        ddx = dispx[n - 1] + (t - kt[n - 1]) * (-s_r * c)
        ddy = dispy[n - 1] + (t - kt[n - 1]) * (s_r * sn)
    else:
        i = 0
        while i < n - 2 and kt[i + 1] <= t:
            i += 1
        span = kt[i + 1] - kt[i]
        f = (t - kt[i]) / span if span > 0.0 else 1.0
        s_r = ks[i] + f * (ks[i + 1] - ks[i])
        d_r = kd[i] + f * (kd[i + 1] - kd[i])
        vx0 = -ks[i] * math.cos(kd[i] - beta)
        vy0 = ks[i] * math.sin(kd[i] - beta)
        vx1 = -s_r * math.cos(d_r - beta)
        vy1 = s_r * math.sin(d_r - beta)
        ddx = dispx[i] + 0.5 * (t - kt[i]) * (vx0 + vx1)
        ddy = dispy[i] + 0.5 * (t - kt[i]) * (vy0 + vy1)
    z = pz if pz > zmin else zmin
    if shear_code == 1:
        s = s_r * (z / zref) ** alpha
    elif shear_code == 2:
        s = s_r * math.log(z / z0) / math.log(zref / z0)
    else:
        s = s_r
    d = d_r + veer * (z - zref)
    ex = -math.cos(d - beta)  # unit vector toward which the local mean wind blows
    ey = math.sin(d - beta)
    wx = s * ex
    wy = s * ey
    wz = 0.0
    if intensity > 0.0:
        # frozen box coordinates: along the initial wind (u0), lateral left (z x u0), up
        qx = px - ddx
        qy = py - ddy
        xi = (qx * u0x + qy * u0y) / dx
        eta = (-qx * u0y + qy * u0x) / dy
        zeta = pz / dz
        nx = box.shape[1]
        ny = box.shape[2]
        nz = box.shape[3]
        fx = math.floor(xi)
        fy = math.floor(eta)
        fz = math.floor(zeta)
        ax = xi - fx
        ay = eta - fy
        az = zeta - fz
        i0 = int(fx) % nx
        j0 = int(fy) % ny
        k0 = int(fz) % nz
        i1 = (i0 + 1) % nx
        j1 = (j0 + 1) % ny
        k1 = (k0 + 1) % nz
        cu = _trilinear(box, 0, i0, i1, j0, j1, k0, k1, ax, ay, az)
        cv = _trilinear(box, 1, i0, i1, j0, j1, k0, k1, ax, ay, az)
        cw = _trilinear(box, 2, i0, i1, j0, j1, k0, k1, ax, ay, az)
        sig = intensity * s
        up = sig * cu
        vp = sig * cv
        wx += up * ex - vp * ey
        wy += up * ey + vp * ex
        wz = sig * cw
    return wx, wy, wz


@numba.njit(cache=True)
def _velocity_many(times, pos, out, kt, ks, kd, dispx, dispy, beta, zref, shear_code, alpha,
                   z0, veer, zmin, intensity, box, dx, dy, dz, u0x, u0y):
    for j in range(pos.shape[0]):
        wx, wy, wz = velocity_kernel(times[j], pos[j, 0], pos[j, 1], pos[j, 2], kt, ks, kd,
                                     dispx, dispy, beta, zref, shear_code, alpha, z0, veer,
                                     zmin, intensity, box, dx, dy, dz, u0x, u0y)
        out[j, 0] = wx
        out[j, 1] = wy
        out[j, 2] = wz
