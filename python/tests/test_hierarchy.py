import numpy as np
import pytest

import mechlab
from mechlab.hierarchy import Task, rotational, solve, translational, wrench_jacobian

RNG = np.random.default_rng(3)


def test_one_full_rank_level_is_its_pseudo_inverse():
    a = RNG.normal(size=(3, 7))
    rate = RNG.normal(size=3)
    result = solve([(a, rate)])
    assert np.allclose(result["qd_v"], np.linalg.pinv(a) @ rate)
    assert result["rank"] == [3]
    assert result["residual"][0] < 1e-9


def test_a_lower_level_never_disturbs_a_higher_one():
    high, low = RNG.normal(size=(4, 7)), RNG.normal(size=(6, 7))
    result = solve([(high, np.ones(4)), (low, RNG.normal(size=6))])
    assert np.allclose(high @ result["qd_v"], np.ones(4))
    assert result["rank"] == [4, 3]
    assert result["residual"][1] > 0.0


def test_tasks_reduce_to_their_subspace():
    jacobian = RNG.normal(size=(6, 7))
    task = Task(jacobian, translational(), gain=2.0, error=np.arange(6.0))
    a, rate = task.level()
    assert np.array_equal(a, jacobian[:3])
    assert np.array_equal(rate, 2.0 * np.arange(3.0))
    with pytest.raises(ValueError, match="orthonormal"):
        Task(jacobian, 2 * rotational(), error=np.zeros(6)).level()
    with pytest.raises(ValueError, match="either"):
        Task(jacobian, rotational()).level()


def test_the_wrench_jacobian_maps_q_v_to_the_estimated_force(root):
    sim = mechlab.Simulation(mechlab.load_scene(root / "scenes" / "door.toml", overrides={"sim.duration": 0.3}))
    sim.step(100)
    a = wrench_jacobian(sim.jacobian, sim.stiffness)
    assert np.allclose((a @ (sim.q_v - sim.q))[:3], sim.force_estimated, atol=1e-3)


def test_bad_levels_are_refused():
    with pytest.raises(ValueError, match="level 1"):
        solve([(np.eye(3, 7), np.zeros(3)), (np.eye(2, 6), np.zeros(2))])
    with pytest.raises(ValueError, match="rate"):
        solve([(np.eye(3, 7), np.zeros(2))])
    with pytest.raises(ArithmeticError):
        solve([(np.full((2, 7), np.nan), np.zeros(2))])
