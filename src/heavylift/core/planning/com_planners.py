"""CoM planners: where the total (robot + object) CoM should be for a given object position.

The planners map the x (or z) position of the manipulated point to a target for the *total*
centre of mass (eqs. 1-2 of Lee et al., ICMT 2015); :func:`compensated_reference` turns that
target into a reference for the *robot's own* CoM once the object mass is known (eq. 4).

Every function accepts a Python float (fast path: plain ``math``, no array allocated, cheap
enough for a 1 kHz control loop) or anything array-like (computed element-wise with NumPy,
returned as an array of the same shape).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import ClassVar, Protocol, TypeVar, overload

import numpy as np
from numpy.typing import NDArray

from heavylift.core.checks import require_finite, require_positive
from heavylift.exceptions import ParameterError

__all__ = [
    "PLANNER_CLASSES",
    "BpPlanner",
    "BpbPlanner",
    "ComPlanner",
    "FixedPlanner",
    "ZPlanner",
    "compensated_reference",
    "make_planner",
    "total_com",
]

ArrayOrFloat = TypeVar("ArrayOrFloat", float, NDArray[np.float64])
"""A float in gives a float out; an array in gives an array of the same shape out."""

FloatOrArray = float | NDArray[np.float64]


def _require_non_negative_mass(name: str, value: FloatOrArray) -> None:
    if isinstance(value, (float, int)):
        if not value >= 0.0 or math.isinf(value):
            raise ParameterError(f"{name} must be >= 0 and finite, got {value}")
    else:
        values = np.asarray(value, dtype=float)
        bad = ~(np.isfinite(values) & (values >= 0.0))
        if np.any(bad):
            raise ParameterError(
                f"{name} must be >= 0 and finite, got {values[bad].flat[0]} (among {values.size})"
            )


def _as_float_or_array(value: float | NDArray[np.float64]) -> FloatOrArray:
    """A float stays a float (fast path); anything else becomes a float array."""
    if isinstance(value, (float, int)):
        return float(value)
    return np.asarray(value, dtype=float)


class ComPlanner(Protocol):
    """Anything that maps the object's x to a target x of the total CoM.

    ``kind`` is the planner's name in scenario files and on the command line;
    ``targets_total_com``: its target is the total (robot + object) CoM, which eq. 4 turns into
    the robot's own CoM reference with the estimated mass (False: the robot's CoM itself).
    """

    kind: ClassVar[str]
    targets_total_com: ClassVar[bool]

    def x_target(self, x_obj: ArrayOrFloat) -> ArrayOrFloat:
        """Target x of the total CoM [m] for the object at ``x_obj`` [m]."""
        ...


@dataclass(frozen=True, slots=True)
class BpbPlanner:
    """Bound-proportional-bound planner (eq. 1): a tanh step from 0 up to the boundary ``u_x``.

    Near the body the total CoM stays at the base centre (saving torque), far out it is held
    at the support boundary, and in between it follows the object.

    Attributes:
        u_x: Upper bound of the total CoM, the support boundary [m]; > 0.
        s_x: Object x at which the target is half-way, ``u_x / 2`` [m].
        k_x: Width of the transition [m]; the slope at ``s_x`` is ``u_x / (2 k_x)``; > 0.
    """

    kind: ClassVar[str] = "bpb"
    targets_total_com: ClassVar[bool] = True

    u_x: float = 0.25
    s_x: float = 0.56
    k_x: float = 0.14

    def __post_init__(self) -> None:
        require_positive("u_x", self.u_x)
        require_finite("s_x", self.s_x)
        require_positive("k_x", self.k_x)

    def x_target(self, x_obj: ArrayOrFloat) -> ArrayOrFloat:
        """x_t [m] = u_x/2 · [1 + tanh((x_obj − s_x)/k_x)] (eq. 1), ``x_obj`` in [m]."""
        if isinstance(x_obj, (float, int)):
            return 0.5 * self.u_x * (1.0 + math.tanh((x_obj - self.s_x) / self.k_x))
        x = np.asarray(x_obj, dtype=float)
        return 0.5 * self.u_x * (1.0 + np.tanh((x - self.s_x) / self.k_x))


@dataclass(frozen=True, slots=True)
class BpPlanner:
    """Bound-proportional planner, the baseline of the paper's ref. [2] (docs/design.md, "The CoM planners").

    Its formula is not public; this is our reconstruction from Fig. 2: proportional with
    gain ``p`` through the origin, bounded smoothly at ``±u_x``. Larger ``n`` gives a sharper
    knee; ``n = 20`` fits Fig. 2 within 0.006 m on 0-1.2 m.

    Attributes:
        u_x: Bound of the total CoM, the support boundary [m]; > 0.
        p: Proportional gain near the origin [m/m]; > 0.
        n: Sharpness of the knee [-]; > 0.
    """

    kind: ClassVar[str] = "bp"
    targets_total_com: ClassVar[bool] = True

    u_x: float = 0.25
    p: float = 0.30
    n: float = 20.0

    def __post_init__(self) -> None:
        require_positive("u_x", self.u_x)
        require_positive("p", self.p)
        require_positive("n", self.n)

    def x_target(self, x_obj: ArrayOrFloat) -> ArrayOrFloat:
        """x_t = u_x · r / (1 + |r|^n)^(1/n), r = p · x_obj / u_x [m] (docs/design.md, "The CoM planners").

        For |r| > 1 the equivalent form sign(r) / (1 + |r|^−n)^(1/n) is used, because |r|^n
        overflows to inf (and the quotient to 0) long before x_obj itself is large.
        """
        n = self.n
        if isinstance(x_obj, (float, int)):
            r = self.p * x_obj / self.u_x
            a = abs(r)
            if a <= 1.0:
                bounded = a / (1.0 + a**n) ** (1.0 / n)
            else:
                bounded = 1.0 / (1.0 + a**-n) ** (1.0 / n)
            return self.u_x * math.copysign(bounded, r)
        r = self.p * np.asarray(x_obj, dtype=float) / self.u_x
        a = np.abs(r)
        # Both branches are evaluated everywhere; clamping keeps each in its own safe range.
        a_small = np.minimum(a, 1.0)
        a_large = np.maximum(a, 1.0)
        bounded = np.where(
            a <= 1.0,
            a_small / (1.0 + a_small**n) ** (1.0 / n),
            1.0 / (1.0 + a_large**-n) ** (1.0 / n),
        )
        return self.u_x * np.copysign(bounded, r)


@dataclass(frozen=True, slots=True)
class FixedPlanner:
    """Baseline that holds the total CoM at a constant ``x`` [m] wherever the object is."""

    kind: ClassVar[str] = "fixed"
    targets_total_com: ClassVar[bool] = False

    x: float = 0.0

    def __post_init__(self) -> None:
        require_finite("x", self.x)

    def x_target(self, x_obj: ArrayOrFloat) -> ArrayOrFloat:
        """The constant ``x`` [m], shaped like ``x_obj``."""
        if isinstance(x_obj, (float, int)):
            return self.x
        return np.full(np.shape(x_obj), self.x, dtype=float)


@dataclass(frozen=True, slots=True)
class ZPlanner:
    """Height planner (eq. 2): a tanh step of the total CoM z from ``l_z`` up to ``u_z``.

    The paper uses its output unfiltered as the robot's z reference (eq. 7).

    Attributes:
        u_z: Upper bound of the total CoM height [m]; > ``l_z``.
        l_z: Lower bound of the total CoM height [m].
        s_z: Object z at which the target is half-way [m].
        k_z: Width of the transition [m]; > 0.
    """

    u_z: float = 0.70
    l_z: float = 0.30
    s_z: float = 0.40
    k_z: float = 0.40

    def __post_init__(self) -> None:
        require_finite("u_z", self.u_z)
        require_finite("l_z", self.l_z)
        if not self.u_z > self.l_z:
            raise ParameterError(f"u_z must be > l_z, got u_z={self.u_z}, l_z={self.l_z}")
        require_finite("s_z", self.s_z)
        require_positive("k_z", self.k_z)

    def z_target(self, z_obj: ArrayOrFloat) -> ArrayOrFloat:
        """z_t [m] = ½[(u_z + l_z) + (u_z − l_z) · tanh((z_obj − s_z)/k_z)] (eq. 2)."""
        mid = self.u_z + self.l_z
        span = self.u_z - self.l_z
        if isinstance(z_obj, (float, int)):
            return 0.5 * (mid + span * math.tanh((z_obj - self.s_z) / self.k_z))
        z = np.asarray(z_obj, dtype=float)
        return 0.5 * (mid + span * np.tanh((z - self.s_z) / self.k_z))


@overload
def compensated_reference(x_t: float, x_obj: float, m_obj: float, m_rob: float) -> float: ...
@overload
def compensated_reference(
    x_t: FloatOrArray, x_obj: FloatOrArray, m_obj: FloatOrArray, m_rob: float
) -> FloatOrArray: ...
def compensated_reference(
    x_t: FloatOrArray, x_obj: FloatOrArray, m_obj: FloatOrArray, m_rob: float
) -> FloatOrArray:
    """Robot CoM reference that puts the total CoM at ``x_t`` (eq. 4).

    x_ref = ((m_rob + m_obj) · x_t − m_obj · x_obj) / m_rob: the robot leans back by exactly
    the object's moment about the target.

    Args:
        x_t: Target x of the total CoM [m] (a planner's output).
        x_obj: x of the object [m] (the paper prints it as a bare x_com).
        m_obj: Object mass [kg], >= 0; the estimate m̃_obj in closed loop.
        m_rob: Robot mass [kg], > 0.

    Returns:
        x_ref, the robot's own CoM reference [m].
    """
    if (isinstance(x_t, float) and isinstance(x_obj, float) and isinstance(m_obj, float)
            and isinstance(m_rob, float) and 0.0 < m_rob < math.inf and 0.0 <= m_obj < math.inf):
        # the control tick's case, three floats that pass the checks below: the same arithmetic
        x_t, x_obj, m_obj = float(x_t), float(x_obj), float(m_obj)
        return ((m_rob + m_obj) * x_t - m_obj * x_obj) / m_rob
    require_positive("m_rob", m_rob)
    _require_non_negative_mass("m_obj", m_obj)
    x_t = _as_float_or_array(x_t)
    x_obj = _as_float_or_array(x_obj)
    m_obj = _as_float_or_array(m_obj)
    return ((m_rob + m_obj) * x_t - m_obj * x_obj) / m_rob


def total_com(
    x_rob: FloatOrArray, x_obj: FloatOrArray, m_obj: FloatOrArray, m_rob: float
) -> FloatOrArray:
    """x of the total (robot + object) CoM (eq. 3); the inverse of :func:`compensated_reference`.

    x_t = (m_rob · x_rob + m_obj · x_obj) / (m_rob + m_obj).

    Args:
        x_rob: x of the robot's own CoM [m].
        x_obj: x of the object [m].
        m_obj: Object mass [kg], >= 0.
        m_rob: Robot mass [kg], > 0.

    Returns:
        x of the total CoM [m].
    """
    require_positive("m_rob", m_rob)
    _require_non_negative_mass("m_obj", m_obj)
    x_rob = _as_float_or_array(x_rob)
    x_obj = _as_float_or_array(x_obj)
    m_obj = _as_float_or_array(m_obj)
    return (m_rob * x_rob + m_obj * x_obj) / (m_rob + m_obj)


PLANNER_CLASSES: dict[str, type[BpbPlanner] | type[BpPlanner] | type[FixedPlanner]] = {
    cls.kind: cls for cls in (BpbPlanner, BpPlanner, FixedPlanner)
}
"""The registry of CoM planners, by their ``kind``: the one list :func:`make_planner` builds from
and the scenario's ``planner.kind`` values are derived from
(:data:`heavylift.scenario.planners.PLANNERS`, which adds ``none``: no CoM task). A new planner:
its class here, one entry in this tuple."""


def make_planner(kind: str, **params: float) -> ComPlanner:
    """Build the planner named ``kind`` with the given parameters (others keep their defaults).

    Raises:
        ParameterError: ``kind`` is not one of :data:`PLANNER_CLASSES`, a parameter name is not
            one of that planner's, or a value is out of range.
    """
    try:
        cls = PLANNER_CLASSES[kind]
    except KeyError:
        raise ParameterError(
            f"unknown planner kind {kind!r}; valid kinds: {', '.join(PLANNER_CLASSES)}"
        ) from None
    valid = [f.name for f in fields(cls)]
    for name in params:
        if name not in valid:
            raise ParameterError(
                f"unknown parameter {name!r} for planner {kind!r}; valid: {', '.join(valid)}"
            )
    return cls(**params)
