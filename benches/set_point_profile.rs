//! mechlab's side of the work-precision comparison in `benches/peer/side_by_side.py`:
//! the scene's arm under joint impedance follows the set-point profile
//! q_v(t) = q0 + s(t) dq, s(t) = (1 - cos(pi t / T)) / 2, for T seconds, and prints
//! (JSON) the opening and the tool position every 10 ms and the wall time of the steps.
//!
//! `cargo bench --bench set_point_profile -- SCENE T DQ DT [--set key=value ...]`, DQ
//! the joint displacement at the end of the profile, comma-separated, DT the time
//! step [s] (also below the scenes' supported range, for a converged reference).

use std::path::PathBuf;
use std::time::Instant;

use mechlab::commands::prepare;
use mechlab::control::{ControlError, Controller, Diagnostics, Measurement};
use mechlab::robot::JointVector;
use mechlab::run::Run;
use mechlab::scene::Override;
use mechlab::setup::AnySetup;
use nalgebra::Vector3;

/// Samples every this many simulated seconds.
const SAMPLE_PERIOD: f64 = 0.01;

/// q_v(t) = q0 + s(t) dq, one tick per control step.
#[derive(Clone)]
struct Profile<const N: usize> {
    q0: JointVector<N>,
    dq: JointVector<N>,
    dt: f64,
    duration: f64,
    ticks: u64,
    diagnostics: Diagnostics,
}

impl<const N: usize> Controller<N> for Profile<N> {
    fn tick(&mut self, _measured: &Measurement<N>, q_v: &mut JointVector<N>) -> Result<(), ControlError> {
        let t = (self.ticks as f64 * self.dt).min(self.duration);
        let s = 0.5 * (1.0 - (std::f64::consts::PI * t / self.duration).cos());
        *q_v = self.q0 + self.dq * s;
        self.ticks += 1;
        Ok(())
    }

    fn diagnostics(&self) -> &Diagnostics {
        &self.diagnostics
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| a != "--bench").collect();
    let [scene, duration, dq, dt, rest @ ..] = args.as_slice() else {
        panic!("usage: set_point_profile SCENE T DQ DT [--set key=value ...]")
    };
    let dt: f64 = dt.parse().expect("DT: seconds");
    let duration: f64 = duration.parse().expect("T: seconds");
    let dq: Vec<f64> = dq.split(',').map(|x| x.parse().expect("DQ: numbers")).collect();
    let mut overrides = vec![Override::parse(&format!("sim.duration={}", duration + 1.0)).unwrap()];
    for pair in rest.chunks(2) {
        assert_eq!(pair[0], "--set", "only --set key=value follows DQ");
        overrides.push(Override::parse(&pair[1]).expect("key=value"));
    }
    let AnySetup::Seven(mut setup) = prepare(&PathBuf::from(scene), &overrides).expect("the scene") else {
        panic!("a 7-joint arm")
    };
    setup.scene.sim.dt = dt;
    let profile = Profile {
        q0: setup.q0,
        dq: JointVector::<7>::from_iterator(dq),
        dt,
        duration,
        ticks: 0,
        diagnostics: Diagnostics::new(Vector3::z()),
    };
    let mut run = Run::with_controller(&setup, Box::new(profile));
    let steps = (duration / dt).round() as u64;
    let every = (SAMPLE_PERIOD / dt).round() as u64;
    let mut samples = Vec::new();
    let started = Instant::now();
    // A step's sample is the state at its start: step `steps` samples t = T.
    for step in 0..=steps {
        let stepped = run.advance();
        assert!(stepped.end.is_none(), "the run ended at step {step}: {:?}", stepped.end);
        if step % every == 0 {
            samples.push((step, stepped.sample));
        }
    }
    let wall = started.elapsed().as_secs_f64();
    let rows: Vec<String> = samples
        .iter()
        .map(|(step, sample)| {
            let p = sample.tcp.translation.vector;
            format!(
                "{{\"t\":{},\"opening\":{},\"tool\":[{},{},{}]}}",
                *step as f64 * dt,
                sample.mech_pos,
                p.x,
                p.y,
                p.z
            )
        })
        .collect();
    println!(
        "{{\"dt\":{dt},\"steps\":{steps},\"wall_s\":{wall},\"samples\":[{}]}}",
        rows.join(",")
    );
}
