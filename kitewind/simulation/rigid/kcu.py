"""Compiled equations of motion of the Kitepower topology: one tether, a suspended KCU.

A rigid wing hangs on a bridle of three massless spring-damper lines from a kite control unit
(KCU), a point mass at the end of ONE discretised main tether from the ground drum. This is
the layout of Kitepower's V3 (and of most single-line soft-kite systems): the KCU steers by
changing the left/right rear (steering) line lengths and depowers by lengthening both
relative to the front (power) line.

State vector (flat, float64)
----------------------------
``[0:13]`` the wing as in :mod:`.dynamics` (centre of mass ``x_g``, body velocity ``v_k``,
quaternion ``q``, body rates ``omega_k``); then the main line's free nodes ``i = 1 .. n-1``
(position 3, velocity 3, ground frame); then the KCU (position 3, velocity 3); then the drum
``(L, dL/dt)``; last the two actuator states ``(delta_L, delta_R)``: the actual lengthening
of the left and right steering lines. Size ``13 + 6 (n - 1) + 6 + 2 + 2``.

Equations
---------
Wing: as in :mod:`.dynamics` (``dv_k/dt = F/m + v_k x omega_k``, ``J domega/dt = M + (J
omega) x omega``), with the bridle-line forces acting at their body attachment points.

Main tether: ``n`` segments of rest length ``l = L/n`` between the drum exit (node 0), the
``n - 1`` point masses ``mu l`` and the KCU (node ``n``); tension-only spring-dampers
``T = EA/l (|d| - l) + c/l (d|d|/dt - dl/dt)``; per-segment weight and drag of the normal
component of the local apparent wind, split over the two end nodes (exactly the segment law
of the three-line model).

KCU: mass ``m_kcu + mu l / 2``; forces: the top segment, half its drag, the bridle lines, its
weight and its own drag ``1/2 rho (C_D A) |w - v| (w - v)`` in the wind at the KCU.

Bridle: line ``j`` (0 front/power, 1 left rear/steering, 2 right rear/steering) runs from the
KCU to the body point ``a_j`` of the wing; rest length ``l_j = l_j0 + delta_j`` (``delta_0 =
0``); massless, tension only, ``T_j = EA_b/l_j (|d_j| - l_j) + c_b/l_j (d|d_j|/dt -
dl_j/dt)``; it pulls the KCU toward the wing and the wing toward the KCU.

Actuators: ``d delta_j / dt = (delta_j,set - delta_j) / tau`` (first-order lag of the KCU's
steering and depower motors); the set points come from the controller
(``delta_L,set = p D_p + u D_s / 2``, ``delta_R,set = p D_p - u D_s / 2``).

Drum: the main drum's law of :mod:`.dynamics` (reel-out torque law, speed law, locked, free).

The wind is evaluated at the wing, every node and the KCU at the start of each step and held
over the Runge-Kutta stages (4th order, fixed step), as in :mod:`.dynamics`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..wind import velocity_kernel
from .dynamics import (
    D_T0,
    D_TAU,
    D_TK,
    KITE_SIZE,
    L_C,
    L_CD,
    L_CV,
    L_D,
    L_EA,
    L_J,
    L_MU,
    L_R,
    L_TC,
    P_DL,
    P_DR,
    P_G,
    P_JX,
    P_JXZ,
    P_JY,
    P_JZ,
    P_KRO,
    P_LINE,
    P_MK,
    P_MODE,
    P_N,
    P_RHO,
    P_TAUMAX,
    P_TAUV,
    P_TDAMP,
    P_TDRAG,
    P_TMAX,
    P_TMIN,
    P_VSET,
    _rot,
    wing_dynamics,
)

# --- parameter vector: the three-line layout's entries plus these ------------------------
P_KCU_MASS = 64    # KCU mass [kg]
P_KCU_CDA = 65     # KCU drag area C_D A [m^2]
P_BR_EA = 66       # bridle-line axial stiffness EA [N]
P_BR_C = 67        # bridle-line material damping c (per line c / l) [N s]
P_BR_L0 = 68       # [68:71] rest lengths of the front, left and right bridle lines [m]
P_ACT_TAU = 71     # actuator time constant [s] (0: the actuators hold their state)
P_KCU_SIZE = 72

# --- diagnostics: the three-line layout's first entries (line 0 only) plus these ---------
D_BRIDLE = 17      # [17:20] tension of the front, left and right bridle lines [N]
D_KCU_ACC = 20     # [20:23] kinematic KCU acceleration, ground frame [m/s^2]
D_KCU_VA = 23      # airspeed at the KCU |w - v_kcu| [m/s]
D_KCU_SIZE = 24


@numba.njit(cache=True)
def kcu_state_size(n: int) -> int:
    """Length of the state vector for ``n`` main-line segments."""
    return KITE_SIZE + 6 * (n - 1) + 6 + 2 + 2


@numba.njit(cache=True)
def kcu_node_index(n: int, node: int) -> int:
    """Offset of main-line free node ``node`` (1 .. n-1); ``node = n`` is the KCU."""
    return KITE_SIZE + (node - 1) * 6


@numba.njit(cache=True)
def kcu_index(n: int) -> int:
    """Offset of the KCU's position and velocity."""
    return KITE_SIZE + 6 * (n - 1)


@numba.njit(cache=True)
def kcu_drum_index(n: int) -> int:
    """Offset of the drum's ``(L, dL/dt)``."""
    return KITE_SIZE + 6 * (n - 1) + 6


@numba.njit(cache=True)
def actuator_index(n: int) -> int:
    """Offset of the actuator states ``(delta_L, delta_R)``."""
    return KITE_SIZE + 6 * (n - 1) + 8


@numba.njit(cache=True)
def kcu_rhs(y, wind, P, attach, a0, da, b0, db, tab, ctrl, damp, dy, diag):
    """Time derivative ``dy`` of state ``y``; fills ``diag`` (``D_*`` of :mod:`.dynamics`
    for line 0, plus ``D_BRIDLE``, ``D_KCU_ACC``, ``D_KCU_VA``).

    ``wind`` (n + 2, 3): the wind at the wing (row 0), at the free nodes (rows 1 .. n-1),
    at the KCU (row n) and at the middle of the line's first segment (row n + 1).
    ``attach`` (3, 3): body-axis attachment points of the front, left and right bridle
    lines.
    """
    n = int(P[P_N])
    R = np.empty((3, 3))
    q = y[6:10]
    _rot(q, R)
    vb = y[3:6]
    om = y[10:13]
    g = P[P_G]
    rho = P[P_RHO]
    vg = R @ vb
    mk = P[P_MK]
    for k in range(y.shape[0]):
        dy[k] = 0.0
    b = P_LINE
    mu = P[b + L_MU]
    ea = P[b + L_EA]
    cdamp = P[b + L_C] * P[P_TDAMP]
    dia = P[b + L_D]
    cdt = P[b + L_CD] * P[P_TDRAG]
    di = kcu_drum_index(n)
    length = y[di]
    ldot = y[di + 1]
    l0 = length / n
    l0dot = ldot / n
    kseg = ea / l0
    cseg = cdamp / l0
    mnode = mu * l0
    ok = kcu_index(n)
    fk = np.zeros(3)  # force on the KCU (ground frame)
    t_ground = 0.0
    t_top = 0.0
    # --- main line: segment s between node s (0: drum exit) and node s+1 (n: the KCU)
    for s in range(n):
        if s == 0:
            x0 = 0.0
            y0 = 0.0
            z0 = 0.0
            u0 = 0.0
            v0 = 0.0
            w0 = 0.0
            # the first segment's wind is the wind at its midpoint (see _kcu_wind)
            wx0 = wind[n + 1, 0]
            wy0 = wind[n + 1, 1]
            wz0 = wind[n + 1, 2]
        else:
            o = kcu_node_index(n, s)
            x0 = y[o]
            y0 = y[o + 1]
            z0 = y[o + 2]
            u0 = y[o + 3]
            v0 = y[o + 4]
            w0 = y[o + 5]
            wx0 = wind[s, 0]
            wy0 = wind[s, 1]
            wz0 = wind[s, 2]
        o = ok if s == n - 1 else kcu_node_index(n, s + 1)
        x1 = y[o]
        y1 = y[o + 1]
        z1 = y[o + 2]
        u1 = y[o + 3]
        v1 = y[o + 4]
        w1 = y[o + 5]
        if s == 0:
            wx1 = wx0
            wy1 = wy0
            wz1 = wz0
        else:
            wx1 = wind[s + 1, 0]
            wy1 = wind[s + 1, 1]
            wz1 = wind[s + 1, 2]
        dx = x1 - x0
        dyy = y1 - y0
        dz = z1 - z0
        dist = math.sqrt(dx * dx + dyy * dyy + dz * dz)
        ex = dx / dist
        ey = dyy / dist
        ez = dz / dist
        rate = (u1 - u0) * ex + (v1 - v0) * ey + (w1 - w0) * ez - l0dot
        tension = kseg * (dist - l0) + cseg * rate
        if tension < 0.0:
            tension = 0.0
        if s == 0:
            t_ground = tension
        if s == n - 1:
            t_top = tension
        fx = tension * ex
        fy = tension * ey
        fz = tension * ez
        ax_ = 0.5 * (wx0 + wx1) - 0.5 * (u0 + u1)
        ay_ = 0.5 * (wy0 + wy1) - 0.5 * (v0 + v1)
        az_ = 0.5 * (wz0 + wz1) - 0.5 * (w0 + w1)
        along = ax_ * ex + ay_ * ey + az_ * ez
        px_ = ax_ - along * ex
        py_ = ay_ - along * ey
        pz_ = az_ - along * ez
        vp = math.sqrt(px_ * px_ + py_ * py_ + pz_ * pz_)
        kd = 0.25 * rho * dia * cdt * dist * vp  # half of 1/2 rho d cD l |v|
        if s > 0:
            o = kcu_node_index(n, s)
            dy[o + 3] += fx + kd * px_
            dy[o + 4] += fy + kd * py_
            dy[o + 5] += fz + kd * pz_
        if s < n - 1:
            o = kcu_node_index(n, s + 1)
            dy[o + 3] += -fx + kd * px_
            dy[o + 4] += -fy + kd * py_
            dy[o + 5] += -fz + kd * pz_
        else:
            fk[0] += -fx + kd * px_
            fk[1] += -fy + kd * py_
            fk[2] += -fz + kd * pz_
    for i in range(1, n):
        o = kcu_node_index(n, i)
        dy[o] = y[o + 3]
        dy[o + 1] = y[o + 4]
        dy[o + 2] = y[o + 5]
        dy[o + 3] = dy[o + 3] / mnode
        dy[o + 4] = dy[o + 4] / mnode
        dy[o + 5] = dy[o + 5] / mnode - g
    diag[D_T0] = t_ground
    diag[D_TK] = t_top
    # --- KCU drag in the wind at the KCU
    kx = y[ok]
    ky = y[ok + 1]
    kz = y[ok + 2]
    ku = y[ok + 3]
    kv = y[ok + 4]
    kw = y[ok + 5]
    rx = wind[n, 0] - ku
    ry = wind[n, 1] - kv
    rz = wind[n, 2] - kw
    kva = math.sqrt(rx * rx + ry * ry + rz * rz)
    kdk = 0.5 * rho * P[P_KCU_CDA] * P[P_TDRAG] * kva
    fk[0] += kdk * rx
    fk[1] += kdk * ry
    fk[2] += kdk * rz
    diag[D_KCU_VA] = kva
    # --- bridle lines, KCU -> attachment point on the wing
    ai = actuator_index(n)
    tau_act = P[P_ACT_TAU]
    fg = np.zeros(3)   # force on the wing, ground frame
    mb = np.zeros(3)   # moment on the wing, body frame
    for j in range(3):
        rest = P[P_BR_L0 + j]
        rest_dot = 0.0
        if j > 0:
            rest += y[ai + j - 1]
            if tau_act > 0.0:
                target = P[P_DL] if j == 1 else P[P_DR]
                rest_dot = (target - y[ai + j - 1]) / tau_act
                dy[ai + j - 1] = rest_dot
        r = attach[j]
        pax = y[0] + R[0, 0] * r[0] + R[0, 1] * r[1] + R[0, 2] * r[2]
        pay = y[1] + R[1, 0] * r[0] + R[1, 1] * r[1] + R[1, 2] * r[2]
        paz = y[2] + R[2, 0] * r[0] + R[2, 1] * r[1] + R[2, 2] * r[2]
        cx = om[1] * r[2] - om[2] * r[1]
        cy = om[2] * r[0] - om[0] * r[2]
        cz = om[0] * r[1] - om[1] * r[0]
        vax = vg[0] + R[0, 0] * cx + R[0, 1] * cy + R[0, 2] * cz
        vay = vg[1] + R[1, 0] * cx + R[1, 1] * cy + R[1, 2] * cz
        vaz = vg[2] + R[2, 0] * cx + R[2, 1] * cy + R[2, 2] * cz
        dx = pax - kx
        dyy = pay - ky
        dz = paz - kz
        dist = math.sqrt(dx * dx + dyy * dyy + dz * dz)
        ex = dx / dist
        ey = dyy / dist
        ez = dz / dist
        rate = (vax - ku) * ex + (vay - kv) * ey + (vaz - kw) * ez - rest_dot
        tension = (P[P_BR_EA] * (dist - rest) + P[P_BR_C] * P[P_TDAMP] * rate) / rest
        if tension < 0.0:
            tension = 0.0
        diag[D_BRIDLE + j] = tension
        fk[0] += tension * ex
        fk[1] += tension * ey
        fk[2] += tension * ez
        fax = -tension * ex
        fay = -tension * ey
        faz = -tension * ez
        fg[0] += fax
        fg[1] += fay
        fg[2] += faz
        fbx = R[0, 0] * fax + R[1, 0] * fay + R[2, 0] * faz
        fby = R[0, 1] * fax + R[1, 1] * fay + R[2, 1] * faz
        fbz = R[0, 2] * fax + R[1, 2] * fay + R[2, 2] * faz
        mb[0] += r[1] * fbz - r[2] * fby
        mb[1] += r[2] * fbx - r[0] * fbz
        mb[2] += r[0] * fby - r[1] * fbx
    # KCU carries half of the top segment
    mkcu = P[P_KCU_MASS] + 0.5 * mnode
    dy[ok] = ku
    dy[ok + 1] = kv
    dy[ok + 2] = kw
    dy[ok + 3] = fk[0] / mkcu
    dy[ok + 4] = fk[1] / mkcu
    dy[ok + 5] = fk[2] / mkcu - g
    diag[D_KCU_ACC] = dy[ok + 3]
    diag[D_KCU_ACC + 1] = dy[ok + 4]
    diag[D_KCU_ACC + 2] = dy[ok + 5]
    # --- drum (the main drum's law of the three-line model)
    rd = P[b + L_R]
    jd = P[b + L_J]
    omd = ldot / rd
    tau_f = P[b + L_CV] * omd + P[b + L_TC] * math.tanh(omd / 0.05)
    mode = int(P[P_MODE])
    tau = 0.0
    lddot = 0.0
    if mode == 0:
        tset = P[P_KRO] * ldot * abs(ldot)
        if tset < P[P_TMIN]:
            tset = P[P_TMIN]
        if tset > P[P_TMAX]:
            tset = P[P_TMAX]
        tau = rd * tset
        lddot = rd * (rd * t_ground - tau - tau_f) / jd
    elif mode == 1:
        acc_des = (P[P_VSET] - ldot) / P[P_TAUV]
        tau = rd * t_ground - jd * acc_des / rd
        if tau > P[P_TAUMAX]:
            tau = P[P_TAUMAX]
        if tau < -P[P_TAUMAX]:
            tau = -P[P_TAUMAX]
        lddot = rd * (rd * t_ground - tau - tau_f) / jd
    elif mode == 3:
        lddot = rd * (rd * t_ground - tau_f) / jd
    diag[D_TAU] = tau
    dy[di] = ldot
    dy[di + 1] = lddot
    wing_dynamics(y, vb, om, vg, R, wind, fg, mb, mk, P, a0, da, b0, db, tab, ctrl, damp, dy,
                  diag)


@numba.njit(cache=True)
def _kcu_wind(t, y, n, wind, wargs):
    """The wind at the wing (row 0), the line's free nodes (1 .. n-1), the KCU (n) and the
    middle of the line's first segment (n + 1: the drum exit has no wind in a sheared
    field, so the mean of its two nodes' winds would halve that segment's; see
    :func:`kitewind.simulation.rigid.dynamics._wind_at_nodes`)."""
    wx, wy, wz = velocity_kernel(t, y[0], y[1], y[2], *wargs)
    wind[0, 0] = wx
    wind[0, 1] = wy
    wind[0, 2] = wz
    for i in range(1, n + 1):
        o = kcu_index(n) if i == n else kcu_node_index(n, i)
        wx, wy, wz = velocity_kernel(t, y[o], y[o + 1], y[o + 2], *wargs)
        wind[i, 0] = wx
        wind[i, 1] = wy
        wind[i, 2] = wz
    o = kcu_index(n) if n == 1 else kcu_node_index(n, 1)
    wx, wy, wz = velocity_kernel(t, 0.5 * y[o], 0.5 * y[o + 1], 0.5 * y[o + 2], *wargs)
    wind[n + 1, 0] = wx
    wind[n + 1, 1] = wy
    wind[n + 1, 2] = wz


@numba.njit(cache=True)
def kcu_integrate(y, t, dt, steps, P, attach, a0, da, b0, db, tab, ctrl, damp, wargs, diag):
    """Advance ``y`` in place by ``steps`` RK4 steps of ``dt`` from time ``t``.

    Returns the end time; ``diag`` holds the diagnostics at the end state.
    """
    n = int(P[P_N])
    m = y.shape[0]
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    tmp = np.empty(m)
    wind = np.empty((n + 2, 3))
    for _ in range(steps):
        _kcu_wind(t + 0.5 * dt, y, n, wind, wargs)
        kcu_rhs(y, wind, P, attach, a0, da, b0, db, tab, ctrl, damp, k1, diag)
        for i in range(m):
            tmp[i] = y[i] + 0.5 * dt * k1[i]
        kcu_rhs(tmp, wind, P, attach, a0, da, b0, db, tab, ctrl, damp, k2, diag)
        for i in range(m):
            tmp[i] = y[i] + 0.5 * dt * k2[i]
        kcu_rhs(tmp, wind, P, attach, a0, da, b0, db, tab, ctrl, damp, k3, diag)
        for i in range(m):
            tmp[i] = y[i] + dt * k3[i]
        kcu_rhs(tmp, wind, P, attach, a0, da, b0, db, tab, ctrl, damp, k4, diag)
        for i in range(m):
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        qn = math.sqrt(y[6] ** 2 + y[7] ** 2 + y[8] ** 2 + y[9] ** 2)
        for i in range(6, 10):
            y[i] /= qn
        t += dt
    _kcu_wind(t, y, n, wind, wargs)
    kcu_rhs(y, wind, P, attach, a0, da, b0, db, tab, ctrl, damp, k1, diag)
    return t


@numba.njit(cache=True)
def kcu_energy(y, P, attach):
    """Mechanical energy (kinetic + gravitational + elastic + drum) of state ``y``. [J]"""
    n = int(P[P_N])
    g = P[P_G]
    R = np.empty((3, 3))
    _rot(y[6:10], R)
    b = P_LINE
    length = y[kcu_drum_index(n)]
    ldot = y[kcu_drum_index(n) + 1]
    l0 = length / n
    mnode = P[b + L_MU] * l0
    kseg = P[b + L_EA] / l0
    e = 0.5 * P[b + L_J] * (ldot / P[b + L_R]) ** 2
    mk = P[P_MK]
    vb = y[3:6]
    om = y[10:13]
    e += 0.5 * mk * (vb[0] ** 2 + vb[1] ** 2 + vb[2] ** 2) + mk * g * y[2]
    e += 0.5 * (P[P_JX] * om[0] ** 2 + P[P_JY] * om[1] ** 2 + P[P_JZ] * om[2] ** 2
                - 2.0 * P[P_JXZ] * om[0] * om[2])
    ok = kcu_index(n)
    mkcu = P[P_KCU_MASS] + 0.5 * mnode
    e += 0.5 * mkcu * (y[ok + 3] ** 2 + y[ok + 4] ** 2 + y[ok + 5] ** 2) + mkcu * g * y[ok + 2]
    prev = np.zeros(3)
    for s in range(n):
        o = ok if s == n - 1 else kcu_node_index(n, s + 1)
        cur = y[o:o + 3]
        if s < n - 1:
            e += 0.5 * mnode * (y[o + 3] ** 2 + y[o + 4] ** 2 + y[o + 5] ** 2)
            e += mnode * g * y[o + 2]
        d = math.sqrt((cur[0] - prev[0]) ** 2 + (cur[1] - prev[1]) ** 2
                      + (cur[2] - prev[2]) ** 2)
        if d > l0:
            e += 0.5 * kseg * (d - l0) ** 2
        prev = cur.copy()
    ai = actuator_index(n)
    for j in range(3):
        rest = P[P_BR_L0 + j] + (y[ai + j - 1] if j > 0 else 0.0)
        r = attach[j]
        d2 = 0.0
        for c in range(3):
            pc = y[c] + R[c, 0] * r[0] + R[c, 1] * r[1] + R[c, 2] * r[2]
            d2 += (pc - y[ok + c]) ** 2
        d = math.sqrt(d2)
        if d > rest:
            e += 0.5 * P[P_BR_EA] / rest * (d - rest) ** 2
    return e
