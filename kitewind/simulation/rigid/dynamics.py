"""Compiled equations of motion: rigid kite, three point-mass tethers, three drums.

State vector (flat, float64)
----------------------------
``[0:3]`` kite centre of mass ``x_g`` (ground frame) [m]; ``[3:6]`` body-frame velocity
``v_k`` [m/s]; ``[6:10]`` attitude quaternion ``q`` (scalar first, body -> ground); ``[10:13]``
body rates ``omega_k`` [rad/s]; then, for each line ``j`` (0 main, 1 left control, 2 right
control) and each free node ``i = 1 .. n-1``: position (3) and velocity (3), ground frame;
last the three drums' paid-out lengths and rates ``(L_j, dL_j/dt)``.

Equations (paper, "Kite Model and Aerodynamics")
-----------------------------------------------
``dv_k/dt = F/m + v_k x omega_k``, ``dx_g/dt = T_gk(q) v_k``, ``dq/dt = E(q) omega_k / 2``,
``J domega_k/dt = M_k + (J omega_k) x omega_k``, with ``F``, ``M_k`` the aerodynamic
(:mod:`.aero`), tether and gravity forces and moments in body axes.

Tethers
-------
Each line of unstretched length ``L_j`` is ``n`` equal segments of rest length ``l = L_j/n``
between the fixed drum exit (node 0), ``n - 1`` point masses ``mu l`` and the line's
attachment point on the kite (node ``n``). Segments are spring-dampers that carry tension
only: ``T = EA/l (|d| - l) + c/l (d|d|/dt - dl/dt)``, clipped at zero, so stiffness and
damping scale with the segment length as in the paper. Aerodynamic drag of each segment,
``1/2 rho d c_D l |v_perp| v_perp`` from the wind at the segment and its velocity (normal
component only), and the segment's weight are split over its two end nodes; the kite carries
half of its last segments' mass. The rest length follows the drum: reeling changes ``l``,
nodes are neither added nor removed (as in Fechner et al. 2015).

Drums
-----
``J_j d^2L_j/dt^2 / R_j = R_j T_0j - tau_j - tau_f(omega_j)``, friction
``tau_f = c_v omega + tau_c tanh(omega / 0.05 rad/s)``. The main drum's motor torque
``tau_0`` follows the winch mode: 0 = reel-out torque law ``R clip(k v|v|, T_min, T_max)``,
1 = speed law (tension feed-forward plus proportional speed loop to ``v_set``, time constant
``tau_v``), 2 = locked, 3 = free (no motor). The control drums are coupled to the main drum:
their motors track ``L_0 + Delta_j`` (a second-order servo with natural frequency
``omega_c``), so steering and depower are set by the offsets ``Delta_j``.

The wind is evaluated at the kite and every node at the start of each step and held over
the Runge-Kutta stages (4th order, fixed step).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..wind import velocity_kernel
from .aero import lookup

# --- parameter vector layout -------------------------------------------------------------
P_N = 0          # segments per line
P_MK = 1         # kite mass [kg]
P_JX = 2         # inertia about body x, y, z and the xz product [kg m^2]
P_JY = 3
P_JZ = 4
P_JXZ = 5
P_RHO = 6        # air density [kg/m^3]
P_AREA = 7       # kite reference area [m^2]
P_SPAN = 8       # span [m]
P_CHORD = 9      # chord [m]
P_G = 10         # gravity [m/s^2]
P_AERO = 11      # scale of kite aerodynamics (0: off)
P_TDRAG = 12     # scale of tether drag (0: off)
P_TDAMP = 13     # scale of tether structural damping (0: off)
P_STEER = 14     # steering input u (aero control terms) [-]
P_DEPOWER = 15   # depower input p (aero control terms) [-]
P_LINE = 20      # per-line block start
P_LSTRIDE = 10
L_MU, L_EA, L_C, L_D, L_CD, L_R, L_J, L_TC, L_CV = range(9)
P_MODE = 50      # main winch mode (0 torque law, 1 speed law, 2 locked, 3 free)
P_KRO = 51       # reel-out law k [N s^2/m^2]
P_TMIN = 52      # reel-out law minimum tension [N]
P_TMAX = 53      # reel-out law maximum tension [N]
P_VSET = 54      # speed-law set point [m/s]
P_TAUV = 55      # speed-loop time constant [s]
P_TAUMAX = 56    # main motor torque limit [N m]
P_CW = 57        # control-drum servo natural frequency [rad/s]
P_CZ = 58        # control-drum servo damping ratio [-]
P_DL = 59        # left control-line offset Delta_1 [m]
P_DR = 60        # right control-line offset Delta_2 [m]
P_CMODE = 61     # control drums: 0 servo, 2 locked, 3 free
P_CTAUMAX = 62   # control motor torque limit [N m]
P_FIXKITE = 63   # 1: the kite is held fixed (tether-only tests)
P_SIZE = 64

# --- diagnostics vector layout -----------------------------------------------------------
D_T0 = 0         # [0:3] tension at the ground, per line [N]
D_TK = 3         # [3:6] tension at the kite, per line [N]
D_ACC = 6        # [6:9] kinematic kite acceleration, ground frame [m/s^2]
D_TAU = 9        # [9:12] motor torques of the three drums [N m]
D_ALPHA = 12
D_BETA = 13
D_VA = 14        # airspeed [m/s]
D_CL = 15
D_CD = 16
D_SIZE = 17

KITE_SIZE = 13


@numba.njit(cache=True)
def state_size(n: int) -> int:
    """Length of the state vector for ``n`` segments per line."""
    return KITE_SIZE + 3 * (n - 1) * 6 + 6


@numba.njit(cache=True)
def node_index(n: int, line: int, node: int) -> int:
    """Offset of free node ``node`` (1 .. n-1) of ``line`` in the state vector."""
    return KITE_SIZE + (line * (n - 1) + node - 1) * 6


@numba.njit(cache=True)
def drum_index(n: int, line: int) -> int:
    """Offset of drum ``line``'s ``(L, dL/dt)`` in the state vector."""
    return KITE_SIZE + 3 * (n - 1) * 6 + 2 * line


@numba.njit(cache=True, inline="always")
def _rot(q, R):
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    R[0, 0] = 1 - 2 * (q2 * q2 + q3 * q3)
    R[0, 1] = 2 * (q1 * q2 - q0 * q3)
    R[0, 2] = 2 * (q1 * q3 + q0 * q2)
    R[1, 0] = 2 * (q1 * q2 + q0 * q3)
    R[1, 1] = 1 - 2 * (q1 * q1 + q3 * q3)
    R[1, 2] = 2 * (q2 * q3 - q0 * q1)
    R[2, 0] = 2 * (q1 * q3 - q0 * q2)
    R[2, 1] = 2 * (q2 * q3 + q0 * q1)
    R[2, 2] = 1 - 2 * (q1 * q1 + q2 * q2)


@numba.njit(cache=True)
def rotation(q):
    """Body-to-ground rotation matrix ``T_gk(q)`` of a unit quaternion (scalar first)."""
    R = np.empty((3, 3))
    _rot(q, R)
    return R


@numba.njit(cache=True)
def rhs(y, wind, P, attach, exits, a0, da, b0, db, tab, ctrl, damp, dy, diag):
    """Time derivative ``dy`` of state ``y``; fills ``diag`` (see ``D_*``).

    ``wind`` (1 + 3 n, 3) holds the wind at the kite, at every free node and at the middle of
    each line's first segment (:func:`_wind_at_nodes`).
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
    # kite translational mass: kite + half of each last segment
    mk = P[P_MK]
    for j in range(3):
        b = P_LINE + j * P_LSTRIDE
        mk += 0.5 * P[b + L_MU] * y[drum_index(n, j)] / n
    fg = np.zeros(3)       # force on the kite, ground frame
    mb = np.zeros(3)       # moment on the kite, body frame
    for k in range(y.shape[0]):
        dy[k] = 0.0
    main_acc = 0.0
    for j in range(3):
        b = P_LINE + j * P_LSTRIDE
        mu = P[b + L_MU]
        ea = P[b + L_EA]
        cdamp = P[b + L_C] * P[P_TDAMP]
        dia = P[b + L_D]
        cdt = P[b + L_CD] * P[P_TDRAG]
        di = drum_index(n, j)
        length = y[di]
        ldot = y[di + 1]
        l0 = length / n
        l0dot = ldot / n
        kseg = ea / l0
        cseg = cdamp / l0
        mnode = mu * l0
        # attachment point on the kite (node n), ground frame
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
        fax = 0.0  # force on the attachment point (ground frame)
        fay = 0.0
        faz = 0.0
        t_ground = 0.0
        t_kite = 0.0
        for s in range(n):
            # lower node s, upper node s+1
            if s == 0:
                x0 = exits[j, 0]
                y0 = exits[j, 1]
                z0 = exits[j, 2]
                u0 = 0.0
                v0 = 0.0
                w0 = 0.0
                # the first segment's wind is the wind at its midpoint, counted twice below
                # (see _wind_at_nodes)
                im = 1 + 3 * (n - 1) + j
                wx0 = wind[im, 0]
                wy0 = wind[im, 1]
                wz0 = wind[im, 2]
            else:
                o = node_index(n, j, s)
                x0 = y[o]
                y0 = y[o + 1]
                z0 = y[o + 2]
                u0 = y[o + 3]
                v0 = y[o + 4]
                w0 = y[o + 5]
                iw = 1 + j * (n - 1) + s - 1
                wx0 = wind[iw, 0]
                wy0 = wind[iw, 1]
                wz0 = wind[iw, 2]
            if s == n - 1:
                x1 = pax
                y1 = pay
                z1 = paz
                u1 = vax
                v1 = vay
                w1 = vaz
                wx1 = wind[0, 0]
                wy1 = wind[0, 1]
                wz1 = wind[0, 2]
            else:
                o = node_index(n, j, s + 1)
                x1 = y[o]
                y1 = y[o + 1]
                z1 = y[o + 2]
                u1 = y[o + 3]
                v1 = y[o + 4]
                w1 = y[o + 5]
                iw = 1 + j * (n - 1) + s
                wx1 = wind[iw, 0]
                wy1 = wind[iw, 1]
                wz1 = wind[iw, 2]
            if s == 0:
                wx1 = wx0
                wy1 = wy0
                wz1 = wz0
            dx = x1 - x0
            dyy = y1 - y0
            dz = z1 - z0
            dist = math.sqrt(dx * dx + dyy * dyy + dz * dz)
            ex = dx / dist
            ey = dyy / dist
            ez = dz / dist
            dvx = u1 - u0
            dvy = v1 - v0
            dvz = w1 - w0
            rate = dvx * ex + dvy * ey + dvz * ez - l0dot
            tension = kseg * (dist - l0) + cseg * rate
            if tension < 0.0:
                tension = 0.0
            if s == 0:
                t_ground = tension
            if s == n - 1:
                t_kite = tension
            fx = tension * ex
            fy = tension * ey
            fz = tension * ez
            # drag on the segment (normal component of the apparent wind)
            ax_ = 0.5 * (wx0 + wx1) - 0.5 * (u0 + u1)
            ay_ = 0.5 * (wy0 + wy1) - 0.5 * (v0 + v1)
            az_ = 0.5 * (wz0 + wz1) - 0.5 * (w0 + w1)
            along = ax_ * ex + ay_ * ey + az_ * ez
            px_ = ax_ - along * ex
            py_ = ay_ - along * ey
            pz_ = az_ - along * ez
            vp = math.sqrt(px_ * px_ + py_ * py_ + pz_ * pz_)
            kd = 0.25 * rho * dia * cdt * dist * vp  # half of 1/2 rho d cD l |v|
            dfx = kd * px_
            dfy = kd * py_
            dfz = kd * pz_
            # lower node gets +T e, upper node -T e; each gets half the drag and weight
            if s > 0:
                o = node_index(n, j, s)
                dy[o + 3] += fx + dfx
                dy[o + 4] += fy + dfy
                dy[o + 5] += fz + dfz
            if s < n - 1:
                o = node_index(n, j, s + 1)
                dy[o + 3] += -fx + dfx
                dy[o + 4] += -fy + dfy
                dy[o + 5] += -fz + dfz
            else:
                fax += -fx + dfx
                fay += -fy + dfy
                faz += -fz + dfz
        # free nodes: kinematics and acceleration (gravity on the node mass)
        for i in range(1, n):
            o = node_index(n, j, i)
            dy[o] = y[o + 3]
            dy[o + 1] = y[o + 4]
            dy[o + 2] = y[o + 5]
            dy[o + 3] = dy[o + 3] / mnode
            dy[o + 4] = dy[o + 4] / mnode
            dy[o + 5] = dy[o + 5] / mnode - g
        fg[0] += fax
        fg[1] += fay
        fg[2] += faz
        # moment about the centre of mass, body frame: r x (R^T f)
        fbx = R[0, 0] * fax + R[1, 0] * fay + R[2, 0] * faz
        fby = R[0, 1] * fax + R[1, 1] * fay + R[2, 1] * faz
        fbz = R[0, 2] * fax + R[1, 2] * fay + R[2, 2] * faz
        mb[0] += r[1] * fbz - r[2] * fby
        mb[1] += r[2] * fbx - r[0] * fbz
        mb[2] += r[0] * fby - r[1] * fbx
        diag[D_T0 + j] = t_ground
        diag[D_TK + j] = t_kite
        # drums
        rd = P[b + L_R]
        jd = P[b + L_J]
        omd = ldot / rd
        tau_f = P[b + L_CV] * omd + P[b + L_TC] * math.tanh(omd / 0.05)
        lddot = 0.0
        tau = 0.0
        if j == 0:
            mode = int(P[P_MODE])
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
            else:
                lddot = 0.0
            main_acc = lddot
        else:
            cmode = int(P[P_CMODE])
            l_main = y[drum_index(n, 0)]
            v_main = y[drum_index(n, 0) + 1]
            offset = P[P_DL] if j == 1 else P[P_DR]
            if cmode == 0:
                wc = P[P_CW]
                acc_des = (main_acc + wc * wc * (l_main + offset - length)
                           + 2.0 * P[P_CZ] * wc * (v_main - ldot))
                tau = rd * t_ground - jd * acc_des / rd
                if tau > P[P_CTAUMAX]:
                    tau = P[P_CTAUMAX]
                if tau < -P[P_CTAUMAX]:
                    tau = -P[P_CTAUMAX]
                lddot = rd * (rd * t_ground - tau - tau_f) / jd
            elif cmode == 3:
                lddot = rd * (rd * t_ground - tau_f) / jd
            else:
                lddot = 0.0
        diag[D_TAU + j] = tau
        dy[di] = ldot
        dy[di + 1] = lddot
    wing_dynamics(y, vb, om, vg, R, wind, fg, mb, mk, P, a0, da, b0, db, tab, ctrl, damp, dy,
                  diag)


@numba.njit(cache=True)
def wing_dynamics(y, vb, om, vg, R, wind, fg, mb, mk, P, a0, da, b0, db, tab, ctrl, damp,
                  dy, diag):
    """The wing's rigid-body derivatives ``dy[0:13]`` and its diagnostics, shared by both
    topologies: aerodynamics from the tables, plus ``fg`` (force on the wing from its lines,
    ground frame) and ``mb`` (their moment, body frame) and gravity on the mass ``mk``.
    ``wind[0]`` is the wind at the wing.
    """
    g = P[P_G]
    rho = P[P_RHO]
    q = y[6:10]
    wkx = wind[0, 0]
    wky = wind[0, 1]
    wkz = wind[0, 2]
    # velocity relative to the air, body frame: v_k - R^T w
    ux = vb[0] - (R[0, 0] * wkx + R[1, 0] * wky + R[2, 0] * wkz)
    uy = vb[1] - (R[0, 1] * wkx + R[1, 1] * wky + R[2, 1] * wkz)
    uz = vb[2] - (R[0, 2] * wkx + R[1, 2] * wky + R[2, 2] * wkz)
    va = math.sqrt(ux * ux + uy * uy + uz * uz)
    fab = np.zeros(3)
    mab = np.zeros(3)
    coef = np.zeros(6)
    alpha = 0.0
    beta = 0.0
    if va > 1e-6 and P[P_AERO] != 0.0:
        alpha = math.atan2(uz, ux)
        sb = uy / va
        if sb > 1.0:
            sb = 1.0
        if sb < -1.0:
            sb = -1.0
        beta = math.asin(sb)
        lookup(a0, da, b0, db, tab, ctrl, alpha, beta, P[P_STEER], P[P_DEPOWER], coef)
        qa = 0.5 * rho * va * va * P[P_AREA] * P[P_AERO]
        # lift direction: y_b x v_hat (perpendicular to the airflow and to y_b, "up")
        lx = uz
        lz = -ux
        ln = math.sqrt(lx * lx + lz * lz)
        if ln > 1e-9:
            lx /= ln
            lz /= ln
        fab[0] = qa * (coef[0] * lx - coef[1] * ux / va)
        fab[1] = qa * (coef[2] - coef[1] * uy / va)
        fab[2] = qa * (coef[0] * lz - coef[1] * uz / va)
        span = P[P_SPAN]
        chord = P[P_CHORD]
        mab[0] = qa * span * (coef[3] + damp[0] * om[0] * span / (2 * va))
        mab[1] = qa * chord * (coef[4] + damp[1] * om[1] * chord / (2 * va))
        mab[2] = qa * span * (coef[5] + damp[2] * om[2] * span / (2 * va))
    # total body force: aero + R^T (tether + gravity)
    fgz = fg[2] - mk * g
    fbx = fab[0] + R[0, 0] * fg[0] + R[1, 0] * fg[1] + R[2, 0] * fgz
    fby = fab[1] + R[0, 1] * fg[0] + R[1, 1] * fg[1] + R[2, 1] * fgz
    fbz = fab[2] + R[0, 2] * fg[0] + R[1, 2] * fg[1] + R[2, 2] * fgz
    # dv_k/dt = F/m + v_k x omega_k
    dy[3] = fbx / mk + (vb[1] * om[2] - vb[2] * om[1])
    dy[4] = fby / mk + (vb[2] * om[0] - vb[0] * om[2])
    dy[5] = fbz / mk + (vb[0] * om[1] - vb[1] * om[0])
    dy[0] = vg[0]
    dy[1] = vg[1]
    dy[2] = vg[2]
    # dq/dt = E(q) omega / 2
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    dy[6] = 0.5 * (-q1 * om[0] - q2 * om[1] - q3 * om[2])
    dy[7] = 0.5 * (q0 * om[0] - q3 * om[1] + q2 * om[2])
    dy[8] = 0.5 * (q3 * om[0] + q0 * om[1] - q1 * om[2])
    dy[9] = 0.5 * (-q2 * om[0] + q1 * om[1] + q0 * om[2])
    # J domega/dt = M + (J omega) x omega, J with an xz product of inertia
    jx = P[P_JX]
    jy = P[P_JY]
    jz = P[P_JZ]
    jxz = P[P_JXZ]
    hx = jx * om[0] - jxz * om[2]
    hy = jy * om[1]
    hz = -jxz * om[0] + jz * om[2]
    mx = mb[0] + mab[0] + (hy * om[2] - hz * om[1])
    my = mb[1] + mab[1] + (hz * om[0] - hx * om[2])
    mz = mb[2] + mab[2] + (hx * om[1] - hy * om[0])
    det = jx * jz - jxz * jxz
    dy[10] = (jz * mx + jxz * mz) / det
    dy[11] = my / jy
    dy[12] = (jxz * mx + jx * mz) / det
    # kinematic acceleration in the ground frame: R (dv/dt + omega x v) = R F / m
    diag[D_ACC + 0] = (R[0, 0] * fbx + R[0, 1] * fby + R[0, 2] * fbz) / mk
    diag[D_ACC + 1] = (R[1, 0] * fbx + R[1, 1] * fby + R[1, 2] * fbz) / mk
    diag[D_ACC + 2] = (R[2, 0] * fbx + R[2, 1] * fby + R[2, 2] * fbz) / mk
    if P[P_FIXKITE] != 0.0:
        for k in range(KITE_SIZE):
            dy[k] = 0.0
    diag[D_ALPHA] = alpha
    diag[D_BETA] = beta
    diag[D_VA] = va
    diag[D_CL] = coef[0]
    diag[D_CD] = coef[1]


@numba.njit(cache=True)
def _wind_at_nodes(t, y, n, wind, wargs, exits):
    """The wind at the kite (row 0), at each line's free nodes, and at the midpoint of each
    line's first segment (rows ``1 + 3 (n - 1) + j``).

    A segment's drag sees the mean of its two nodes' winds, but the node at the drum exit
    has none (a sheared wind vanishes at the ground), so the first segment would see half
    of its upper node's wind where the wind at its middle is ``(1/2)^alpha`` of it: with 8
    segments and alpha = 1/7 that took 10 % off the line's drag moment about the kite
    (the ground angle's sag), against 0.8 % with the midpoint's wind. (With one segment
    per line the midpoint is taken to the kite's centre, not to the line's attachment
    point: a few metres on a line of hundreds.)
    """
    wx, wy, wz = velocity_kernel(t, y[0], y[1], y[2], *wargs)
    wind[0, 0] = wx
    wind[0, 1] = wy
    wind[0, 2] = wz
    for j in range(3):
        for i in range(1, n):
            o = node_index(n, j, i)
            iw = 1 + j * (n - 1) + i - 1
            wx, wy, wz = velocity_kernel(t, y[o], y[o + 1], y[o + 2], *wargs)
            wind[iw, 0] = wx
            wind[iw, 1] = wy
            wind[iw, 2] = wz
        if n > 1:
            o = node_index(n, j, 1)
            px, py, pz = y[o], y[o + 1], y[o + 2]
        else:
            px, py, pz = y[0], y[1], y[2]
        im = 1 + 3 * (n - 1) + j
        wx, wy, wz = velocity_kernel(t, 0.5 * (exits[j, 0] + px), 0.5 * (exits[j, 1] + py),
                                     0.5 * (exits[j, 2] + pz), *wargs)
        wind[im, 0] = wx
        wind[im, 1] = wy
        wind[im, 2] = wz


@numba.njit(cache=True)
def integrate(y, t, dt, steps, P, attach, exits, a0, da, b0, db, tab, ctrl, damp, wargs,
              diag):
    """Advance ``y`` in place by ``steps`` RK4 steps of ``dt`` from time ``t``.

    Returns the end time; ``diag`` holds the diagnostics at the end state. Raises
    nothing: a non-finite state is left for the caller to detect.
    """
    n = int(P[P_N])
    m = y.shape[0]
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    tmp = np.empty(m)
    wind = np.empty((1 + 3 * (n - 1) + 3, 3))
    for _ in range(steps):
        _wind_at_nodes(t + 0.5 * dt, y, n, wind, wargs, exits)
        rhs(y, wind, P, attach, exits, a0, da, b0, db, tab, ctrl, damp, k1, diag)
        for i in range(m):
            tmp[i] = y[i] + 0.5 * dt * k1[i]
        rhs(tmp, wind, P, attach, exits, a0, da, b0, db, tab, ctrl, damp, k2, diag)
        for i in range(m):
            tmp[i] = y[i] + 0.5 * dt * k2[i]
        rhs(tmp, wind, P, attach, exits, a0, da, b0, db, tab, ctrl, damp, k3, diag)
        for i in range(m):
            tmp[i] = y[i] + dt * k3[i]
        rhs(tmp, wind, P, attach, exits, a0, da, b0, db, tab, ctrl, damp, k4, diag)
        for i in range(m):
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        qn = math.sqrt(y[6] ** 2 + y[7] ** 2 + y[8] ** 2 + y[9] ** 2)
        for i in range(6, 10):
            y[i] /= qn
        t += dt
    # diagnostics at the end state
    _wind_at_nodes(t, y, n, wind, wargs, exits)
    rhs(y, wind, P, attach, exits, a0, da, b0, db, tab, ctrl, damp, k1, diag)
    return t


@numba.njit(cache=True)
def energy(y, P, attach, exits):
    """Mechanical energy (kinetic + gravitational + elastic + drums) of state ``y``. [J]"""
    n = int(P[P_N])
    g = P[P_G]
    R = np.empty((3, 3))
    _rot(y[6:10], R)
    mk = P[P_MK]
    e = 0.0
    for j in range(3):
        b = P_LINE + j * P_LSTRIDE
        length = y[drum_index(n, j)]
        ldot = y[drum_index(n, j) + 1]
        mk += 0.5 * P[b + L_MU] * length / n
        e += 0.5 * P[b + L_J] * (ldot / P[b + L_R]) ** 2
    vb = y[3:6]
    om = y[10:13]
    e += 0.5 * mk * (vb[0] ** 2 + vb[1] ** 2 + vb[2] ** 2) + mk * g * y[2]
    e += 0.5 * (P[P_JX] * om[0] ** 2 + P[P_JY] * om[1] ** 2 + P[P_JZ] * om[2] ** 2
                - 2.0 * P[P_JXZ] * om[0] * om[2])
    for j in range(3):
        b = P_LINE + j * P_LSTRIDE
        length = y[drum_index(n, j)]
        l0 = length / n
        mnode = P[b + L_MU] * l0
        kseg = P[b + L_EA] / l0
        r = attach[j]
        pa = np.empty(3)
        for c in range(3):
            pa[c] = y[c] + R[c, 0] * r[0] + R[c, 1] * r[1] + R[c, 2] * r[2]
        prev = exits[j].copy()
        for s in range(n):
            if s < n - 1:
                o = node_index(n, j, s + 1)
                cur = y[o:o + 3]
                e += 0.5 * mnode * (y[o + 3] ** 2 + y[o + 4] ** 2 + y[o + 5] ** 2)
                e += mnode * g * y[o + 2]
            else:
                cur = pa
            d = math.sqrt((cur[0] - prev[0]) ** 2 + (cur[1] - prev[1]) ** 2
                          + (cur[2] - prev[2]) ** 2)
            if d > l0:
                e += 0.5 * kseg * (d - l0) ** 2
            prev = cur.copy()
    return e
