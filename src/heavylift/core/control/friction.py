"""Joint friction: the plant's static and kinetic friction, and the controller's compensator.

The paper's robot experiment (Sec. 5, Figs. 10–11) found "sections where the robot CoM does not
reach the desired position because of the static friction and kinetic friction", and its
controller is a "PD controller with gravity and friction compensator" (Sec. 3.3). This module
gives the simulated plant that friction and the controller that compensator.

Friction model, per joint (a Stribeck curve, e.g. Armstrong-Hélouvry et al., Automatica 1994):

    level(q̇) = τ_c + (τ_s − τ_c)·exp(−(q̇/v_s)²)           [N·m]
    τ_f     = −level(q̇)·sign(q̇) − b·q̇                     (while the joint slips)
    |τ_f|  ≤ τ_s, q̇ = 0                                   (while it sticks)

τ_s is the static (breakaway) torque, τ_c the kinetic Coulomb level, b the viscous coefficient and
v_s the Stribeck (breakaway) velocity. In the plant the dry part is MuJoCo's joint
``frictionloss``: a constraint solved together with contacts and limits, so a joint whose net
torque stays below the level is held still (no velocity-sign chattering, no creep beyond a solver
regularisation we set tight), and it slips once the net torque exceeds it. The level is updated
every tick from the joint's speed (:meth:`PlantFriction.update`), which turns MuJoCo's constant
dry friction into the breakaway-then-drop Stribeck curve. The viscous part adds to the MJCF's
joint ``damping`` (integrated implicitly, hence stable at any b).

Defaults (:data:`DEFAULT_STATIC_PCT` …) are given as % of each joint's torque limit, the peak
torque of its actuator, because harmonic-drive friction scales with the size of the drive. A
compact 100:1 harmonic drive needs about 1.5–4 N·m to be back-driven with no load (Harmonic
Drive's CSF/CSD engineering data list it as "starting" and "back-driving torque"; the figure is
quoted e.g. at tendonkindle.com/blog/backdrivability-design), against rated torques of a few tens
of N·m: roughly 5–15 % of rated. Identified robot joints (e.g. Bittencourt et al., IROS 2010;
Wolf & Iskandar, DLR, on the harmonic drives of the humanoid David) show Coulomb levels of a few
% of rated torque. With peak torque 2–3 times the rated one, our defaults of 3 % of the limit for
breakaway (15 N·m at the 500 N·m waist pitch, 9 N·m at a shoulder, 1.8 N·m at a wrist) and 2 %
for the kinetic Coulomb level are 6–9 % and 4–6 % of rated: the middle of those figures, not
their worst case. The breakaway 1.5 times the Coulomb level and v_s = 0.02 rad/s (2 rad/s at the
motor of a 100:1 drive) are typical Stribeck-model values, chosen, not measured. All of them are
scenario data (``friction:``), not constants.

Compensator (:class:`FrictionCompensator`): the identified model, scaled by ``scale`` < 1 and
added to eq. 8's torque. While a joint slips it feeds forward its kinetic friction along q̇;
while it sticks it cannot know which way the joint is about to move, so it pushes along the net
torque it is applying to it: eq. 8's τ less the weights it holds, the robot's own g_rob and the
estimated object's (m̃_obj·g shared by the palms, whatever ε is: the base F/T measures the
load the hands carry, also while the springs alone hold it before ε ramps in).
Because ``scale`` < 1 the compensator alone never exceeds a joint's true breakaway torque: it
cannot start a joint the controller does not drive, nor keep one moving, nor chatter one in place.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.exceptions import ParameterError

if TYPE_CHECKING:
    from heavylift.core.model import RobotModel

#: Breakaway (static) friction, % of each joint's torque limit.
DEFAULT_STATIC_PCT = 3.0
#: Kinetic Coulomb friction, % of each joint's torque limit.
DEFAULT_COULOMB_PCT = 2.0
#: Viscous friction torque at 1 rad/s, % of each joint's torque limit (5 N·m·s/rad at the waist).
DEFAULT_VISCOUS_PCT = 1.0
#: Stribeck (breakaway) velocity [rad/s].
DEFAULT_STRIBECK_VELOCITY = 0.02
#: MuJoCo solver settings of the dry-friction constraint: stiff and nearly hard, so a held joint
#: creeps at ~1e-5 rad/s instead of the ~1e-2 rad/s of MuJoCo's defaults (0.02 s, d = 0.9).
SOLREF_FRICTION = (0.002, 1.0)
SOLIMP_FRICTION = (0.999, 0.9999, 0.001)


@dataclass(frozen=True)
class FrictionSpec:
    """Joint friction as fractions of the torque limits (the scenario's ``friction`` section).

    Attributes:
        static_pct: breakaway torque τ_s [% of the joint's torque limit].
        coulomb_pct: kinetic Coulomb level τ_c [% of the torque limit], at most ``static_pct``.
        viscous_pct: viscous torque at 1 rad/s [% of the torque limit per rad/s].
        stribeck_velocity: v_s, the speed over which the level falls from τ_s to τ_c [rad/s].
    """

    static_pct: float = DEFAULT_STATIC_PCT
    coulomb_pct: float = DEFAULT_COULOMB_PCT
    viscous_pct: float = DEFAULT_VISCOUS_PCT
    stribeck_velocity: float = DEFAULT_STRIBECK_VELOCITY

    def __post_init__(self) -> None:
        for name in ("static_pct", "coulomb_pct", "viscous_pct"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value < 100.0):
                raise ParameterError(f"friction.{name} must be in [0, 100) %, got {value!r}")
        if self.coulomb_pct > self.static_pct:
            raise ParameterError(f"friction.coulomb_pct ({self.coulomb_pct}) must not exceed "
                                 f"friction.static_pct ({self.static_pct}): a joint cannot slip harder than it sticks")
        if not (math.isfinite(self.stribeck_velocity) and self.stribeck_velocity > 0):
            raise ParameterError(f"friction.stribeck_velocity must be > 0 rad/s, got {self.stribeck_velocity!r}")

    def per_joint(self, torque_limit: NDArray[np.float64]) -> JointFriction:
        """The friction of each joint with torque limits ``torque_limit`` [N·m]."""
        limit = np.asarray(torque_limit, dtype=float)
        return JointFriction(static=self.static_pct / 100.0 * limit, coulomb=self.coulomb_pct / 100.0 * limit,
                             viscous=self.viscous_pct / 100.0 * limit, stribeck_velocity=self.stribeck_velocity)


@dataclass(frozen=True)
class JointFriction:
    """Per-joint friction parameters, paper joint order.

    Attributes:
        static: breakaway torque τ_s [N·m].
        coulomb: kinetic Coulomb level τ_c [N·m].
        viscous: viscous coefficient b [N·m·s/rad] (on top of the MJCF's joint damping).
        stribeck_velocity: v_s [rad/s].
    """

    static: NDArray[np.float64]
    coulomb: NDArray[np.float64]
    viscous: NDArray[np.float64]
    stribeck_velocity: float

    def level(self, qdot: NDArray[np.float64]) -> NDArray[np.float64]:
        """Dry-friction level at joint speeds ``qdot`` [rad/s]: τ_s at rest, τ_c when fast [N·m]."""
        drop = np.exp(-np.square(np.asarray(qdot) / self.stribeck_velocity))
        return self.coulomb + (self.static - self.coulomb) * drop

    def kinetic_torque(self, qdot: NDArray[np.float64]) -> NDArray[np.float64]:
        """Friction torque on joints slipping at ``qdot`` [rad/s]: −level·sign(q̇) − b·q̇ [N·m]."""
        qdot = np.asarray(qdot, dtype=float)
        return -self.level(qdot) * np.sign(qdot) - self.viscous * qdot


class PlantFriction:
    """The Stribeck curve on a compiled MuJoCo plant whose joints carry a ``frictionloss``.

    The scene builder writes τ_s as each joint's ``frictionloss`` and b into its damping
    (:func:`heavylift.sim.scene.scene_xml`); :meth:`update`, called before every ``mj_step``, lowers
    the dry level towards τ_c while a joint slips and restores τ_s as it comes to rest.

    Args:
        friction: the per-joint parameters (paper order).
        model: the compiled plant.
        dof_idx: dof address of each of the 19 joints in ``model``, paper order.
    """

    def __init__(self, friction: JointFriction, model: mujoco.MjModel, dof_idx: NDArray[np.int_]) -> None:
        self.friction = friction
        self._model = model
        self._dof = np.asarray(dof_idx)
        model.dof_frictionloss[self._dof] = friction.static

    def update(self, data: mujoco.MjData) -> None:
        """Set each joint's dry-friction level from its current speed."""
        self._model.dof_frictionloss[self._dof] = self.friction.level(data.qvel[self._dof])


class FrictionCompensator:
    """The friction compensator of the paper's controller (Sec. 3.3), added to eq. 8.

        w     = exp(−(q̇/v_s)²)                               (1 at rest, 0 when slipping)
        d     = (1 − w)·tanh(q̇/v_band) + w·tanh(τ_push/(k_band·τ̂_s))
        τ_fc  = scale·[(τ̂_c + (τ̂_s − τ̂_c)·w)·d + b̂·q̇]

    with τ_push = τ − g_rob − Σ_palms J_e,zᵀ·m̃_obj·g/2, eq. 8's torque less the weights it holds:
    the direction the controller is pushing a stuck joint in.

    Args:
        friction: the identified joint friction (paper order).
        scale: share of it compensated [-], in [0, 1]; below 1 by design (see the module doc).
        velocity_band: speed below which the sign of q̇ is smoothed [rad/s].
        torque_band: net push that counts as a clear one, as a fraction of τ̂_s [-].
        viscous: compensate the viscous part b̂·q̇ as well.
    """

    def __init__(self, friction: JointFriction, scale: float = 0.9, velocity_band: float = 0.005,
                 torque_band: float = 0.1, viscous: bool = True) -> None:
        if not (math.isfinite(scale) and 0.0 <= scale <= 1.0):
            raise ParameterError(f"friction_compensation.scale must be in [0, 1], got {scale!r}")
        if not (math.isfinite(velocity_band) and velocity_band > 0):
            raise ParameterError(f"friction_compensation.velocity_band must be > 0 rad/s, got {velocity_band!r}")
        if not (math.isfinite(torque_band) and torque_band > 0):
            raise ParameterError(f"friction_compensation.torque_band must be > 0, got {torque_band!r}")
        self.friction = friction
        self.scale = scale
        self.velocity_band = velocity_band
        self._torque_band = torque_band * np.maximum(friction.static, 1e-9)
        self._viscous = friction.viscous if viscous else np.zeros_like(friction.viscous)
        #: The last compensation torque [N·m], for the log.
        self.tau = np.zeros_like(friction.static)

    def torque(self, qdot: NDArray[np.float64], tau: NDArray[np.float64], robot: RobotModel,
               palm_load: float) -> NDArray[np.float64]:
        """Compensation torque [N·m] for encoder speeds ``qdot`` and eq. 8's torque ``tau``.

        ``palm_load`` is m̃_obj·g/2 [N], the estimated object weight carried at each palm, so
        that ``tau`` less g_rob and that load leaves the torque pushing the joints.
        """
        f = self.friction
        push = tau - robot.gravity
        if palm_load:
            push = push - palm_load * (robot.palm_jacobian["left"][2] + robot.palm_jacobian["right"][2])
        at_rest = np.exp(-np.square(qdot / f.stribeck_velocity))
        direction = (1.0 - at_rest) * np.tanh(qdot / self.velocity_band) + at_rest * np.tanh(push / self._torque_band)
        level = f.coulomb + (f.static - f.coulomb) * at_rest
        self.tau[:] = self.scale * (level * direction + self._viscous * qdot)
        return self.tau
