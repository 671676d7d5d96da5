//! What the robot's joint encoders report (`[sensing]`): the true joint angle
//! plus white Gaussian noise, rounded to the encoder's resolution, read out
//! `delay` control periods late. The rates are differences of successive
//! readings, as the robot forms them. Allocation-free after construction.

use mechlab_control::Measurement;
use mechlab_random::{Pcg32, Random};
use mechlab_robot::JointVector;
use mechlab_scene::SensingSettings;

/// The encoder model of one run: its readings of the last `delay + 2` periods.
#[derive(Clone, Debug)]
pub struct Sensing<const N: usize> {
    settings: SensingSettings,
    /// Ring of readings; `readings[newest]` is the latest.
    readings: Vec<JointVector<N>>,
    newest: usize,
    rng: Pcg32,
}

impl<const N: usize> Sensing<N> {
    /// The encoders of an arm standing still at the true angles `q`: every
    /// reading so far is one reading of `q`, so the first rates are zero.
    pub fn new(settings: SensingSettings, q: &JointVector<N>) -> Self {
        let mut sensing = Sensing {
            settings,
            readings: Vec::new(),
            newest: 0,
            rng: Pcg32::new(settings.seed, settings.seed),
        };
        let first = sensing.read(q);
        sensing.readings = vec![first; settings.delay + 2];
        sensing
    }

    /// One reading of the true angles `q`: noise added, then rounded to the resolution.
    fn read(&mut self, q: &JointVector<N>) -> JointVector<N> {
        let SensingSettings {
            encoder_noise,
            encoder_resolution,
            ..
        } = self.settings;
        JointVector::from_fn(|i, _| {
            let mut angle = q[i];
            if encoder_noise > 0.0 {
                angle += encoder_noise * self.rng.normal();
            }
            if encoder_resolution > 0.0 {
                angle = (angle / encoder_resolution).round() * encoder_resolution;
            }
            angle
        })
    }

    /// Takes the reading of one control period, of the true angles `q`.
    pub fn record(&mut self, q: &JointVector<N>) {
        let reading = self.read(q);
        self.newest = (self.newest + 1) % self.readings.len();
        self.readings[self.newest] = reading;
    }

    /// What the controller senses now: the reading `delay` periods old, and its
    /// difference from the one before over the period `dt`.
    pub fn measurement(&self, dt: f64) -> Measurement<N> {
        let len = self.readings.len();
        let aged = |age: usize| self.readings[(self.newest + len - age) % len];
        let q = aged(self.settings.delay);
        Measurement {
            q,
            qd: (q - aged(self.settings.delay + 1)) / dt,
        }
    }
}
