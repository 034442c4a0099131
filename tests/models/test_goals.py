"""GoalSet validation and the goal-set average against hand-computed oracles."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from models.goals import GoalGains, GoalSet, GoalSetError, average_goal_sets


def test_validation_names_the_bad_term():
    with pytest.raises(GoalSetError, match="ee_position"):
        GoalSet(ee_position=[1.0, 2.0])
    with pytest.raises(GoalSetError, match="base_heading"):
        GoalSet(base_heading=np.nan)
    with pytest.raises(GoalSetError, match="gripper"):
        GoalSet(gripper=2.0)
    with pytest.raises(GoalSetError, match="joints"):
        GoalSet(joints=[0.0] * 6)
    with pytest.raises(GoalSetError, match="ee_orientation"):
        GoalSet(ee_orientation=[0, 0, 0, 0])
    with pytest.raises(GoalSetError, match="'base'"):
        GoalGains(base=-1.0)


def test_terms_are_read_only_and_heading_wrapped():
    goal = GoalSet(ee_position=[0.1, 0.2, 0.3], base_heading=3 * np.pi / 2, joints=[np.nan] * 7)
    assert goal.base_heading == pytest.approx(-np.pi / 2)
    with pytest.raises(ValueError):
        goal.ee_position[0] = 1.0


@settings(deadline=None, max_examples=40)
@given(st.lists(st.floats(0.01, 1.0), min_size=3, max_size=3), st.integers(0, 2**31 - 1))
def test_average_is_q_at_table(raw, seed):
    rng = np.random.default_rng(seed)
    q = np.array(raw) / sum(raw)
    ee = rng.normal(size=(3, 3))
    base = rng.normal(size=(3, 2))
    heading = rng.uniform(-np.pi, np.pi, size=3)
    grip = rng.uniform(-1, 1, size=3)
    table = [GoalSet(ee_position=ee[k], base_position=base[k], base_heading=heading[k],
                     gripper=grip[k], gains=GoalGains(ee=k + 1.0)) for k in range(3)]
    mean = average_goal_sets(table, q)
    np.testing.assert_allclose(mean.ee_position, q @ ee, atol=1e-12)
    np.testing.assert_allclose(mean.base_position, q @ base, atol=1e-12)
    assert mean.gripper == pytest.approx(q @ grip, abs=1e-12)
    assert mean.gains.ee == pytest.approx(q @ np.array([1.0, 2.0, 3.0]), abs=1e-12)
    # circular oracle: the argument of the weighted sum of unit complex numbers
    assert mean.base_heading == pytest.approx(np.angle(q @ np.exp(1j * heading)), abs=1e-12)


def test_heading_average_crosses_pi():
    table = [GoalSet(base_heading=np.pi - 0.1), GoalSet(base_heading=-np.pi + 0.1)]
    mean = average_goal_sets(table, [0.5, 0.5])
    assert abs(abs(mean.base_heading) - np.pi) < 1e-12  # not 0, which a linear mean gives


def test_free_joints_and_missing_terms():
    a = GoalSet(joints=[0.0, np.nan, 1.0, np.nan, 0, 0, 0], ee_position=[1, 0, 0])
    b = GoalSet(joints=[1.0, 2.0, np.nan, np.nan, 0, 0, 0])
    mean = average_goal_sets([a, b], [0.25, 0.75])
    np.testing.assert_allclose(mean.joints[:2], [0.75, 2.0])
    # joint 2: only a quarter of the belief fixes it, so it is free (one gain serves every joint);
    # joint 3 is free in both rows
    assert np.isnan(mean.joints[2]) and np.isnan(mean.joints[3])
    assert average_goal_sets([a, b], [0.5, 0.5]).joints[2] == pytest.approx(1.0)
    assert mean.ee_position is None            # only row a (a quarter of the belief) defines it
    assert mean.base_position is None
    np.testing.assert_allclose(average_goal_sets([a, b], [0.5, 0.5]).ee_position, [1, 0, 0])


def test_orientation_mean_is_sign_invariant():
    qa = np.array([1.0, 0, 0, 0])
    mean = average_goal_sets([GoalSet(ee_orientation=qa), GoalSet(ee_orientation=-qa)], [0.5, 0.5])
    np.testing.assert_allclose(np.abs(mean.ee_orientation), qa, atol=1e-12)


def test_weights_validated():
    with pytest.raises(GoalSetError, match="weights"):
        average_goal_sets([GoalSet()], [0.0])
    with pytest.raises(GoalSetError, match="row 1"):
        average_goal_sets([GoalSet(), "x"], [0.5, 0.5])


def test_averages_stay_valid_under_rounding_and_a_sure_state_gives_its_row():
    table = [GoalSet(gripper=1.0, ee_position=[0.1, 0.2, 0.3]) for _ in range(6)]
    assert average_goal_sets(table, np.full(6, 1 / 6)).gripper == 1.0      # q @ g rounds to 1 + 2e-16
    weights = np.zeros(6)
    weights[4] = 0.3
    assert average_goal_sets(table, weights) is table[4]


def test_a_term_only_improbable_rows_define_is_no_goal_and_gains_follow_the_belief():
    """A stale 1e-5 belief in a 'stand' step must not drive the base (nor block goal reached);
    rows without a term add no force, so a term's gain is the weight of the rows defining it."""
    stand = GoalSet(base_position=[3.0, 1.0], joints=np.zeros(7), gains=GoalGains(base=2.0, joints=1.0))
    reach = GoalSet(ee_position=[0.5, 0.0, 0.8], joints=np.ones(7), gains=GoalGains(ee=4.0, joints=3.0))
    mean = average_goal_sets([stand, reach], [1e-5, 1 - 1e-5])
    assert mean.base_position is None and mean.gains.base == pytest.approx(2e-5, rel=1e-9)
    assert mean.gains.ee == pytest.approx(4.0 * (1 - 1e-5), rel=1e-9)
    half = average_goal_sets([stand, GoalSet(base_position=[1.0, 1.0], gains=GoalGains(base=1.0))], [0.6, 0.4])
    np.testing.assert_allclose(half.base_position, [2.2, 1.0])
    assert half.gains.base == pytest.approx(0.6 * 2.0 + 0.4 * 1.0)
    assert mean.gains.joints == pytest.approx(1e-5 * 1.0 + (1 - 1e-5) * 3.0, rel=1e-9)


def test_tolerance_scale_is_validated_averaged_and_scales_goal_error():
    from models.haif.events import EventParams, SensedState, goal_error
    with pytest.raises(GoalSetError, match="tolerance"):
        GoalSet(ee_position=[0, 0, 1], tolerance=0.0)
    loose, tight = GoalSet(ee_position=[0, 0, 1], tolerance=2.0), GoalSet(ee_position=[0, 0, 1.1])
    assert average_goal_sets([loose, tight], [0.25, 0.75]).tolerance == pytest.approx(0.25 * 2.0 + 0.75)
    sensed = SensedState(np.array([0.0, 0.03, 1.0]), np.array([1.0, 0, 0, 0]), np.zeros(7), None)
    params = EventParams(ee_tolerance=0.02)
    assert goal_error(tight, sensed, params) == pytest.approx(np.hypot(0.03, 0.1) / 0.02)
    assert goal_error(loose, sensed, params) == pytest.approx(0.03 / 0.04)       # reached at twice the tolerance


def test_a_table_rewritten_in_place_is_averaged_anew():
    """The stacked rows of a table are kept between averages (a level's belief moves over the same
    table for many ticks), keyed by its rows: a row replaced in place (as the navigation level
    rewrites its table on every plan) gives the new average, the same rows give the same one."""
    q = np.array([0.25, 0.75])
    table = [GoalSet(ee_position=[0.0, 0.0, 0.0]), GoalSet(ee_position=[1.0, 0.0, 0.0])]
    first = average_goal_sets(table, q)
    np.testing.assert_array_equal(average_goal_sets(list(table), q).ee_position, first.ee_position)
    table[1] = GoalSet(ee_position=[0.0, 2.0, 0.0], joints=[0.5] * 7)
    again = average_goal_sets(table, q)
    np.testing.assert_allclose(again.ee_position, [0.0, 1.5, 0.0], atol=1e-15)
    np.testing.assert_allclose(again.joints, np.full(7, 0.5))          # the rows fixing them carry 0.75
    np.testing.assert_allclose(first.ee_position, [0.75, 0.0, 0.0], atol=1e-15)


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning", "ignore:overflow:RuntimeWarning")
@pytest.mark.parametrize("weights", [[np.nan, 1.0], [np.inf, 1.0], [np.inf, -np.inf], [-0.5, 1.5], [0.0, 0.0],
                                     [1e308, 1e308]])
def test_weights_that_are_not_finite_non_negative_and_non_zero_are_refused(weights):
    table = [GoalSet(base_position=np.zeros(2)), GoalSet(base_position=np.ones(2))]
    with pytest.raises(GoalSetError, match="finite, >= 0 and not all zero"):
        average_goal_sets(table, weights)
    with pytest.raises(GoalSetError, match=r"shape \(2,\)"):
        average_goal_sets(table, [1.0])
