"""The one validation helper of the core's parameters: positive, non-negative, finite.

Each check raises :class:`~heavylift.exceptions.ParameterError` naming the parameter, written as
``not value > 0`` so that NaN fails too (planning, smoothing, the ZMP, the support regions, the mass
estimator and the simulated scene use it).
"""

from __future__ import annotations

import math
from numbers import Real

from heavylift.exceptions import ParameterError


def _require_number(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ParameterError(f"{name} must be a number, got {value!r}")


def require_positive(name: str, value: float) -> None:
    """``value`` a number, > 0 and finite."""
    _require_number(name, value)
    if not value > 0.0:
        raise ParameterError(f"{name} must be > 0, got {value}")
    if math.isinf(value):
        raise ParameterError(f"{name} must be finite, got {value}")


def require_non_negative(name: str, value: float) -> None:
    """``value`` a number, >= 0 and finite."""
    _require_number(name, value)
    if not value >= 0.0:
        raise ParameterError(f"{name} must be >= 0, got {value}")
    if math.isinf(value):
        raise ParameterError(f"{name} must be finite, got {value}")


def require_finite(name: str, value: float) -> None:
    """``value`` neither NaN nor infinite."""
    if not math.isfinite(value):
        raise ParameterError(f"{name} must be finite, got {value}")
