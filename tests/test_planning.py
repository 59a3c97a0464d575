"""The CoM planners (eqs. 1-4) against the paper's Figs. 2 and 8 and docs/design.md's numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from heavylift.exceptions import ParameterError
from heavylift.core.planning.com_planners import (
    PLANNER_CLASSES,
    BpbPlanner,
    BpPlanner,
    ComPlanner,
    FixedPlanner,
    ZPlanner,
    compensated_reference,
    make_planner,
    total_com,
)

M_ROB = 52.0
positions = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)
masses = st.floats(min_value=0.0, max_value=200.0)


# --- values read off the paper's Fig. 2 -------------------------------------------------------


@pytest.mark.parametrize(("x_obj", "expected"), [(0.4, 0.02), (0.6, 0.155), (0.8, 0.24)])
def test_bpb_matches_fig2(x_obj: float, expected: float) -> None:
    assert BpbPlanner().x_target(x_obj) == pytest.approx(expected, abs=0.01)


@pytest.mark.parametrize(("x_obj", "expected"), [(0.4, 0.12), (0.8, 0.237)])
def test_bp_matches_fig2(x_obj: float, expected: float) -> None:
    assert BpPlanner().x_target(x_obj) == pytest.approx(expected, abs=0.01)


def test_bpb_is_half_way_at_the_shift() -> None:
    planner = BpbPlanner(u_x=0.3, s_x=0.5, k_x=0.1)
    assert planner.x_target(0.5) == pytest.approx(0.15, abs=1e-15)


def test_fig7_start_and_end_points() -> None:
    # docs/design.md: BPB(0.30) ≈ 0.006 (Fig. 7's start) and x_ref(0.20, 20 kg) ≈ −0.075 (its end).
    bpb = BpbPlanner()
    assert bpb.x_target(0.30) == pytest.approx(0.006, abs=0.001)
    assert compensated_reference(bpb.x_target(0.20), 0.20, 20.0, M_ROB) == pytest.approx(
        -0.075, abs=0.002
    )


def test_fig8_reference_minimum() -> None:
    x_obj = np.linspace(0.0, 1.2, 120_001)
    x_ref = compensated_reference(BpbPlanner().x_target(x_obj), x_obj, 20.0, M_ROB)
    lowest = int(np.argmin(x_ref))
    assert x_ref[lowest] == pytest.approx(-0.125, abs=0.01)
    # docs/design.md computes 0.39, the paper's plot shows 0.42.
    assert x_obj[lowest] == pytest.approx(0.42, abs=0.04)
    assert 0.0 < lowest < x_obj.size - 1  # an interior minimum, not the end of the range


def test_z_planner_bounds_and_mid_point() -> None:
    planner = ZPlanner()
    assert planner.z_target(planner.s_z) == pytest.approx(0.5 * (0.70 + 0.30), abs=1e-15)
    assert planner.z_target(1e3) == pytest.approx(0.70, abs=1e-12)
    assert planner.z_target(-1e3) == pytest.approx(0.30, abs=1e-12)


# --- asymptotes and monotonicity -------------------------------------------------------------


def test_bpb_asymptotes() -> None:
    planner = BpbPlanner()
    assert planner.x_target(-1e6) == 0.0
    assert planner.x_target(1e6) == planner.u_x
    assert planner.x_target(-math.inf) == 0.0
    assert planner.x_target(math.inf) == planner.u_x


def test_bp_asymptotes_without_overflow() -> None:
    planner = BpPlanner()
    # |r|^n overflows for |r| > ~1e15; the bounded form must still give ±u_x.
    assert planner.x_target(1e300) == planner.u_x
    assert planner.x_target(-1e300) == -planner.u_x
    np.testing.assert_array_equal(
        planner.x_target(np.array([1e300, -1e300, 0.0])), [planner.u_x, -planner.u_x, 0.0]
    )


@given(positions)
def test_bpb_stays_within_zero_and_bound(x: float) -> None:
    assert 0.0 <= BpbPlanner().x_target(x) <= 0.25


@given(positions)
def test_bp_stays_within_bounds_and_is_odd(x: float) -> None:
    planner = BpPlanner()
    assert abs(planner.x_target(x)) <= planner.u_x
    assert planner.x_target(-x) == -planner.x_target(x)


@given(st.floats(min_value=20.0, max_value=1e6))
def test_bp_approaches_its_bound(x: float) -> None:
    # r = 24 at x = 20: the gap u_x·(1 − (1 + r^−20)^(−1/20)) is ~1e−30.
    assert BpPlanner().x_target(x) == pytest.approx(0.25, abs=1e-12)
    assert BpPlanner().x_target(-x) == pytest.approx(-0.25, abs=1e-12)


@given(st.floats(min_value=5.0, max_value=1e6))
def test_bpb_approaches_its_bounds(x: float) -> None:
    assert BpbPlanner().x_target(x) == pytest.approx(0.25, abs=1e-12)
    assert BpbPlanner().x_target(-x) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("planner", [BpbPlanner(), BpPlanner()], ids=["bpb", "bp"])
@given(a=positions, b=positions)
def test_x_planners_are_monotonic(planner: ComPlanner, a: float, b: float) -> None:
    low, high = min(a, b), max(a, b)
    assert planner.x_target(low) <= planner.x_target(high)


@given(a=positions, b=positions)
def test_z_planner_is_monotonic(a: float, b: float) -> None:
    low, high = min(a, b), max(a, b)
    assert ZPlanner().z_target(low) <= ZPlanner().z_target(high)


def test_bp_is_strictly_increasing_on_the_working_range() -> None:
    x = np.linspace(-1.2, 1.2, 24_001)
    assert np.all(np.diff(BpPlanner().x_target(x)) > 0.0)


# --- eq. 3 inverts eq. 4 ---------------------------------------------------------------------


@given(
    x_t=st.floats(min_value=-1.0, max_value=1.0),
    x_obj=st.floats(min_value=-2.0, max_value=2.0),
    m_obj=masses,
    m_rob=st.floats(min_value=1.0, max_value=200.0),
)
def test_total_com_of_compensated_reference_is_the_target(
    x_t: float, x_obj: float, m_obj: float, m_rob: float
) -> None:
    x_rob = compensated_reference(x_t, x_obj, m_obj, m_rob)
    assert total_com(x_rob, x_obj, m_obj, m_rob) == pytest.approx(x_t, abs=1e-9)


def test_compensated_reference_by_hand() -> None:
    # 52 kg robot, 20 kg object at 0.6, total target 0.1: x_ref = (72·0.1 − 20·0.6)/52.
    assert compensated_reference(0.1, 0.6, 20.0, 52.0) == pytest.approx(-4.8 / 52.0, abs=1e-15)
    assert compensated_reference(0.1, 0.6, 0.0, 52.0) == 0.1


# --- vectorisation ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "planner", [BpbPlanner(), BpPlanner(), FixedPlanner(x=0.03)], ids=["bpb", "bp", "fixed"]
)
def test_vectorised_call_equals_scalar_calls(planner: ComPlanner) -> None:
    x = np.linspace(-1.5, 1.5, 60).reshape(3, 20)
    batch = planner.x_target(x)
    assert isinstance(batch, np.ndarray) and batch.shape == x.shape
    scalars = np.array([[planner.x_target(float(v)) for v in row] for row in x])
    np.testing.assert_allclose(batch, scalars, rtol=0.0, atol=1e-15)


def test_scalar_call_returns_a_plain_float() -> None:
    for value in (BpbPlanner().x_target(0.5), BpPlanner().x_target(0.5), ZPlanner().z_target(0.5)):
        assert type(value) is float


def test_z_planner_and_references_vectorise() -> None:
    z = np.linspace(-0.5, 1.5, 41)
    np.testing.assert_allclose(
        ZPlanner().z_target(z), [ZPlanner().z_target(float(v)) for v in z], rtol=0.0, atol=1e-15
    )
    x_obj = np.linspace(0.0, 1.2, 13)
    m_obj = np.linspace(0.0, 20.0, 13)
    x_t = BpbPlanner().x_target(x_obj)
    batch = compensated_reference(x_t, x_obj, m_obj, M_ROB)
    scalars = [
        compensated_reference(float(a), float(b), float(c), M_ROB)
        for a, b, c in zip(x_t, x_obj, m_obj)
    ]
    np.testing.assert_allclose(batch, scalars, rtol=0.0, atol=1e-15)


def test_fixed_planner_returns_its_constant_in_the_input_shape() -> None:
    planner = FixedPlanner(x=0.05)
    assert planner.x_target(0.9) == 0.05
    out = planner.x_target(np.zeros((2, 3)))
    assert out.shape == (2, 3) and np.all(out == 0.05)


# --- validation and the factory --------------------------------------------------------------


@pytest.mark.parametrize(
    ("build", "name"),
    [
        (lambda: BpbPlanner(k_x=-0.1), "k_x"),
        (lambda: BpbPlanner(k_x=0.0), "k_x"),
        (lambda: BpbPlanner(k_x=math.nan), "k_x"),
        (lambda: BpbPlanner(u_x=0.0), "u_x"),
        (lambda: BpbPlanner(s_x=math.inf), "s_x"),
        (lambda: BpPlanner(p=-1.0), "p"),
        (lambda: BpPlanner(n=0.0), "n"),
        (lambda: BpPlanner(u_x=-0.25), "u_x"),
        (lambda: FixedPlanner(x=math.nan), "x"),
        (lambda: ZPlanner(u_z=0.3, l_z=0.3), "u_z"),
        (lambda: ZPlanner(u_z=0.2, l_z=0.3), "l_z"),
        (lambda: ZPlanner(k_z=-0.4), "k_z"),
        (lambda: compensated_reference(0.1, 0.6, -1.0, 52.0), "m_obj"),
        (lambda: compensated_reference(0.1, 0.6, 20.0, 0.0), "m_rob"),
        (lambda: compensated_reference(0.1, 0.6, np.array([1.0, -2.0]), 52.0), "m_obj"),
        (lambda: total_com(0.1, 0.6, -1.0, 52.0), "m_obj"),
        (lambda: total_com(0.1, 0.6, 1.0, -52.0), "m_rob"),
    ],
)
def test_invalid_parameters_raise_naming_the_parameter(build, name: str) -> None:
    with pytest.raises(ParameterError, match=rf"\b{name}\b"):
        build()


def test_error_message_names_parameter_and_value() -> None:
    with pytest.raises(ParameterError, match=r"^k_x must be > 0, got -0\.1$"):
        BpbPlanner(k_x=-0.1)


def test_parameter_error_is_a_value_error() -> None:
    with pytest.raises(ValueError):
        BpPlanner(n=-3)


@pytest.mark.parametrize(
    ("kind", "cls"), [("bpb", BpbPlanner), ("bp", BpPlanner), ("fixed", FixedPlanner)]
)
def test_make_planner_builds_each_kind(kind: str, cls: type) -> None:
    planner = make_planner(kind)
    assert type(planner) is cls and planner.kind == kind
    assert PLANNER_CLASSES[kind] is cls


def test_make_planner_passes_parameters() -> None:
    planner = make_planner("bpb", s_x=0.7)
    assert planner.x_target(0.7) == pytest.approx(0.125, abs=1e-15)
    assert make_planner("fixed", x=0.02).x_target(0.9) == 0.02


def test_make_planner_rejects_unknown_kind_listing_valid_ones() -> None:
    with pytest.raises(ParameterError, match=r"'zmp'.*bpb, bp, fixed"):
        make_planner("zmp")


def test_make_planner_rejects_unknown_parameter_by_name() -> None:
    with pytest.raises(ParameterError, match=r"'s_z'.*'bpb'"):
        make_planner("bpb", s_z=0.4)


def test_make_planner_validates_values() -> None:
    with pytest.raises(ParameterError, match="k_x must be > 0"):
        make_planner("bpb", k_x=-1.0)
