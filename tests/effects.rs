//! The physical effects of issue 11, each a scene key that is off by default:
//! joint armature and friction, encoder noise, quantisation and delay, a grasp
//! that can slip, play in the guide. Each test shows the effect doing what it
//! should, and the failure or the difference without it.

mod common;

use common::{mechlab, scene, setup};
use mechlab::robot::{JointVector, forward_kinematics, tcp_jacobian};
use mechlab::setup::RunModel;
use mechlab::sim::World;

/// The step response of joint 7 (the flange) under the joint impedance, grasp
/// open, the other joints held: q7 at every period for `seconds` after q_v7
/// steps by `step` rad.
fn joint7_step_response(sets: &[&str], step: f64, seconds: f64) -> Vec<f64> {
    let s = setup("drawer.toml", sets);
    let law = RunModel::new(&s).impedance;
    let mut world = World::new(&s);
    world.release_grasp();
    let mut q_v = s.q0;
    q_v[6] += step;
    let steps = (seconds / s.scene.sim.dt).round() as usize;
    (0..steps)
        .map(|_| {
            let m = world.measure();
            world.step(&law.torque(&s.robot, &m.q, &m.qd, &q_v).torque);
            world.measure().q[6] - s.q0[6]
        })
        .collect()
}

/// Largest excursion of a step response beyond its target, as a fraction of the step.
fn overshoot(response: &[f64], step: f64) -> f64 {
    response
        .iter()
        .map(|q| (q - step) / step)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Sign changes of the step-to-step motion: the period-2 ringing of an explicit
/// damping with D dt > M (a negative real root of the discrete loop) changes sign every step.
fn reversals(response: &[f64]) -> usize {
    let moves: Vec<f64> = response.windows(2).map(|w| w[1] - w[0]).collect();
    moves.windows(2).filter(|w| w[0] * w[1] < 0.0).count()
}

#[test]
fn armature_removes_the_damping_ringing_of_joint_7_at_k_200() {
    let step = 0.05;
    let base = ["robot.stiffness=200", "sim.dt=0.001", "sim.gravity=[0.0, 0.0, 0.0]"];
    let bare = joint7_step_response(&base, step, 0.2);
    let with_armature = joint7_step_response(&[&base[..], &["robot.armature=1e-3"]].concat(), step, 0.2);
    let (o_bare, o_armature) = (overshoot(&bare, step), overshoot(&with_armature, step));
    let (r_bare, r_armature) = (reversals(&bare[..50]), reversals(&with_armature[..50]));
    println!("overshoot: {o_bare:.4} without armature, {o_armature:.4} with 1e-3 kg m^2");
    println!("reversals in the first 50 ms: {r_bare} without, {r_armature} with");
    // Without armature (M77 = 2.4e-4 kg m^2) D dt / M77 = 1.28: joint 7 rings at the sampling rate.
    assert!(r_bare > 25, "the bare joint 7 reverses {r_bare} times only");
    // With it the response is the smooth one of zeta = 0.7: it crosses the target once.
    assert!(r_armature <= 2, "with armature joint 7 reverses {r_armature} times");
    assert!(
        o_armature < o_bare,
        "overshoot {o_armature} with armature, {o_bare} without"
    );
    assert!((with_armature.last().unwrap() - step).abs() < 1e-3 * step);
}

/// Joint 7's travel over `seconds` under a constant torque `torque` on it alone,
/// with the joint friction `friction` on every joint, no gravity, grasp open.
fn joint7_travel(friction: f64, torque: f64, seconds: f64) -> f64 {
    let s = setup(
        "drawer.toml",
        &[
            &format!("robot.joint_friction={friction}"),
            "sim.gravity=[0.0, 0.0, 0.0]",
        ],
    );
    let mut world = World::new(&s);
    world.release_grasp();
    let mut tau = JointVector::<7>::zeros();
    tau[6] = torque;
    for _ in 0..(seconds / s.scene.sim.dt).round() as usize {
        world.step(&tau);
    }
    world.measure().q[6] - s.q0[6]
}

#[test]
fn joint_friction_holds_below_its_torque_and_gives_way_above() {
    let friction = 0.5;
    let below = joint7_travel(friction, 0.8 * friction, 0.5);
    let above = joint7_travel(friction, 1.2 * friction, 0.5);
    let free = joint7_travel(0.0, 0.2 * friction, 0.5);
    println!("joint 7 travel in 0.5 s: {below:e} rad at 0.8 f, {above} rad at 1.2 f, {free} rad without friction");
    assert!(
        below.abs() < 1e-5,
        "joint 7 crept {below} rad under 80 % of its friction"
    );
    assert!(
        above > 0.1,
        "joint 7 moved only {above} rad under 120 % of its friction"
    );
    // The net torque 0.2 f turns it alike with and without friction.
    assert!(
        (above - free).abs() < 0.05 * free,
        "{above} rad against {free} rad without friction"
    );
}

/// Each `--set` of `cases` (set, key, reason) on `drawer` is refused with exit 2 and
/// `error: <file>: <key>: ...` naming the reason.
fn refused(cases: &[(&str, &str, &str)]) {
    let file = scene("drawer.toml");
    let file = file.to_str().unwrap();
    for (set, key, reason) in cases {
        let (code, _, stderr) = mechlab(&["run", file, "--set", set]);
        assert_eq!(code, 2, "{set}: {stderr}");
        assert!(
            stderr.contains(&format!("{file}: {key}: ")) && stderr.contains(reason),
            "{set}: {stderr}"
        );
    }
}

#[test]
fn per_joint_effect_keys_are_validated() {
    refused(&[
        ("robot.armature=-1", "robot.armature", "outside"),
        (
            "robot.armature=[0.1, 0.2]",
            "robot.armature",
            "expected one number or 7 numbers",
        ),
        (
            "robot.joint_friction=\"a\"",
            "robot.joint_friction",
            "expected a number",
        ),
        ("robot.joint_friction=1e9", "robot.joint_friction", "outside"),
        ("mechanism.play=-0.001", "mechanism.play", "outside"),
        ("mechanism.play=1", "mechanism.play", "outside"),
    ]);
}

/// The sensed joint angles of a world at rest (no gravity, grasp closed) over
/// `steps` periods, with `sets`; and the true angles (ideal sensing) alike.
fn sensed_at_rest(sets: &[&str], steps: usize) -> Vec<(JointVector<7>, JointVector<7>)> {
    let zero_g = "sim.gravity=[0.0, 0.0, 0.0]";
    let mut sensed = World::new(&setup("drawer.toml", &[&[zero_g][..], sets].concat()));
    let mut ideal = World::new(&setup("drawer.toml", &[zero_g]));
    (0..steps)
        .map(|_| {
            sensed.step(&JointVector::zeros());
            ideal.step(&JointVector::zeros());
            (sensed.measure().q, ideal.measure().q)
        })
        .collect()
}

#[test]
fn encoder_noise_has_the_stated_standard_deviation() {
    let sigma = 1e-4;
    let samples = sensed_at_rest(&[&format!("sensing.encoder_noise={sigma}"), "sensing.seed=3"], 4000);
    let errors: Vec<f64> = samples
        .iter()
        .flat_map(|(sensed, truth)| (sensed - truth).iter().copied().collect::<Vec<_>>())
        .collect();
    let n = errors.len() as f64;
    let mean = errors.iter().sum::<f64>() / n;
    let std = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
    println!("{n} samples: mean {mean:e} rad, standard deviation {std:e} rad (stated {sigma:e})");
    // 28000 samples: the standard error of the estimate is 0.4 %.
    assert!(
        (std - sigma).abs() < 0.02 * sigma,
        "standard deviation {std:e}, stated {sigma:e}"
    );
    assert!(mean.abs() < 0.03 * sigma, "mean {mean:e}");
    // White: successive errors of one joint are uncorrelated.
    let joint: Vec<f64> = samples.iter().map(|(s, t)| s[2] - t[2]).collect();
    let lag1 = joint.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / (joint.len() as f64 * std * std);
    assert!(lag1.abs() < 0.05, "lag-1 correlation {lag1}");
    // The same seed gives the same run; another seed another one.
    let again = sensed_at_rest(&[&format!("sensing.encoder_noise={sigma}"), "sensing.seed=3"], 10);
    let other = sensed_at_rest(&[&format!("sensing.encoder_noise={sigma}"), "sensing.seed=4"], 10);
    assert_eq!(again[9].0, samples[9].0);
    assert_ne!(other[9].0, samples[9].0);
}

#[test]
fn encoder_resolution_rounds_to_the_step() {
    let step = 1e-3;
    for (sensed, truth) in sensed_at_rest(&[&format!("sensing.encoder_resolution={step}")], 50) {
        for (s, t) in sensed.iter().zip(truth.iter()) {
            let ticks = s / step;
            assert!((ticks - ticks.round()).abs() < 1e-9, "{s} is not a multiple of {step}");
            assert!(
                (s - t).abs() <= 0.5 * step + 1e-12,
                "{s} rounds {t} to more than half a step"
            );
        }
    }
}

#[test]
fn sensing_delay_returns_the_sample_from_delay_periods_earlier() {
    // The arm falls under gravity (no torques, grasp open), so every period differs.
    let delay = 3;
    let run = |sets: &[&str]| {
        let s = setup("drawer.toml", sets);
        let mut world = World::new(&s);
        world.release_grasp();
        (0..40)
            .map(|_| {
                world.step(&JointVector::zeros());
                world.measure()
            })
            .collect::<Vec<_>>()
    };
    let ideal = run(&[]);
    let delayed = run(&[&format!("sensing.delay={delay}")]);
    for k in delay..ideal.len() {
        assert_eq!(delayed[k], ideal[k - delay], "period {k}");
    }
    assert_ne!(ideal[delay], ideal[0], "the arm moved");
}

#[test]
fn sensing_keys_are_validated() {
    refused(&[
        ("sensing.encoder_noise=-1e-3", "sensing.encoder_noise", "outside"),
        ("sensing.encoder_resolution=1", "sensing.encoder_resolution", "outside"),
        ("sensing.delay=1.5", "sensing.delay", "whole number"),
        ("sensing.delay=-1", "sensing.delay", "whole number"),
        ("sensing.seed=\"x\"", "sensing.seed", "expected a number"),
        ("sensing.lag=1", "sensing.lag", "unknown key"),
    ]);
}

/// The handle's offset from its closed position, across the opening axis, after
/// the drawer (grasp open, alone) has rested for 0.5 s under `gravity`, with `play`.
fn lateral_rest_offset(play: f64, gravity: &str) -> nalgebra::Vector3<f64> {
    let s = setup(
        "drawer.toml",
        &[&format!("mechanism.play={play}"), &format!("sim.gravity={gravity}")],
    );
    let mut world = World::new(&s);
    world.release_grasp();
    for _ in 0..500 {
        world.step(&JointVector::zeros());
    }
    let offset = world.mechanism_state().handle - s.scene.mechanism.handle;
    let axis = s.scene.mechanism.axis.into_inner();
    offset - axis * axis.dot(&offset)
}

#[test]
fn play_applies_to_prismatic_guides_only() {
    let file = scene("door.toml");
    let (code, _, stderr) = mechlab(&["run", file.to_str().unwrap(), "--set", "mechanism.play=0.002"]);
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("mechanism.play: applies to prismatic mechanisms only"),
        "{stderr}"
    );
}

#[test]
fn play_lets_the_handle_move_sideways_by_the_backlash_and_no_further() {
    let play = 0.004;
    // The drawer opens along -x; a pull along -y, then +y, then down.
    for (gravity, direction) in [
        ("[0.0, -9.81, 0.0]", nalgebra::Vector3::new(0.0, -1.0, 0.0)),
        ("[0.0, 29.43, 0.0]", nalgebra::Vector3::new(0.0, 1.0, 0.0)),
        ("[0.0, 0.0, -9.81]", nalgebra::Vector3::new(0.0, 0.0, -1.0)),
    ] {
        let offset = lateral_rest_offset(play, gravity);
        println!("gravity {gravity}: handle shifted {offset:?} m with play {play} m");
        assert!(
            (offset - direction * play / 2.0).norm() < 0.02 * play,
            "gravity {gravity}: shifted {offset:?}, expected {} m along {direction:?}",
            play / 2.0
        );
        let rigid = lateral_rest_offset(0.0, gravity);
        assert!(rigid.norm() < 1e-5, "without play the handle shifted {rigid:?}");
    }
}

/// Slip of the tool along the handle [m] and the largest grasp force along it [N]
/// over 1 s, while the impedance pushes the tool along the handle with about
/// `force` newtons (q_v offset by K^-1 J^T F); the drawer's guide takes the push.
fn slip_under(force: f64, sets: &[&str]) -> (f64, f64) {
    let s = setup("drawer.toml", sets);
    let bar = s
        .scene
        .grasp
        .slip
        .map_or(nalgebra::Vector3::y(), |slip| slip.axis.into_inner());
    let law = RunModel::new(&s).impedance;
    let mut world = World::new(&s);
    let jacobian = tcp_jacobian(&s.robot, &forward_kinematics(&s.robot, &s.q0));
    let wrench = nalgebra::Vector6::new(bar.x, bar.y, bar.z, 0.0, 0.0, 0.0) * force;
    let q_v = s.q0 + (jacobian.transpose() * wrench).component_div(&s.stiffness);
    let mut largest: f64 = 0.0;
    for _ in 0..1000 {
        let m = world.measure();
        world.step(&law.torque(&s.robot, &m.q, &m.qd, &q_v).torque);
        largest = largest.max(world.grasp_force().dot(&bar).abs());
    }
    let tool = world.link_poses(&s.robot.tcp_offset).tcp.translation.vector;
    ((tool - world.mechanism_state().handle).dot(&bar), largest)
}

#[test]
fn slip_lets_the_tool_slide_along_the_handle_above_mu_n_and_holds_below() {
    let slip = ["grasp.slip.normal_force=20.0", "grasp.slip.friction=0.5"];
    let holding = 0.5 * 20.0;
    let (held, held_force) = slip_under(0.6 * holding, &slip);
    let (slid, slid_force) = slip_under(2.0 * holding, &slip);
    let (rigid, rigid_force) = slip_under(2.0 * holding, &[]);
    // A compliant grasp slips alike: along the handle the friction replaces its spring.
    let compliant = [
        &slip[..],
        &[
            "grasp.kind=\"compliant\"",
            "grasp.linear_stiffness=5000",
            "grasp.angular_stiffness=50",
        ],
    ]
    .concat();
    let (compliant_held, _) = slip_under(0.6 * holding, &compliant);
    let (compliant_slid, compliant_force) = slip_under(2.0 * holding, &compliant);
    println!(
        "compliant grasp: slip {compliant_held:e} m at 6 N, {compliant_slid:e} m at 20 N ({compliant_force:.2} N)"
    );
    // The compliant grasp's own spring (5000 N/m) gives 1.2 mm at 6 N; it slides no further.
    assert!(
        compliant_held.abs() < 2e-3,
        "compliant: slipped {compliant_held} m under 60 % of mu N"
    );
    // The springs across the handle add a few percent along it as the tool turns.
    assert!(
        compliant_slid > 5e-3 && compliant_force < 1.1 * holding,
        "compliant: {compliant_slid} m, {compliant_force} N"
    );
    println!("push 6 N: slip {held:e} m, force along the handle {held_force:.2} N");
    println!("push 20 N: slip {slid:e} m, force along the handle {slid_force:.2} N");
    println!("push 20 N, rigid grasp: slip {rigid:e} m, force {rigid_force:.2} N");
    // Below mu N the pads only give elastically (0.1 mm at 10 N for a rigid grasp).
    assert!(held.abs() < 1e-4, "slipped {held} m under 60 % of mu N");
    assert!(slid > 5e-3, "slipped only {slid} m under twice mu N");
    assert!(
        slid_force < 1.05 * holding,
        "{slid_force} N along the handle, mu N = {holding} N"
    );
    assert!(
        rigid.abs() < 1e-4 && rigid_force > 1.5 * holding,
        "rigid: {rigid} m, {rigid_force} N"
    );
}

#[test]
fn slip_keys_are_validated() {
    refused(&[
        ("grasp.slip.normal_force=-1", "grasp.slip.normal_force", "outside"),
        ("grasp.slip.friction=100", "grasp.slip.friction", "outside"),
        (
            "grasp.slip.axis=[1.0, 0.0, 0.0]",
            "grasp.slip.axis",
            "must lie across grasp.approach",
        ),
        ("grasp.slip.axis=[0.0, 0.0, 0.0]", "grasp.slip.axis", "non-zero"),
        ("grasp.slip.grip=1", "grasp.slip.grip", "unknown key"),
        ("grasp.slip=1", "grasp.slip", "expected a table"),
    ]);
}
