#!/usr/bin/env python3
"""mechlab beside MuJoCo on the same model: time per simulation step, alternated.

Builds the MuJoCo equivalent of a bundled prismatic scene (default
scenes/drawer_vertical.toml) from the bundled URDF and the scene file: the arm
from assets/lwr4/lwr4.urdf, the drawer as a slide joint with the scene's mass,
axis and range, the grasp as a weld between the tool point and the handle, and
per-joint position actuators (stiffness K, damping 2 zeta sqrt(K M_ii) as in
mechlab's impedance law) with gravity compensation; implicitfast, the scene's dt,
Newton solver, contacts off. It then times `mujoco.rollout` over as many steps
as `mechlab run --json` took, and `mechlab run` itself (hold and the scene's
strategy, wall_time_s / steps), alternating the programs for --rounds rounds,
and prints the medians and the ratio mechlab / MuJoCo.

Needs the Python `mujoco` package (pip install mujoco) and a release build of
mechlab (cargo build --release). Not part of `cargo test`.
"""

import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import time
import tomllib

import mujoco
import numpy as np
from mujoco import rollout

ROOT = pathlib.Path(__file__).resolve().parents[2]
URDF = ROOT / "assets/lwr4/lwr4.urdf"
TOOL_BODY = "lwr_link_7"
# The URDF's fixed joint tcp_joint: the tool point in the last link's frame.
TCP_OFFSET = np.array([0.0, 0.0, 0.12])
# The work-precision profile: its length [s], how far it moves the tool's set point
# along the mechanism's axis [m], the time steps compared and the reference step [s],
# and the sampling period of the errors [s].
PROFILE_DURATION = 5.0
PROFILE_AMPLITUDE = 0.1
PROFILE_DTS = [0.002, 0.001, 0.0005]
REFERENCE_DT = 0.00005
SAMPLE = 0.01


def mechlab_run(binary, scene, sets):
    """The --json summary of one mechlab run."""
    command = [str(binary), "run", str(scene), "--json"]
    for s in sets:
        command += ["--set", s]
    out = subprocess.run(command, capture_output=True, text=True)
    if out.returncode not in (0, 1):
        sys.exit(f"mechlab failed: {out.stderr}")
    return json.loads(out.stdout)


def build_model(scene, q0):
    """The MuJoCo model of the scene, and the control (joint targets q0) that holds it."""
    sim = scene.get("sim", {})
    robot = scene["robot"]
    mech = scene["mechanism"]
    if mech["kind"] != "prismatic" or scene["grasp"]["kind"] != "rigid":
        sys.exit("only prismatic mechanisms with a rigid grasp are built here")
    dt = sim.get("dt", 0.001)
    stiffness = robot["stiffness"]
    stiffness = np.full(7, stiffness) if np.isscalar(stiffness) else np.array(stiffness)
    zeta = robot.get("damping_ratio", 0.7)

    spec = mujoco.MjSpec.from_file(str(URDF))
    spec.option.timestep = dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.gravity = sim.get("gravity", [0.0, 0.0, -9.81])
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT

    handle = np.array(mech["handle"], dtype=float)
    axis = np.array(mech["axis"], dtype=float)
    axis /= np.linalg.norm(axis)
    drawer = spec.worldbody.add_body(name="drawer", pos=handle)
    drawer.mass = mech["mass"]
    drawer.inertia = [0.01, 0.01, 0.01]
    drawer.explicitinertial = True
    slide = drawer.add_joint(name="slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis)
    slide.range = mech["range"]
    slide.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    slide.damping = [mech.get("damping", 0.0), 0.0, 0.0]
    slide.frictionloss = mech.get("friction", 0.0)
    spec.add_equality(
        type=mujoco.mjtEq.mjEQ_WELD,
        name1=TOOL_BODY,
        name2="drawer",
        objtype=mujoco.mjtObj.mjOBJ_BODY,
    )
    arm_joints = [j.name for j in spec.joints if j.name != "slide"]
    for body in spec.bodies:
        if body.name.startswith("lwr_link"):
            body.gravcomp = 1.0
    for name in arm_joints:
        spec.joint(name).actgravcomp = True
        # No limits in the simulated arm: mechlab's joint limits sit far from this motion.
        spec.joint(name).limited = mujoco.mjtLimited.mjLIMITED_FALSE
    tool_body = next(b for b in spec.bodies if b.name == TOOL_BODY)
    tool_body.add_site(name="tool", pos=TCP_OFFSET)
    spec.add_sensor(name="tool", type=mujoco.mjtSensor.mjSENS_FRAMEPOS, objtype=mujoco.mjtObj.mjOBJ_SITE, objname="tool")
    actuators = [spec.add_actuator(name=f"act_{n}", target=n, trntype=mujoco.mjtTrn.mjTRN_JOINT) for n in arm_joints]
    for act, k in zip(actuators, stiffness):
        act.set_to_position(kp=float(k))
    model = spec.compile()
    data = mujoco.MjData(model)

    # The arm at q0; the damping of the impedance law from the joint-space inertia there.
    arm_qpos = [model.joint(n).qposadr[0] for n in arm_joints]
    data.qpos[arm_qpos] = q0
    mujoco.mj_forward(model, data)
    inertia = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, inertia)
    arm_dof = [model.joint(n).dofadr[0] for n in arm_joints]
    for i, (dof, k) in enumerate(zip(arm_dof, stiffness)):
        model.actuator_biasprm[i, 2] = -2.0 * zeta * np.sqrt(k * inertia[dof, dof])

    # The grasp closed where the tool point is: the drawer's pose in the tool frame.
    tool = model.body(TOOL_BODY).id
    tool_rot = data.xmat[tool].reshape(3, 3)
    tcp = data.xpos[tool] + tool_rot @ TCP_OFFSET
    miss = np.linalg.norm(tcp - handle)
    if miss > 1e-6:
        sys.exit(f"the tool point at q0 is {miss} m off the handle: not the same arm")
    weld = model.eq_data[0]
    weld[0:3] = 0.0  # anchor: the handle, the drawer body's origin
    weld[3:6] = tool_rot.T @ (handle - data.xpos[tool])
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, tool_rot.T.flatten())  # drawer (world axes) in the tool frame
    weld[6:10] = quat
    weld[10] = 1.0
    mujoco.mj_forward(model, data)
    return model, data, np.array(q0)


def time_mujoco(model, data, control, steps):
    """Seconds per step of one rollout of `steps` steps holding `control`."""
    state = np.zeros(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    controls = np.tile(control, (1, steps, 1))
    started = time.perf_counter()
    final, _ = rollout.rollout(model, data, state[None, :], controls, nstep=steps)
    elapsed = time.perf_counter() - started
    return elapsed / steps, final


def profile(q0, dq, t, duration):
    """The set points q_v(t) = q0 + s(t) dq, s(t) = (1 - cos(pi t / T)) / 2 (t clipped to T)."""
    s = 0.5 * (1.0 - np.cos(np.pi * np.minimum(t, duration) / duration))
    return q0[None, :] + s[:, None] * dq[None, :]


def profile_direction(model, data, axis, amplitude):
    """The joint displacement that moves the tool point `amplitude` along `axis` at q0 (J^+)."""
    jac = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jac, None, model.site("tool").id)
    arm_dof = [model.joint(n).dofadr[0] for n in range(model.njnt) if model.joint(n).name != "slide"]
    return np.linalg.pinv(jac[:, arm_dof]) @ (amplitude * np.asarray(axis))


def mujoco_profile(model, data, initial, q0, dq, duration, dt):
    """(times, openings, tool positions) every SAMPLE s of the profile at timestep dt from
    the state `initial`, and the wall seconds per simulated second."""
    model.opt.timestep = dt
    steps = round(duration / dt)
    controls = profile(q0, dq, np.arange(steps) * dt, duration)[None, :, :]
    started = time.perf_counter()
    states, sensors = rollout.rollout(model, data, initial[None, :], controls, nstep=steps)
    wall = time.perf_counter() - started
    every = round(SAMPLE / dt)
    rows = np.arange(every - 1, steps, every)  # the state after step k is at t = (k + 1) dt
    slide = 1 + model.joint("slide").qposadr[0]
    return (rows + 1) * dt, states[0, rows, slide], sensors[0, rows, 0:3], wall / duration


def mechlab_profile(binary, scene, dq, duration, dt):
    """As mujoco_profile, from mechlab's set_point_profile bench (the scene's start)."""
    command = [str(binary), str(scene), str(duration), ",".join(repr(float(x)) for x in dq), str(dt)]
    out = subprocess.run(command, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"set_point_profile failed: {out.stderr}")
    result = json.loads(out.stdout)
    rows = [r for r in result["samples"] if r["t"] > 0.5 * SAMPLE]
    times = np.array([r["t"] for r in rows])
    return times, np.array([r["opening"] for r in rows]), np.array([r["tool"] for r in rows]), result["wall_s"] / duration


def errors(run, reference):
    """Largest error of the opening and of the tool position against the reference run."""
    times, opening, tool, _ = run
    ref_times, ref_opening, ref_tool, _ = reference
    if len(times) != len(ref_times) or np.abs(times - ref_times).max() > 1e-9:
        sys.exit("the runs are not sampled at the same times")
    return np.abs(opening - ref_opening).max(), np.linalg.norm(tool - ref_tool, axis=1).max()


def cost_at_error(points, error):
    """The cost at `error` on a curve of (error, cost) points, log-log interpolated
    (extrapolated from the nearest two points outside the curve)."""
    points = sorted(points)
    logs = np.log([[e, c] for e, c in points])
    i = int(np.clip(np.searchsorted(logs[:, 0], np.log(error)), 1, len(points) - 1))
    (e0, c0), (e1, c1) = logs[i - 1], logs[i]
    return float(np.exp(c0 + (np.log(error) - e0) * (c1 - c0) / (e1 - e0)))


def bench_binary():
    """The set_point_profile bench executable (built if needed)."""
    out = subprocess.run(
        ["cargo", "build", "--release", "--bench", "set_point_profile", "--message-format=json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    for line in out.stdout.splitlines():
        message = json.loads(line)
        if message.get("executable") and message.get("target", {}).get("name") == "set_point_profile":
            return message["executable"]
    sys.exit("no set_point_profile executable")


def work_precision(args, scene, model, data, q0):
    """Both engines follow the same set-point profile at each dt; errors against each
    engine's own run at REFERENCE_DT, cost per simulated second (medians of alternated rounds)."""
    mech = scene["mechanism"]
    initial = np.zeros(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, initial, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    dq = profile_direction(model, data, mech["axis"], PROFILE_AMPLITUDE)
    binary = bench_binary()
    duration = PROFILE_DURATION
    reference = {
        "mujoco": mujoco_profile(model, data, initial, q0, dq, duration, REFERENCE_DT),
        "mechlab": mechlab_profile(binary, args.scene, dq, duration, REFERENCE_DT),
    }
    print(
        f"work-precision: {duration} s profile, tool moved {PROFILE_AMPLITUDE} m along {mech['axis']} at the set points; "
        f"reference openings at T: {reference['mujoco'][1][-1]:.5f} (MuJoCo), {reference['mechlab'][1][-1]:.5f} (mechlab)"
    )
    costs = {(engine, dt): [] for engine in reference for dt in PROFILE_DTS}
    results = {}
    for _ in range(args.rounds):
        for dt in PROFILE_DTS:
            for engine in reference:
                if engine == "mujoco":
                    run = mujoco_profile(model, data, initial, q0, dq, duration, dt)
                else:
                    run = mechlab_profile(binary, args.scene, dq, duration, dt)
                costs[(engine, dt)].append(run[3])
                results[(engine, dt)] = errors(run, reference[engine])
    model.opt.timestep = scene.get("sim", {}).get("dt", 0.001)
    table = {key: (*results[key], statistics.median(c)) for key, c in costs.items()}
    print("| engine | dt [ms] | max opening error [m] | max tool error [m] | wall s per simulated s |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for (engine, dt), (e_open, e_tool, cost) in sorted(table.items()):
        print(f"| {engine} | {dt * 1e3:g} | {e_open:.2e} | {e_tool:.2e} | {cost:.4f} |")
    for dt in PROFILE_DTS:
        mech_open, mech_tool, mech_cost = table[("mechlab", dt)]
        mj_cost = table[("mujoco", dt)][2]
        curve = lambda k: [(v[k], v[2]) for (e, _), v in table.items() if e == "mujoco"]  # noqa: E731
        print(
            f"dt {dt * 1e3:g} ms: cost mechlab / MuJoCo at equal dt {mech_cost / mj_cost:.2f}; at equal error "
            f"(opening) {mech_cost / cost_at_error(curve(0), mech_open):.2f}, "
            f"(tool) {mech_cost / cost_at_error(curve(1), mech_tool):.2f}"
        )
    if args.figure:
        figure(table, args.figure)


def figure(table, path):
    """Error against cost per simulated second, one panel per measure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for k, (axis, title) in enumerate(zip(axes, ["opening", "tool position"])):
        for engine, marker in [("mujoco", "s"), ("mechlab", "o")]:
            points = sorted((dt, v) for (e, dt), v in table.items() if e == engine)
            axis.loglog([v[2] for _, v in points], [v[k] for _, v in points], marker=marker, label=engine)
            for dt, v in points:
                axis.annotate(f"{dt * 1e3:g} ms", (v[2], v[k]), textcoords="offset points", xytext=(4, 4), fontsize=8)
        axis.set_xlabel("wall seconds per simulated second")
        axis.set_ylabel(f"largest {title} error [m] vs dt = {REFERENCE_DT * 1e3:g} ms")
        axis.set_title(title)
        axis.grid(True, which="both", alpha=0.3)
        axis.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", default=ROOT / "scenes/drawer_vertical.toml", type=pathlib.Path)
    parser.add_argument("--mechlab", default=ROOT / "target/release/mechlab", type=pathlib.Path)
    parser.add_argument("--rounds", default=5, type=int)
    parser.add_argument("--skip-step", action="store_true", help="only the work-precision comparison")
    parser.add_argument("--skip-work-precision", action="store_true", help="only the per-step timing")
    parser.add_argument("--figure", type=pathlib.Path, help="PNG of the work-precision comparison")
    args = parser.parse_args()

    scene = tomllib.loads(args.scene.read_text())
    strategy = scene.get("controller", {}).get("strategy", "hierarchical")
    probe = mechlab_run(args.mechlab, args.scene, [])
    model, data, control = build_model(scene, probe["q0"])
    steps = probe["steps"]

    if not args.skip_work_precision:
        work_precision(args, scene, model, data, np.array(probe["q0"]))
    if args.skip_step:
        return

    # A check that the two hold the drawer alike: opening after 1 s of hold.
    _, final = time_mujoco(model, data, control, 1000)
    slide_qpos = 1 + model.joint("slide").qposadr[0]  # the state starts with the time
    held = mechlab_run(args.mechlab, args.scene, ["controller.strategy=hold", "sim.duration=1"])
    print(
        f"after 1 s of hold: drawer opening {final[0, -1, slide_qpos]:.2e} m (MuJoCo) "
        f"vs {held['opening']:.2e} m (mechlab)"
    )

    times = {"mujoco": [], "hold": [], strategy: []}
    for _ in range(args.rounds):
        per_step, _ = time_mujoco(model, data, control, steps)
        times["mujoco"].append(per_step)
        for name, sets in [("hold", ["controller.strategy=hold"]), (strategy, [])]:
            s = mechlab_run(args.mechlab, args.scene, sets)
            times[name].append(s["wall_time_s"] / s["steps"])
    median = {name: statistics.median(t) for name, t in times.items()}
    print(f"{args.scene.name}: {steps} steps, {args.rounds} alternated rounds, median us per step:")
    for name, t in median.items():
        print(f"  {name:14s} {t * 1e6:8.2f}   (rounds: {', '.join(f'{x * 1e6:.1f}' for x in times[name])})")
    for name in ["hold", strategy]:
        print(f"ratio mechlab {name} / MuJoCo physics step: {median[name] / median['mujoco']:.2f}")


if __name__ == "__main__":
    main()
