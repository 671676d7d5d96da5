//! `mechlab.Simulation`: a run stepped from Python, its state read as numpy arrays.
//! Steps go through the same [`Run::advance`] that `mechlab run` loops over.

use std::time::Instant;

use nalgebra::{Isometry3, Vector3};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use self_cell::self_cell;

use mechlab::control::strategy::StrategyKind;
use mechlab::robot::{JointVector, forward_kinematics, tcp_jacobian};
use mechlab::run::{Event, Outcome, Run, StepSample, Summary};
use mechlab::setup::{AnySetup, Setup};

use crate::scene::Scene;
use crate::summary_dict;

/// A run with what Python reads of it beyond its state.
struct Stepper<'a, const N: usize> {
    run: Run<'a, N>,
    /// The last step's sample (its commanded torque).
    last: Option<StepSample<N>>,
    /// How the run ended, if it has.
    end: Option<(Outcome, Option<String>)>,
    /// `(t, text)` of every event so far.
    events: Vec<(f64, String)>,
    /// Wall time spent stepping [s].
    wall: f64,
}

impl<'a, const N: usize> Stepper<'a, N> {
    fn new(setup: &'a Setup<N>) -> Self {
        Stepper {
            run: Run::new(setup),
            last: None,
            end: None,
            events: vec![(0.0, Event::StartPose.to_string())],
            wall: 0.0,
        }
    }

    /// Up to `n` steps, fewer if the run ends.
    fn step(&mut self, n: u64) {
        let started = Instant::now();
        let dt = self.run.model().dt;
        for _ in 0..n {
            let stepped = self.run.advance();
            self.last = Some(stepped.sample);
            let t = self.run.state().time(dt);
            if let Some(event) = stepped.event {
                self.events.push((t, event.to_string()));
            }
            if let Some((outcome, event)) = stepped.end {
                self.events.push((t, event.to_string()));
                let reason = match event {
                    Event::Aborted(r) | Event::Diverged(r) => Some(r),
                    _ => None,
                };
                self.end = Some((outcome, reason));
                break;
            }
        }
        self.wall += started.elapsed().as_secs_f64();
    }

    fn summary(&self) -> Summary {
        let (outcome, reason) = self.end.clone().unwrap_or((Outcome::Timeout, None));
        self.run.summary(outcome, reason, self.wall)
    }

    fn reset(&mut self) {
        self.run.reset();
        self.last = None;
        self.end = None;
        self.events.truncate(1);
        self.wall = 0.0;
    }

    fn state_vector(&self, which: Vector) -> Vec<f64> {
        let state = self.run.state();
        let sensed = &state.sensed;
        let v3 = |v: Vector3<f64>| vec![v.x, v.y, v.z];
        match which {
            Vector::Q => sensed.measured.q.as_slice().to_vec(),
            Vector::Qd => sensed.measured.qd.as_slice().to_vec(),
            Vector::QV => self.run.q_v().as_slice().to_vec(),
            Vector::Tau => self.last.map_or_else(|| vec![0.0; N], |s| s.tau.as_slice().to_vec()),
            Vector::Tcp => pose(&sensed.tcp),
            Vector::ForceEstimated => v3(sensed.force()),
            Vector::ForceSensed => self.last.map_or_else(|| vec![0.0; 3], |s| v3(s.f_sensed)),
            Vector::ForceMeasured => v3(state.world.grasp_force()),
            Vector::Direction => v3(state.controller.diagnostics().direction),
            Vector::Tangent => v3(sensed.mechanism.tangent),
            Vector::Stiffness => self.run.model().setup.stiffness.as_slice().to_vec(),
            Vector::Lower => self.run.model().setup.robot.lower_limits().as_slice().to_vec(),
            Vector::Upper => self.run.model().setup.robot.upper_limits().as_slice().to_vec(),
        }
    }

    /// J(q) at the measured q (6 x n, linear rows first), or at `q`.
    fn jacobian(&self, q: Option<&[f64]>) -> Array2<f64> {
        let robot = &self.run.model().setup.robot;
        let sensed = &self.run.state().sensed;
        let jacobian = match (q, &sensed.kinematics) {
            (None, Some(k)) => k.jacobian,
            (None, None) => tcp_jacobian(robot, &forward_kinematics(robot, &sensed.measured.q)),
            (Some(q), _) => tcp_jacobian(robot, &forward_kinematics(robot, &JointVector::from_column_slice(q))),
        };
        Array2::from_shape_fn((6, N), |(r, c)| jacobian[(r, c)])
    }

    fn tcp_at(&self, q: &[f64]) -> Vec<f64> {
        let robot = &self.run.model().setup.robot;
        pose(&forward_kinematics(robot, &JointVector::from_column_slice(q)).tcp)
    }
}

/// A pose as `[x, y, z, qw, qx, qy, qz]`, as the trace writes it.
fn pose(p: &Isometry3<f64>) -> Vec<f64> {
    let t = p.translation.vector;
    let r = p.rotation;
    vec![t.x, t.y, t.z, r.w, r.i, r.j, r.k]
}

/// The state vectors Python reads.
#[derive(Clone, Copy)]
enum Vector {
    Q,
    Qd,
    QV,
    Tau,
    Tcp,
    ForceEstimated,
    ForceSensed,
    ForceMeasured,
    Direction,
    Tangent,
    Stiffness,
    Lower,
    Upper,
}

type Stepper6<'a> = Stepper<'a, 6>;
type Stepper7<'a> = Stepper<'a, 7>;

self_cell!(
    struct Cell6 {
        owner: Setup<6>,
        #[covariant]
        dependent: Stepper6,
    }
);

self_cell!(
    struct Cell7 {
        owner: Setup<7>,
        #[covariant]
        dependent: Stepper7,
    }
);

enum Cells {
    Six(Cell6),
    Seven(Cell7),
}

/// Runs `$body` on the stepper (`$s`) of either joint count.
macro_rules! with_stepper {
    ($cells:expr, $s:ident => $body:expr) => {
        match $cells {
            Cells::Six(c) => c.with_dependent(|_, $s| $body),
            Cells::Seven(c) => c.with_dependent(|_, $s| $body),
        }
    };
}

macro_rules! with_stepper_mut {
    ($cells:expr, $s:ident => $body:expr) => {
        match $cells {
            Cells::Six(c) => c.with_dependent_mut(|_, $s| $body),
            Cells::Seven(c) => c.with_dependent_mut(|_, $s| $body),
        }
    };
}

/// A scene's run, stepped one control period (`sim.dt`) at a time.
#[pyclass(module = "mechlab", unsendable)]
pub struct Simulation {
    cells: Cells,
    strategy: StrategyKind,
    joints: usize,
}

impl Simulation {
    fn vector<'py>(&self, py: Python<'py>, which: Vector) -> Bound<'py, PyArray1<f64>> {
        with_stepper!(&self.cells, s => s.state_vector(which)).into_pyarray(py)
    }

    fn joint_slice<'a>(&self, array: &'a PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<&'a [f64]> {
        let slice = array
            .as_slice()
            .map_err(|_| PyValueError::new_err(format!("{what} must be a contiguous array")))?;
        if slice.len() != self.joints {
            return Err(PyValueError::new_err(format!(
                "{what} must have {} entries (one per joint), got {}",
                self.joints,
                slice.len()
            )));
        }
        Ok(slice)
    }
}

#[pymethods]
impl Simulation {
    /// The start state of `scene`'s run: the arm at q0 with the grasp closed and settled.
    #[new]
    fn new(scene: &Scene) -> Self {
        let setup = scene.setup();
        let cells = match setup.clone() {
            AnySetup::Six(s) => Cells::Six(Cell6::new(s, |s| Stepper::new(s))),
            AnySetup::Seven(s) => Cells::Seven(Cell7::new(s, |s| Stepper::new(s))),
        };
        Simulation {
            cells,
            strategy: setup.scene().controller.strategy,
            joints: setup.joint_count(),
        }
    }

    /// Advances up to `n` control steps (fewer when the run ends); whether it has ended.
    #[pyo3(signature = (n=1))]
    fn step(&mut self, n: u64) -> PyResult<bool> {
        let ended = with_stepper!(&self.cells, s => s.end.clone());
        if let Some((outcome, _)) = ended {
            let outcome = serde_json::to_value(outcome).unwrap_or_default();
            return Err(PyRuntimeError::new_err(format!(
                "the run has ended ({outcome}): reset() starts it again"
            )));
        }
        Ok(with_stepper_mut!(&mut self.cells, s => { s.step(n); s.end.is_some() }))
    }

    /// Sets the virtual configuration q_v the next steps command (strategy `external`).
    fn set_q_v(&mut self, q_v: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        if self.strategy != StrategyKind::External {
            return Err(PyValueError::new_err(format!(
                "set_q_v needs controller.strategy = \"external\"; this scene's \"{}\" moves q_v itself",
                mechlab::scene::strategy_name(self.strategy)
            )));
        }
        let slice = self.joint_slice(&q_v, "q_v")?;
        if !slice.iter().all(|x| x.is_finite()) {
            return Err(PyValueError::new_err("q_v must be finite"));
        }
        with_stepper_mut!(&mut self.cells, s => s.run.set_q_v(JointVector::from_column_slice(slice)));
        Ok(())
    }

    /// Back to the start state.
    fn reset(&mut self) {
        with_stepper_mut!(&mut self.cells, s => s.reset());
    }

    /// The `--json` summary of the steps so far (`outcome` is None while the run goes on).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let (summary, running) = with_stepper!(&self.cells, s => (s.summary(), s.end.is_none()));
        let dict = summary_dict(py, &summary)?;
        if running {
            dict.set_item("outcome", py.None())?;
        }
        Ok(dict)
    }

    /// Measured joint angles [rad] at the instant the next step starts.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::Q)
    }

    /// Measured joint rates [rad/s].
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::Qd)
    }

    /// The virtual configuration commanded over the last step (q0 before the first).
    #[getter]
    fn q_v<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::QV)
    }

    /// Joint torque commanded over the last step, gravity compensation included
    /// [N m] (zeros before the first).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::Tau)
    }

    /// Tool pose at q: `[x, y, z, qw, qx, qy, qz]`, world frame.
    #[getter]
    fn tcp<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::Tcp)
    }

    /// The tool Jacobian J(q), 6 x n (linear rows first), world frame.
    #[getter]
    fn jacobian<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        with_stepper!(&self.cells, s => s.jacobian(None)).into_pyarray(py)
    }

    /// J at any configuration `q` (e.g. q_v for a Cartesian pose task).
    fn jacobian_at<'py>(&self, py: Python<'py>, q: PyReadonlyArray1<'_, f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.joint_slice(&q, "q")?;
        Ok(with_stepper!(&self.cells, s => s.jacobian(Some(q))).into_pyarray(py))
    }

    /// The tool pose `[x, y, z, qw, qx, qy, qz]` at any configuration `q`.
    fn tcp_at<'py>(&self, py: Python<'py>, q: PyReadonlyArray1<'_, f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.joint_slice(&q, "q")?;
        Ok(with_stepper!(&self.cells, s => s.tcp_at(q)).into_pyarray(py))
    }

    /// Estimated tool force (J^T)^+ K (q_v - q), translational part [N] (what the robot sees).
    #[getter]
    fn force_estimated<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::ForceEstimated)
    }

    /// The joint-torque channel's tool force (J^T)^+ (K (q_v - q) - D qd) over the last
    /// step, translational part [N] (zero before the first step).
    #[getter]
    fn force_sensed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::ForceSensed)
    }

    /// Force on the handle from the grasp constraint over the last step [N] (ground truth).
    #[getter]
    fn force_measured<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::ForceMeasured)
    }

    /// The built-in controller's tangent estimate d (its initial guess for `external`).
    #[getter]
    fn d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::Direction)
    }

    /// GROUND TRUTH, unknown to a real robot: the mechanism's constraint tangent at the handle.
    #[getter]
    fn true_tangent<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::Tangent)
    }

    /// Joint stiffness K [N m/rad] of the impedance.
    #[getter]
    fn stiffness<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::Stiffness)
    }

    /// Lower joint limits [rad] (-inf for a continuous joint).
    #[getter]
    fn lower_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::Lower)
    }

    /// Upper joint limits [rad] (+inf for a continuous joint).
    #[getter]
    fn upper_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.vector(py, Vector::Upper)
    }

    /// The mechanism's opening [m or rad] (ground truth).
    #[getter]
    fn opening(&self) -> f64 {
        with_stepper!(&self.cells, s => s.run.state().sensed.mechanism.position)
    }

    /// Simulated time at the start of the next step [s].
    #[getter]
    fn time(&self) -> f64 {
        with_stepper!(&self.cells, s => s.run.state().time(s.run.model().dt))
    }

    #[getter]
    fn steps(&self) -> u64 {
        with_stepper!(&self.cells, s => s.run.state().steps)
    }

    /// `sim.dt` [s].
    #[getter]
    fn dt(&self) -> f64 {
        with_stepper!(&self.cells, s => s.run.model().dt)
    }

    #[getter]
    fn joint_count(&self) -> usize {
        self.joints
    }

    /// The outcome so far: None while the run goes on, else `"opened"`, `"timeout"`,
    /// `"aborted"` or `"diverged"`.
    #[getter]
    fn outcome(&self) -> Option<String> {
        let end = with_stepper!(&self.cells, s => s.end.clone());
        end.and_then(|(outcome, _)| serde_json::to_value(outcome).ok())
            .and_then(|v| v.as_str().map(str::to_string))
    }

    #[getter]
    fn abort_reason(&self) -> Option<String> {
        with_stepper!(&self.cells, s => s.end.clone()).and_then(|(_, reason)| reason)
    }

    /// Whether the run has ended.
    #[getter]
    fn done(&self) -> bool {
        with_stepper!(&self.cells, s => s.end.is_some())
    }

    /// `(t, text)` of the run's events so far (start pose, latch release, the end).
    #[getter]
    fn events(&self) -> Vec<(f64, String)> {
        with_stepper!(&self.cells, s => s.events.clone())
    }
}
