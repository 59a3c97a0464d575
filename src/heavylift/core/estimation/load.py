"""The held load's mass and centre of mass from the base F/T wrench and the robot's own model.

The paper (Sec. 3.2) reads one number, the object's mass, from F_z. The same sensor also measures
M_x and M_y, and the controller's model knows, at every tick, where the robot's own mass is and how
its momentum changes; what the sensor carries beyond that is the load's. With F, M the wrench the
plate exerts on the robot about the sensor origin s (world-aligned axes, as
:func:`heavylift.zmp.zmp_from_wrench` takes it), the momentum theorems of robot + load give

    F = ṗ_rob + m_rob·g·e_z + F_obj,                   F_obj = m_obj·(a_obj + g·e_z)
    M = Ḣ_rob,s + (c_rob − s) × m_rob·g·e_z + M_obj,   M_obj = (c_obj − s) × F_obj

(p_rob: the robot's linear momentum, H_rob,s: its angular momentum about s, both from the encoders
through the model, MuJoCo's ``mj_subtreeVel``; the load's own angular-momentum rate is neglected).
Hence, with mid the palms' midpoint and d = c_obj − mid the load's offset from it,

    m̃_obj = F_obj,z / (g + a_mid,z),    d × F_obj = M_obj − (mid − s) × F_obj,
    d_x = −(d × F_obj)_y / F_obj,z,      d_y = (d × F_obj)_x / F_obj,z          (d_z = 0),

a_mid the palms' midpoint acceleration (the load moves with the palms) and d_z, unobservable from
one wrench, taken as 0 (the palms' height; it multiplies the small horizontal F_obj only). The
offset d is constant while the palms hold the load, so the estimate c_obj = mid + d does not lag
the moving palms. F, M, p, H, the gravity moment, (mid − s) × F_obj and the midpoint velocity all
pass the same first-order lag (cutoff ``cutoff_hz``), so lowpass(F − ṗ) = lowpass(F) − d/dt
lowpass(p): the momentum rates are one-tick differences of low-passed momenta, i.e. of the momenta
of low-passed joint velocities.

Only encoders and the F/T wrench go in: never the simulator's object pose or contact forces.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from heavylift.exceptions import ParameterError
from heavylift.core.model import RobotModel

# ufunc reductions called directly: ndarray.max/.all/.any go through a Python wrapper
# (numpy._core._methods) that costs more than the reduction of a 3- to 19-vector itself
_all = np.logical_and.reduce

__all__ = ["LoadEstimator"]

#: Ticks of (mass, CoM) history kept for :meth:`LoadEstimator.past` (the safety layer's look-back).
HISTORY_TICKS = 2048


def _cross(a: NDArray[np.float64], b: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """out = a × b for 3-vectors (np.cross costs ~20 µs a call, this ~1 µs; Python floats, the
    same IEEE products and differences as NumPy's scalars, without their per-operation cost)."""
    ax, ay, az = a.tolist()
    bx, by, bz = b.tolist()
    out[0] = ay * bz - az * by
    out[1] = az * bx - ax * bz
    out[2] = ax * by - ay * bx


class LoadEstimator:
    """Low-pass, momentum-corrected estimate of the held load's mass [kg] and CoM (x, y) [m].

    The interface follows :class:`heavylift.core.estimation.mass.MassEstimator` (``estimate``, ``frozen``,
    :meth:`freeze`, :meth:`unfreeze`, :meth:`reset`), so the safety layer can hold it on a bad F/T
    sample; :meth:`past` gives the estimate of some ticks ago, the last good one of a stuck sensor.

    Args:
        robot: the controller's own model (its MJCF, masses and base height); the estimator keeps
            its own ``MjData`` on it, so the controller's quantities are not touched.
        cutoff_hz: −3 dB frequency of the low-pass [Hz]; > 0.
        dt: update period [s]; > 0.
        g: gravity acceleration [m/s²]; > 0.
        momentum: subtract the robot's momentum rates ṗ, Ḣ and use the palms' acceleration
            (False: the static formula, the wrench against the robot's weight alone).
        min_mass_kg: below this estimated mass [kg] the CoM is not observable against the sensor
            noise; the estimate is then the palms' midpoint (the paper's assumption).
    """

    def __init__(self, robot: RobotModel, cutoff_hz: float = 2.0, dt: float = 0.001, g: float = 9.81,
                 momentum: bool = True, min_mass_kg: float = 1.0) -> None:
        if not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
            raise ParameterError(f"cutoff_hz must be > 0 and finite, got {cutoff_hz}")
        if not (math.isfinite(dt) and dt > 0):
            raise ParameterError(f"dt must be > 0 and finite, got {dt}")
        if not (math.isfinite(g) and g > 0):
            raise ParameterError(f"g must be > 0 and finite, got {g}")
        if not (math.isfinite(min_mass_kg) and min_mass_kg > 0):
            raise ParameterError(f"min_mass_kg must be > 0 and finite, got {min_mass_kg}")
        self.robot = robot
        self.model = robot.model
        self.data = mujoco.MjData(self.model)
        self.dt = float(dt)
        self.g = float(g)
        self.momentum = bool(momentum)
        self.min_mass_kg = float(min_mass_kg)
        self.robot_mass = robot.mass
        tau = 1.0 / (2.0 * math.pi * cutoff_hz)
        self.alpha = 1.0 - math.exp(-self.dt / tau)  # exact discretisation of the first-order lag
        layout = robot.layout
        self._base = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, layout.base)
        self._ft = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, layout.ft_sites[0])
        if self._ft < 0:
            raise ParameterError(f"{robot.path}: robot model has no site named '{layout.ft_sites[0]}'")
        self._palms = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, layout.palm_sites[s])
                       for s in ("left", "right")]
        self._qadr, self._dadr = robot._qadr, robot._dadr
        # filtered channels, one vector: F (3), M (3), p (3), H_s (3), gravity moment (3), v_mid (3),
        # the load force's moment about the palms' midpoint (3)
        self._state = np.zeros(21)
        self._prev_state = np.zeros(21)
        self._raw = np.zeros(21)
        # views and scratch buffers taken once: the tick's arithmetic writes into them (the same
        # operations as the expressions they replace, without a temporary or a slice each)
        self._raw_force, self._raw_p, self._raw_vmid = self._raw[0:3], self._raw[6:9], self._raw[15:18]
        self._p_rate = np.zeros(3)
        self._force = np.zeros(3)
        self._step = np.zeros(21)
        self._rates = np.zeros(6)
        self._weight = robot.mass * float(g)  # m_rob·g [N]
        self._prev_p = np.zeros(3)
        self._bias = np.zeros(6)
        self._mid = np.zeros(3)
        self._prev_mid = np.zeros(3)
        self._started = False
        self._resume = False
        self._frozen = False
        self._estimate = 0.0
        self._com = np.full(2, np.nan)
        self._tare: list[NDArray[np.float64]] | None = None
        self._sensor = np.zeros(3)
        self._axes = np.eye(3)
        self._history = np.zeros((HISTORY_TICKS, 3))
        self._ticks = 0
        self._view_cache: dict[int, tuple[NDArray[np.float64], ...]] = {}
        #: Residual load wrench of the last tick: F_obj [N], M_obj about s [N·m] (filtered).
        self.load_wrench = np.zeros(6)
        #: Load CoM from the palms' midpoint (x, y) [m] (constant while the palms hold the load).
        self.offset = np.zeros(2)
        #: Palms' midpoint of the last tick (controller's model) [m].
        self.midpoint = np.zeros(3)

    @property
    def estimate(self) -> float:
        """Current load-mass estimate m̃_obj [kg], >= 0."""
        return self._estimate

    @property
    def com(self) -> NDArray[np.float64]:
        """Current load CoM estimate (x, y) in the world frame [m] (a copy)."""
        return self._com.copy()

    @property
    def frozen(self) -> bool:
        """Whether :meth:`update` is holding the estimate."""
        return self._frozen

    @property
    def bias(self) -> NDArray[np.float64]:
        """Wrench offset removed from every reading, F [N] then M [N·m] (0 until :meth:`finish_tare`)."""
        return self._bias.copy()

    def _kinematics(self, q: NDArray[np.float64], qdot: NDArray[np.float64], model_current: bool = False) -> None:
        """Robot momentum and gravity moment about the sensor, palms' midpoint: into ``_raw[6:15]``.

        ``model_current``: the robot model was just updated at this ``q`` (the controller's tick), so
        its poses are reused instead of recomputed (the same MuJoCo calls on the same model and
        ``q``: the same bits); only the velocity terms are computed, on its data, whose ``qvel``,
        ``cvel`` and ``cdof_dot`` are put back to zero afterwards (its ``mj_rne`` must give pure
        gravity torques).
        """
        m = self.model
        if model_current:
            d = self.robot.data
        else:
            d = self.data
            d.qpos[self._qadr] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
        s, c, qvel, cvel, cdof_dot, linvel, angmom, palm_left, palm_right, sensor_axes = self._views(d)
        lever = c - s
        raw = self._raw
        weight = self.robot_mass * self.g
        raw[12], raw[13], raw[14] = lever[1] * weight, -lever[0] * weight, 0.0  # (c − s) × m·g·e_z
        if self.momentum:
            qvel.put(self._dadr, qdot)  # qvel[dadr] = qdot, without the index parsing
            mujoco.mj_comVel(m, d)
            mujoco.mj_subtreeVel(m, d)
            if model_current:  # the model's data back as it was: no velocity anywhere (mj_rne reads cvel, cdof_dot)
                qvel.put(self._dadr, 0.0)
                cvel.fill(0.0)
                cdof_dot.fill(0.0)
            p = self.robot_mass * linvel
            raw[6:9] = p
            _cross(lever, p, raw[9:12])
            raw[9:12] += angmom
        else:
            raw[6:12] = 0.0
        np.multiply(0.5, palm_left + palm_right, out=self._mid)
        self._sensor[:] = s
        self._axes[:] = sensor_axes

    def _views(self, d: mujoco.MjData) -> tuple[NDArray[np.float64], ...]:
        """Views into ``d`` of what :meth:`_kinematics` reads and writes, taken once per MjData (its
        arrays are persistent buffers; an attribute access builds a new array wrapper each time):
        sensor site position, base subtree CoM, qvel, cvel, cdof_dot, base subtree linear velocity
        and angular momentum, the two palm sites' positions, the sensor site's axes (3x3)."""
        views = self._view_cache.get(id(d))
        if views is None:
            base, ft = self._base, self._ft
            views = (d.site_xpos[ft], d.subtree_com[base], d.qvel, d.cvel, d.cdof_dot, d.subtree_linvel[base],
                     d.subtree_angmom[base], d.site_xpos[self._palms[0]], d.site_xpos[self._palms[1]],
                     d.site_xmat[ft].reshape(3, 3))
            self._view_cache[id(d)] = views
        return views

    def start_tare(self) -> None:
        """Begin collecting the bias: nothing may be held until :meth:`finish_tare`."""
        self._tare = []

    def finish_tare(self) -> NDArray[np.float64]:
        """Set the bias from the readings since :meth:`start_tare`, restart the load filters at 0.

        bias = mean(F − m_rob·g·e_z) − Δp/T and mean(M − gravity moment) − ΔH/T over the window
        of length T (momentum theorem: a robot still settling does not pollute the bias).

        Returns:
            The new bias, F [N] then M [N·m].
        """
        if not self._tare:
            raise ParameterError("finish_tare needs at least one update since start_tare")
        rows = np.array(self._tare)
        self._tare = None
        span = len(rows) * self.dt
        bias = np.zeros(6)
        bias[:3] = rows[:, 0:3].mean(axis=0) - (rows[-1, 6:9] - rows[0, 6:9]) / span
        bias[2] -= self.robot_mass * self.g
        bias[3:] = rows[:, 3:6].mean(axis=0) - rows[:, 12:15].mean(axis=0) - (rows[-1, 9:12] - rows[0, 9:12]) / span
        self._bias = bias
        self._started = False  # the filters restart at the next reading, bias removed
        self._estimate = 0.0
        return bias.copy()

    def update(self, q: ArrayLike, qdot: ArrayLike, wrench: ArrayLike, model_current: bool = False) -> float:
        """Feed one tick: encoders q [rad], q̇ [rad/s] (paper order) and the F/T wrench F [N], M [N·m].

        ``model_current``: the robot model (:class:`RobotModel`) was updated at this ``q`` just
        before, as the controller's tick does; its poses are then reused (bit-identical, cheaper).

        Returns:
            The new mass estimate m̃_obj [kg]; while frozen, the held one.
        """
        q = np.asarray(q, dtype=float)
        qdot = np.asarray(qdot, dtype=float)
        if not (_all(np.isfinite(q)) and _all(np.isfinite(qdot))):
            self._record()  # a bad reading the safety layer has not screened: hold, never poison the filter
            return self._estimate
        self._kinematics(q, qdot, model_current)  # encoders are good while a bad wrench holds the estimate
        raw = self._raw
        v_mid = self._raw_vmid  # the palms' midpoint velocity [m/s]
        if self.momentum and self._started:
            np.subtract(self._mid, self._prev_mid, out=v_mid)
            v_mid /= self.dt
        else:
            v_mid[:] = 0.0
        self._prev_mid[:] = self._mid
        p_rate = self._p_rate  # the robot's momentum rate ṗ, tick to tick [N]
        if self._started:
            np.subtract(self._raw_p, self._prev_p, out=p_rate)
            p_rate /= self.dt
        else:
            p_rate[:] = 0.0
        self._prev_p[:] = self._raw_p
        if self._frozen:
            self._record()
            return self._estimate
        w = np.asarray(wrench, dtype=float)
        if not _all(np.isfinite(w)):
            self._record()
            return self._estimate
        axes = self._axes  # sensor frame to world (the fixed-base model's)
        raw[0:3] = axes @ w[:3]
        raw[3:6] = axes @ w[3:6]
        if self._tare is not None:
            self._tare.append(raw.copy())
        raw[0:6] -= self._bias
        # (mid − s) × F_obj, tick by tick: the load's moment about the palms' midpoint follows from
        # the filtered moments without the filter's lag of the moving palms (the offset is constant)
        force = np.subtract(self._raw_force, p_rate, out=self._force)
        force[2] -= self._weight
        _cross(self._mid - self._sensor, force, raw[18:21])
        state, prev = self._state, self._prev_state
        prev[:] = state
        if not self._started:
            state[:] = raw
            state[0:6] = (0.0, 0.0, self.robot_mass * self.g, 0.0, 0.0, 0.0)  # nothing held
            state[3:6] = raw[12:15]
            state[18:21] = 0.0
            prev[:] = state
            self._started = True
        else:
            step = np.subtract(raw, state, out=self._step)
            step *= self.alpha
            state += step  # state += α·(raw − state)
            if self._resume:  # after a hold: the momenta restart here, the wrench filter goes on
                state[6:12], state[15:18] = raw[6:12], raw[15:18]
                prev[6:12], prev[15:18] = raw[6:12], raw[15:18]
                self._resume = False
        rate = np.subtract(state[6:12], prev[6:12], out=self._rates)  # the momenta's rates ṗ, Ḣ (filtered)
        rate /= self.dt
        load = self.load_wrench
        load[0:3] = state[0:3] - rate[0:3]
        load[2] -= self._weight
        load[3:6] = state[3:6] - rate[3:6] - state[12:15]
        accel_z = (state[17] - prev[17]) / self.dt  # the palms' midpoint's vertical acceleration
        mass = load[2] / (self.g + accel_z)
        self._estimate = mass if mass > 0.0 else 0.0
        self.midpoint[:] = self._mid
        if self._estimate >= self.min_mass_kg:
            # d × F_obj = M_obj − (mid − s) × F_obj, d = c_obj − mid with d_z = 0 (the palms' height)
            rel = load[3:6] - state[18:21]
            self.offset[0] = -rel[1] / load[2]
            self.offset[1] = rel[0] / load[2]
            self._com[:] = self._mid[:2] + self.offset
        else:
            self._com[:] = self._mid[:2]
        self._record()
        return self._estimate

    def _record(self) -> None:
        row = self._history[self._ticks % HISTORY_TICKS]
        row[0] = self._estimate
        row[1:] = self._com
        self._ticks += 1

    def past(self, ticks: int) -> tuple[float, NDArray[np.float64]]:
        """The (mass [kg], CoM (x, y) [m]) estimate ``ticks`` updates ago (0: the last one).

        Before the first update, or further back than kept, the start: 0 kg at no CoM (NaN).
        """
        if ticks < 0 or ticks >= min(self._ticks, HISTORY_TICKS):
            return 0.0, np.full(2, np.nan)
        row = self._history[(self._ticks - 1 - ticks) % HISTORY_TICKS]
        return float(row[0]), row[1:].copy()

    def freeze(self, value: float | None = None, com: ArrayLike | None = None) -> None:
        """Hold the estimate until :meth:`unfreeze`: at its current value, or at ``value`` [kg] and
        ``com`` (x, y) [m] (the last good estimate, e.g. from :meth:`past`)."""
        if value is not None:
            if not math.isfinite(value) or value < 0:
                raise ParameterError(f"a frozen mass estimate must be finite and >= 0, got {value}")
            self._estimate = float(value)
        if com is not None:
            held = np.asarray(com, dtype=float)
            if held.shape != (2,):
                raise ParameterError(f"a frozen load CoM must be (x, y), got shape {held.shape}")
            self._com[:] = held
        self._frozen = True

    def unfreeze(self) -> None:
        """Resume from the held filter state; the momentum rates restart at the next tick."""
        if self._frozen:
            self._resume = True
        self._frozen = False

    def reset(self) -> None:
        """Back to the start of a lift: nothing held, filters restart, not frozen; the bias stays."""
        self._started = False
        self._resume = False
        self._frozen = False
        self._estimate = 0.0
        self._com[:] = np.nan

    def __repr__(self) -> str:
        return (f"LoadEstimator(mass={self._estimate:.3f} kg, com={self._com.round(4).tolist()} m, "
                f"momentum={self.momentum}, frozen={self._frozen})")
