"""The QP controller's per-tick assembly (:meth:`heavylift.core.control.qp.controller.QpController.assemble`)
as one compiled kernel.

The arithmetic of a tick is small (the cost H = Jᵀ·W·J is ≈ 5 000 multiply-adds for 19 joints and
15 task rows), but in NumPy it took ≈ 60 calls on 3- to 38-element arrays, each costing its call
overhead (≈ 1–2 µs) and not its arithmetic: ≈ 140 µs of the 340 µs QP tick on kist19 (docs/qp.md,
"Cost of a QP tick"). Written as loops and compiled once by numba (``cache=True``: the machine
code is kept beside this file, so only the first run on a machine pays the compilation), the
same assembly is one call of a few µs. The formulas are those of :mod:`heavylift.core.control.qp.problem`
(whose NumPy functions stay the reference the tests compare against); summation orders differ
from NumPy's BLAS products, so the results agree to rounding (≈ 1e-15 relative), not bit for bit.

Layout of the packed arguments (filled by the controller):

* ``rows``: int64 [left palm's first row, right palm's first row, CoM's first row, 1 if the
  targets' previous velocities are known, 1 if the CoM reference's previous value is known,
  left palm's first orientation row, right palm's first orientation row];
* ``par``: float64 [dt [s], d_0 [m], lift per palm [N], held point mass per palm [kg], load per
  palm in the ZMP rows [N], CoM soft-start factor [-], posture K_p [1/s²], posture K_d [1/s],
  1 if the torque cost is on (some ``tau_w`` > 0) else 0, robot mass [kg], joint speed limit
  [rad/s], horizon [s], g [m/s²], θ_0 [rad], the joints' braking deceleration D [rad/s²] (0: the horizon rule)];
* ``stiffness``: eq. 8's hand stiffness, K_tp [N/m] (3) then K_tp,rot [N·m/rad] (3);
* ``gains``: 3×rows, the task rows' K_p [1/s²], K_d [1/s] and weights;
* ``limits``: 2×n, the springs' torque limit and the joints' torque limit [N·m];
* ``post_w``: n, the posture task's weight per joint (``qp.posture_weight``, times
  ``qp.trunk_posture_factor`` on the mapping's trunk joints);
* ``tau_w``: n, the torque cost's weight per joint, d_j = ``qp.torque_weight`` +
  ``qp.effort_weight``/τ_max,j² [1/(N·m)²]: the cost's term ½·Σ_j d_j·τ_j²(q̈).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from heavylift.core.control.qp.workspace import ROW_FLAGS, SLOT_START

F64 = NDArray[np.float64]


@njit(cache=True)
def braking_limit(distance: float, speed: float, deceleration: float, dt: float,
                  horizon: float) -> float:  # pragma: no cover
    """:func:`heavylift.core.control.qp.problem.braking_limit` for one joint and one stop: the largest q̈
    toward the stop [rad/s²] at distance [rad] and speed toward it [rad/s] that still lets it
    stop in range at ``deceleration`` D [rad/s²] (viability, Del Prete RA-L 2018)."""
    x, v, d = distance, speed, deceleration
    if x == math.inf:
        return math.inf
    b = dt * (2.0 * v + d * dt)
    c = v * v + 2.0 * d * dt * v - 2.0 * d * x
    disc = d * dt * dt * (d * dt * dt - 4.0 * v * dt + 8.0 * x)
    limit = -v / dt
    if disc >= 0.0:
        s = math.sqrt(disc)
        root = -2.0 * c / (b + s) if b > 0.0 else (-b + s) / (2.0 * dt * dt)
        limit = max(limit, root)
    limit = max(limit, -d - (v - math.sqrt(2.0 * d * max(x, 0.0))) / horizon)
    if x < 0.0:
        limit = min(limit, 2.0 * (x - v * horizon) / (horizon * horizon))
    return limit


@njit(cache=True, inline="always")
def _split_dead_band(err: F64, start: int, band: float, stiffness: F64, out: F64) -> None:  # pragma: no cover
    """Move the part of the 3-row error ``err[start:start + 3]`` beyond ``band`` out of it, into the
    spring ``out`` = ``stiffness``·(excess) (0 inside the band)."""
    size = math.sqrt(err[start] * err[start] + err[start + 1] * err[start + 1] + err[start + 2] * err[start + 2])
    for c in range(3):
        out[c] = 0.0
    if size > band:
        share = 1.0 - band / size
        for c in range(3):
            excess = err[start + c] * share
            err[start + c] -= excess
            out[c] = excess * stiffness[c]


@njit(cache=True)
def fill_qp(J: F64, J_prev: F64, q: F64, qdot: F64, err_in: F64, rate_in: F64,
            rows: NDArray[np.int64], par: F64, gains: F64, limits: F64, stiffness: F64,
            post_w: F64, nnr: F64, joint_range: F64, M_dyn: F64, h_dyn: F64, com: F64, palms: F64,
            com_desired: F64, com_prev: F64, v_left: F64, v_right: F64, v_prev: F64, posture: F64,
            err: F64, rate: F64, bias: F64, acc: F64, post: F64, force: F64, moment: F64, spring: F64,
            offset: F64, M: F64, H: F64, f: F64, A: F64, lower: F64, upper: F64,
            tau_w: F64) -> float:  # pragma: no cover
    """Fill the tick's QP in place; returns the palm springs' scale α [-] (:func:`spring_scale`).

    Inputs: J (task rows × n, this tick) and J_prev (last tick's, overwritten with J); q [rad],
    q̇ [rad/s]; eq. 8's task errors and rates (err_in, rate_in); M_dyn [kg·m²], h_dyn [N·m] of
    the fixed-base model; the robot CoM [m], the palm positions (2×3) [m], the CoM reference
    and its last value (overwritten) [m]; the targets' palm velocities and their last values
    (2×3, overwritten) [m/s]; the posture [rad]; nnr (3×k: edge normals' x, y and offsets [m]);
    joint_range (n×2) [rad]; post_w, the posture weight per joint; tau_w, the torque cost's
    weight per joint [1/(N·m)²]. Outputs, as the NumPy
    assembly's attributes: the QP's task errors and rates, J̇·q̇ (bias), the task accelerations
    (acc), the posture acceleration, the palm forces (2×3) [N] and moments beyond θ_0 (2×3)
    [N·m], the spring torques J_pᵀ·f + J_ωᵀ·m [N·m], the torque offset, M_eff, the cost H, f,
    A = [M_eff; G_zmp] and the two-sided bounds (lower, upper; the ZMP rows' lower bounds are
    left as they are: −∞).
    """
    n = q.shape[0]
    n_rows = J.shape[0]
    k = nnr.shape[1]
    left, right, c0 = rows[0], rows[1], rows[2]
    dt, band, lift_each, held, load_each = par[0], par[1], par[2], par[3], par[4]
    soft, post_kp, post_kd, torque_cost = par[5], par[6], par[7], par[8]
    mass, v_lim, horizon, g, rot_band = par[9], par[10], par[11], par[12], par[13]
    decel = par[14]
    starts = (left, right)
    rot_starts = (rows[5], rows[6])

    # J̇·q̇ by a backward difference of the Jacobians [m/s², rad/s²]; the errors and rates copied
    for r in range(n_rows):
        s = 0.0
        for j in range(n):
            s += (J[r, j] - J_prev[r, j]) * qdot[j]
            J_prev[r, j] = J[r, j]
        bias[r] = s * (1.0 / dt)
        err[r] = err_in[r]
        rate[r] = rate_in[r]

    # the palm error beyond the dead band d_0 becomes eq. 8's spring force f = K_tp·(excess),
    # and the orientation error beyond θ_0 eq. 8's rotational spring m = K_tp,rot·(excess)
    for i in range(2):
        _split_dead_band(err, starts[i], band, stiffness[0:3], force[i])
        _split_dead_band(err, rot_starts[i], rot_band, stiffness[3:6], moment[i])

    # base = h + (ε·)g_obj/2 at each palm; spring = J_linᵀ·f; α: the share of the springs that fits
    fits = True
    for j in range(n):
        base = (J[left + 2, j] + J[right + 2, j]) * lift_each + h_dyn[j]
        s = 0.0
        for i in range(2):
            st = starts[i]
            for c in range(3):
                s += force[i, c] * J[st + c, j]
            st = rot_starts[i]
            for c in range(3):
                s += moment[i, c] * J[st + c, j]
        spring[j] = s
        offset[j] = base  # the spring share is added once α is known
        if abs(base + s) > limits[0, j]:
            fits = False
    scale = 1.0
    if not fits:
        found = False
        best = 0.0
        for j in range(n):
            sign = 1.0 if spring[j] > 0 else (-1.0 if spring[j] < 0 else 0.0)
            push = sign * spring[j]
            if push > 1e-12:
                ratio = (limits[0, j] - sign * offset[j]) / push
                if not found or ratio < best:
                    best, found = ratio, True
        if found:
            scale = max(0.0, min(1.0, best))
    for i in range(2):
        for c in range(3):
            force[i, c] *= scale
            moment[i, c] *= scale
        force[i, 2] += lift_each
    for j in range(n):
        offset[j] = spring[j] * scale + offset[j]

    # damp the CoM error's rate (not the CoM velocity), PD task accelerations, the targets' own
    if rows[4]:
        for c in range(3):
            rate[c0 + c] -= (com_desired[c] - com_prev[c]) / dt
    for c in range(3):
        com_prev[c] = com_desired[c]
    for r in range(n_rows):
        acc[r] = gains[0, r] * err[r] - gains[1, r] * rate[r]
    for c in range(3):
        if rows[3]:
            acc[left + c] += (v_left[c] - v_prev[0, c]) / dt
            acc[right + c] += (v_right[c] - v_prev[1, c]) / dt
        v_prev[0, c] = v_left[c]
        v_prev[1, c] = v_right[c]
        acc[c0 + c] *= soft  # eq. 8's CoM soft start (1 after it)
    for j in range(n):
        post[j] = (posture[j] - q[j]) * post_kp - qdot[j] * post_kd

    # M_eff = M + the held object's point masses at the palms: τ += Σ m_h·J_pᵀ(J_p·q̈ + J̇_p·q̇)
    for i in range(n):
        for j in range(n):
            M[i, j] = M_dyn[i, j]
    if held > 0:
        for i in range(n):
            s_off = 0.0
            for p in range(2):
                st = starts[p]
                for c in range(3):
                    s_off += bias[st + c] * J[st + c, i]
            offset[i] += s_off * held
            for j in range(i, n):
                s = 0.0
                for p in range(2):
                    st = starts[p]
                    for c in range(3):
                        s += J[st + c, i] * J[st + c, j]
                M[i, j] += s * held
                if j > i:
                    M[j, i] += s * held

    # the cost: H = Jᵀ·W·J + diag(w_post) (+ MᵀDM), f = −Jᵀ·W·(a − J̇q̇) − w_post∘a_post (+ MᵀD·offset),
    # D = diag(tau_w): ½·Σ_j d_j·τ_j² with τ = M_eff·q̈ + offset
    for i in range(n):
        s_f = 0.0
        for r in range(n_rows):
            s_f += (acc[r] - bias[r]) * (J[r, i] * gains[2, r])
        f[i] = -s_f - post[i] * post_w[i]
        for j in range(i, n):
            s = 0.0
            for r in range(n_rows):
                s += J[r, i] * (J[r, j] * gains[2, r])
            H[i, j] = s
            H[j, i] = s
        H[i, i] += post_w[i]
    if torque_cost > 0:
        for i in range(n):
            s_f = 0.0
            for r in range(n):
                s_f += M[r, i] * (tau_w[r] * offset[r])
            f[i] += s_f
            for j in range(i, n):
                s = 0.0
                for r in range(n):
                    s += M[r, i] * (tau_w[r] * M[r, j])
                H[i, j] += s
                if j > i:
                    H[j, i] += s

    # torque rows: −τ_max − offset ≤ M_eff·q̈ ≤ τ_max − offset
    for i in range(n):
        for j in range(n):
            A[i, j] = M[i, j]
        upper[n + i] = limits[1, i] - offset[i]
        lower[n + i] = -limits[1, i] - offset[i]

    # ZMP rows G·q̈ ≤ b (qp_problem.ZmpRows), G = coefᵀ·J_com, with coef (3×k)
    cx, cy, cz = com[0], com[1], com[2]
    w_l = w_r = load_each
    m0 = -(mass * g * cx + w_l * palms[0, 0] + w_r * palms[1, 0])
    m1 = -(mass * g * cy + w_l * palms[0, 1] + w_r * palms[1, 1])
    m2 = mass * g + w_l + w_r
    for e in range(k):
        k0 = nnr[0, e] * (-mass * cz)
        k1 = nnr[1, e] * (-mass * cz)
        k2 = mass * cx * nnr[0, e] + mass * cy * nnr[1, e] - mass * nnr[2, e]
        for j in range(n):
            A[n + e, j] = k0 * J[c0, j] + k1 * J[c0 + 1, j] + k2 * J[c0 + 2, j]
        upper[2 * n + e] = (m0 * nnr[0, e] + m1 * nnr[1, e] + m2 * nnr[2, e]
                            - (bias[c0] * k0 + bias[c0 + 1] * k1 + bias[c0 + 2] * k2))

    # q̈ bounds: the joint range (the horizon rule, or with D > 0 the braking rule) and the speed
    # limit (qp_problem.joint_acceleration_bounds)
    kk = 2.0 / (horizon * horizon)
    for j in range(n):
        if decel > 0.0:  # the range rule wins over the speed rule where they clash
            rng_high = braking_limit(joint_range[j, 1] - q[j], qdot[j], decel, dt, horizon)
            rng_low = -braking_limit(q[j] - joint_range[j, 0], -qdot[j], decel, dt, horizon)
            low = min(max(rng_low, (-v_lim - qdot[j]) / horizon), rng_high)
            high = max(min(rng_high, (v_lim - qdot[j]) / horizon), rng_low)
        else:
            drift = q[j] + qdot[j] * horizon
            low = max((joint_range[j, 0] - drift) * kk, (-v_lim - qdot[j]) / horizon)
            high = min((joint_range[j, 1] - drift) * kk, (v_lim - qdot[j]) / horizon)
        if low > high:
            low = high = 0.5 * (low + high)
        lower[j] = low
        upper[j] = high
    return scale


@njit(cache=True)
def qp_torques(M: F64, x: F64, offset: F64, low: F64, high: F64, qddot: F64, unsaturated: F64, out: F64,
               saturate: bool) -> bool:  # pragma: no cover
    """τ = M_eff·q̈ + offset [N·m] of a solution ``x`` = q̈ [rad/s²]: False (nothing written) if ``x``
    is not finite; else q̈ into ``qddot``, τ into ``unsaturated`` and, if ``saturate``, τ clipped
    to [low, high] into ``out``."""
    n = x.shape[0]
    for j in range(n):
        if not math.isfinite(x[j]):
            return False
    for i in range(n):
        qddot[i] = x[i]
        s = 0.0
        for j in range(n):
            s += M[i, j] * x[j]
        unsaturated[i] = s + offset[i]
        if saturate:
            out[i] = min(max(unsaturated[i], low[i]), high[i])
    return True


@njit(cache=True, inline="always")
def _slot(ws: F64, index: NDArray[np.int64], i: int) -> F64:  # pragma: no cover
    """Slot ``i`` of the packed workspace (:data:`heavylift.core.control.qp.workspace.SLOTS`), flat."""
    return ws[index[SLOT_START + i]:index[SLOT_START + i + 1]]


@njit(cache=True)
def fill_qp_packed(ws: F64, index: NDArray[np.int64], J: F64, q: F64, qdot: F64, err_in: F64, rate_in: F64,
                   M_dyn: F64, h_dyn: F64, com: F64, palms: F64, com_desired: F64, v_left: F64, v_right: F64,
                   posture: F64) -> float:  # pragma: no cover
    """:func:`fill_qp` on a :class:`~heavylift.core.control.qp.workspace.QpWorkspace` (``ws`` its
    ``data``, ``index`` its ``index``): the controller's own arrays are rebuilt as views of the
    buffer (slot order of :data:`~heavylift.core.control.qp.workspace.SLOTS`), the others are passed as
    they are; the same call of :func:`fill_qp`, so the same arithmetic (bit for bit), with 15
    arguments to check and unbox instead of 39. Returns the palm springs' scale α [-]."""
    n, r, k = index[ROW_FLAGS], index[ROW_FLAGS + 1], index[ROW_FLAGS + 2]
    rows = index[:ROW_FLAGS]
    return fill_qp(J, _slot(ws, index, 7).reshape((r, n)), q, qdot, err_in, rate_in, rows,
                   _slot(ws, index, 0), _slot(ws, index, 1).reshape((3, r)), _slot(ws, index, 2).reshape((2, n)),
                   _slot(ws, index, 3), _slot(ws, index, 4), _slot(ws, index, 5).reshape((3, k)),
                   _slot(ws, index, 6).reshape((n, 2)), M_dyn, h_dyn, com, palms, com_desired,
                   _slot(ws, index, 8), v_left, v_right, _slot(ws, index, 9).reshape((2, 3)), posture,
                   _slot(ws, index, 10), _slot(ws, index, 11), _slot(ws, index, 12), _slot(ws, index, 13),
                   _slot(ws, index, 14), _slot(ws, index, 15).reshape((2, 3)), _slot(ws, index, 16).reshape((2, 3)),
                   _slot(ws, index, 17), _slot(ws, index, 18), _slot(ws, index, 19).reshape((n, n)),
                   _slot(ws, index, 20).reshape((n, n)), _slot(ws, index, 21), _slot(ws, index, 22).reshape((n + k, n)),
                   _slot(ws, index, 23), _slot(ws, index, 24), _slot(ws, index, 26))


@njit(cache=True)
def qp_torques_packed(ws: F64, index: NDArray[np.int64], x: F64, low: F64, high: F64, unsaturated: F64, out: F64,
                      saturate: bool) -> bool:  # pragma: no cover
    """:func:`qp_torques` on the packed workspace (M_eff, offset and q̈ from its slots): τ =
    M_eff·q̈ + offset [N·m] into ``unsaturated`` (and, clipped to [low, high], into ``out`` if
    ``saturate``); False, nothing written, if ``x`` is not finite."""
    n = index[ROW_FLAGS]
    return qp_torques(_slot(ws, index, 19).reshape((n, n)), x, _slot(ws, index, 18), low, high,
                      _slot(ws, index, 25), unsaturated, out, saturate)
