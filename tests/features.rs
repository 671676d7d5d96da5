//! Each feature of the controller against a figure it alone produces: the
//! velocity filter's time constant, the damped inverse's bound, the joint-limit
//! level's margin, and what each orientation and null-space mode changes. A test
//! here fails when its feature is switched off or ignored.

mod common;

use common::setup;
use mechlab::control::estimator::{EstimatorKind, TangentEstimator};
use mechlab::control::hierarchy::{PinvSettings, PrioritySolver};
use mechlab::control::strategy::{NullspaceMode, build_controller};
use mechlab::robot::{JointVector, forward_kinematics};
use mechlab::run::{Outcome, Run, Stepped};
use mechlab::setup::{LEVEL_PINV, RunModel};
use nalgebra::{SMatrix, SVector, Unit, Vector3};

/// The bundled LWR's joint count.
const NJ: usize = 7;

/// The time at which the filter first turns d for a velocity step of `speed` that
/// starts at t = 0: the filtered speed speed (1 - e^(-t/tau)) passes `min_speed`.
fn first_turn(time_constant: f64, speed: f64, min_speed: f64, dt: f64) -> f64 {
    let start = Unit::new_normalize(Vector3::z());
    let mut estimator = TangentEstimator::new(
        EstimatorKind::VelocityFilter {
            time_constant,
            min_speed,
        },
        start,
    );
    let velocity = Vector3::new(1.0, 0.0, 1.0).normalize() * speed;
    for step in 1..=100_000 {
        let d = estimator.update(&velocity, dt);
        if d.angle(&start) > 0.0 {
            return step as f64 * dt;
        }
    }
    panic!("d never turned");
}

#[test]
fn the_velocity_filter_responds_to_a_step_with_its_time_constant() {
    // With min_speed at 1 - 1/e of the step, d first turns when t = tau.
    for time_constant in [0.02, 0.05, 0.5, 2.0] {
        let speed = 0.05;
        let t = first_turn(time_constant, speed, speed * (1.0 - (-1.0f64).exp()), 0.001);
        assert!(
            (t - time_constant).abs() <= 0.1 * time_constant,
            "tau {time_constant} s: d turned after {t} s"
        );
    }
}

/// The joint rates the hierarchy gives a 2-row task whose second singular value is
/// `ratio` times the first, asked for rate 1 along its weak direction.
fn weak_direction_rate(settings: PinvSettings, ratio: f64) -> f64 {
    let mut a = SMatrix::<f64, 2, NJ>::zeros();
    a[(0, 0)] = 1.0;
    a[(1, 1)] = ratio;
    let mut solver = PrioritySolver::new(settings);
    solver.push(&a, &SVector::<f64, 2>::new(0.0, 1.0)).unwrap();
    solver.velocity().norm()
}

#[test]
fn near_a_singularity_the_damped_inverse_keeps_the_rates_at_its_bound() {
    // sigma / (sigma^2 + lambda^2 (1 - (sigma / onset)^2)) with lambda = onset grows as
    // sigma / onset^2 up to the onset: the largest rate for a unit task rate is 1 / onset.
    for settings in [PinvSettings::default(), LEVEL_PINV] {
        assert_eq!(settings.damping_onset, settings.max_damping);
        let bound = 1.0 / settings.damping_onset;
        let worst = (0..=60)
            .map(|i| {
                settings.truncation
                    * 1.0001
                    * 10f64.powf(i as f64 / 60.0 * (settings.damping_onset / settings.truncation).log10())
            })
            .map(|ratio| weak_direction_rate(settings, ratio))
            .fold(0.0, f64::max);
        assert!(
            worst <= bound * 1.001 && worst >= 0.5 * bound,
            "{settings:?}: worst rate {worst}, bound {bound}"
        );
        // Below the truncation the direction is dropped, above the onset it is exact.
        assert_eq!(weak_direction_rate(settings, 0.5 * settings.truncation), 0.0);
        let exact = 2.0 * settings.damping_onset;
        assert!((weak_direction_rate(settings, exact) - 1.0 / exact).abs() < 1e-9 / exact);
    }
}

#[test]
fn the_joint_limit_level_keeps_q_v_off_the_limits_by_the_margin() {
    // Self-collision and its avoidance off: the joint-limit level alone holds the
    // wrist (joint 6) here.
    let s = setup(
        "cabinet_door.toml",
        &["robot.self_collision=false", "controller.collision_avoidance=false"],
    );
    let margin = s.scene.controller.joint_limit_margin;
    let mut run = Run::new(&s);
    let (mut deepest, mut closest) = (f64::INFINITY, f64::INFINITY);
    let outcome = loop {
        let Stepped { sample, end, .. } = run.advance();
        for (i, joint) in s.robot.joints.iter().enumerate() {
            let clearance = (joint.upper - sample.q_v[i]).min(sample.q_v[i] - joint.lower);
            deepest = deepest.min(clearance - margin);
            closest = closest.min(clearance);
        }
        if let Some((outcome, _)) = end {
            break outcome;
        }
    };
    println!("cabinet door: {outcome:?}; q_v came {closest} rad from a limit ({deepest} past the margin)");
    assert_eq!(outcome, Outcome::Opened);
    assert!(deepest > -0.005, "q_v went {deepest} rad into the margin");
    assert!(
        closest < margin + 0.02,
        "no joint came near its margin ({closest} rad): the level was not needed"
    );
}

/// The virtual tool (the kinematics of q_v) after `seconds` of `scene` with
/// `sets`: its rotation from the start orientation in the start's tool frame, and
/// the angle of its z axis from -d.
fn virtual_tool_after(scene: &str, sets: &[&str], seconds: f64) -> (Vector3<f64>, f64) {
    let s = setup(scene, sets);
    let start = forward_kinematics(&s.robot, &s.q0).tcp.rotation;
    let mut run = Run::new(&s);
    let mut last = None;
    for _ in 0..(seconds / s.scene.sim.dt) as usize {
        let Stepped { sample, end, .. } = run.advance();
        assert!(end.is_none(), "{scene} {sets:?}: ended at {} s", sample.t);
        last = Some(sample);
    }
    let last = last.unwrap();
    let tool = forward_kinematics(&s.robot, &last.q_v).tcp.rotation;
    (
        (start.inverse() * tool).scaled_axis(),
        (tool * Vector3::z()).angle(&-last.d),
    )
}

/// Section III.C's orientation goals, each by what it alone does to the virtual
/// tool: on the door (20 s, its tangent turns) `align` keeps z on -d and `hold` the
/// start orientation; on the drawer (d fixed along z) `caging` leaves the rotation
/// about y_ee free, which the null-space level then turns, while the others hold it.
#[test]
fn each_orientation_mode_steers_the_virtual_tool_its_own_way() {
    let mode = |m: &str| format!("controller.orientation={m}");
    let (turn, z_from_d) = virtual_tool_after("door.toml", &[&mode("align")], 20.0);
    println!("door, align: turned {} rad, z {z_from_d} rad from -d", turn.norm());
    assert!(
        z_from_d < 0.05 && turn.norm() > 0.2,
        "align: turned {turn:?}, z {z_from_d} rad from -d"
    );
    let (turn, z_from_d) = virtual_tool_after("door.toml", &[&mode("hold")], 20.0);
    println!("door, hold: turned {} rad, z {z_from_d} rad from -d", turn.norm());
    assert!(
        turn.norm() < 1e-4 && z_from_d > 0.2,
        "hold: turned {turn:?}, z {z_from_d} rad from -d"
    );
    for m in ["align", "hold"] {
        let (turn, _) = virtual_tool_after("drawer.toml", &[&mode(m)], 10.0);
        assert!(turn.norm() < 1e-3, "drawer, {m}: turned {turn:?}");
    }
    let (turn, _) = virtual_tool_after("drawer.toml", &[&mode("caging")], 10.0);
    println!("drawer, caging: turned {turn:?}");
    assert!(
        turn.y.abs() > 0.1 && turn.x.hypot(turn.z) < 0.01 * turn.y.abs(),
        "caging: turned {turn:?} (tool frame)"
    );
}

/// q_v's change over one tick of a fresh controller of each null-space mode, all
/// from the same state of the drawer 2 s into its run: (changes, q_v before, q measured).
fn one_tick(modes: [NullspaceMode; 3]) -> ([JointVector<NJ>; 3], JointVector<NJ>, JointVector<NJ>) {
    let s = setup("drawer.toml", &["robot.initial_q=[0.0, 0.6, 0.8, -1.3, 0.0, 0.9, 0.0]"]);
    let mut run = Run::new(&s);
    for _ in 0..2000 {
        run.advance();
    }
    let (measured, before) = (run.world().measure(), *run.q_v());
    let changes = modes.map(|mode| {
        let mut config = RunModel::new(&s).strategy;
        config.nullspace = mode;
        let mut controller = build_controller(config, s.robot.clone(), &s.q0);
        let mut q_v = before;
        controller.tick(&measured, &mut q_v).unwrap();
        q_v - before
    });
    (changes, before, measured.q)
}

/// The null space levels' figures (section III.D): against `none`, joint centering
/// adds dt (m . r) m with r = gain (centre - q_v), and torque minimisation adds
/// -dt gain (m . (q_v - q)) m (uniform K), where m spans the null space the
/// levels above leave (one direction for 7 joints and 6 task rows).
#[test]
fn each_null_space_mode_adds_its_own_rate_in_the_null_space() {
    let s = setup("drawer.toml", &[]);
    let (dt, gain) = (s.scene.sim.dt, s.scene.controller.nullspace_gain);
    let ([none, centering, torque], q_v, q) = one_tick([
        NullspaceMode::None,
        NullspaceMode::JointCentering,
        NullspaceMode::TorqueMinimization,
    ]);
    let torque_part = torque - none;
    let centering_part = centering - none;
    assert!(torque_part.norm() > 1e-9, "torque minimisation changed nothing");
    let m = torque_part.normalize();
    let centre = JointVector::<NJ>::from_fn(|i, _| 0.5 * (s.robot.joints[i].lower + s.robot.joints[i].upper));
    let expected_centering = m * (dt * m.dot(&((centre - q_v) * gain)));
    let expected_torque = m * (-dt * gain * m.dot(&(q_v - q)));
    println!(
        "centering adds {:e} (expected {:e}), torque minimisation {:e} (expected {:e})",
        centering_part.norm(),
        expected_centering.norm(),
        torque_part.norm(),
        expected_torque.norm()
    );
    assert!(
        (centering_part - expected_centering).norm() < 1e-4 * expected_centering.norm(),
        "joint centering added {centering_part:?}, expected {expected_centering:?}"
    );
    assert!(
        (torque_part - expected_torque).norm() < 1e-4 * expected_torque.norm(),
        "torque minimisation added {torque_part:?}, expected {expected_torque:?}"
    );
}
