"""The DMP: reproduction, goal change, temporal scaling, translation, bad input."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cell.dmp import DMP, DMPError

TIMES = np.linspace(0.0, 1.0, 200)
DT = TIMES[1]


def demonstration(seed: int, dofs: int) -> np.ndarray:
    """A minimum-jerk move plus a bump that starts and ends at rest (the benchmark's family)."""
    rng = np.random.default_rng(seed)
    start = rng.uniform(-0.3, 0.3, dofs)
    goal = start + rng.uniform(-0.4, 0.4, dofs)
    u = TIMES[:, None]
    bump = 16 * (u * (1 - u)) ** 2 * rng.uniform(0.05, 0.3, dofs) * np.sin(
        2 * np.pi * rng.uniform(0.5, 3.0, dofs) * u + rng.uniform(0, 2 * np.pi, dofs))
    return start + (goal - start) * (10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5) + bump


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10 ** 6), dofs=st.sampled_from([1, 2, 4]))
def test_a_rollout_reproduces_its_demonstration(seed, dofs):
    demo = demonstration(seed, dofs)
    path = DMP().fit(demo, DT).rollout()
    assert path.shape == demo.shape
    rmse = np.sqrt(((path - demo) ** 2).mean(axis=0))
    assert (rmse / np.ptp(demo, axis=0)).max() < 1e-4


def test_a_demonstration_that_does_not_start_at_rest_is_reproduced_too():
    demo = np.stack([np.sin(np.pi * TIMES) * 0.3 + TIMES * 0.5, np.cos(2 * np.pi * TIMES) * 0.1], axis=1)
    path = DMP().fit(demo, DT).rollout()
    assert np.abs(path - demo).max() < 1e-4 * np.ptp(demo, axis=0).min()


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10 ** 6), shift=st.floats(-0.5, 0.5))
def test_a_new_goal_is_reached_and_the_motion_is_affine_in_it(seed, shift):
    demo = demonstration(seed, 2)
    dmp = DMP().fit(demo, DT)
    goal = demo[-1] + np.array([shift, -shift])
    long = dmp.rollout(goal=goal, samples=3 * len(demo))
    assert np.abs(long[-1] - goal).max() < 1e-3 * max(1.0, abs(shift))
    # the system is linear in its goal: the rollout for the midpoint goal is the midpoint rollout
    middle = dmp.rollout(goal=(goal + demo[-1]) / 2)
    assert np.allclose(middle, (dmp.rollout(goal=goal) + dmp.rollout()) / 2, atol=1e-9)


def test_a_moved_start_and_goal_move_the_whole_motion():
    demo = demonstration(7, 4)
    dmp = DMP().fit(demo, DT)
    offset = np.array([0.1, -0.2, 0.05, 0.3])
    assert np.allclose(dmp.rollout(start=demo[0] + offset, goal=demo[-1] + offset), dmp.rollout() + offset,
                       atol=1e-9)


@pytest.mark.parametrize("factor", [0.5, 2.0, 3.0])
def test_temporal_scaling_runs_the_same_path_slower_or_faster(factor):
    demo = demonstration(3, 2)
    dmp = DMP().fit(demo, DT)
    scaled = dmp.rollout(duration=dmp.duration_ * factor, dt=DT * factor)
    assert np.allclose(scaled, dmp.rollout(), atol=1e-9)
    if factor == int(factor):
        # sampled at the demonstration's rate, the slower motion has more samples along the same path
        slow = dmp.rollout(duration=dmp.duration_ * factor)
        assert len(slow) == (len(demo) - 1) * int(factor) + 1
        assert np.abs(slow[::int(factor)] - dmp.rollout()).max() < 1e-5 * np.ptp(demo, axis=0).min()


def test_the_forcing_term_vanishes_with_the_phase():
    dmp = DMP().fit(demonstration(5, 2), DT)
    assert np.abs(dmp.forcing(np.array([0.0]))).max() == 0.0


@pytest.mark.parametrize("demo, dt, message", [
    (np.zeros((30, 2)), DT, "too short to fit 50 basis functions"),
    (np.zeros((0, 2)), DT, "too short"),
    (np.zeros((200, 0)), DT, "not of shape"),
    (np.zeros((200, 2, 2)), DT, "not of shape"),
    (np.full((200, 2), np.nan), DT, "not finite"),
    (np.zeros((200, 2)), 0.0, "positive number of seconds"),
    (np.zeros((200, 2)), float("inf"), "positive number of seconds"),
])
def test_a_demonstration_that_cannot_be_fitted_is_refused(demo, dt, message):
    dmp = DMP()
    with pytest.raises(DMPError, match=message):
        dmp.fit(demo, dt)
    assert not hasattr(dmp, "weights_")


def test_bad_rollouts_are_refused():
    with pytest.raises(DMPError, match="not been fitted"):
        DMP().rollout()
    dmp = DMP().fit(demonstration(1, 2), DT)
    with pytest.raises(DMPError, match="goal must be 2 finite numbers"):
        dmp.rollout(goal=[1.0, 2.0, 3.0])
    with pytest.raises(DMPError, match="start must be 2 finite numbers"):
        dmp.rollout(start=[float("nan"), 0.0])
    with pytest.raises(DMPError, match="must be positive"):
        dmp.rollout(duration=-1.0)
    with pytest.raises(DMPError, match="at least 2 basis functions"):
        DMP(n_basis=1)
