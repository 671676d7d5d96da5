#!/usr/bin/env python3
"""Robots of example-robot-data against Pinocchio, and whether each opens the
vertical drawer.

Needs a Python with `example-robot-data` and `pin` (Pinocchio) installed:
    python3 -m venv /work/venv-erd && /work/venv-erd/bin/pip install example-robot-data pin
    /work/venv-erd/bin/python scripts/erd_compare.py OUT [--run]

Writes into OUT:
- scenes/NAME.toml: scenes/drawer_vertical.toml with the robot NAME and its
  handle moved where that robot reaches it;
- reference.json: for every robot, three configurations of the arm's joints with
  the tool pose and gravity torques Pinocchio computes on the same URDF, the joints
  of `locked_joints` (and every other joint off the chain, at its zero) held by
  `pinocchio.buildReducedModel`, the tool frame placed by `tcp_offset`/`tcp_rpy`.
The Rust test `cargo test --release --test chains -- --ignored example_robot_data`
with MECHLAB_ERD_REFERENCE=OUT/reference.json compares mechlab's model with it.
With --run, `mechlab run --json` runs every scene and a table is printed.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parent.parent
SHARE = Path(pin.__file__).resolve().parents[4] / "share"
ERD = SHARE / "example-robot-data" / "robots"
HALF_PI = math.pi / 2

# name, URDF below ERD, tcp_link, extra [robot] keys (TOML), handle, stiffness.
ROBOTS = [
    ("ur5", "ur_description/urdf/ur5_robot.urdf", "tool0", {}, [0.45, 0.15, 0.15], 100.0),
    ("ur10", "ur_description/urdf/ur10_robot.urdf", "tool0", {}, [0.65, 0.2, 0.2], 200.0),
    ("z1", "z1_description/urdf/z1.urdf", "gripperStator", {"tcp_rpy": [0.0, HALF_PI, 0.0]}, [0.3, 0.0, 0.1], 50.0),
    (
        "baxter_left",
        "baxter_description/urdf/baxter.urdf",
        "left_gripper",
        {"locked_joints": {"right_s0": -0.8, "right_s1": -0.5, "right_e1": 1.5}},
        [0.75, 0.35, -0.1],
        100.0,
    ),
    (
        "baxter_right",
        "baxter_description/urdf/baxter.urdf",
        "right_gripper",
        {"locked_joints": {"left_s0": 0.8, "left_s1": -0.5, "left_e1": 1.5}},
        [0.75, -0.35, -0.1],
        100.0,
    ),
    (
        "tiago",
        "tiago_description/robots/tiago.urdf",
        "arm_tool_link",
        {"locked_joints": {"torso_lift_joint": 0.15}, "tcp_rpy": [0.0, HALF_PI, 0.0]},
        [0.6, -0.2, 0.55],
        100.0,
    ),
    ("panda", "panda_description/urdf/panda.urdf", "panda_hand_tcp", {}, [0.5, 0.0, 0.25], 100.0),
    ("kinova", "kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", {}, [0.4, 0.2, 0.2], 60.0),
]


def toml_value(value):
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(float(value))


def scene_text(name, urdf, tcp_link, keys, handle, stiffness):
    """drawer_vertical with this robot, its handle at `handle`, lifted 0.2 m."""
    base = (ROOT / "scenes" / "drawer_vertical.toml").read_text()
    robot = [f'urdf = "file://{ERD / urdf}"', f'tcp_link = "{tcp_link}"', f"stiffness = {stiffness}"]
    robot += [f"{k} = {toml_value(v)}" for k, v in keys.items()]
    lines = []
    for line in base.splitlines():
        if line.startswith("name = "):
            line = f'name = "drawer_vertical_{name}"'
        elif line.startswith(("initial_q", "stiffness")):
            continue
        elif line.startswith("handle = "):
            line = f"handle = {toml_value(handle)}"
        elif line.startswith(("range = ", "opening = ")):
            line = line.replace("0.3", "0.2")
        lines.append(line)
        if line == "[robot]":
            lines += robot
    return "\n".join(lines) + "\n"


def chain_joints(model, frame_id):
    """The joints (ids) from the universe to the frame's parent joint, in order."""
    joints = []
    j = model.frames[frame_id].parentJoint
    while j > 0:
        joints.append(j)
        j = model.parents[j]
    return joints[::-1]


def set_joint(model, q, joint_id, value):
    """Sets one joint of q: revolute/prismatic directly, continuous as (cos, sin)."""
    idx, nq = model.joints[joint_id].idx_q, model.joints[joint_id].nq
    if nq == 1:
        q[idx] = value
    else:
        q[idx : idx + 2] = [math.cos(value), math.sin(value)]


def reduced_arm(urdf, tcp_link, locked):
    """The URDF's model with every joint off the chain (and each of `locked`) held."""
    full = pin.buildModelFromUrdf(str(urdf))
    tcp = full.getFrameId(tcp_link, pin.BODY)
    chain = set(chain_joints(full, tcp)) - {full.getJointId(n) for n in locked}
    q_ref = pin.neutral(full)
    for name, value in locked.items():
        set_joint(full, q_ref, full.getJointId(name), value)
    held = [j for j in range(1, full.njoints) if j not in chain]
    return pin.buildReducedModel(full, held, q_ref)


def configurations(model, names):
    """Three configurations inside the limits: near zero, mid-range, and a spread one."""
    rng = np.random.default_rng(22)
    result = []
    for kind in ("zero", "middle", "random"):
        q = []
        for name in names:
            j = model.joints[model.getJointId(name)]
            lo, hi = model.lowerPositionLimit[j.idx_q], model.upperPositionLimit[j.idx_q]
            if j.nq == 2 or not (np.isfinite(lo) and np.isfinite(hi)) or hi - lo > 100:
                lo, hi = -math.pi, math.pi
            value = {"zero": 0.0, "middle": 0.5 * (lo + hi), "random": rng.uniform(lo, hi)}[kind]
            q.append(float(min(max(value, lo + 0.01), hi - 0.01)))
        result.append(q)
    return result


def reference(urdf, tcp_link, keys):
    locked = keys.get("locked_joints", {})
    model = reduced_arm(urdf, tcp_link, locked)
    data = model.createData()
    tcp = model.getFrameId(tcp_link, pin.BODY)
    names = [model.names[j] for j in chain_joints(model, tcp)]
    tool = pin.SE3(pin.rpy.rpyToMatrix(*keys.get("tcp_rpy", [0.0] * 3)), np.array(keys.get("tcp_offset", [0.0] * 3)))
    cases = []
    for values in configurations(model, names):
        q = pin.neutral(model)
        for name, value in zip(names, values):
            set_joint(model, q, model.getJointId(name), value)
        pin.framesForwardKinematics(model, data, q)
        pose = data.oMf[tcp] * tool
        gravity = pin.computeGeneralizedGravity(model, data, q)
        torques = [float(gravity[model.joints[model.getJointId(n)].idx_v]) for n in names]
        cases.append(
            {
                "q": values,
                "position": pose.translation.tolist(),
                "rotation": pose.rotation.tolist(),
                "gravity": torques,
            }
        )
    return {"joints": names, "cases": cases}


def run_scene(scene):
    out = subprocess.run(
        [str(ROOT / "target/release/mechlab"), "run", str(scene), "--json"], capture_output=True, text=True
    )
    if out.returncode == 2:
        return {"outcome": "invalid", "abort_reason": out.stderr.strip()}
    return json.loads(out.stdout)


def main():
    out = Path(sys.argv[1])
    (out / "scenes").mkdir(parents=True, exist_ok=True)
    references = {}
    for name, urdf, tcp_link, keys, handle, stiffness in ROBOTS:
        scene = out / "scenes" / f"{name}.toml"
        scene.write_text(scene_text(name, urdf, tcp_link, keys, handle, stiffness))
        references[name] = {"scene": str(scene), **reference(ERD / urdf, tcp_link, keys)}
    (out / "reference.json").write_text(json.dumps(references, indent=1))
    print(f"wrote {out / 'reference.json'} and {len(ROBOTS)} scenes")
    if "--run" in sys.argv:
        print("| robot | joints | outcome | time to open [s] | RMS f_perp measured [N] | peak force [N] |")
        print("|---|---|---|---|---|---|")
        for name, *_ in ROBOTS:
            s = run_scene(out / "scenes" / f"{name}.toml")
            t = s.get("time_to_open")
            reason = f" ({s['abort_reason']})" if s.get("abort_reason") else ""
            print(
                f"| {name} | {len(references[name]['joints'])} | {s['outcome']}{reason} | "
                f"{t if t is None else round(t, 2)} | {s.get('rms_f_perp_measured', float('nan')):.2f} | "
                f"{s.get('peak_force_measured', float('nan')):.1f} |"
            )


if __name__ == "__main__":
    main()
