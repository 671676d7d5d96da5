//! The simulation core: kinematics against Rapier and finite differences,
//! gravity compensation, indirect force sensing, the latch, scene validation.

mod common;

use common::{Lcg, mechlab, root, scene, scratch, setup, six_joint_setup};
use mechlab::control::{ControlError, Controller, Diagnostics, Measurement};
use mechlab::robot::{JointVector, forward_kinematics, gravity_torques, mass_matrix_diagonal, tcp_jacobian};
use mechlab::run::{Run, Stepped};
use mechlab::scene::Latch;
use mechlab::setup::Setup;
use mechlab::sim::World;
use nalgebra::{Isometry3, Vector3};

/// The bundled LWR's joint count.
const NJ: usize = 7;

fn pose_distance(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        (a.rotation.inverse() * b.rotation).angle(),
    )
}

/// Link and tool poses of our forward kinematics agree with Rapier's multibody.
fn link_poses_agree_with_rapier<const N: usize>(base: &Setup<N>) {
    let mut rng = Lcg(7);
    for _ in 0..10 {
        let mut s = base.clone();
        s.q0 = rng.configuration(&base.robot, 0.1);
        let world = World::new(&s);
        let measured = world.measure();
        assert!(
            (measured.q - s.q0).amax() < 1e-5,
            "{N} joints: joint read-back {:?} vs {:?}",
            measured.q,
            s.q0
        );
        let ours = forward_kinematics(&s.robot, &s.q0);
        let rapier = world.link_poses(&s.robot.tcp_offset);
        for (i, (a, b)) in ours.iter().zip(rapier.iter()).enumerate() {
            let (dp, da) = pose_distance(a, b);
            assert!(dp < 2e-5 && da < 2e-5, "{N} joints, link {i}: {dp} m, {da} rad apart");
        }
        let (dp, da) = pose_distance(&ours.tcp, &rapier.tcp);
        assert!(dp < 2e-5 && da < 2e-5, "{N} joints, tool point: {dp} m, {da} rad apart");
    }
}

#[test]
fn link_poses_agree_with_rapier_at_random_configurations() {
    link_poses_agree_with_rapier(&setup("drawer_vertical.toml", &[]));
    link_poses_agree_with_rapier(&six_joint_setup(&[]));
}

/// The geometric Jacobian equals central differences of the tool pose.
fn jacobian_matches_finite_differences_of<const N: usize>(s: &Setup<N>) {
    let mut rng = Lcg(11);
    let h = 1e-6;
    for _ in 0..20 {
        let q = rng.configuration(&s.robot, 0.1);
        let jac = tcp_jacobian(&s.robot, &forward_kinematics(&s.robot, &q));
        for i in 0..N {
            let mut plus = q;
            let mut minus = q;
            plus[i] += h;
            minus[i] -= h;
            let (a, b) = (
                forward_kinematics(&s.robot, &plus).tcp,
                forward_kinematics(&s.robot, &minus).tcp,
            );
            let linear = (a.translation.vector - b.translation.vector) / (2.0 * h);
            let angular = (a.rotation * b.rotation.inverse()).scaled_axis() / (2.0 * h);
            let column = jac.column(i);
            assert!(
                (column.fixed_rows::<3>(0) - linear).norm() < 1e-6,
                "{N} joints: linear column {i}"
            );
            assert!(
                (column.fixed_rows::<3>(3) - angular).norm() < 1e-6,
                "{N} joints: angular column {i}"
            );
        }
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    jacobian_matches_finite_differences_of(&setup("drawer_vertical.toml", &[]));
    jacobian_matches_finite_differences_of(&six_joint_setup(&[]));
}

/// Gravity torques are the gradient of the potential energy; the inertia diagonal is positive.
fn gravity_is_the_gradient_of_potential_energy<const N: usize>(s: &Setup<N>) {
    let g = Vector3::new(0.0, 0.0, -9.81);
    let potential = |q: &JointVector<N>| {
        let poses = forward_kinematics(&s.robot, q);
        (1..=N)
            .map(|i| -s.robot.links()[i].inertial.mass * g.dot(&poses.link_com(&s.robot, i)))
            .sum::<f64>()
    };
    let mut rng = Lcg(3);
    for _ in 0..20 {
        let q = rng.configuration(&s.robot, 0.1);
        let tau = gravity_torques(&s.robot, &forward_kinematics(&s.robot, &q), &g);
        for i in 0..N {
            let mut plus = q;
            let mut minus = q;
            plus[i] += 1e-6;
            minus[i] -= 1e-6;
            let gradient = (potential(&plus) - potential(&minus)) / 2e-6;
            assert!(
                (tau[i] - gradient).abs() < 1e-6,
                "{N} joints, joint {i}: {} vs {gradient}",
                tau[i]
            );
        }
        assert!(mass_matrix_diagonal(&s.robot, &forward_kinematics(&s.robot, &q)).min() > 0.0);
    }
}

#[test]
fn gravity_torques_are_the_gradient_of_potential_energy() {
    gravity_is_the_gradient_of_potential_energy(&setup("drawer_vertical.toml", &[]));
    gravity_is_the_gradient_of_potential_energy(&six_joint_setup(&[]));
}

#[test]
fn start_pose_puts_the_tool_on_the_handle() {
    for name in ["drawer_vertical.toml", "drawer.toml", "door.toml", "microwave.toml"] {
        let s = setup(name, &[]);
        let tcp = forward_kinematics(&s.robot, &s.q0).tcp;
        let z = tcp.rotation * Vector3::z();
        assert!(
            (tcp.translation.vector - s.scene.mechanism.handle).norm() < 1e-8,
            "{name}"
        );
        assert!((z - s.scene.grasp.approach.into_inner()).norm() < 1e-8, "{name}");
        assert!(s.robot.within_limits(&s.q0, 0.0), "{name}");
    }
}

#[test]
fn gravity_compensated_free_arm_drifts_less_than_a_millimetre_in_five_seconds() {
    let s = setup("drawer_vertical.toml", &["controller.strategy=hold"]);
    let mut run = Run::new(&s);
    run.world_mut().release_grasp();
    let start = forward_kinematics(&s.robot, &s.q0).tcp.translation.vector;
    let mut worst: f64 = 0.0;
    for _ in 0..5000 {
        let sample = run.advance().sample;
        worst = worst.max((sample.tcp.translation.vector - start).norm());
    }
    assert!(worst < 1e-3, "the tool point drifted {worst} m");
}

#[test]
fn impedance_estimate_and_measured_grasp_force_balance_the_hanging_drawer() {
    // Let the drawer hang from the arm: its range reaches below the start.
    let s = setup(
        "drawer_vertical.toml",
        &["controller.strategy=hold", "mechanism.range=[-0.2, 0.3]"],
    );
    let mut run = Run::new(&s);
    let (mut est, mut meas) = (Vector3::zeros(), Vector3::zeros());
    let n = 500;
    for step in 0..4000 {
        let Stepped { sample, end, .. } = run.advance();
        assert!(end.is_none());
        if step >= 4000 - n {
            est += sample.f_est / n as f64;
            meas += sample.f_meas / n as f64;
        }
    }
    let weight = 1.2 * 9.81;
    assert!(
        (est - meas).norm() < 0.05 * meas.norm(),
        "estimate {est:?} vs measured {meas:?}"
    );
    for f in [est, meas] {
        // The guide takes what the sagging arm pushes sideways; the weight is the arm's.
        assert!((f.z - weight).abs() < 0.05 * weight, "{f:?} does not carry {weight} N");
    }
}

/// Pulls with a constant force F along the start tangent t by keeping
/// q_v = q + K^-1 J(q)^T [F t; 0] (the force ramps in over 0.5 s); after
/// `release_after` s it lets go and returns to the start pose, q_v = q0.
#[derive(Clone)]
struct ConstantPull {
    wrench: nalgebra::SVector<f64, 6>,
    stiffness: JointVector<NJ>,
    setup: Setup<NJ>,
    t: f64,
    release_after: f64,
    diagnostics: Diagnostics,
}

impl ConstantPull {
    fn new(s: &Setup<NJ>, force: f64, release_after: f64) -> Self {
        let t = s.scene.mechanism.tangent_at(0.0).into_inner() * force;
        ConstantPull {
            wrench: nalgebra::SVector::<f64, 6>::new(t.x, t.y, t.z, 0.0, 0.0, 0.0),
            stiffness: s.stiffness,
            setup: s.clone(),
            t: 0.0,
            release_after,
            diagnostics: Diagnostics::new(t.normalize()),
        }
    }
}

impl Controller<NJ> for ConstantPull {
    fn tick(&mut self, measured: &Measurement<NJ>, q_v: &mut JointVector<NJ>) -> Result<(), ControlError> {
        self.t += self.setup.scene.sim.dt;
        if self.t > self.release_after {
            *q_v = self.setup.q0;
            return Ok(());
        }
        let jac = tcp_jacobian(&self.setup.robot, &forward_kinematics(&self.setup.robot, &measured.q));
        let share = (self.t / 0.5).min(1.0);
        *q_v = measured.q + (jac.transpose() * self.wrench * share).component_div(&self.stiffness);
        Ok(())
    }

    fn diagnostics(&self) -> &Diagnostics {
        &self.diagnostics
    }
}

/// The horizontal drawer without friction, held shut by a catch of 10 N over 1 cm.
fn latched_drawer() -> Setup<NJ> {
    setup(
        "drawer.toml",
        &[
            "mechanism.friction=0",
            "mechanism.latch={release = 10.0, engage = 0.01}",
        ],
    )
}

/// Under a constant pull of `force` N along the latched drawer's axis: the largest
/// and the final opening, and the mean measured grasp force along the axis over
/// the last 0.5 s before `release_after` (or the end).
fn pull_on_latch(force: f64, release_after: f64, seconds: f64) -> (f64, f64, f64) {
    let s = latched_drawer();
    let mut run = Run::with_controller(&s, Box::new(ConstantPull::new(&s, force, release_after)));
    let (mut largest, mut last, mut pull, mut samples) = (0.0f64, 0.0, 0.0, 0.0);
    let window_end = release_after.min(seconds);
    for _ in 0..(seconds / s.scene.sim.dt) as usize {
        let sample = run.advance().sample;
        largest = largest.max(sample.mech_pos);
        last = sample.mech_pos;
        if sample.t > window_end - 0.5 && sample.t <= window_end {
            pull += sample.f_meas.dot(&sample.tangent);
            samples += 1.0;
        }
    }
    (largest, last, pull / samples)
}

/// The catch is a spring up to its release force R at `engage`: held by a pull f
/// below R the drawer stands at f / R of the catch's travel (within 5 %), and a pull
/// 5 % above R breaks it free; let go, the catch takes the drawer back.
#[test]
fn latch_holds_in_proportion_to_its_release_force_and_lets_go_above_it() {
    let latch = latched_drawer().scene.mechanism.latch.expect("a latch");
    for share in [0.5, 0.95] {
        let (held, _, pull) = pull_on_latch(share * latch.release, f64::INFINITY, 3.0);
        println!("pull {share} of release: held at {held} m under {pull} N");
        let expected = latch.engage * pull / latch.release;
        assert!(
            (held - expected).abs() < 0.05 * expected,
            "under {pull} N the drawer stands at {held} m, the catch gives {expected} m"
        );
    }
    let (opened, closed, pull) = pull_on_latch(1.05 * latch.release, 3.0, 6.0);
    println!("pull 1.05 of release: reached {opened} m under {pull} N");
    assert!(
        opened > 3.0 * latch.engage,
        "a pull above release only reached {opened} m"
    );
    assert!(
        closed < latch.engage,
        "the catch did not take the drawer back: {closed} m"
    );
}

#[test]
fn latch_force_rises_to_release_and_vanishes_beyond() {
    let latch = Latch {
        release: 5.0,
        engage: 0.01,
    };
    assert_eq!(latch.force(0.0), 0.0);
    assert!((latch.force(0.005) + 2.5).abs() < 1e-12);
    assert!((latch.force(0.0099999) + 5.0).abs() < 1e-3);
    assert_eq!(latch.force(0.01), 0.0);
    assert_eq!(latch.force(0.2), 0.0);
}

#[test]
fn bundled_scenes_pass_check() {
    let dir = root().join("scenes");
    let mut scenes: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path().display().to_string())
        .filter(|p| p.ends_with(".toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 4);
    let mut args = vec!["check"];
    args.extend(scenes.iter().map(String::as_str));
    let (code, stdout, stderr) = mechlab(&args);
    assert_eq!(code, 0, "{stdout}{stderr}");
}

#[test]
fn broken_scenes_exit_2_naming_the_key() {
    let dir = scratch("broken-scenes");
    let good = std::fs::read_to_string(scene("drawer_vertical.toml")).unwrap();
    let cases = [
        (
            "wrong_type",
            good.replace("mass = 1.2", "mass = \"heavy\""),
            "mechanism.mass",
        ),
        (
            "unknown_key",
            good.replace("mass = 1.2", "mass = 1.2\nmasss = 1.0"),
            "mechanism.masss",
        ),
        (
            "zero_axis",
            good.replace("axis = [0.0, 0.0, 1.0]", "axis = [0.0, 0.0, 0.0]"),
            "mechanism.axis",
        ),
        (
            "unreachable",
            good.replace("handle = [0.55, 0.0, 0.25]", "handle = [2.5, 0.0, 0.25]"),
            "mechanism.handle",
        ),
    ];
    for (name, text, key) in cases {
        assert_ne!(text, good, "{name}: the case did not change the scene");
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let (code, _, stderr) = mechlab(&["check", path.to_str().unwrap()]);
        assert_eq!(code, 2, "{name}: {stderr}");
        let expected = format!("error: {}: {key}: ", path.display());
        assert!(stderr.starts_with(&expected), "{name}: {stderr}");
    }
}
