import numpy as np
import pytest

import mechlab


@pytest.fixture
def door(root):
    return mechlab.load_scene(root / "scenes" / "door.toml", overrides={"sim.duration": 0.5})


@pytest.fixture
def external(root):
    return mechlab.load_scene(
        root / "scenes" / "door.toml", overrides={"sim.duration": 0.5, "controller.strategy": "external"}
    )


def test_the_state_reads_as_numpy_arrays(door):
    sim = mechlab.Simulation(door)
    n = door.joint_count
    assert np.allclose(sim.q, door.q0, atol=1e-3)
    assert np.array_equal(sim.q_v, door.q0)
    assert np.array_equal(sim.tau, np.zeros(n))
    sim.step(10)
    assert sim.steps == 10 and sim.time == pytest.approx(0.01)
    for name, shape in [("q", (n,)), ("qd", (n,)), ("q_v", (n,)), ("tau", (n,)), ("tcp", (7,)),
                        ("force_estimated", (3,)), ("force_sensed", (3,)), ("force_measured", (3,)), ("d", (3,)),
                        ("true_tangent", (3,)), ("stiffness", (n,))]:
        value = getattr(sim, name)
        assert isinstance(value, np.ndarray) and value.shape == shape, name
        assert np.all(np.isfinite(value)), name
    assert sim.jacobian.shape == (6, n)
    assert np.linalg.norm(sim.true_tangent) == pytest.approx(1.0)
    assert sim.outcome is None and not sim.done


def test_the_jacobian_and_pose_agree_with_finite_differences(door):
    sim = mechlab.Simulation(door)
    q = sim.q
    assert np.allclose(sim.jacobian_at(q), sim.jacobian)
    assert np.allclose(sim.tcp_at(q), sim.tcp)
    h = 1e-6
    for i in range(door.joint_count):
        dq = np.zeros_like(q)
        dq[i] = h
        velocity = (sim.tcp_at(q + dq)[:3] - sim.tcp_at(q - dq)[:3]) / (2 * h)
        assert np.allclose(velocity, sim.jacobian[:3, i], atol=1e-6)


def test_the_estimated_force_is_the_impedance_through_the_jacobian(door):
    sim = mechlab.Simulation(door)
    sim.step(200)
    torque = sim.stiffness * (sim.q_v - sim.q)
    wrench = np.linalg.pinv(sim.jacobian.T) @ torque
    assert np.allclose(wrench[:3], sim.force_estimated, atol=1e-3 * max(1.0, np.abs(wrench).max()))


def test_summary_while_running_and_reset(door):
    sim = mechlab.Simulation(door)
    sim.step(100)
    running = sim.summary()
    assert running["outcome"] is None and running["steps"] == 100
    assert sim.step(1000)
    assert sim.outcome == "timeout" and sim.done
    with pytest.raises(RuntimeError, match="reset"):
        sim.step()
    assert sim.summary()["outcome"] == "timeout"
    sim.reset()
    assert sim.steps == 0 and not sim.done
    assert np.array_equal(sim.q_v, door.q0)


def test_reset_repeats_the_run_exactly(door):
    sim = mechlab.Simulation(door)
    sim.step(300)
    first = sim.q.copy()
    sim.reset()
    sim.step(300)
    assert np.array_equal(sim.q, first)


def test_external_q_v_drives_the_arm(external):
    sim = mechlab.Simulation(external)
    q_v = sim.q_v.copy()
    sim.step(50)
    assert np.array_equal(sim.q_v, q_v)
    q_v[0] += 0.05
    sim.set_q_v(q_v)
    sim.step(300)
    assert np.array_equal(sim.q_v, q_v)
    assert sim.tau[0] != 0.0
    assert abs(sim.force_estimated).max() > 0.1


def test_set_q_v_is_refused_where_it_cannot_act(door, external):
    with pytest.raises(ValueError, match="external"):
        mechlab.Simulation(door).set_q_v(door.q0)
    sim = mechlab.Simulation(external)
    with pytest.raises(ValueError, match="7 entries"):
        sim.set_q_v(np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        sim.set_q_v(np.full(7, np.nan))


def test_the_cli_holds_an_external_q_v_at_the_start(external):
    summary = mechlab.run(external)
    assert summary["strategy"] == "external"
    assert summary["outcome"] == "timeout"
    assert summary["opening"] < 1e-3
