//! Singular value decomposition of a short, wide matrix by one-sided Jacobi
//! rotations of its rows (Hestenes' method), for any static size.
//!
//! Used by the task hierarchy and the force estimate's pseudo-inverse. Working on
//! the rows themselves rather than on the Gram matrix X X^T keeps small singular
//! values accurate to round-off. The iteration is capped: a non-finite input or
//! one that does not converge within [`MAX_SWEEPS`] sweeps gives `None`, never a hang.

use nalgebra::{SMatrix, SVector};

/// Most sweeps before giving up (convergence is quadratic: these sizes need 3-8).
pub const MAX_SWEEPS: usize = 40;

/// Rows count as orthogonal once |w_p . w_q| <= this times ||w_p|| ||w_q||.
const ORTHOGONALITY: f64 = 1e-15;

/// X = U diag(sigma) V^T for an m x n matrix X with m <= n.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowSvd<const M: usize, const N: usize> {
    /// U^T: row k is the left singular vector u_k.
    pub u_t: SMatrix<f64, M, M>,
    /// The singular values, in no particular order (zero for a zero row of the result).
    pub sigma: SVector<f64, M>,
    /// V^T: row k is the right singular vector v_k, or zero where sigma_k is zero.
    pub v_t: SMatrix<f64, M, N>,
}

/// The SVD of `x`, or `None` if `x` is not finite or the rotations do not converge.
pub fn row_svd<const M: usize, const N: usize>(x: &SMatrix<f64, M, N>) -> Option<RowSvd<M, N>> {
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    // W = Q X with Q orthogonal; once the rows of W are orthogonal, W = diag(sigma) V^T
    // and X = Q^T W, so U = Q^T.
    let mut w = *x;
    let mut q = SMatrix::<f64, M, M>::identity();
    let mut converged = false;
    for _ in 0..MAX_SWEEPS {
        converged = true;
        for p in 0..M {
            for r in (p + 1)..M {
                let alpha = w.row(p).norm_squared();
                let beta = w.row(r).norm_squared();
                let gamma = w.row(p).dot(&w.row(r));
                if gamma.abs() <= ORTHOGONALITY * (alpha * beta).sqrt() {
                    continue;
                }
                converged = false;
                // The plane rotation that makes rows p and r orthogonal.
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                rotate_rows(&mut w, p, r, c, s);
                rotate_rows(&mut q, p, r, c, s);
            }
        }
        if converged {
            break;
        }
    }
    if !converged || !w.iter().all(|v| v.is_finite()) {
        return None;
    }
    let sigma = SVector::<f64, M>::from_fn(|k, _| w.row(k).norm());
    let v_t = SMatrix::<f64, M, N>::from_fn(|k, c| if sigma[k] > 0.0 { w[(k, c)] / sigma[k] } else { 0.0 });
    Some(RowSvd { u_t: q, sigma, v_t })
}

/// Rows p and r of `m` become c p - s r and s p + c r.
fn rotate_rows<const R: usize, const C: usize>(m: &mut SMatrix<f64, R, C>, p: usize, r: usize, c: f64, s: f64) {
    for k in 0..C {
        let (a, b) = (m[(p, k)], m[(r, k)]);
        m[(p, k)] = c * a - s * b;
        m[(r, k)] = s * a + c * b;
    }
}
