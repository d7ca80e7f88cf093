//! Dense linear algebra, the only module of the crate that has any: the symmetric and
//! general eigenproblems of the modes, the complex systems of the frequency response, the
//! Newton steps of the static equilibrium and the normal equations of the damper
//! identification. Matrices are row-major n×n `&[f64]` / `&[Complex64]` slices; they are
//! small (typically 16×16, the state matrix of the hull and the road wheels; at most about
//! 140×140).
//!
//! # Why hand-written
//!
//! Replacing this module by faer 0.24 (without default features) was tried and measured on
//! 2 cores: a clean release build of the workspace went from 222 s to 507 s (159 s to
//! 302 s of CPU time; 43 more crates, faer alone compiling for 131 s before the library can
//! start). It also moved the damper fit's stiffnesses by 7·10⁻⁷ relative, its Cholesky
//! rounding differently on the table fit's nearly singular normal equations. nalgebra 0.33,
//! the lighter crate, has no eigenvectors of general matrices, and its real Schur iteration
//! has no exceptional shifts (it does not converge on an 8-cycle permutation matrix). So
//! this module implements the textbook algorithms it needs in plain Rust:
//!
//! * [`symmetric_eigen`]: the cyclic Jacobi method (Rutishauser's formulation,
//!   as in Golub & Van Loan, *Matrix Computations*, §8.5, and Numerical Recipes
//!   §11.1), which gives orthonormal eigenvectors to working precision.
//! * [`eigenvalues`]: balancing (Parlett & Reinsch, EISPACK `balanc`),
//!   Householder reduction to upper Hessenberg form (EISPACK `orthes`) and the
//!   Francis double-shift QR algorithm (EISPACK `hqr`, Numerical Recipes
//!   §11.6), with an exceptional shift after every ten sweeps that do not
//!   deflate and EISPACK's budget of 30·n QR sweeps in total.
//! * [`eigenvector`]: inverse iteration on the complex matrix A − (λ+ε)I
//!   (Wilkinson; EISPACK `invit`).
//! * [`solve_complex`]: Gaussian elimination with partial pivoting, after exact row and
//!   column scaling.
//! * [`solve`]: Gaussian elimination with partial pivoting of a real system.
//! * [`solve_spd`]: Cholesky factorisation of a symmetric positive definite system.
//!
//! # Robustness
//!
//! No routine panics on any input: wrong lengths, non-finite entries, failure
//! to converge, singular systems and results that overflow all give `None`.
//! The eigen routines and [`solve_complex`] first scale their input by a power of two so
//! that the largest entry is of order one ([`solve_complex`] scales each row and column);
//! the scaling is exact, and it keeps intermediate products such as squared norms
//! from overflowing or underflowing, whatever the overall magnitude of the
//! matrix.
//!
//! Eigenvalues of non-normal matrices are only as accurate as their
//! conditioning allows; this module does not estimate condition numbers.
#![allow(clippy::needless_range_loop)] // Index loops mirror the published algorithms line by line.

use std::cmp::Ordering;

/// Complex number type of the complex routines, re-exported so that callers need not depend on
/// `num-complex` themselves.
pub use num_complex::Complex64;

const EPS: f64 = f64::EPSILON;

/// Jacobi needs 6–10 sweeps for matrices of this module's sizes; far more means the input was
/// pathological and the caller is better served by `None` than by a long loop.
const MAX_JACOBI_SWEEPS: usize = 60;

/// Relative asymmetry tolerated by [`symmetric_eigen`]: matrices such as M^(-1/2)·K·M^(-1/2)
/// come out of floating-point products slightly asymmetric, and should still be accepted.
const SYMMETRY_TOLERANCE: f64 = 1e-10;

/// EISPACK's iteration budget for `hqr`: 30 QR sweeps per eigenvalue on average, counted
/// over the whole matrix so that one hard eigenvalue may use the slack of easy ones.
const QR_SWEEPS_PER_EIGENVALUE: usize = 30;

/// Inverse iteration converges in one or two steps from a good eigenvalue; a few more allow
/// for close eigenvalues, after which more steps would not help.
const MAX_INVERSE_ITERATIONS: usize = 8;

/// Largest relative residual ‖A·v − λ·v‖∞ / ((‖A‖∞ + |λ|)·‖v‖∞) accepted by [`eigenvector`].
/// Well-conditioned eigenpairs reach about 1e-15; the slack admits defective eigenvalues
/// (critically damped modes), whose computed λ is accurate only to about √ε.
const EIGENVECTOR_ACCEPT: f64 = 1e-6;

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

/// Eigenvalues of a general real matrix.
///
/// `a` is row-major n×n. The matrix is balanced, reduced to upper Hessenberg form by
/// Householder reflections and its eigenvalues found by the Francis double-shift QR algorithm
/// (as in EISPACK `hqr` and Numerical Recipes `hqr`). Complex eigenvalues come in exactly
/// conjugate pairs.
///
/// Order: ascending modulus |λ|, ties broken by ascending real part and then by descending
/// imaginary part. A conjugate pair therefore always sits in consecutive places with the
/// member of positive imaginary part first.
///
/// Returns `None` if `a.len() != n * n`, if an entry is not finite, if an eigenvalue
/// overflows, or if the iteration fails to converge within 30·n QR sweeps in total
/// (EISPACK's budget).
pub fn eigenvalues(a: &[f64], n: usize) -> Option<Vec<Complex64>> {
    check_real(a, n)?;
    if n == 0 {
        return Some(Vec::new());
    }
    let (scale, inv_scale) = pow2_scale(max_abs(a));
    let mut h: Vec<f64> = a.iter().map(|&x| x * inv_scale).collect();
    balance(&mut h, n);
    hessenberg(&mut h, n);
    let mut values = hqr(&mut h, n)?;
    for z in &mut values {
        *z *= scale;
        if !(z.re.is_finite() && z.im.is_finite()) {
            return None;
        }
    }
    values.sort_by(eigenvalue_order);
    Some(values)
}

/// Eigenvector of a general real matrix for a known eigenvalue `lambda`.
///
/// `a` is row-major n×n and `lambda` is typically one of the values returned by
/// [`eigenvalues`]. The vector is found by inverse iteration on the complex matrix
/// A − (λ+ε)I, where the tiny real shift ε (about 1e-14·(‖A‖∞ + |λ|)) keeps that matrix
/// invertible without measurably slowing convergence. The result is normalised so that its
/// largest-magnitude component (the first one, if several tie exactly) is exactly 1 + 0i; for
/// a real eigenvalue the other components are then real up to rounding.
///
/// Returns `None` if `a.len() != n * n`, if `n == 0`, if an entry or `lambda` is not finite,
/// or if the best residual ‖A·v − λ·v‖∞ exceeds 1e-6·(‖A‖∞ + |λ|)·‖v‖∞, which means `lambda`
/// is not an eigenvalue of `a` to about six digits.
pub fn eigenvector(a: &[f64], n: usize, lambda: Complex64) -> Option<Vec<Complex64>> {
    check_real(a, n)?;
    if n == 0 || !(lambda.re.is_finite() && lambda.im.is_finite()) {
        return None;
    }
    let biggest = max_abs(a).max(lambda.re.abs()).max(lambda.im.abs());
    let (_, inv_scale) = pow2_scale(biggest);
    let s: Vec<f64> = a.iter().map(|&x| x * inv_scale).collect();
    let lam = lambda * inv_scale;
    let row_norm = (0..n)
        .map(|i| s[i * n..(i + 1) * n].iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    // A zero matrix with λ = 0 has every vector as eigenvector; a unit norm keeps ε and the
    // pivot floor meaningful for it.
    let norm = if row_norm + cabs1(lam) > 0.0 {
        row_norm + lam.norm()
    } else {
        1.0
    };

    let shift = lam + Complex64::new(64.0 * EPS * norm, 0.0);
    let mut b: Vec<Complex64> = s.iter().map(|&x| Complex64::new(x, 0.0)).collect();
    for i in 0..n {
        b[i * n + i] -= shift;
    }
    let lu = ComplexLu::factor(b, n, SmallPivot::Replace(EPS * norm))?;

    let mut x = start_vector(n);
    let mut best: Option<(f64, Vec<Complex64>)> = None;
    let mut previous = f64::INFINITY;
    for iteration in 0..MAX_INVERSE_ITERATIONS {
        if !lu.solve_in_place(&mut x, true) {
            break;
        }
        if !normalise_max_component(&mut x) {
            break;
        }
        let residual = relative_residual(&s, n, lam, &x, norm);
        if !residual.is_finite() {
            break;
        }
        if best.as_ref().is_none_or(|(r, _)| residual < *r) {
            best = Some((residual, x.clone()));
        }
        // The first step may still carry some of the arbitrary start vector; after that, stop
        // at rounding level or when a step no longer halves the residual.
        if iteration >= 1 && (residual <= 4.0 * EPS * n as f64 || residual > 0.5 * previous) {
            break;
        }
        previous = residual;
    }
    match best {
        Some((residual, v)) if residual <= EIGENVECTOR_ACCEPT => Some(v),
        _ => None,
    }
}

/// Solves the complex linear system m·x = b by Gaussian elimination with partial pivoting.
///
/// `m` is row-major n×n and `b` has n entries. Rows and then columns of `m` are first scaled
/// by powers of two so that each has its largest entry of order one; this is exact, and it
/// lets systems whose unknowns or equations have very different units (metres and radians,
/// newtons and newton-metres) be solved as accurately as well-scaled ones.
///
/// Returns `None` if the lengths do not match, if an entry is not finite, if the solution
/// overflows, or if the matrix is singular to working precision: a zero row or column, or a
/// pivot of the equilibrated matrix no larger than n·ε times its largest entry (which makes
/// its condition number at least of order 1/(n²ε)).
pub fn solve_complex(m: &[Complex64], b: &[Complex64], n: usize) -> Option<Vec<Complex64>> {
    if n.checked_mul(n) != Some(m.len()) || b.len() != n {
        return None;
    }
    let finite = |z: &Complex64| z.re.is_finite() && z.im.is_finite();
    if !m.iter().all(finite) || !b.iter().all(finite) {
        return None;
    }
    if n == 0 {
        return Some(Vec::new());
    }
    let mut a = m.to_vec();
    let mut row_exp = vec![0; n];
    for i in 0..n {
        let big = a[i * n..(i + 1) * n]
            .iter()
            .fold(0.0, |acc: f64, &z| acc.max(cabs1(z)));
        if big == 0.0 {
            return None;
        }
        row_exp[i] = -pow2_exponent(big);
        for z in &mut a[i * n..(i + 1) * n] {
            *z = mul_pow2(*z, row_exp[i]);
        }
    }
    let mut col_exp = vec![0; n];
    for j in 0..n {
        let big = (0..n).fold(0.0, |acc: f64, i| acc.max(cabs1(a[i * n + j])));
        if big == 0.0 {
            return None;
        }
        col_exp[j] = -pow2_exponent(big);
        for i in 0..n {
            a[i * n + j] = mul_pow2(a[i * n + j], col_exp[j]);
        }
    }
    let largest = a.iter().fold(0.0, |acc: f64, &z| acc.max(cabs1(z)));
    let lu = ComplexLu::factor(a, n, SmallPivot::Reject(n as f64 * EPS * largest))?;
    // b is brought to order one as well, so that R·b cannot overflow on its own.
    let b_exp = pow2_exponent(b.iter().fold(0.0, |acc: f64, &z| acc.max(cabs1(z))));
    let mut x: Vec<Complex64> = b
        .iter()
        .zip(&row_exp)
        .map(|(&z, &e)| mul_pow2(z, e - b_exp))
        .collect();
    if !lu.solve_in_place(&mut x, false) {
        return None;
    }
    // (R·M·C)·y = R·b, so x = C·y, times the scale taken out of b.
    for (z, &e) in x.iter_mut().zip(&col_exp) {
        *z = mul_pow2(*z, e + b_exp);
        if !finite(z) {
            return None;
        }
    }
    Some(x)
}

/// Solves the real linear system a·x = b by Gaussian elimination with partial pivoting.
///
/// `a` is row-major n×n and `b` has n entries. Unlike [`solve_complex`] the system is not
/// scaled first: the static equilibrium's Newton steps, its caller, need no more, and its
/// results on every vehicle would change at rounding level with scaling.
///
/// Returns `None` if the lengths do not match, if an entry is not finite, if a pivot is
/// below 1e-300 in magnitude (singular), or if the solution overflows.
pub fn solve(a: &[f64], b: &[f64], n: usize) -> Option<Vec<f64>> {
    check_real(a, n)?;
    if b.len() != n || !b.iter().all(|x| x.is_finite()) {
        return None;
    }
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    for c in 0..n {
        // max_by keeps the last of equal candidates: the pivot order of the static
        // equilibrium since it was written, and with it its results to the last bit.
        let p = (c..n).max_by(|&i, &j| a[i * n + c].abs().total_cmp(&a[j * n + c].abs()))?;
        if a[p * n + c].abs() < 1e-300 {
            return None;
        }
        if p != c {
            for k in 0..n {
                a.swap(p * n + k, c * n + k);
            }
            b.swap(p, c);
        }
        for r in c + 1..n {
            let f = a[r * n + c] / a[c * n + c];
            if f != 0.0 {
                for k in c..n {
                    a[r * n + k] -= f * a[c * n + k];
                }
                b[r] -= f * b[c];
            }
        }
    }
    for c in (0..n).rev() {
        let mut s = b[c];
        for k in c + 1..n {
            s -= a[c * n + k] * b[k];
        }
        b[c] = s / a[c * n + c];
    }
    b.iter().all(|x| x.is_finite()).then_some(b)
}

/// Solves a·x = b for a symmetric positive definite `a` by Cholesky factorisation
/// (a = L·Lᵀ, then two triangular solves).
///
/// `a` is row-major n×n, of which only the lower triangle is read, and `b` has n entries.
///
/// Returns `None` if the lengths do not match, if an entry is not finite, if a pivot of the
/// factorisation is not positive (`a` is not positive definite to working precision), or if
/// the solution overflows.
pub fn solve_spd(a: &[f64], b: &[f64], n: usize) -> Option<Vec<f64>> {
    check_real(a, n)?;
    if b.len() != n || !b.iter().all(|x| x.is_finite()) {
        return None;
    }
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i * n + k] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    b.iter().all(|x| x.is_finite()).then_some(b)
}

/// Checks the shape and finiteness shared by the real-matrix routines.
fn check_real(a: &[f64], n: usize) -> Option<()> {
    if n.checked_mul(n) != Some(a.len()) || !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    Some(())
}

fn max_abs(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// Exponent e with 2^e within a factor of two of `x` (0 for zero or non-finite x).
fn pow2_exponent(x: f64) -> i32 {
    if x > 0.0 && x.is_finite() {
        // The float-to-int cast saturates, and log2 of a positive finite number is within
        // [−1075, 1024], so this cannot misbehave.
        x.log2().floor() as i32
    } else {
        0
    }
}

/// 2^k for k in the normal range, clamped to it.
fn pow2(k: i32) -> f64 {
    let k = k.clamp(-1022, 1023);
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// z·2^e, applied in steps that stay within the normal range, so that the product is exact
/// unless it under- or overflows itself.
fn mul_pow2(mut z: Complex64, mut e: i32) -> Complex64 {
    while e != 0 {
        let step = e.clamp(-1000, 1000);
        z *= pow2(step);
        e -= step;
    }
    z
}

/// Returns (2^e, 2^−e) with 2^e within a factor of two of `x` (1 for x = 0). Scaling by a
/// power of two is exact, so eigenvalues scale back without rounding.
fn pow2_scale(x: f64) -> (f64, f64) {
    // Clamped so that both factors are normal numbers; subnormal inputs simply stay small.
    let e = pow2_exponent(x).clamp(-1022, 1022);
    (pow2(e), pow2(-e))
}

/// Fortran's SIGN(a, b): |a| with the sign of b, where b = −0 counts as non-negative.
fn sign(a: f64, b: f64) -> f64 {
    if b >= 0.0 {
        a.abs()
    } else {
        -a.abs()
    }
}

/// Total order of [`eigenvalues`]: |λ|, then Re λ, then −Im λ. Conjugates have bit-identical
/// moduli and real parts, so they stay adjacent whatever the rounding.
fn eigenvalue_order(a: &Complex64, b: &Complex64) -> Ordering {
    a.norm()
        .total_cmp(&b.norm())
        .then(a.re.total_cmp(&b.re))
        .then(b.im.total_cmp(&a.im))
}

/// Balances a matrix in place by diagonal similarity with powers of two (EISPACK `balanc`,
/// without the permutation step). Row and column norms of very different size make the QR
/// iteration's rounding errors proportional to the largest of them; balancing evens them out
/// without changing the eigenvalues and without any rounding.
fn balance(a: &mut [f64], n: usize) {
    const RADIX: f64 = 2.0;
    const RADIX_SQ: f64 = RADIX * RADIX;
    // Each accepted scaling lowers the off-diagonal row-plus-column sum of its index by at
    // least 5 %, and with it the off-diagonal 1-norm, so the loop ends; the cap only guards
    // against underflow making that decrease stall.
    for _ in 0..200 {
        let mut done = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += a[j * n + i].abs();
                    r += a[i * n + j].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let mut g = r / RADIX;
            while c < g {
                f *= RADIX;
                c *= RADIX_SQ;
            }
            g = r * RADIX;
            while c > g {
                f /= RADIX;
                c /= RADIX_SQ;
            }
            if (c + r) / f < 0.95 * s && f.is_finite() && f > 0.0 {
                done = false;
                let g = 1.0 / f;
                for j in 0..n {
                    a[i * n + j] *= g;
                }
                for j in 0..n {
                    a[j * n + i] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
}

/// Reduces a matrix in place to upper Hessenberg form by Householder similarity
/// transformations (EISPACK `orthes`), and zeroes the entries below the subdiagonal.
/// Orthogonal reflections, unlike the cheaper elimination of `elmhes`, cannot amplify
/// rounding errors.
fn hessenberg(a: &mut [f64], n: usize) {
    if n < 3 {
        return;
    }
    let mut u = vec![0.0; n];
    for m in 1..n - 1 {
        // Scaling the column first keeps the sum of squares from overflowing or underflowing.
        let scale: f64 = (m..n).map(|i| a[i * n + m - 1].abs()).sum();
        if scale == 0.0 {
            continue;
        }
        let mut h = 0.0;
        for i in (m..n).rev() {
            u[i] = a[i * n + m - 1] / scale;
            h += u[i] * u[i];
        }
        // Opposite sign to u[m], so that u[m] − g adds magnitudes instead of cancelling.
        let g = -sign(h.sqrt(), u[m]);
        h -= u[m] * g;
        u[m] -= g;
        for j in m..n {
            let f = (m..n).rev().map(|i| u[i] * a[i * n + j]).sum::<f64>() / h;
            for i in m..n {
                a[i * n + j] -= f * u[i];
            }
        }
        for i in 0..n {
            let f = (m..n).rev().map(|j| u[j] * a[i * n + j]).sum::<f64>() / h;
            for j in m..n {
                a[i * n + j] -= f * u[j];
            }
        }
        a[m * n + m - 1] = scale * g;
        for i in m + 1..n {
            a[i * n + m - 1] = 0.0;
        }
    }
}

/// Eigenvalues of an upper Hessenberg matrix by the Francis double-shift QR algorithm,
/// following EISPACK `hqr` (Numerical Recipes `hqr` is the same algorithm); the matrix is
/// destroyed. `None` if the sweep budget runs out.
fn hqr(h: &mut [f64], n: usize) -> Option<Vec<Complex64>> {
    let mut wr = vec![0.0; n];
    let mut wi = vec![0.0; n];
    let mut norm = 0.0;
    for i in 0..n {
        for j in i.saturating_sub(1)..n {
            norm += h[i * n + j].abs();
        }
    }
    let mut budget = QR_SWEEPS_PER_EIGENVALUE.saturating_mul(n);
    // Sum of the exceptional shifts, which are subtracted from the diagonal explicitly.
    let mut t = 0.0;
    let mut hi = n; // rows hi.. are deflated
    while hi > 0 {
        let en = hi - 1;
        let mut its = 0; // sweeps since the last deflation or exceptional shift
        loop {
            // Find the start l of the unreduced block ending at en: a subdiagonal entry is
            // negligible when it does not change the sum of its diagonal neighbours.
            let mut l = en;
            while l > 0 {
                let mut s = h[(l - 1) * n + l - 1].abs() + h[l * n + l].abs();
                if s == 0.0 {
                    s = norm;
                }
                if h[l * n + l - 1].abs() + s == s {
                    h[l * n + l - 1] = 0.0;
                    break;
                }
                l -= 1;
            }
            let mut x = h[en * n + en];
            if l == en {
                wr[en] = x + t;
                wi[en] = 0.0;
                hi -= 1;
                break;
            }
            let mut y = h[(en - 1) * n + en - 1];
            let mut w = h[en * n + en - 1] * h[(en - 1) * n + en];
            if l == en - 1 {
                // A 2×2 block: its eigenvalues in closed form, the real pair computed so as to
                // avoid cancellation.
                let p = 0.5 * (y - x);
                let q = p * p + w;
                let z = q.abs().sqrt();
                x += t;
                if q >= 0.0 {
                    let z = p + sign(z, p);
                    wr[en - 1] = x + z;
                    wr[en] = if z != 0.0 { x - w / z } else { x + z };
                    wi[en - 1] = 0.0;
                    wi[en] = 0.0;
                } else {
                    wr[en - 1] = x + p;
                    wr[en] = x + p;
                    wi[en - 1] = z;
                    wi[en] = -z;
                }
                hi -= 2;
                break;
            }
            if budget == 0 {
                return None;
            }
            budget -= 1;
            if its == 10 {
                // Exceptional shift after every ten sweeps without deflation, as LAPACK's
                // dlahqr does (EISPACK stops shifting after the second): it breaks the cycles
                // that the Francis shifts can fall into, for example on permutation matrices.
                its = 0;
                t += x;
                for i in 0..=en {
                    h[i * n + i] -= x;
                }
                let s = h[en * n + en - 1].abs() + h[(en - 1) * n + en - 2].abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;

            // Look for two consecutive small subdiagonal entries, so that the double step can
            // start below l and save work.
            let mut m = en - 2;
            let (mut p, mut q, mut r);
            loop {
                let z = h[m * n + m];
                let r0 = x - z;
                let s0 = y - z;
                p = (r0 * s0 - w) / h[(m + 1) * n + m] + h[m * n + m + 1];
                q = h[(m + 1) * n + m + 1] - z - r0 - s0;
                r = h[(m + 2) * n + m + 1];
                let s = p.abs() + q.abs() + r.abs();
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = h[m * n + m - 1].abs() * (q.abs() + r.abs());
                let v = p.abs() * (h[(m - 1) * n + m - 1].abs() + z.abs() + h[(m + 1) * n + m + 1].abs());
                if u + v == v {
                    break;
                }
                m -= 1;
            }
            for i in m + 2..=en {
                h[i * n + i - 2] = 0.0;
                if i != m + 2 {
                    h[i * n + i - 3] = 0.0;
                }
            }

            // The double QR step, chasing the bulge with 3×3 Householder reflections.
            for k in m..en {
                let not_last = k != en - 1;
                if k != m {
                    p = h[k * n + k - 1];
                    q = h[(k + 1) * n + k - 1];
                    r = if not_last { h[(k + 2) * n + k - 1] } else { 0.0 };
                    x = p.abs() + q.abs() + r.abs();
                    if x != 0.0 {
                        p /= x;
                        q /= x;
                        r /= x;
                    }
                }
                let s = sign((p * p + q * q + r * r).sqrt(), p);
                if s == 0.0 {
                    continue;
                }
                if k == m {
                    if l != m {
                        h[k * n + k - 1] = -h[k * n + k - 1];
                    }
                } else {
                    h[k * n + k - 1] = -s * x;
                }
                p += s;
                x = p / s;
                y = q / s;
                let z = r / s;
                q /= p;
                r /= p;
                for j in k..=en {
                    let mut pp = h[k * n + j] + q * h[(k + 1) * n + j];
                    if not_last {
                        pp += r * h[(k + 2) * n + j];
                        h[(k + 2) * n + j] -= pp * z;
                    }
                    h[(k + 1) * n + j] -= pp * y;
                    h[k * n + j] -= pp * x;
                }
                for i in l..=en.min(k + 3) {
                    let mut pp = x * h[i * n + k] + y * h[i * n + k + 1];
                    if not_last {
                        pp += z * h[i * n + k + 2];
                        h[i * n + k + 2] -= pp * r;
                    }
                    h[i * n + k + 1] -= pp * q;
                    h[i * n + k] -= pp;
                }
            }
        }
    }
    Some(
        wr.into_iter()
            .zip(wi)
            .map(|(re, im)| Complex64::new(re, im))
            .collect(),
    )
}

/// |re| + |im|: as good as the modulus for choosing pivots, and free of square roots.
fn cabs1(z: Complex64) -> f64 {
    z.re.abs() + z.im.abs()
}

/// a / b by Smith's algorithm; `num-complex` divides by |b|², which under- or overflows for
/// moduli beyond about 1e±154.
fn cdiv(a: Complex64, b: Complex64) -> Complex64 {
    if b.re.abs() >= b.im.abs() {
        let r = b.im / b.re;
        let d = b.re + b.im * r;
        Complex64::new((a.re + a.im * r) / d, (a.im - a.re * r) / d)
    } else {
        let r = b.re / b.im;
        let d = b.re * r + b.im;
        Complex64::new((a.re * r + a.im) / d, (a.im * r - a.re) / d)
    }
}

/// What [`ComplexLu::factor`] does with a small pivot.
#[derive(Clone, Copy)]
enum SmallPivot {
    /// A pivot of size (|re| + |im|) at or below this means singular.
    Reject(f64),
    /// A zero pivot is replaced by this value: a shifted matrix that is singular to working
    /// precision is what inverse iteration wants, as in EISPACK `invit`.
    Replace(f64),
}

/// LU factors of a complex matrix with partial pivoting: L (unit diagonal, not stored) below
/// the diagonal, U on and above it, and the row swapped with each row in turn.
struct ComplexLu {
    n: usize,
    lu: Vec<Complex64>,
    swaps: Vec<usize>,
}

impl ComplexLu {
    /// Factors `lu` in place, treating pivots at or below the policy's threshold as it says.
    fn factor(mut lu: Vec<Complex64>, n: usize, small: SmallPivot) -> Option<Self> {
        let mut swaps = vec![0; n];
        for k in 0..n {
            let mut p = k;
            for i in k + 1..n {
                if cabs1(lu[i * n + k]) > cabs1(lu[p * n + k]) {
                    p = i;
                }
            }
            swaps[k] = p;
            if p != k {
                for j in 0..n {
                    lu.swap(k * n + j, p * n + j);
                }
            }
            let size = cabs1(lu[k * n + k]);
            match small {
                SmallPivot::Reject(threshold) if size.is_nan() || size <= threshold => return None,
                SmallPivot::Replace(floor) if size.is_nan() || size == 0.0 => {
                    lu[k * n + k] = Complex64::new(floor, 0.0)
                }
                _ => {}
            }
            let pivot = lu[k * n + k];
            for i in k + 1..n {
                let factor = cdiv(lu[i * n + k], pivot);
                lu[i * n + k] = factor;
                if factor == Complex64::new(0.0, 0.0) {
                    continue;
                }
                for j in k + 1..n {
                    let u = lu[k * n + j];
                    lu[i * n + j] -= factor * u;
                }
            }
        }
        Some(Self { n, lu, swaps })
    }

    /// Overwrites `x` with the solution for right-hand side `x`; false if it is not finite.
    /// With `rescale`, the working vector is scaled down whenever a component grows past
    /// 1e100: only the direction matters to inverse iteration, whose nearly singular U can
    /// otherwise overflow one back-substitution step at a time.
    fn solve_in_place(&self, x: &mut [Complex64], rescale: bool) -> bool {
        let n = self.n;
        let lu = &self.lu;
        for k in 0..n {
            x.swap(k, self.swaps[k]);
        }
        for i in 1..n {
            let mut sum = x[i];
            for j in 0..i {
                sum -= lu[i * n + j] * x[j];
            }
            x[i] = sum;
        }
        for i in (0..n).rev() {
            let mut sum = x[i];
            for j in i + 1..n {
                sum -= lu[i * n + j] * x[j];
            }
            x[i] = cdiv(sum, lu[i * n + i]);
            let size = cabs1(x[i]);
            if rescale && size > 1e100 && size.is_finite() {
                let f = 1.0 / size;
                for z in x.iter_mut() {
                    *z *= f;
                }
            }
        }
        x.iter().all(|z| z.re.is_finite() && z.im.is_finite())
    }
}

/// A fixed pseudo-random complex start vector: unlike a vector of ones it cannot be
/// orthogonal to a mode shape by symmetry (the antisymmetric modes of a chain of masses),
/// and being fixed keeps the results reproducible.
fn start_vector(n: usize) -> Vec<Complex64> {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| Complex64::new(0.5 + next(), next() - 0.5))
        .collect()
}

/// Divides by the first component of largest modulus and sets it to exactly 1 + 0i; false if
/// the vector is zero or not finite.
fn normalise_max_component(x: &mut [Complex64]) -> bool {
    let mut big = 0;
    let mut big_size = -1.0;
    for (i, z) in x.iter().enumerate() {
        let size = z.norm();
        if size > big_size {
            big = i;
            big_size = size;
        }
    }
    if !(big_size > 0.0 && big_size.is_finite()) {
        return false;
    }
    let d = x[big];
    for z in x.iter_mut() {
        *z = cdiv(*z, d);
    }
    x[big] = Complex64::new(1.0, 0.0);
    true
}

/// ‖A·v − λ·v‖∞ / (norm·‖v‖∞) for a real matrix and complex λ, v.
fn relative_residual(a: &[f64], n: usize, lambda: Complex64, v: &[Complex64], norm: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..n {
        let mut sum = -lambda * v[i];
        for j in 0..n {
            sum += v[j] * a[i * n + j];
        }
        worst = worst.max(sum.norm());
    }
    let v_max = v.iter().fold(0.0, |m: f64, z| m.max(z.norm()));
    worst / (norm * v_max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// Deterministic generator for reproducible test matrices.
    struct Lcg(u64);

    impl Lcg {
        /// Uniform in [−1, 1).
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            2.0 * ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 1.0
        }
    }

    fn c(re: f64, im: f64) -> Complex64 {
        Complex64::new(re, im)
    }

    fn matmul(a: &[f64], b: &[f64], n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n * n];
        for i in 0..n {
            for k in 0..n {
                for j in 0..n {
                    out[i * n + j] += a[i * n + k] * b[k * n + j];
                }
            }
        }
        out
    }

    fn transpose(a: &[f64], n: usize) -> Vec<f64> {
        let mut out = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                out[j * n + i] = a[i * n + j];
            }
        }
        out
    }

    fn inf_norm(a: &[f64], n: usize) -> f64 {
        (0..n)
            .map(|i| a[i * n..(i + 1) * n].iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    /// Determinant by Gaussian elimination with partial pivoting, independent of the module.
    fn det(a: &[f64], n: usize) -> f64 {
        let mut m = a.to_vec();
        let mut d = 1.0;
        for k in 0..n {
            let p = (k..n)
                .max_by(|&i, &j| m[i * n + k].abs().total_cmp(&m[j * n + k].abs()))
                .unwrap();
            if p != k {
                for j in 0..n {
                    m.swap(k * n + j, p * n + j);
                }
                d = -d;
            }
            d *= m[k * n + k];
            for i in k + 1..n {
                let f = m[i * n + k] / m[k * n + k];
                for j in k..n {
                    m[i * n + j] -= f * m[k * n + j];
                }
            }
        }
        d
    }

    /// Checks A·v = λ·v column by column and VᵀV = I; returns the worst of both errors.
    fn symmetric_errors(a: &[f64], n: usize, values: &[f64], vectors: &[f64]) -> (f64, f64) {
        let mut residual: f64 = 0.0;
        for k in 0..n {
            for i in 0..n {
                let av: f64 = (0..n).map(|j| a[i * n + j] * vectors[j * n + k]).sum();
                residual = residual.max((av - values[k] * vectors[i * n + k]).abs());
            }
        }
        let vtv = matmul(&transpose(vectors, n), vectors, n);
        let mut orth: f64 = 0.0;
        for i in 0..n {
            for j in 0..n {
                let expected = if i == j { 1.0 } else { 0.0 };
                orth = orth.max((vtv[i * n + j] - expected).abs());
            }
        }
        (residual, orth)
    }

    /// Worst relative eigenvector residual over the given eigenvalues, with ‖v‖∞ = 1 checked.
    fn eigenvector_residual(a: &[f64], n: usize, values: &[Complex64]) -> f64 {
        let norm = inf_norm(a, n);
        let mut worst: f64 = 0.0;
        for &lambda in values {
            let v = eigenvector(a, n, lambda).expect("eigenvector");
            assert_eq!(v.len(), n);
            assert!(v.contains(&c(1.0, 0.0)), "a component is exactly 1");
            // Up to rounding: the eigenvectors of a cyclic matrix have components of equal size.
            assert!(
                v.iter().all(|z| z.norm() <= 1.0 + 1e-15),
                "largest component is not the unit one"
            );
            for i in 0..n {
                let av: Complex64 = (0..n).map(|j| v[j] * a[i * n + j]).sum();
                worst = worst.max((av - lambda * v[i]).norm() / (norm + lambda.norm()));
            }
        }
        worst
    }

    /// Matches computed eigenvalues to expected ones (any order) and returns the worst error
    /// relative to max(|λ|, floor).
    fn match_error(got: &[Complex64], expected: &[Complex64], floor: f64) -> f64 {
        assert_eq!(got.len(), expected.len());
        let mut used = vec![false; expected.len()];
        let mut worst: f64 = 0.0;
        for g in got {
            let (k, e) = expected
                .iter()
                .enumerate()
                .filter(|(k, _)| !used[*k])
                .min_by(|(_, a), (_, b)| (**a - g).norm().total_cmp(&(**b - g).norm()))
                .unwrap();
            used[k] = true;
            worst = worst.max((g - e).norm() / e.norm().max(floor));
        }
        worst
    }

    fn assert_sorted(values: &[Complex64]) {
        for pair in values.windows(2) {
            assert_ne!(
                eigenvalue_order(&pair[0], &pair[1]),
                Ordering::Greater,
                "{pair:?} out of order"
            );
        }
        let mut i = 0;
        while i < values.len() {
            if values[i].im != 0.0 {
                assert!(
                    values[i].im > 0.0,
                    "positive imaginary part first: {:?}",
                    values[i]
                );
                assert_eq!(values[i + 1], values[i].conj(), "conjugates adjacent and exact");
                i += 2;
            } else {
                i += 1;
            }
        }
    }

    /// Damped oscillator state matrix [[0, 1], [−ω², −2ζω]].
    fn oscillator(omega: f64, zeta: f64) -> Vec<f64> {
        vec![0.0, 1.0, -omega * omega, -2.0 * zeta * omega]
    }

    /// State matrix [[0, I], [−M⁻¹K, −M⁻¹C]] of a diagonal mass matrix.
    fn state_matrix(mass: &[f64], k: &[f64], cm: &[f64]) -> Vec<f64> {
        let dof = mass.len();
        let n = 2 * dof;
        let mut a = vec![0.0; n * n];
        for i in 0..dof {
            a[i * n + dof + i] = 1.0;
            for j in 0..dof {
                a[(dof + i) * n + j] = -k[i * dof + j] / mass[i];
                a[(dof + i) * n + dof + j] = -cm[i * dof + j] / mass[i];
            }
        }
        a
    }

    /// Stiffness-like matrix of a chain of elements between neighbours, with element 0 tying
    /// the first mass to the ground and, if `fixed_end`, element dof tying the last one.
    fn chain(elements: &[f64], dof: usize) -> Vec<f64> {
        let mut k = vec![0.0; dof * dof];
        for (e, &ke) in elements.iter().enumerate() {
            let left = e.checked_sub(1);
            let right = if e < dof { Some(e) } else { None };
            for (i, j) in [(left, left), (right, right)] {
                if let (Some(i), Some(j)) = (i, j) {
                    k[i * dof + j] += ke;
                }
            }
            if let (Some(i), Some(j)) = (left, right) {
                k[i * dof + j] -= ke;
                k[j * dof + i] -= ke;
            }
        }
        k
    }

    /// Roots of a polynomial (coefficients, highest degree first) by the Durand–Kerner
    /// iteration and Newton polishing: a reference that shares nothing with the QR code.
    fn poly_roots(coefficients: &[f64]) -> Vec<Complex64> {
        let degree = coefficients.len() - 1;
        let monic: Vec<f64> = coefficients.iter().map(|x| x / coefficients[0]).collect();
        let eval = |z: Complex64| monic.iter().fold(c(0.0, 0.0), |acc, &a| acc * z + a);
        let deriv = |z: Complex64| {
            monic[..degree]
                .iter()
                .enumerate()
                .fold(c(0.0, 0.0), |acc, (i, &a)| acc * z + a * (degree - i) as f64)
        };
        let radius = 1.0 + monic[1..].iter().fold(0.0, |m: f64, x| m.max(x.abs()));
        let mut roots: Vec<Complex64> = (0..degree).map(|k| c(0.4, 0.9).powu(k as u32) * radius).collect();
        for _ in 0..2000 {
            for i in 0..degree {
                let mut den = c(1.0, 0.0);
                for j in 0..degree {
                    if j != i {
                        den *= roots[i] - roots[j];
                    }
                }
                let step = eval(roots[i]) / den;
                roots[i] -= step;
            }
        }
        for root in &mut roots {
            for _ in 0..5 {
                let d = deriv(*root);
                if d.norm() > 0.0 {
                    *root -= eval(*root) / d;
                }
            }
        }
        roots
    }

    #[test]
    fn symmetric_2x2_closed_form() {
        let a = [2.0, 1.0, 1.0, 2.0];
        let (values, vectors) = symmetric_eigen(&a, 2).unwrap();
        assert!(
            (values[0] - 1.0).abs() < 1e-15 && (values[1] - 3.0).abs() < 1e-15,
            "{values:?}"
        );
        let h = std::f64::consts::FRAC_1_SQRT_2;
        // Column 0 ∝ (1, −1), column 1 ∝ (1, 1), each with a positive largest component.
        assert!((vectors[0].abs() - h).abs() < 1e-15 && (vectors[2] + vectors[0]).abs() < 1e-15);
        assert!((vectors[1] - h).abs() < 1e-15 && (vectors[3] - h).abs() < 1e-15);
        let (residual, orth) = symmetric_errors(&a, 2, &values, &vectors);
        assert!(residual < 1e-12 && orth < 1e-12, "{residual:e} {orth:e}");
    }

    #[test]
    fn symmetric_toeplitz_tridiagonal() {
        for n in [3, 10, 25] {
            let mut a = vec![0.0; n * n];
            for i in 0..n {
                a[i * n + i] = 2.0;
                if i + 1 < n {
                    a[i * n + i + 1] = -1.0;
                    a[(i + 1) * n + i] = -1.0;
                }
            }
            let (values, vectors) = symmetric_eigen(&a, n).unwrap();
            for (k, value) in values.iter().enumerate() {
                let expected = 2.0 - 2.0 * ((k + 1) as f64 * PI / (n + 1) as f64).cos();
                assert!(
                    (value - expected).abs() < 1e-13,
                    "n={n} k={k}: {value} vs {expected}"
                );
            }
            let (residual, orth) = symmetric_errors(&a, n, &values, &vectors);
            assert!(residual < 1e-12 && orth < 1e-12, "n={n}: {residual:e} {orth:e}");
        }
    }

    #[test]
    fn symmetric_random_40_reconstructs() {
        let n = 40;
        let mut rng = Lcg(42);
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in i..n {
                let x = rng.next();
                a[i * n + j] = x;
                a[j * n + i] = x;
            }
        }
        let (values, vectors) = symmetric_eigen(&a, n).unwrap();
        assert!(values.windows(2).all(|w| w[0] <= w[1]));
        let mut scaled = vectors.clone();
        for i in 0..n {
            for j in 0..n {
                scaled[i * n + j] *= values[j];
            }
        }
        let rebuilt = matmul(&scaled, &transpose(&vectors, n), n);
        let error = a
            .iter()
            .zip(&rebuilt)
            .fold(0.0, |m: f64, (x, y)| m.max((x - y).abs()));
        assert!(error < 1e-10, "reconstruction error {error:e}");
        let (residual, orth) = symmetric_errors(&a, n, &values, &vectors);
        assert!(residual < 1e-12 && orth < 1e-12, "{residual:e} {orth:e}");
        let trace: f64 = (0..n).map(|i| a[i * n + i]).sum();
        assert!((values.iter().sum::<f64>() - trace).abs() < 1e-12);
    }

    #[test]
    fn symmetric_edge_cases() {
        assert_eq!(symmetric_eigen(&[], 0), Some((vec![], vec![])));
        assert_eq!(symmetric_eigen(&[-2.5], 1), Some((vec![-2.5], vec![1.0])));
        assert_eq!(symmetric_eigen(&[1.0, 2.0, 3.0], 2), None);
        assert_eq!(symmetric_eigen(&[1.0], 2), None);
        assert_eq!(symmetric_eigen(&[1.0, 2.0, 2.0, 1.0], usize::MAX), None);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(symmetric_eigen(&[1.0, bad, bad, 1.0], 2), None);
            assert_eq!(symmetric_eigen(&[bad], 1), None);
        }
        assert_eq!(symmetric_eigen(&[1.0, 2.0, 0.0, 1.0], 2), None, "asymmetric");
        // Rounding-level asymmetry is accepted.
        assert!(symmetric_eigen(&[1.0, 2.0, 2.0 + 1e-15, 1.0], 2).is_some());
        // Zero, diagonal and extreme-magnitude matrices.
        let (values, vectors) = symmetric_eigen(&[0.0; 9], 3).unwrap();
        assert_eq!(values, vec![0.0; 3]);
        assert_eq!(vectors, vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
        let (values, _) = symmetric_eigen(&[3.0, 0.0, 0.0, -1.0], 2).unwrap();
        assert_eq!(values, vec![-1.0, 3.0]);
        for s in [1e300, 1e-300, 1e-320] {
            let (values, vectors) = symmetric_eigen(&[2.0 * s, s, s, 2.0 * s], 2).unwrap();
            let tolerance = if s < 1e-310 { 1e-3 } else { 1e-14 };
            assert!(
                (values[0] / s - 1.0).abs() < tolerance && (values[1] / s - 3.0).abs() < tolerance,
                "{values:?}"
            );
            assert!((vectors[1] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-14);
        }
        assert_eq!(
            symmetric_eigen(&[f64::MAX, f64::MAX, f64::MAX, f64::MAX], 2),
            None,
            "overflow"
        );
    }

    #[test]
    fn damped_oscillator_closed_form() {
        for (omega, zeta) in [(1.0, 0.05), (2.0 * PI * 1.3, 0.3), (50.0, 0.7), (3.0, 0.0)] {
            let values = eigenvalues(&oscillator(omega, zeta), 2).unwrap();
            let re = -zeta * omega;
            let im = omega * (1.0 - zeta * zeta).sqrt();
            assert_eq!(values.len(), 2);
            assert!((values[0] - c(re, im)).norm() < 1e-12 * omega, "{values:?}");
            assert!((values[1] - c(re, -im)).norm() < 1e-12 * omega, "{values:?}");
            assert_sorted(&values);
            assert!(eigenvector_residual(&oscillator(omega, zeta), 2, &values) < 1e-10);
        }
        // Overdamped: two real roots −ζω ± ω√(ζ²−1).
        let (omega, zeta) = (4.0, 2.5);
        let values = eigenvalues(&oscillator(omega, zeta), 2).unwrap();
        let d = omega * (zeta * zeta - 1.0).sqrt();
        assert!(
            (values[0] - c(-zeta * omega + d, 0.0)).norm() < 1e-12 * omega,
            "{values:?}"
        );
        assert!(
            (values[1] - c(-zeta * omega - d, 0.0)).norm() < 1e-12 * omega,
            "{values:?}"
        );
        assert!(eigenvector_residual(&oscillator(omega, zeta), 2, &values) < 1e-10);
    }

    /// S·U·S⁻¹ with U upper triangular and S = I + N unit lower triangular, all exact in
    /// floating point, so the eigenvalues are exactly U's diagonal.
    fn similar_to_triangular() -> (Vec<f64>, usize, Vec<f64>) {
        let n = 6;
        let diagonal = [-3.0, -1.0, 0.5, 2.0, 4.0, 7.0];
        let mut u = vec![0.0; n * n];
        let mut s = vec![0.0; n * n];
        let mut rng = Lcg(7);
        for i in 0..n {
            u[i * n + i] = diagonal[i];
            s[i * n + i] = 1.0;
            for j in i + 1..n {
                u[i * n + j] = (4.0 * rng.next()).round();
                s[j * n + i] = (2.0 * rng.next()).round();
            }
        }
        // Inverse of the unit lower triangular S by forward substitution, in integers.
        let mut s_inv = vec![0.0; n * n];
        for col in 0..n {
            for i in 0..n {
                let mut x = if i == col { 1.0 } else { 0.0 };
                for j in 0..i {
                    x -= s[i * n + j] * s_inv[j * n + col];
                }
                s_inv[i * n + col] = x;
            }
        }
        let identity = matmul(&s, &s_inv, n);
        assert!(identity
            .iter()
            .enumerate()
            .all(|(k, &x)| x == if k % (n + 1) == 0 { 1.0 } else { 0.0 }));
        (matmul(&matmul(&s, &u, n), &s_inv, n), n, diagonal.to_vec())
    }

    #[test]
    fn similarity_transformed_triangular() {
        let (a, n, diagonal) = similar_to_triangular();
        let values = eigenvalues(&a, n).unwrap();
        assert_sorted(&values);
        let expected: Vec<Complex64> = diagonal.iter().map(|&x| c(x, 0.0)).collect();
        let error = match_error(&values, &expected, 1.0);
        assert!(error < 1e-10, "relative error {error:e}: {values:?}");
        assert!(values.iter().all(|z| z.im == 0.0));
        let residual = eigenvector_residual(&a, n, &values);
        assert!(residual < 1e-10, "eigenvector residual {residual:e}");
    }

    /// Q·B·Qᵀ with B block diagonal of rotation generators [[σ, ω], [−ω, σ]] and Q a product
    /// of plane rotations.
    fn rotation_blocks(blocks: &[(f64, f64)]) -> (Vec<f64>, usize) {
        let n = 2 * blocks.len();
        let mut b = vec![0.0; n * n];
        for (k, &(sigma, omega)) in blocks.iter().enumerate() {
            let i = 2 * k;
            b[i * n + i] = sigma;
            b[(i + 1) * n + i + 1] = sigma;
            b[i * n + i + 1] = omega;
            b[(i + 1) * n + i] = -omega;
        }
        let mut q = vec![0.0; n * n];
        for i in 0..n {
            q[i * n + i] = 1.0;
        }
        let mut rng = Lcg(99);
        for p in 0..n {
            for r in p + 1..n {
                let angle = PI * rng.next();
                let mut g = vec![0.0; n * n];
                for i in 0..n {
                    g[i * n + i] = 1.0;
                }
                g[p * n + p] = angle.cos();
                g[r * n + r] = angle.cos();
                g[p * n + r] = angle.sin();
                g[r * n + p] = -angle.sin();
                q = matmul(&q, &g, n);
            }
        }
        (matmul(&matmul(&q, &b, n), &transpose(&q, n), n), n)
    }

    #[test]
    fn rotation_blocks_pure_imaginary() {
        let omegas = [0.5, 1.0, 3.0, 10.0];
        let (a, n) = rotation_blocks(&omegas.map(|w| (0.0, w)));
        let values = eigenvalues(&a, n).unwrap();
        assert_sorted(&values);
        for (k, &omega) in omegas.iter().enumerate() {
            for (z, im) in [(values[2 * k], omega), (values[2 * k + 1], -omega)] {
                assert!(z.re.abs() < 1e-12 * 10.0, "{z}");
                assert!((z.im - im).abs() < 1e-12 * 10.0, "{z} vs {im}");
            }
        }
        assert!(eigenvector_residual(&a, n, &values) < 1e-10);
        // Repeated pairs with non-zero real parts, which make the eigenvalues non-simple.
        let (a, n) = rotation_blocks(&[(-0.2, 2.0), (-0.2, 2.0), (0.1, 1.0)]);
        let values = eigenvalues(&a, n).unwrap();
        let expected = [
            c(-0.2, 2.0),
            c(-0.2, -2.0),
            c(-0.2, 2.0),
            c(-0.2, -2.0),
            c(0.1, 1.0),
            c(0.1, -1.0),
        ];
        let error = match_error(&values, &expected, 1.0);
        assert!(error < 1e-10, "{error:e} {values:?}");
        assert!(eigenvector_residual(&a, n, &values) < 1e-10);
    }

    #[test]
    fn two_dof_chain_matches_quartic() {
        let (m1, m2) = (3.0, 0.7);
        let (k1, k2) = (400.0, 150.0);
        let (c1, c2) = (2.0, 1.5);
        let k = chain(&[k1, k2], 2);
        let cm = chain(&[c1, c2], 2);
        let a = state_matrix(&[m1, m2], &k, &cm);
        let values = eigenvalues(&a, 4).unwrap();
        assert_sorted(&values);
        // det(λ²M + λC + K) = (m1λ² + (c1+c2)λ + k1+k2)(m2λ² + c2λ + k2) − (c2λ + k2)².
        let (p2, p1, p0) = (m1, c1 + c2, k1 + k2);
        let (q2, q1, q0) = (m2, c2, k2);
        let quartic = [
            p2 * q2,
            p2 * q1 + p1 * q2,
            p2 * q0 + p1 * q1 + p0 * q2 - c2 * c2,
            p1 * q0 + p0 * q1 - 2.0 * c2 * k2,
            p0 * q0 - k2 * k2,
        ];
        let reference = poly_roots(&quartic);
        let error = match_error(&values, &reference, 1.0);
        assert!(
            error < 1e-12,
            "relative error {error:e}: {values:?} vs {reference:?}"
        );
        assert!(eigenvector_residual(&a, 4, &values) < 1e-10);
    }

    #[test]
    fn sixteen_state_rayleigh_chain_closed_form() {
        // Eight equal masses between two walls; Rayleigh damping C = αM + βK keeps the
        // undamped modes, each with 2ζω = α + βω².
        let (dof, mass, stiffness, alpha, beta) = (8, 2.0, 5000.0, 0.8, 4e-4);
        let k = chain(&vec![stiffness; dof + 1], dof);
        let mut cm: Vec<f64> = k.iter().map(|x| beta * x).collect();
        for i in 0..dof {
            cm[i * dof + i] += alpha * mass;
        }
        let a = state_matrix(&vec![mass; dof], &k, &cm);
        let n = 2 * dof;
        let values = eigenvalues(&a, n).unwrap();
        assert_sorted(&values);
        let mut expected = Vec::new();
        for j in 1..=dof {
            let omega = (stiffness / mass * (2.0 - 2.0 * (j as f64 * PI / (dof + 1) as f64).cos())).sqrt();
            let zeta = (alpha + beta * omega * omega) / (2.0 * omega);
            assert!(zeta < 1.0);
            let (re, im) = (-zeta * omega, omega * (1.0 - zeta * zeta).sqrt());
            expected.push(c(re, im));
            expected.push(c(re, -im));
        }
        let error = match_error(&values, &expected, 1.0);
        assert!(error < 1e-12, "relative error {error:e}");
        assert!(eigenvector_residual(&a, n, &values) < 1e-10);
    }

    #[test]
    fn sixteen_state_nonproportional_chain_invariants() {
        // Unequal masses, springs and dampers, free at the far end: no closed form, but
        // Πλ = det(K)/det(M), Σλ = −tr(M⁻¹C), and every λ makes λ²M + λC + K singular.
        let masses = [12.0, 0.9, 0.8, 1.1, 0.7, 0.95, 1.3, 0.6];
        let springs = [2.0e5, 3.1e4, 2.7e4, 3.5e4, 2.2e4, 4.0e4, 2.9e4, 3.3e4];
        let dampers = [1.5e3, 40.0, 0.0, 95.0, 60.0, 10.0, 120.0, 75.0];
        let dof = masses.len();
        let n = 2 * dof;
        let k = chain(&springs, dof);
        let cm = chain(&dampers, dof);
        let a = state_matrix(&masses, &k, &cm);
        let values = eigenvalues(&a, n).unwrap();
        assert_eq!(values.len(), n);
        assert_sorted(&values);
        assert!(values.iter().all(|z| z.re < 0.0), "a damped chain is stable");

        let product = values.iter().fold(c(1.0, 0.0), |p, z| p * z);
        let expected = det(&k, dof) / masses.iter().product::<f64>();
        assert!(
            (product - expected).norm() < 1e-10 * expected,
            "{product} vs {expected}"
        );
        let sum: Complex64 = values.iter().sum();
        let trace: f64 = -(0..dof).map(|i| cm[i * dof + i] / masses[i]).sum::<f64>();
        assert!((sum - trace).norm() < 1e-12 * trace.abs(), "{sum} vs {trace}");

        // The top half of each state eigenvector is a null vector of the quadratic pencil.
        for &lambda in &values {
            let v = eigenvector(&a, n, lambda).unwrap();
            let x = &v[..dof];
            let x_max = x.iter().fold(0.0, |m: f64, z| m.max(z.norm()));
            let scale =
                lambda.norm_sqr() * masses.iter().fold(0.0, |m: f64, &x| m.max(x)) + inf_norm(&k, dof);
            for i in 0..dof {
                let mut r = lambda * lambda * masses[i] * x[i];
                for j in 0..dof {
                    r += (lambda * cm[i * dof + j] + k[i * dof + j]) * x[j];
                }
                assert!(
                    r.norm() < 1e-10 * scale * x_max,
                    "pencil residual {} at {lambda}",
                    r.norm()
                );
            }
        }
        assert!(eigenvector_residual(&a, n, &values) < 1e-10);
    }

    #[test]
    fn random_20_trace_and_determinant() {
        let n = 20;
        let mut rng = Lcg(2024);
        let a: Vec<f64> = (0..n * n).map(|_| rng.next()).collect();
        let values = eigenvalues(&a, n).unwrap();
        assert_sorted(&values);
        let trace: f64 = (0..n).map(|i| a[i * n + i]).sum();
        let sum: Complex64 = values.iter().sum();
        let scale: f64 = values.iter().map(|z| z.norm()).sum();
        assert!((sum - trace).norm() < 1e-8 * scale, "{sum} vs {trace}");
        let product = values.iter().fold(c(1.0, 0.0), |p, z| p * z);
        let d = det(&a, n);
        assert!((product - d).norm() < 1e-8 * d.abs(), "{product} vs {d}");
        assert!(eigenvector_residual(&a, n, &values) < 1e-10);
    }

    #[test]
    fn cyclic_permutations_need_exceptional_shifts() {
        // Eigenvalues of the n-cycle are the n-th roots of unity; the Francis shifts alone
        // stall on these matrices.
        for n in [3, 4, 5, 8] {
            let mut a = vec![0.0; n * n];
            for i in 0..n {
                a[((i + 1) % n) * n + i] = 1.0;
            }
            let values = eigenvalues(&a, n).unwrap();
            assert_sorted(&values);
            let expected: Vec<Complex64> = (0..n)
                .map(|k| Complex64::from_polar(1.0, 2.0 * PI * k as f64 / n as f64))
                .collect();
            let error = match_error(&values, &expected, 1.0);
            assert!(error < 1e-12, "n={n}: {error:e}");
            assert!(eigenvector_residual(&a, n, &values) < 1e-10);
        }
    }

    #[test]
    fn general_edge_cases() {
        assert_eq!(eigenvalues(&[], 0), Some(vec![]));
        assert_eq!(eigenvalues(&[-4.0], 1), Some(vec![c(-4.0, 0.0)]));
        assert_eq!(eigenvalues(&[1.0, 2.0], 2), None);
        assert_eq!(eigenvalues(&[1.0; 4], usize::MAX), None);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(eigenvalues(&[1.0, bad, 0.0, 1.0], 2), None);
            assert_eq!(eigenvalues(&[bad], 1), None);
        }
        assert_eq!(eigenvalues(&[0.0; 16], 4), Some(vec![c(0.0, 0.0); 4]));
        // Extreme scales: the damped oscillator scaled by s has eigenvalues scaled by s.
        for s in [1e-300, 1e300] {
            let a: Vec<f64> = oscillator(1.0, 0.1).iter().map(|x| x * s).collect();
            let values = eigenvalues(&a, 2).unwrap();
            let expected = c(-0.1, 0.99f64.sqrt());
            assert!((values[0] / s - expected).norm() < 1e-14, "{values:?}");
        }
        assert_eq!(eigenvalues(&[f64::MAX; 4], 2), None, "2·MAX overflows");
        // Order: |λ|, then Re, then Im descending.
        let values = eigenvalues(&[2.0, 0.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0, 0.5], 3).unwrap();
        assert_eq!(values, vec![c(0.5, 0.0), c(-2.0, 0.0), c(2.0, 0.0)]);
    }

    #[test]
    fn eigenvector_edge_cases() {
        let a = [2.0, 1.0, 0.0, 2.0]; // Jordan block: one eigenvector, (1, 0)
        let v = eigenvector(&a, 2, c(2.0, 0.0)).unwrap();
        assert_eq!(v[0], c(1.0, 0.0));
        assert!(v[1].norm() < 1e-10, "{v:?}");
        assert_eq!(eigenvector(&[5.0], 1, c(5.0, 0.0)), Some(vec![c(1.0, 0.0)]));
        assert_eq!(eigenvector(&[], 0, c(0.0, 0.0)), None);
        assert_eq!(eigenvector(&[1.0, 2.0], 2, c(1.0, 0.0)), None);
        assert_eq!(eigenvector(&[1.0, 0.0, 0.0, 1.0], 2, c(f64::NAN, 0.0)), None);
        assert_eq!(eigenvector(&[1.0, 0.0, 0.0, 1.0], 2, c(1.0, f64::INFINITY)), None);
        assert_eq!(eigenvector(&[1.0, f64::NAN, 0.0, 1.0], 2, c(1.0, 0.0)), None);
        // Not an eigenvalue.
        assert_eq!(eigenvector(&[2.0, 1.0, 1.0, 2.0], 2, c(2.0, 0.0)), None);
        assert_eq!(eigenvector(&oscillator(3.0, 0.1), 2, c(-0.3, 2.0)), None);
        // Zero matrix: every vector is an eigenvector of 0.
        let v = eigenvector(&[0.0; 9], 3, c(0.0, 0.0)).unwrap();
        assert!(v.contains(&c(1.0, 0.0)));
        // Identity: a repeated eigenvalue still gives an eigenvector.
        let v = eigenvector(&[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], 3, c(1.0, 0.0)).unwrap();
        assert!(v.contains(&c(1.0, 0.0)));
        // Extreme scale.
        let a: Vec<f64> = oscillator(1.0, 0.1).iter().map(|x| x * 1e250).collect();
        let values = eigenvalues(&a, 2).unwrap();
        let v = eigenvector(&a, 2, values[0]).unwrap();
        // First row of A·v = λ·v: 1e250·v₁ = λ·v₀.
        assert!((v[1] - values[0] / 1e250 * v[0]).norm() < 1e-14, "{v:?}");
    }

    #[test]
    fn solve_complex_random_10() {
        let n = 10;
        let mut rng = Lcg(5);
        let m: Vec<Complex64> = (0..n * n).map(|_| c(rng.next(), rng.next())).collect();
        let b: Vec<Complex64> = (0..n).map(|_| c(rng.next(), rng.next())).collect();
        let x = solve_complex(&m, &b, n).unwrap();
        for i in 0..n {
            let mx: Complex64 = (0..n).map(|j| m[i * n + j] * x[j]).sum();
            assert!((mx - b[i]).norm() < 1e-12, "residual {}", (mx - b[i]).norm());
        }
        // A zero leading entry needs a row exchange; the solution is known exactly.
        let m = [c(0.0, 0.0), c(2.0, 1.0), c(1.0, -1.0), c(3.0, 0.0)];
        let x_true = [c(1.0, 2.0), c(-0.5, 0.25)];
        let b = [
            m[0] * x_true[0] + m[1] * x_true[1],
            m[2] * x_true[0] + m[3] * x_true[1],
        ];
        let x = solve_complex(&m, &b, 2).unwrap();
        assert!(
            (x[0] - x_true[0]).norm() < 1e-15 && (x[1] - x_true[1]).norm() < 1e-15,
            "{x:?}"
        );
    }

    #[test]
    fn solve_complex_badly_scaled_rows_and_columns() {
        // M = R·W·C with W well conditioned: equations and unknowns in wildly different units.
        let n = 4;
        let mut rng = Lcg(11);
        let w: Vec<Complex64> = (0..n * n)
            .map(|k| {
                c(rng.next(), rng.next())
                    + if k % (n + 1) == 0 {
                        c(4.0, 0.0)
                    } else {
                        c(0.0, 0.0)
                    }
            })
            .collect();
        let rows = [1e8, 1.0, 1e-6, 1e-150];
        let cols = [1.0, 1e-3, 1e120, 1e-150];
        let m: Vec<Complex64> = (0..n * n).map(|k| w[k] * rows[k / n] * cols[k % n]).collect();
        let y: Vec<Complex64> = (0..n).map(|_| c(rng.next(), rng.next())).collect();
        let x_true: Vec<Complex64> = (0..n).map(|j| y[j] / cols[j]).collect();
        let b: Vec<Complex64> = (0..n)
            .map(|i| (0..n).map(|j| w[i * n + j] * y[j]).sum::<Complex64>() * rows[i])
            .collect();
        let x = solve_complex(&m, &b, n).expect("well conditioned after equilibration");
        for j in 0..n {
            let error = (x[j] - x_true[j]).norm() / x_true[j].norm();
            assert!(error < 1e-13, "component {j}: relative error {error:e}");
        }
    }

    #[test]
    fn solve_complex_singular_and_edge_cases() {
        let one = c(1.0, 0.0);
        // Second row is (1 + i) times the first.
        let m = [c(1.0, 2.0), c(3.0, -1.0), c(-1.0, 3.0), c(4.0, 2.0)];
        assert_eq!(solve_complex(&m, &[one, one], 2), None);
        assert_eq!(solve_complex(&[c(0.0, 0.0); 9], &[one; 3], 3), None);
        let mut rank2 = vec![c(0.0, 0.0); 9];
        rank2[0] = one;
        rank2[4] = one;
        assert_eq!(solve_complex(&rank2, &[one; 3], 3), None);
        assert_eq!(solve_complex(&[], &[], 0), Some(vec![]));
        assert_eq!(
            solve_complex(&[c(0.0, 2.0)], &[c(4.0, 0.0)], 1),
            Some(vec![c(0.0, -2.0)])
        );
        assert_eq!(solve_complex(&[one; 4], &[one], 2), None);
        assert_eq!(solve_complex(&[one; 3], &[one; 2], 2), None);
        for bad in [f64::NAN, f64::INFINITY] {
            assert_eq!(solve_complex(&[c(1.0, bad)], &[one], 1), None);
            assert_eq!(solve_complex(&[one], &[c(bad, 0.0)], 1), None);
        }
        // Extreme but representable: scaled exactly.
        let x = solve_complex(&[c(1e300, 0.0)], &[c(1e-10, 1e-10)], 1).unwrap();
        assert!((x[0] - c(1e-310, 1e-310)).norm() < 1e-320);
        let x = solve_complex(&[c(0.0, 1e-300)], &[c(1e200, 0.0)], 1);
        assert_eq!(x, None, "solution overflows");
        let x = solve_complex(
            &[c(1e-200, 0.0), c(0.0, 0.0), c(0.0, 0.0), c(1e200, 0.0)],
            &[one, one],
            2,
        )
        .unwrap();
        assert!((x[0] - c(1e200, 0.0)).norm() < 1e186 && (x[1] - c(1e-200, 0.0)).norm() < 1e-214);
    }

    #[test]
    fn no_panics_on_awkward_finite_input() {
        let mut rng = Lcg(31337);
        for case in 0..400 {
            let n = case % 9;
            let exponent = 300.0 * rng.next();
            let a: Vec<f64> = (0..n * n)
                .map(|_| {
                    let x = rng.next();
                    match case % 5 {
                        0 => x * 10f64.powf(exponent),
                        1 => (x * 3.0).round(),
                        2 => x * 10f64.powf(300.0 * rng.next()),
                        3 if x.abs() < 0.7 => 0.0,
                        _ => x,
                    }
                })
                .collect();
            let values = eigenvalues(&a, n).unwrap_or_else(|| panic!("case {case}: no eigenvalues"));
            assert_eq!(values.len(), n);
            assert_sorted(&values);
            for &lambda in values.iter().take(2) {
                let v = eigenvector(&a, n, lambda).unwrap_or_else(|| panic!("case {case}: no eigenvector"));
                assert!(v
                    .iter()
                    .all(|z| z.re.is_finite() && z.im.is_finite() && z.norm() <= 1.0 + 1e-15));
            }
            let mut s = a.clone();
            for i in 0..n {
                for j in 0..i {
                    s[i * n + j] = s[j * n + i];
                }
            }
            let (values, vectors) = symmetric_eigen(&s, n).unwrap_or_else(|| panic!("case {case}: no eigen"));
            assert!(values.windows(2).all(|w| w[0] <= w[1]));
            let (_, orth) = symmetric_errors(&vec![0.0; n * n], n, &vec![0.0; n], &vectors);
            assert!(orth < 1e-12, "case {case}: orthogonality {orth:e}");
            let m: Vec<Complex64> = a.iter().map(|&x| c(x, rng.next())).collect();
            let b: Vec<Complex64> = (0..n).map(|_| c(rng.next(), 0.0)).collect();
            let _ = solve_complex(&m, &b, n);
        }
    }

    #[test]
    fn real_solve_needs_a_row_exchange() {
        // Moved from the static equilibrium's former Gaussian elimination.
        let a = vec![0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let b = vec![3.0, 3.0, 7.0];
        let x = solve(&a, &b, 3).unwrap();
        let expected = [2.0, 1.0, 1.0];
        for i in 0..3 {
            assert!((x[i] - expected[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn real_solve_badly_scaled_singular_and_edge_cases() {
        // Forces [N] and a moment [N·m] against displacements [m] and a rotation [rad].
        let a = [2.0e5, -1.0e5, 3.0e4, -1.0e5, 3.0e5, -2.0e4, 3.0e4, -2.0e4, 9.0e6];
        let x_true = [-0.12, 0.03, -0.004];
        let b: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| a[i * 3 + j] * x_true[j]).sum())
            .collect();
        let x = solve(&a, &b, 3).unwrap();
        for j in 0..3 {
            assert!((x[j] - x_true[j]).abs() < 1e-14 * x_true[j].abs(), "{x:?}");
        }
        assert_eq!(solve(&[1.0, 2.0, 2.0, 4.0], &[1.0, 1.0], 2), None, "singular");
        assert_eq!(solve(&[1.0, 0.0, 0.0, 0.0], &[1.0, 1.0], 2), None, "zero row");
        assert_eq!(solve(&[], &[], 0), Some(vec![]));
        assert_eq!(solve(&[4.0], &[2.0], 1), Some(vec![0.5]));
        assert_eq!(solve(&[1.0; 4], &[1.0], 2), None);
        assert_eq!(solve(&[1.0; 3], &[1.0; 2], 2), None);
        assert_eq!(solve(&[1.0], &[1.0], usize::MAX), None);
        for bad in [f64::NAN, f64::INFINITY] {
            assert_eq!(solve(&[bad], &[1.0], 1), None);
            assert_eq!(solve(&[1.0], &[bad], 1), None);
        }
        assert_eq!(solve(&[1e-300], &[1e300], 1), None, "solution overflows");
        let x = solve(&[1e-200, 0.0, 0.0, 1e200], &[1.0, 1.0], 2).unwrap();
        assert!((x[0] / 1e200 - 1.0).abs() < 1e-15 && (x[1] / 1e-200 - 1.0).abs() < 1e-15);
    }

    #[test]
    fn spd_solve_and_refusals() {
        // A Gram matrix BᵀB of a well-conditioned B; only its lower triangle is read.
        let n = 6;
        let mut rng = Lcg(77);
        let b: Vec<f64> = (0..n * n)
            .map(|k| rng.next() + if k % (n + 1) == 0 { 3.0 } else { 0.0 })
            .collect();
        let mut a = matmul(&transpose(&b, n), &b, n);
        let x_true: Vec<f64> = (0..n).map(|_| rng.next()).collect();
        let rhs: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| a[i * n + j] * x_true[j]).sum())
            .collect();
        for i in 0..n {
            for j in i + 1..n {
                a[i * n + j] = 1e9;
            }
        }
        let x = solve_spd(&a, &rhs, n).unwrap();
        for j in 0..n {
            assert!((x[j] - x_true[j]).abs() < 1e-12, "{x:?} vs {x_true:?}");
        }
        assert_eq!(
            solve_spd(&[1.0, 2.0, 2.0, 1.0], &[1.0, 1.0], 2),
            None,
            "indefinite"
        );
        assert_eq!(solve_spd(&[0.0], &[1.0], 1), None, "semidefinite");
        assert_eq!(solve_spd(&[], &[], 0), Some(vec![]));
        assert_eq!(solve_spd(&[4.0], &[2.0], 1), Some(vec![0.5]));
        assert_eq!(solve_spd(&[1.0; 3], &[1.0; 2], 2), None);
        assert_eq!(solve_spd(&[f64::NAN], &[1.0], 1), None);
        assert_eq!(solve_spd(&[1.0], &[f64::INFINITY], 1), None);
    }
}
