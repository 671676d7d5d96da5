//! Collision avoidance: inequality rows in the top level of the hierarchy, beside
//! the joint-limit rows (see [`super::limits`]), above the exploration.
//!
//! The world hands in, for each arm link near an object or another link, the
//! distance d between them at the measured q and its gradient g = dd/dq
//! (n^T (J_b - J_a) at the two closest points, n from a to b). The rows act on the
//! distance at q_v, d_v = d + g^T (q_v - q): the arm follows q_v through the
//! impedance, and a bound on d alone would push q_v on without end where the closed
//! loop holds q. A pair with d_v within the safety distance d_s whose solved rate
//! would close it faster than gain (d_v - d_s / 2) is held at that rate,
//! g^T qd_v = -gain (d_v - d_s / 2): it may approach to half the safety distance and
//! is pushed back inside it. Pairs are activated as the joint limits are, in an
//! active set; a pair farther away never constrains anything. The rows share the
//! top level with the joint limits (both are hard bounds; the levels below keep
//! their numbers) and take the rows of joints that are not held, so that at most
//! n rows are active.

use nalgebra::{SMatrix, SVector};

use mechlab_kinematics::JointVector;

/// A pair whose distance the joints move by less than this [m/rad] is not held: the
/// arm cannot open it (a link that turns about its own axis, an object that comes
/// at a link the joints do not move), and its row would ask for unbounded rates.
pub const MIN_GRADIENT: f64 = 0.05;

/// The most pairs the world hands in per tick (the nearest ones).
pub const MAX_PROXIMITIES: usize = 8;

/// One pair near each other: their distance and its gradient in joint space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximity<const N: usize> {
    /// Distance between the two shapes [m]; negative when they overlap.
    pub distance: f64,
    /// dd/dq [m/rad].
    pub gradient: JointVector<N>,
}

impl<const N: usize> Proximity<N> {
    /// The distance at q_v, to first order: d + g^T (q_v - q), with `offset` = q_v - q.
    pub fn virtual_distance(&self, offset: &JointVector<N>) -> f64 {
        self.distance + self.gradient.dot(offset)
    }
}

/// The pairs within reach this tick, fixed capacity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximities<const N: usize> {
    items: [Proximity<N>; MAX_PROXIMITIES],
    len: usize,
}

impl<const N: usize> Default for Proximities<N> {
    fn default() -> Self {
        Proximities {
            items: [Proximity {
                distance: 0.0,
                gradient: JointVector::zeros(),
            }; MAX_PROXIMITIES],
            len: 0,
        }
    }
}

impl<const N: usize> Proximities<N> {
    /// Adds a pair; when full, it replaces the farthest if it is nearer.
    pub fn push(&mut self, p: Proximity<N>) {
        if self.len < MAX_PROXIMITIES {
            self.items[self.len] = p;
            self.len += 1;
            return;
        }
        let (farthest, _) =
            self.items.iter().enumerate().fold(
                (0, f64::MIN),
                |best, (i, q)| if q.distance > best.1 { (i, q.distance) } else { best },
            );
        if p.distance < self.items[farthest].distance {
            self.items[farthest] = p;
        }
    }

    pub fn as_slice(&self) -> &[Proximity<N>] {
        &self.items[..self.len]
    }

    /// The smallest distance, if any pair was handed in.
    pub fn nearest(&self) -> Option<f64> {
        self.as_slice().iter().map(|p| p.distance).reduce(f64::min)
    }
}

/// How the avoidance rows work.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AvoidanceSettings {
    pub enabled: bool,
    /// d_s [m]: pairs nearer than this may be held.
    pub safety_distance: f64,
    /// Rate at which a pair may close [1/s].
    pub gain: f64,
}

/// The avoidance rows of one tick: which pairs are held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AvoidanceLevel {
    active: [bool; MAX_PROXIMITIES],
}

impl AvoidanceLevel {
    pub fn inactive() -> Self {
        AvoidanceLevel {
            active: [false; MAX_PROXIMITIES],
        }
    }

    pub fn any(&self) -> bool {
        self.active.iter().any(|a| *a)
    }

    /// The rate bound of pair `p`, with `offset` = q_v - q.
    fn bound<const N: usize>(settings: &AvoidanceSettings, p: &Proximity<N>, offset: &JointVector<N>) -> f64 {
        -settings.gain * (p.virtual_distance(offset) - 0.5 * settings.safety_distance)
    }

    /// Activates every pair within the safety distance whose rate under `rate` passes
    /// its bound; whether any was added.
    pub fn activate_violations<const N: usize>(
        &mut self,
        settings: &AvoidanceSettings,
        pairs: &Proximities<N>,
        offset: &JointVector<N>,
        rate: &JointVector<N>,
    ) -> bool {
        if !settings.enabled {
            return false;
        }
        let mut added = false;
        for (i, p) in pairs.as_slice().iter().enumerate() {
            let near = p.virtual_distance(offset) < settings.safety_distance && p.gradient.norm() >= MIN_GRADIENT;
            if !self.active[i] && near && p.gradient.dot(rate) < Self::bound(settings, p, offset) {
                self.active[i] = true;
                added = true;
            }
        }
        added
    }

    /// Writes the held pairs' rows g^T and rates into the rows of `level` whose
    /// `free` flag is set (the rows of joints the joint-limit level does not hold).
    pub fn fill<const N: usize>(
        &self,
        settings: &AvoidanceSettings,
        pairs: &Proximities<N>,
        offset: &JointVector<N>,
        free: &[bool; N],
        level: &mut (SMatrix<f64, N, N>, SVector<f64, N>),
    ) {
        let mut rows = (0..N).filter(|&r| free[r]);
        for (_, p) in pairs.as_slice().iter().enumerate().filter(|(i, _)| self.active[*i]) {
            let Some(r) = rows.next() else { return };
            level.0.set_row(r, &p.gradient.transpose());
            level.1[r] = Self::bound(settings, p, offset);
        }
    }

    /// How far the held pairs reach inside half the safety distance [m] (the rows' task error).
    pub fn intrusion<const N: usize>(
        &self,
        settings: &AvoidanceSettings,
        pairs: &Proximities<N>,
        offset: &JointVector<N>,
    ) -> f64 {
        pairs
            .as_slice()
            .iter()
            .enumerate()
            .filter(|(i, _)| self.active[*i])
            .map(|(_, p)| (0.5 * settings.safety_distance - p.virtual_distance(offset)).max(0.0))
            .fold(0.0, f64::max)
    }
}
