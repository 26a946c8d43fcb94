"""The evaluation function f = g + h + k and the layer step's reversal at the bounds."""

from __future__ import annotations

import pytest

from gcs_planner.planning.layered import LayeredSettings
from gcs_planner.planning.layers import (
    LayerState,
    evaluate,
    g_term,
    h_term,
    k_term,
    next_layer,
)

ALPHA, BETA, GAMMA = 40, 80, 240  # Table 3


@pytest.mark.parametrize(("added", "value"), [(40, 0.0), (41, 0.5)])
def test_g_branches(added: int, value: float) -> None:
    assert g_term(added, ALPHA) == value


@pytest.mark.parametrize(("failed", "value"), [(80, 0.0), (81, 0.5)])
def test_h_branches(failed: int, value: float) -> None:
    assert h_term(failed, BETA) == value


@pytest.mark.parametrize(("failed", "value"), [(240, 0.0), (241, 1.0)])
def test_k_branches(failed: int, value: float) -> None:
    assert k_term(failed, GAMMA) == value


@pytest.mark.parametrize(
    ("added", "failed", "f"),
    [(41, 0, 0.5), (0, 81, 0.5), (41, 81, 1.0), (0, 241, 1.5), (41, 241, 2.0), (10, 10, 0.0)],
)
def test_evaluation_sums_the_terms(added: int, failed: int, f: float) -> None:
    assert evaluate(added, failed, ALPHA, BETA, GAMMA) == f


def test_gamma_is_r_times_beta() -> None:
    assert LayerState.start(LayeredSettings(beta=80, r=3.0), 0.3, 0.2, 0.0, 6.0).gamma == 240


def test_reversal_at_upper_bound() -> None:
    assert next_layer(6.0, 0.3, 0.0, 6.0) == pytest.approx((5.7, -0.3))


def test_reversal_at_lower_bound() -> None:
    assert next_layer(0.0, -0.3, 0.0, 6.0) == pytest.approx((0.3, 0.3))


def test_step_inside_bounds_keeps_direction_and_clamps() -> None:
    assert next_layer(3.0, -0.3, 0.0, 6.0) == pytest.approx((2.7, -0.3))
    assert next_layer(5.9, 0.3, 0.0, 6.0) == pytest.approx((6.0, 0.3))


def test_layer_changes_only_when_f_reaches_one_then_counters_restart() -> None:
    lay = LayerState.start(LayeredSettings(), 0.3, height=0.2, z_min=0.0, z_max=6.0)
    changed = [lay.record(True) for _ in range(41)] + [lay.record(False) for _ in range(80)]
    assert not any(changed)  # g = 0.5, h = 0: f = 0.5
    assert lay.record(False)  # 81st failure: g + h = 1
    assert lay.height == pytest.approx(0.5)
    assert (lay.added, lay.failed, lay.changes) == (0, 0, 1)


def test_stuck_layer_changes_on_failures_alone() -> None:
    lay = LayerState.start(LayeredSettings(), 0.3, height=0.2, z_min=0.0, z_max=6.0)
    changed = [lay.record(False) for _ in range(241)]
    assert changed.index(True) == 240  # k = 1 once failed > gamma = 240
