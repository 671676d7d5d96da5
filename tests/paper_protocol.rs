//! The paper's protocol (issue 19): eq. 11's erroneous force grows with lambda,
//! each strategy's orientation bandwidth is the one its gains predict, the
//! misalignment key turns the tool's goal, and the sensed force channel is
//! (J^T)^+ (K (q_v - q) - D qd).

mod common;

use common::setup;
use mechlab::control::strategy::{OrientationMode, regulated};
use mechlab::robot::{forward_kinematics, mass_matrix_diagonal, tcp_jacobian};
use mechlab::run::{NoObserver, Run, Summary, orientation_error, run};
use mechlab::setup::Setup;
use nalgebra::{SMatrix, UnitQuaternion, Vector3};

/// d fixed on the true tangent of the paper's vertical guide.
const TRUE_TANGENT: &str = "controller.estimator={kind = \"fixed\", direction = [0.0, 0.0, 1.0]}";

fn paper_run(strategy: &str, lambda: f64) -> Summary {
    let strategy = format!("controller.strategy={strategy}");
    let gain = format!("controller.orientation_gain={lambda}");
    let sets = [strategy.as_str(), gain.as_str(), TRUE_TANGENT, "controller.kappa=15"];
    let summary = run(&setup("paper_drawer.toml", &sets), &mut NoObserver, None).unwrap();
    assert_eq!(summary.outcome, mechlab::run::Outcome::Opened, "{summary:?}");
    summary
}

/// Eq. 11 re-applies a wrench every tick on the rigid guide, about lambda Delta T
/// times the pull: ten times lambda gives at least three times the estimated
/// f_perp. The hierarchy's orientation level lies in the null space of the force
/// task, so its f_perp changes by less than 20 %.
#[test]
fn the_conflicting_force_grows_with_lambda_and_the_hierarchys_does_not() {
    let f = |strategy: &str, lambda: f64| paper_run(strategy, lambda).rms_f_perp_estimated;
    let (c1, c10) = (f("conflicting", 1.0), f("conflicting", 10.0));
    let (h1, h10) = (f("hierarchical", 1.0), f("hierarchical", 10.0));
    println!("RMS f_perp estimated: conflicting {c1} -> {c10} N, hierarchical {h1} -> {h10} N (lambda 1 -> 10)");
    assert!(c10 >= 3.0 * c1, "conflicting {c1} -> {c10} N");
    assert!((h10 - h1).abs() < 0.2 * h1, "hierarchical {h1} -> {h10} N");
}

/// The paper scene in free space (grasp released at t = 0; a drawer of 1 g, so that
/// the arm holds no weight at the start), ideal sensing and no joint friction (whose 0.1 N m the conflicting law's torques of about
/// K lambda Delta T |J^+ sigma| never overcome), holding the start orientation
/// with the goal turned by `misalignment` degrees: a step of the orientation goal.
fn free_space(strategy: &str, lambda: f64, misalignment: f64) -> Setup<7> {
    let sets = [
        format!("controller.strategy={strategy}"),
        format!("controller.orientation_gain={lambda}"),
        format!("grasp.misalignment={misalignment}"),
        "controller.orientation=\"hold\"".into(),
        "controller.kappa=1e-6".into(),
        "robot.joint_friction=0.0".into(),
        "mechanism.mass=0.001".into(),
        "mechanism.frame=false".into(),
        "sensing={}".into(),
        TRUE_TANGENT.into(),
    ];
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    setup("paper_drawer.toml", &sets)
}

/// The angle of x_v (virtual) and of the tool (actual) from the goal at every step
/// of `seconds` in free space, and the orientation of x_v at the end.
fn orientation_errors(s: &Setup<7>, seconds: f64) -> (Vec<(f64, f64)>, UnitQuaternion<f64>) {
    let mut run = Run::new(s);
    run.world_mut().release_grasp();
    let initial = forward_kinematics(&s.robot, &s.q0).tcp.rotation;
    let offset = s.scene.grasp.goal_offset();
    let error = |r: &UnitQuaternion<f64>| {
        orientation_error(OrientationMode::Hold, &initial, &regulated(r, &offset), &Vector3::z()).unwrap()
    };
    let steps = (seconds / s.scene.sim.dt) as usize;
    let mut virtual_tool = initial;
    let errors = (0..steps)
        .map(|_| {
            let sample = run.advance().sample;
            virtual_tool = sample.virtual_tcp.rotation;
            (error(&virtual_tool), error(&sample.tcp.rotation))
        })
        .collect();
    (errors, virtual_tool)
}

/// The time constant of a decaying series sampled every `dt`: the time it takes
/// from 70 % of its first value to 70 % x e^-1 of it.
fn time_constant(series: &[f64], dt: f64) -> f64 {
    let first = series[0];
    let at = |level: f64| {
        series
            .iter()
            .position(|&e| e <= level * first)
            .expect("decays that far") as f64
            * dt
    };
    at(0.7 * (-1f64).exp()) - at(0.7)
}

/// The conflicting law's orientation time constant the gains predict about the
/// goal's axis `axis` (world): eq. 10-11 put q_v - q = lambda Delta T J^+ [0; sigma]
/// each tick; the arm follows it overdamped, qd = D^-1 K (q_v - q) with
/// D_jj = 2 zeta sqrt(K_jj (M_jj + a_j)), so sigma decays at
/// lambda Delta T a^T J_w D^-1 K J^+_w a.
fn conflicting_prediction(s: &Setup<7>, lambda: f64, axis: &Vector3<f64>) -> f64 {
    let poses = forward_kinematics(&s.robot, &s.q0);
    let jacobian = tcp_jacobian(&s.robot, &poses);
    let inertia = mass_matrix_diagonal(&s.robot, &poses) + s.armature;
    let zeta = s.scene.robot.damping_ratio;
    let follow = SMatrix::<f64, 7, 7>::from_fn(|i, j| {
        if i == j {
            s.stiffness[i] / (2.0 * zeta * (s.stiffness[i] * inertia[i]).sqrt())
        } else {
            0.0
        }
    });
    let pinv = jacobian.pseudo_inverse(1e-12).unwrap();
    let rate = jacobian.fixed_rows::<3>(3) * follow * pinv.fixed_columns::<3>(3);
    1.0 / (lambda * s.scene.sim.dt * axis.dot(&(rate * axis)))
}

/// A step of the orientation goal in free space: the hierarchy's x_v turns onto
/// it with 1 / lambda (its orientation level is a first-order task with gain
/// lambda), the conflicting strategy with the time constant its gains predict;
/// both measured within 10 %.
#[test]
fn each_strategys_orientation_bandwidth_is_what_its_gains_predict() {
    let dt = 0.001;
    let h = free_space("hierarchical", 2.0, 3.0);
    let virtual_h: Vec<f64> = orientation_errors(&h, 2.0).0.iter().map(|e| e.0).collect();
    let tau_h = time_constant(&virtual_h, dt);
    let lambda_c = 50.0;
    let c = free_space("conflicting", lambda_c, 3.0);
    let virtual_c: Vec<f64> = orientation_errors(&c, 6.0).0.iter().map(|e| e.0).collect();
    let tau_c = time_constant(&virtual_c, dt);
    let initial = forward_kinematics(&c.robot, &c.q0).tcp.rotation;
    let axis = initial * c.scene.grasp.misalignment_axis.into_inner();
    let predicted_c = conflicting_prediction(&c, lambda_c, &axis);
    println!(
        "time constants: hierarchical {tau_h} s (1 / lambda = 0.5 s), conflicting {tau_c} s (predicted {predicted_c} s)"
    );
    assert!((tau_h - 0.5).abs() < 0.05, "{tau_h} s");
    assert!(
        (tau_c - predicted_c).abs() < 0.1 * predicted_c,
        "{tau_c} s against {predicted_c} s"
    );
}

/// `grasp.misalignment = 3` turns the goal 3 degrees about tool y: in free space
/// the hierarchy's x_v settles there, 3 degrees from the grasp's orientation
/// (within 0.01 degrees), about that axis; the tool follows it to within 0.5 degrees.
#[test]
fn the_misalignment_key_tilts_the_tool_by_the_stated_angle() {
    let s = free_space("hierarchical", 5.0, 3.0);
    let (errors, virtual_tool) = orientation_errors(&s, 2.0);
    let (virtual_error, tool_error) = *errors.last().unwrap();
    let initial = forward_kinematics(&s.robot, &s.q0).tcp.rotation;
    let (axis, angle) = (initial.inverse() * virtual_tool).axis_angle().unwrap();
    println!(
        "x_v turned {} deg about {axis:?} (tool frame); error from the goal: x_v {} deg, tool {} deg",
        angle.to_degrees(),
        virtual_error.to_degrees(),
        tool_error.to_degrees()
    );
    assert!((angle.to_degrees() - 3.0).abs() < 0.01, "{} deg", angle.to_degrees());
    assert!(axis.dot(&Vector3::y()) > 0.999, "{axis:?}");
    assert!(tool_error.to_degrees() < 0.5, "{} deg", tool_error.to_degrees());
}

/// The trace's `f_perp_sensed` at a recorded step is the part across the true
/// tangent of (J^T)^+ (K (q_v - q) - D qd), from that row's q, q_v and qd.
#[test]
fn the_sensed_channel_is_the_joint_torque_formula_at_a_recorded_step() {
    let dir = common::scratch("sensed_channel");
    let trace = dir.join("trace.csv");
    let scene = common::scene("paper_drawer.toml");
    let (code, _, stderr) = common::mechlab(&[
        "run",
        scene.to_str().unwrap(),
        "--set",
        "sim.duration=0.5",
        "--trace",
        trace.to_str().unwrap(),
    ]);
    assert!(code == 0 || code == 1, "{stderr}");
    let mut reader = csv::Reader::from_path(&trace).unwrap();
    let header = reader.headers().unwrap().clone();
    let row = reader.records().nth(400).expect("step 400").unwrap();
    let value = |name: &str| -> f64 {
        let i = header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"));
        row[i].parse().unwrap()
    };
    let joints = |prefix: &str| nalgebra::SVector::<f64, 7>::from_fn(|i, _| value(&format!("{prefix}{i}")));
    let (q, q_v, qd) = (joints("q"), joints("qv"), joints("qd"));
    let s = setup("paper_drawer.toml", &[]);
    let poses = forward_kinematics(&s.robot, &q);
    let jacobian = tcp_jacobian(&s.robot, &poses);
    let inertia = mass_matrix_diagonal(&s.robot, &poses) + s.armature;
    let zeta = s.scene.robot.damping_ratio;
    let damping = s.stiffness.component_mul(&inertia).map(f64::sqrt) * (2.0 * zeta);
    let torque = s.stiffness.component_mul(&(q_v - q)) - damping.component_mul(&qd);
    let wrench = jacobian.transpose().pseudo_inverse(1e-12).unwrap() * torque;
    let f = wrench.fixed_rows::<3>(0).into_owned();
    let t = Vector3::new(value("tangent_x"), value("tangent_y"), value("tangent_z"));
    let expected = (f - t * t.dot(&f)).norm();
    let traced = value("f_perp_sensed");
    println!("f_perp_sensed at step 400: traced {traced} N, from the row's q, q_v, qd {expected} N");
    assert!(expected > 1e-3, "{expected} N");
    assert!(
        (traced - expected).abs() < 1e-6 * expected.max(1.0),
        "{traced} against {expected}"
    );
}
