"""heavylift.core.checks: the one validation helper refuses NaN, infinities and wrong signs, naming the parameter."""

import math

import pytest

from heavylift.core.checks import require_finite, require_non_negative, require_positive
from heavylift.exceptions import ParameterError


@pytest.mark.parametrize("value, why", [(0.0, "> 0"), (-1.0, "> 0"), (math.nan, "> 0"), (math.inf, "finite")])
def test_require_positive(value, why):
    with pytest.raises(ParameterError, match=f"^dt must be {why}, got"):
        require_positive("dt", value)


@pytest.mark.parametrize("value, why", [(-1e-300, ">= 0"), (math.nan, ">= 0"), (math.inf, "finite")])
def test_require_non_negative(value, why):
    with pytest.raises(ParameterError, match=f"^tau must be {why}, got"):
        require_non_negative("tau", value)


def test_the_accepted_values_pass():
    require_positive("a", 1e-300)
    require_non_negative("b", 0.0)
    require_finite("c", -1e300)
    with pytest.raises(ParameterError, match=r"^c must be finite"):
        require_finite("c", -math.inf)
