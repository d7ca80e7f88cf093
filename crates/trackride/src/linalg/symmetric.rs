//! The symmetric eigenproblem by the cyclic Jacobi method.

use super::{check_real, max_abs, pow2_scale, sign, EPS};

/// Jacobi needs 6–10 sweeps for matrices of this module's sizes; far more means the input was
/// pathological and the caller is better served by `None` than by a long loop.
const MAX_JACOBI_SWEEPS: usize = 60;

/// Relative asymmetry tolerated by [`symmetric_eigen`]: matrices such as M^(-1/2)·K·M^(-1/2)
/// come out of floating-point products slightly asymmetric, and should still be accepted.
const SYMMETRY_TOLERANCE: f64 = 1e-10;

/// Eigen-decomposition of a real symmetric matrix by the cyclic Jacobi method.
///
/// `a` is row-major n×n. Returns the eigenvalues in ascending order and the eigenvectors as
/// the columns of a row-major n×n matrix `v` (column `j` is `v[i * n + j]` for `i in 0..n`),
/// orthonormal to working precision, each signed so that its largest-magnitude component is
/// positive. The matrix may be asymmetric by rounding (up to 1e-10 times its largest
/// entry); its symmetric part is decomposed.
///
/// Returns `None` if `a.len() != n * n`, if an entry is not finite, if the matrix is not
/// symmetric within that tolerance, if an eigenvalue overflows, or if the iteration does not
/// converge (which does not happen for finite symmetric input in practice).
pub fn symmetric_eigen(a: &[f64], n: usize) -> Option<(Vec<f64>, Vec<f64>)> {
    check_real(a, n)?;
    if n == 0 {
        return Some((Vec::new(), Vec::new()));
    }
    let (scale, inv_scale) = pow2_scale(max_abs(a));
    let mut m: Vec<f64> = a.iter().map(|&x| x * inv_scale).collect();
    let tolerance = SYMMETRY_TOLERANCE * max_abs(&m);
    for i in 0..n {
        for j in i + 1..n {
            let (x, y) = (m[i * n + j], m[j * n + i]);
            if (x - y).abs() > tolerance {
                return None;
            }
            let mean = 0.5 * (x + y);
            m[i * n + j] = mean;
            m[j * n + i] = mean;
        }
    }
    let mut v = vec![0.0; n * n];
    for i in 0..n {
        v[i * n + i] = 1.0;
    }

    let mut converged = false;
    for _ in 0..MAX_JACOBI_SWEEPS {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                let apq = m[p * n + q];
                let app = m[p * n + p];
                let aqq = m[q * n + q];
                // Demmel–Veselić threshold: an entry this small relative to its diagonal pair
                // moves those eigenvalues by at most about an ulp, so rotating it away would
                // only churn. The absolute floor (the scaled matrix has entries of order one) stops
                // rotations of rounding dust next to zero eigenvalues.
                if apq.abs() <= EPS * app.abs().sqrt() * aqq.abs().sqrt() || apq.abs() <= EPS * EPS {
                    continue;
                }
                rotated = true;
                let theta = (aqq - app) / (2.0 * apq);
                // The smaller root of t² + 2θt − 1 = 0 keeps the rotation angle below π/4, which
                // is what makes the cyclic method converge.
                let t = if theta.abs() > 1e150 {
                    0.5 / theta
                } else {
                    sign(1.0, theta) / (theta.abs() + (theta * theta + 1.0).sqrt())
                };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                // Updating through τ = s/(1+c) loses less to rounding than forming c·g − s·h.
                let tau = s / (1.0 + c);
                m[p * n + p] = app - t * apq;
                m[q * n + q] = aqq + t * apq;
                m[p * n + q] = 0.0;
                m[q * n + p] = 0.0;
                for r in 0..n {
                    if r == p || r == q {
                        continue;
                    }
                    let g = m[r * n + p];
                    let h = m[r * n + q];
                    let new_p = g - s * (h + g * tau);
                    let new_q = h + s * (g - h * tau);
                    m[r * n + p] = new_p;
                    m[p * n + r] = new_p;
                    m[r * n + q] = new_q;
                    m[q * n + r] = new_q;
                }
                for r in 0..n {
                    let g = v[r * n + p];
                    let h = v[r * n + q];
                    v[r * n + p] = g - s * (h + g * tau);
                    v[r * n + q] = h + s * (g - h * tau);
                }
            }
        }
        if !rotated {
            converged = true;
            break;
        }
    }
    if !converged {
        return None;
    }

    let diag: Vec<f64> = (0..n).map(|i| m[i * n + i] * scale).collect();
    if diag.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| diag[i].total_cmp(&diag[j]));
    let values: Vec<f64> = order.iter().map(|&k| diag[k]).collect();
    let mut vectors = vec![0.0; n * n];
    for (col, &k) in order.iter().enumerate() {
        // A fixed sign makes results reproducible across platforms and input orderings.
        let mut big = 0;
        for i in 1..n {
            if v[i * n + k].abs() > v[big * n + k].abs() {
                big = i;
            }
        }
        let flip = if v[big * n + k] < 0.0 { -1.0 } else { 1.0 };
        for i in 0..n {
            vectors[i * n + col] = flip * v[i * n + k];
        }
    }
    Some((values, vectors))
}
