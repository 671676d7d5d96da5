import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from mechlab.gym import OpenMechanism  # noqa: E402


def test_the_environment_passes_gymnasiums_checker(root):
    from gymnasium.utils.env_checker import check_env

    env = OpenMechanism(scene=root / "scenes" / "door.toml", overrides={"sim.duration": 0.3})
    check_env(env, skip_render_check=True)


def test_reset_draws_generated_scenes_by_seed():
    env = OpenMechanism(kinds=["drawer"], overrides={"sim.duration": 0.2})
    first, _ = env.reset(seed=11)
    name = env.scene.name
    again, _ = env.reset(seed=11)
    assert env.scene.name == name and name.endswith("drawer")
    assert np.array_equal(first, again)
    assert env.observation_space.contains(first)


def test_pulling_along_the_opening_is_rewarded_and_time_truncates(root):
    env = OpenMechanism(scene=root / "scenes" / "drawer_vertical.toml", overrides={"sim.duration": 0.5})
    env.reset(seed=0)
    sim = env.sim
    # Joint motion that moves the tool up the drawer's guide (ground truth, for the test only).
    up = np.linalg.pinv(sim.jacobian[:3]) @ sim.true_tangent
    total, truncated = 0.0, False
    while not truncated:
        _, reward, terminated, truncated, info = env.step(np.clip(up / np.abs(up).max(), -1, 1))
        assert not terminated
        total += reward
    assert total > 0.0
    assert info["outcome"] == "timeout" and "summary" in info
