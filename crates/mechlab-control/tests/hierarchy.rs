//! The task hierarchy on the bundled LWR's model: strict priorities (eq. 8),
//! the null-space projector, and the task Jacobians of Table I against finite
//! differences. Builds with nalgebra and the robot crates only (no simulator).

use mechlab_control::hierarchy::{JointMatrix, PinvSettings, PrioritySolver, RateBounds};
use mechlab_control::task::{
    Goal, Subspace, Task, TaskContext, TaskLevel, TaskType, rotation_about, rotational, translational,
};
use mechlab_kinematics::{AnyRobot, JointVector, RobotModel, Vector6};
use mechlab_random::{Random, SplitMix64};
use mechlab_robot::robot_from_urdf;
use nalgebra::{Isometry3, SMatrix, SVector, Translation3, UnitQuaternion, Vector3};

/// The bundled arm's description.
const BUNDLED_URDF: &str = include_str!("../../../assets/lwr4/lwr4.urdf");

/// Samples for the randomised checks: mechlab's [`SplitMix64`] stream from a seed.
struct Lcg(u64);

impl Lcg {
    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        let mut stream = SplitMix64::new(self.0);
        let u = stream.unit();
        self.0 = stream.state();
        u
    }

    /// Uniform in [-1, 1).
    fn symmetric(&mut self) -> f64 {
        2.0 * self.uniform() - 1.0
    }

    /// A vector of M values uniform in [-1, 1).
    fn vector<const M: usize>(&mut self) -> SVector<f64, M> {
        SVector::from_fn(|_, _| self.symmetric())
    }

    /// A configuration inside the joint limits, `margin` (a fraction of each range) away from them.
    fn configuration<const N: usize>(&mut self, model: &RobotModel<N>, margin: f64) -> JointVector<N> {
        let (lower, upper) = (model.lower_limits(), model.upper_limits());
        JointVector::from_fn(|i, _| lower[i] + (upper[i] - lower[i]) * (margin + (1.0 - 2.0 * margin) * self.uniform()))
    }
}

/// The bundled LWR's joint count.
const NJ: usize = 7;

fn model() -> RobotModel<NJ> {
    match robot_from_urdf(BUNDLED_URDF, "tcp", Isometry3::identity()).unwrap() {
        AnyRobot::Seven(model) => model,
        other => panic!("the LWR has 7 joints, not {}", other.joint_count()),
    }
}

/// A random task context: q and q_v near each other, as in control.
fn context(model: &RobotModel<NJ>, rng: &mut Lcg) -> TaskContext<NJ> {
    let q = rng.configuration(model, 0.15);
    let q_v = q + rng.vector::<NJ>() * 0.05;
    let stiffness = JointVector::from_fn(|i, _| 40.0 + 20.0 * i as f64);
    TaskContext::new(model, &q, &q_v, &stiffness, &PinvSettings::default()).unwrap()
}

/// The levels of the paper's stack (wrench, twist about z_ee, swing, joint centering) at `ctx`.
fn levels(
    model: &RobotModel<NJ>,
    ctx: &TaskContext<NJ>,
    rng: &mut Lcg,
) -> (TaskLevel<NJ, 3>, TaskLevel<NJ, 1>, TaskLevel<NJ, 2>, TaskLevel<NJ, 7>) {
    let r = ctx.virtual_tcp.rotation;
    let (x, y, z) = (r * Vector3::x(), r * Vector3::y(), r * Vector3::z());
    let force = Vector6::from_fn(|i, _| if i < 3 { 5.0 * rng.symmetric() } else { 0.0 });
    let target = Isometry3::from_parts(
        ctx.virtual_tcp.translation,
        UnitQuaternion::from_scaled_axis(rng.vector::<3>() * 0.2) * r,
    );
    let turn = rng.vector::<6>();
    (
        Task::new(
            TaskType::Wrench,
            translational(),
            1000.0,
            Goal::Value(ctx.wrench + force),
        )
        .unwrap()
        .level(ctx),
        Task::new(
            TaskType::CartesianPose,
            rotation_about([z]).unwrap(),
            1.0,
            Goal::Pose(target),
        )
        .unwrap()
        .level(ctx),
        Task::new(
            TaskType::CartesianPose,
            rotation_about([x, y]).unwrap(),
            1.0,
            Goal::Rate(turn),
        )
        .unwrap()
        .level(ctx),
        Task::new(
            TaskType::JointPosition,
            Subspace::new(JointMatrix::<NJ>::identity()).unwrap(),
            0.5,
            Goal::Value(model.mid_range()),
        )
        .unwrap()
        .level(ctx),
    )
}

fn solve_prefix(
    l: &(TaskLevel<NJ, 3>, TaskLevel<NJ, 1>, TaskLevel<NJ, 2>, TaskLevel<NJ, 7>),
    count: usize,
) -> PrioritySolver<NJ> {
    let mut solver = PrioritySolver::new(PinvSettings::default());
    solver.push(&l.0.jacobian, &l.0.rate).unwrap();
    if count > 1 {
        solver.push(&l.1.jacobian, &l.1.rate).unwrap();
    }
    if count > 2 {
        solver.push(&l.2.jacobian, &l.2.rate).unwrap();
    }
    if count > 3 {
        solver.push(&l.3.jacobian, &l.3.rate).unwrap();
    }
    solver
}

#[test]
fn lower_tasks_never_change_what_higher_tasks_get() {
    let model = model();
    let mut rng = Lcg(42);
    for _ in 0..50 {
        let ctx = context(&model, &mut rng);
        let l = levels(&model, &ctx, &mut rng);
        let rows_of = |v: &JointVector<NJ>| (l.0.jacobian * v, l.1.jacobian * v, l.2.jacobian * v);
        // Adding the lower levels one by one.
        let one = *solve_prefix(&l, 1).velocity();
        let two = *solve_prefix(&l, 2).velocity();
        let three = *solve_prefix(&l, 3).velocity();
        let four = *solve_prefix(&l, 4).velocity();
        let scale = |a: &SVector<f64, 3>| 1e-9 * (1.0 + a.norm());
        for v in [two, three, four] {
            assert!((l.0.jacobian * v - l.0.jacobian * one).norm() < scale(&(l.0.jacobian * one)));
        }
        for v in [three, four] {
            assert!((rows_of(&v).1 - rows_of(&two).1).norm() < 1e-9);
        }
        assert!((rows_of(&four).2 - rows_of(&three).2).norm() < 1e-9);

        // Changing the lowest level's goal and gain.
        let mut changed = solve_prefix(&l, 3);
        changed.push(&l.3.jacobian, &(rng.vector::<7>() * 10.0)).unwrap();
        let v = *changed.velocity();
        assert!((l.0.jacobian * v - l.0.jacobian * one).norm() < scale(&(l.0.jacobian * one)));
        assert!((rows_of(&v).1 - rows_of(&two).1).norm() < 1e-9);
        assert!((rows_of(&v).2 - rows_of(&three).2).norm() < 1e-9);

        // Changing a middle level leaves the top level alone.
        let mut middle = PrioritySolver::new(PinvSettings::default());
        middle.push(&l.0.jacobian, &l.0.rate).unwrap();
        middle.push(&l.1.jacobian, &SVector::<f64, 1>::new(3.0)).unwrap();
        middle.push(&l.3.jacobian, &l.3.rate).unwrap();
        let v = *middle.velocity();
        assert!((l.0.jacobian * v - l.0.jacobian * one).norm() < scale(&(l.0.jacobian * one)));
    }
}

#[test]
fn compatible_tasks_are_all_met() {
    let model = model();
    let mut rng = Lcg(5);
    let mut regular = 0;
    for _ in 0..50 {
        let ctx = context(&model, &mut rng);
        let l = levels(&model, &ctx, &mut rng);
        // 3 + 1 + 2 = 6 rows for 7 joints: compatible where their stack is well conditioned
        // (away from the damped neighbourhood of singularities).
        let mut stack = SMatrix::<f64, 6, NJ>::zeros();
        stack
            .fixed_rows_mut::<3>(0)
            .copy_from(&(l.0.jacobian / l.0.jacobian.norm()));
        stack.fixed_rows_mut::<1>(3).copy_from(&l.1.jacobian);
        stack.fixed_rows_mut::<2>(4).copy_from(&l.2.jacobian);
        if stack.singular_values().min() < 0.02 * stack.norm() {
            continue;
        }
        regular += 1;
        let solver = solve_prefix(&l, 3);
        let v = solver.velocity();
        assert!((l.0.jacobian * v - l.0.rate).norm() < 1e-9 * (1.0 + l.0.rate.norm()));
        assert!((l.1.jacobian * v - l.1.rate).norm() < 1e-9 * (1.0 + l.1.rate.norm()));
        assert!((l.2.jacobian * v - l.2.rate).norm() < 1e-9 * (1.0 + l.2.rate.norm()));
    }
    assert!(regular >= 30, "only {regular} of 50 random configurations were regular");
}

#[test]
fn null_space_projector_is_symmetric_idempotent_and_annihilates_higher_tasks() {
    let model = model();
    let mut rng = Lcg(9);
    for _ in 0..50 {
        let ctx = context(&model, &mut rng);
        let l = levels(&model, &ctx, &mut rng);
        for count in 1..=3 {
            let solver = solve_prefix(&l, count);
            let n = solver.projector();
            assert!((n - n.transpose()).amax() < 1e-12);
            assert!((n * n - n).amax() < 1e-10, "count {count}: {:e}", (n * n - n).amax());
            assert!((l.0.jacobian * n).amax() < 1e-9 * l.0.jacobian.amax());
            if count > 1 {
                assert!((l.1.jacobian * n).amax() < 1e-9);
            }
            if count > 2 {
                assert!((l.2.jacobian * n).amax() < 1e-9);
            }
            // Rank: 7 - (3, 4, 6) directions remain.
            let remaining = [4.0, 3.0, 1.0][count - 1];
            assert!(
                (n.trace() - remaining).abs() < 1e-9,
                "trace {} for {count} levels",
                n.trace()
            );
        }
    }
}

/// Central differences of sigma(q_v) for a task at fixed q.
fn numeric_jacobian<const D: usize, const M: usize>(
    model: &RobotModel<NJ>,
    task: &Task<NJ, D, M>,
    ctx: &TaskContext<NJ>,
) -> SMatrix<f64, D, NJ> {
    let h = 1e-6;
    let mut jac = SMatrix::<f64, D, NJ>::zeros();
    for i in 0..NJ {
        let shifted = |sign: f64| {
            let mut q_v = ctx.q_v;
            q_v[i] += sign * h;
            TaskContext::new(model, &ctx.q, &q_v, &ctx.stiffness, &PinvSettings::default()).unwrap()
        };
        let (plus, minus) = (shifted(1.0), shifted(-1.0));
        let column = if task.kind == TaskType::CartesianPose {
            // Orientation: the rotation vector of R(+h) R(-h)^T, as J maps to angular velocity.
            let dp = plus.virtual_tcp.translation.vector - minus.virtual_tcp.translation.vector;
            let dr = (plus.virtual_tcp.rotation * minus.virtual_tcp.rotation.inverse()).scaled_axis();
            SVector::<f64, D>::from_fn(|r, _| if r < 3 { dp[r] } else { dr[r - 3] }) / (2.0 * h)
        } else {
            (task.variable_and_jacobian(&plus).0 - task.variable_and_jacobian(&minus).0) / (2.0 * h)
        };
        jac.set_column(i, &column);
    }
    jac
}

#[test]
fn task_jacobians_match_finite_differences_of_their_variables() {
    let model = model();
    let mut rng = Lcg(17);
    for _ in 0..20 {
        let ctx = context(&model, &mut rng);
        let joints = Subspace::new(JointMatrix::<NJ>::identity()).unwrap();
        let full = Subspace::new(SMatrix::<f64, 6, 6>::identity()).unwrap();
        let zero7 = Goal::Value(JointVector::zeros());
        let zero6 = Goal::Value(Vector6::zeros());
        let checks: [(f64, f64); 4] = [
            {
                let t = Task::new(TaskType::JointPosition, joints, 1.0, zero7).unwrap();
                let (_, a) = t.variable_and_jacobian(&ctx);
                ((a - numeric_jacobian(&model, &t, &ctx)).amax(), a.amax())
            },
            {
                let t = Task::new(TaskType::JointTorque, joints, 1.0, zero7).unwrap();
                let (_, a) = t.variable_and_jacobian(&ctx);
                ((a - numeric_jacobian(&model, &t, &ctx)).amax(), a.amax())
            },
            {
                let t = Task::new(TaskType::Wrench, full, 1.0, zero6).unwrap();
                let (_, a) = t.variable_and_jacobian(&ctx);
                ((a - numeric_jacobian(&model, &t, &ctx)).amax(), a.amax())
            },
            {
                let t = Task::new(TaskType::CartesianPose, full, 1.0, zero6).unwrap();
                let (_, a) = t.variable_and_jacobian(&ctx);
                ((a - numeric_jacobian(&model, &t, &ctx)).amax(), a.amax())
            },
        ];
        for (kind, (error, scale)) in ["joint position", "joint torque", "wrench", "pose"].iter().zip(checks) {
            assert!(error < 1e-6 * scale.max(1.0), "{kind}: {error} off (scale {scale})");
        }
    }
}

#[test]
fn subspaces_and_tasks_are_checked() {
    let mut s = SMatrix::<f64, 6, 2>::zeros();
    s[(3, 0)] = 1.0;
    s[(3, 1)] = 1.0;
    assert!(Subspace::new(s).is_err(), "parallel columns accepted");
    assert!(
        Subspace::new(SMatrix::<f64, 6, 1>::from_element(1.0)).is_err(),
        "unnormalised column accepted"
    );
    let pose = Goal::Pose(Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::identity(),
    ));
    assert!(Task::<NJ, 6, 3>::new(TaskType::Wrench, rotational(), 1.0, pose).is_err());
    assert!(
        Task::<NJ, 6, 3>::new(
            TaskType::CartesianPose,
            rotational(),
            -1.0,
            Goal::Value(Vector6::zeros())
        )
        .is_err()
    );
    let joints = Subspace::new(SMatrix::<f64, 6, 6>::identity()).unwrap();
    assert!(Task::<NJ, 6, 6>::new(TaskType::JointPosition, joints, 1.0, Goal::Value(Vector6::zeros())).is_err());
    // The same joint task on a 6-joint arm has the right dimension.
    assert!(Task::<6, 6, 6>::new(TaskType::JointPosition, joints, 1.0, Goal::Value(Vector6::zeros())).is_ok());
}

#[test]
fn a_scaled_level_keeps_every_rate_within_its_bounds_and_its_directions() {
    let model = model();
    let mut rng = Lcg(7);
    for _ in 0..50 {
        let ctx = context(&model, &mut rng);
        let l = levels(&model, &ctx, &mut rng);
        let mut free = solve_prefix(&l, 1);
        let before = *free.velocity();
        free.push(&l.1.jacobian, &l.1.rate).unwrap();
        let addition = free.velocity() - before;
        // Bounds that the unscaled level passes on one joint: at a quarter of its change.
        let j = addition.iamax();
        let mut bounds = RateBounds::unbounded();
        if addition[j] > 0.0 {
            bounds.upper[j] = before[j] + 0.25 * addition[j];
        } else {
            bounds.lower[j] = before[j] + 0.25 * addition[j];
        }
        let mut scaled = solve_prefix(&l, 1);
        scaled.push_within(&l.1.jacobian, &l.1.rate, &bounds).unwrap();
        let expected = before + addition * 0.25;
        assert!(
            (scaled.velocity() - expected).amax() < 1e-9,
            "{}",
            scaled.velocity() - expected
        );
        // The level's directions are used up all the same: the null space below is the unscaled one.
        assert!((scaled.projector() - free.projector()).amax() < 1e-9);
        // A rate already past its bound is not moved further past it.
        let mut past = RateBounds::unbounded();
        if addition[j] > 0.0 {
            past.upper[j] = before[j] - 1.0;
        } else {
            past.lower[j] = before[j] + 1.0;
        }
        let mut held = solve_prefix(&l, 1);
        held.push_within(&l.1.jacobian, &l.1.rate, &past).unwrap();
        assert!((held.velocity() - before).amax() < 1e-12);
    }
}
