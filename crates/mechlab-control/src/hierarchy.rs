//! Strict task priorities by successive null-space projection (paper eq. 8).
//!
//! The printed eq. 8 is damaged by OCR (the gain Lambda shows as A, and the
//! projector is written in front of the pseudo-inverse). This is the standard
//! recursive form it describes, with N_1 = I:
//!
//!   qd_v,i = qd_v,i-1 + (Â_i N_i)^+ (S_i^T Lambda_i sigma~_i - Â_i qd_v,i-1)
//!   N_i+1  = N_i - (Â_i N_i)^+ (Â_i N_i)
//!
//! N_i is the orthogonal projector onto the kernel of the stacked Â_1 .. Â_i-1.
//! The range of (Â_i N_i)^+ lies inside the range of N_i, so a task never changes
//! Â_j qd_v of a task j above it.
//!
//! Pseudo-inverse near singularities: singular values of Â_i N_i below
//! `truncation` (relative to the Frobenius norm of Â_i) are dropped,
//! which keeps N_i an exact projector; above it, singular values smaller than
//! `damping_onset` are damped with a variable factor (sigma / (sigma^2 + l^2),
//! l^2 growing from 0 at the onset to `max_damping`^2 at zero), which bounds the
//! joint rates a nearly singular task can ask for. Fixed sizes, no heap; the
//! SVD iterations are capped (a non-finite or non-converging one is an error).

use nalgebra::{SMatrix, SVector};

use super::svd::row_svd;
use mechlab_kinematics::JointVector;

/// An n x n joint-space matrix.
pub type JointMatrix<const N: usize> = SMatrix<f64, N, N>;

/// The hierarchy met a non-finite task or an eigen solve that did not converge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("a priority level's task is not finite or its SVD did not converge")]
pub struct NumericalFailure;

/// Singular-value handling of the pseudo-inverse (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PinvSettings {
    /// Relative singular value below which a direction is dropped.
    pub truncation: f64,
    /// Relative singular value below which damping sets in.
    pub damping_onset: f64,
    /// Relative damping at a singular value of zero.
    pub max_damping: f64,
}

impl Default for PinvSettings {
    fn default() -> Self {
        PinvSettings {
            truncation: 1e-6,
            damping_onset: 1e-3,
            max_damping: 1e-3,
        }
    }
}

impl PinvSettings {
    /// The factor that replaces 1 / sigma for a singular value `sigma` of a task whose
    /// unprojected Jacobian has largest singular value `scale`; `None` drops the direction.
    pub fn inverse(&self, sigma: f64, scale: f64) -> Option<f64> {
        if scale <= 0.0 || sigma <= self.truncation * scale {
            return None;
        }
        let onset = self.damping_onset * scale;
        if sigma >= onset {
            return Some(1.0 / sigma);
        }
        let lambda = self.max_damping * scale;
        let damping = lambda * lambda * (1.0 - (sigma / onset).powi(2));
        Some(sigma / (sigma * sigma + damping))
    }
}

/// Result of adding one priority level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelReport {
    /// Rank the level received in the null space of the levels above.
    pub rank: usize,
    /// Norm of what the level asked for that the hierarchy could not give it:
    /// || r_i - Â_i qd_v || after the level was added.
    pub residual: f64,
}

/// Bounds on each joint's rate [rad/s]; infinite where a joint is free.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RateBounds<const N: usize> {
    pub lower: JointVector<N>,
    pub upper: JointVector<N>,
}

impl<const N: usize> RateBounds<N> {
    /// No joint bounded.
    pub fn unbounded() -> Self {
        RateBounds {
            lower: JointVector::repeat(f64::NEG_INFINITY),
            upper: JointVector::repeat(f64::INFINITY),
        }
    }

    /// The largest s in [0, 1] for which `velocity + s addition` keeps within the
    /// bounds every joint that `addition` moves towards a bound (changes below
    /// 1e-12 rad/s are rounding and ignored).
    pub fn largest_scaling(&self, velocity: &JointVector<N>, addition: &JointVector<N>) -> f64 {
        (0..N).fold(1.0, |s: f64, j| {
            let (v, a) = (velocity[j], addition[j]);
            let room = if a > 1e-12 {
                self.upper[j] - v
            } else if a < -1e-12 {
                self.lower[j] - v
            } else {
                return s;
            };
            s.min((room / a).max(0.0))
        })
    }
}

/// Accumulates the hierarchy of eq. 8, one priority level at a time.
///
/// The projector is kept as an orthonormal basis Z of the null space of the levels
/// so far (N_i = Z Z^T): a level then needs only the SVD of Â_i Z, which has
/// min(m, dim Z) rows, and the lower levels of a 7-joint arm have one or two.
#[derive(Clone, Copy, Debug)]
pub struct PrioritySolver<const N: usize> {
    velocity: JointVector<N>,
    /// Columns 0..`dim` are Z; the others are zero.
    basis: JointMatrix<N>,
    dim: usize,
    settings: PinvSettings,
}

impl<const N: usize> PrioritySolver<N> {
    /// qd_v,0 = 0 and N_1 = I.
    pub fn new(settings: PinvSettings) -> Self {
        PrioritySolver {
            velocity: JointVector::zeros(),
            basis: JointMatrix::identity(),
            dim: N,
            settings,
        }
    }

    /// Adds a level below all levels added so far: `jacobian` is Â_i = S_i^T A_i
    /// (m x n) and `rate` the desired task rate S_i^T Lambda_i sigma~_i (m).
    ///
    /// With X = Â_i Z = U Sigma W^T (one-sided Jacobi on the shorter side of X), the
    /// level adds sum_k (Z w_k) g(sigma_k) u_k^T (r_i - Â_i qd_v), g the damped inverse
    /// of [`PinvSettings`], and Z loses the directions w_k it used.
    pub fn push<const M: usize>(
        &mut self,
        jacobian: &SMatrix<f64, M, N>,
        rate: &SVector<f64, M>,
    ) -> Result<LevelReport, NumericalFailure> {
        self.push_within(jacobian, rate, &RateBounds::unbounded())
    }

    /// As [`Self::push`], with the level's addition scaled by the largest factor in
    /// [0, 1] that keeps every joint rate within `bounds` (a rate already past a
    /// bound may not move further past it): task scaling, the second remedy of
    /// saturation in the null space (Flacco et al., 2012). The level keeps its
    /// directions, so the levels below it see the same null space as unscaled.
    pub fn push_within<const M: usize>(
        &mut self,
        jacobian: &SMatrix<f64, M, N>,
        rate: &SVector<f64, M>,
        bounds: &RateBounds<N>,
    ) -> Result<LevelReport, NumericalFailure> {
        const { assert!(M <= N, "a task has at most n rows") };
        let scale = jacobian.norm();
        let remaining = rate - jacobian * self.velocity;
        if !(scale.is_finite() && remaining.iter().all(|x| x.is_finite())) {
            return Err(NumericalFailure);
        }
        // X in the coordinates of Z: columns beyond `dim` are zero.
        let x = jacobian * self.basis;
        // Used directions w_k (coordinates of Z), as columns.
        let mut used = JointMatrix::<N>::zeros();
        let mut addition = SVector::<f64, N>::zeros();
        let mut rank = 0;
        let mut take = |sigma: f64, u_dot_e: f64, w: SVector<f64, N>, basis: &JointMatrix<N>| {
            if let Some(inverse) = self.settings.inverse(sigma, scale) {
                addition += basis * w * (inverse * u_dot_e);
                used.set_column(rank, &w);
                rank += 1;
            }
        };
        if M <= self.dim {
            let svd = row_svd(&x).ok_or(NumericalFailure)?;
            let u_t_e = svd.u_t * remaining;
            for k in 0..M {
                take(svd.sigma[k], u_t_e[k], svd.v_t.row(k).transpose(), &self.basis);
            }
        } else {
            // X^T = W Sigma U^T: its rows beyond `dim` are zero and stay so.
            let svd = row_svd(&x.transpose()).ok_or(NumericalFailure)?;
            for k in 0..self.dim {
                let u_dot_e = svd.v_t.row(k).transpose().dot(&remaining);
                take(svd.sigma[k], u_dot_e, svd.u_t.row(k).transpose(), &self.basis);
            }
        }
        self.velocity += addition * bounds.largest_scaling(&self.velocity, &addition);
        if rank > 0 {
            self.remove_directions(&used, rank);
        }
        Ok(LevelReport {
            rank,
            residual: (rate - jacobian * self.velocity).norm(),
        })
    }

    /// Z becomes Z C, C an orthonormal basis of the complement of the first `count`
    /// columns of `used` (orthonormal, in Z's coordinates): pivoted Gram-Schmidt on
    /// the columns of the complement's projector P = I - U U^T (each new c is
    /// the largest column of P, normalised and orthogonalised once more).
    fn remove_directions(&mut self, used: &JointMatrix<N>, count: usize) {
        let dim = self.dim;
        let mut projector = JointMatrix::<N>::from_fn(|r, c| if r < dim && r == c { 1.0 } else { 0.0 });
        for k in 0..count {
            let u = used.column(k);
            projector -= u * u.transpose();
        }
        let mut complement = JointMatrix::<N>::zeros();
        for found in 0..(dim - count) {
            let (j, norm) = (0..dim)
                .map(|j| (j, projector.column(j).norm()))
                .fold((0, -1.0), |best, next| if next.1 > best.1 { next } else { best });
            let mut c = projector.column(j) / norm;
            for k in 0..count {
                let u = used.column(k);
                c -= u * u.dot(&c);
            }
            for k in 0..found {
                let q = complement.column(k);
                c -= q * q.dot(&c);
            }
            let c = c.normalize();
            projector -= c * (c.transpose() * projector);
            complement.set_column(found, &c);
        }
        self.basis *= complement;
        self.dim = dim - count;
    }

    /// The virtual joint velocity qd_v of all levels added so far.
    pub fn velocity(&self) -> &JointVector<N> {
        &self.velocity
    }

    /// The projector N = Z Z^T onto the null space of all levels added so far.
    pub fn projector(&self) -> JointMatrix<N> {
        self.basis * self.basis.transpose()
    }

    /// The dimension of that null space (the rank of N).
    pub fn null_space_dimension(&self) -> usize {
        self.dim
    }
}
