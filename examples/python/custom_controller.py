"""A Cartesian impedance baseline written in Python, opening the bundled door.

The scene's controller is replaced by this one (``controller.strategy =
"external"``): every control step it reads what the robot senses and sets q_v.
The tool is pulled along an estimate d of the opening direction by a Cartesian
spring whose set point leads the tool by e along d; e grows while the tool is
slower than ``SPEED`` and shrinks when it is faster (at most ``MAX_LEAD``). The
spring's force becomes joint torques through J^T, and the joint impedance K
yields them at q_v = q + K^-1 J^T f. Rotations are left free: a rigid grasp turns
the tool with the handle. A joint spring towards the start pose, projected into the
null space of J^T, keeps the arm's self-motion near that pose (without it the wrist
bent until link 7 met link 5 of the LWR's earlier cylinder wrist). d starts at the scene's initial guess and follows the
tool's velocity, low-pass filtered, once the tool moves.

    python examples/python/custom_controller.py [scenes/door.toml]
"""

import json
import sys
from pathlib import Path

import numpy as np

import mechlab

SPEED = 0.05  # wanted tool speed along d [m/s]
STIFFNESS = 400.0  # Cartesian spring [N/m]
MAX_LEAD = 0.1  # the set point leads the tool by at most this [m]
TIME_CONSTANT = 0.05  # low-pass of the tool velocity for d [s]
MIN_SPEED = 0.005  # below this tool speed d is held [m/s]
POSTURE_STIFFNESS = 10.0  # null-space joint spring towards the start pose [N m/rad]


def open_mechanism(scene):
    sim = mechlab.Simulation(scene)
    dt = sim.dt
    d = sim.d
    velocity = np.zeros(3)
    lead = 0.0
    start = sim.q.copy()
    while not sim.done:
        jacobian = sim.jacobian
        tool_velocity = jacobian[:3] @ sim.qd
        velocity += (tool_velocity - velocity) * (dt / TIME_CONSTANT)
        if np.linalg.norm(velocity) > MIN_SPEED:
            d = velocity / np.linalg.norm(velocity)
        lead = np.clip(lead + (SPEED - d @ tool_velocity) * dt, 0.0, MAX_LEAD)
        force = STIFFNESS * lead * d
        nullspace = np.eye(len(start)) - jacobian.T @ np.linalg.pinv(jacobian.T)
        torque = jacobian[:3].T @ force + nullspace @ (POSTURE_STIFFNESS * (start - sim.q))
        sim.set_q_v(sim.q + torque / sim.stiffness)
        sim.step()
    return sim.summary()


def main():
    root = Path(__file__).resolve().parents[2]
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "scenes" / "door.toml"
    scene = mechlab.load_scene(path, overrides={"controller.strategy": "external"})
    summary = open_mechanism(scene)
    print(json.dumps(summary, indent=2))
    return 0 if summary["outcome"] == "opened" else 1


if __name__ == "__main__":
    sys.exit(main())
