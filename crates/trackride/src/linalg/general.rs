//! Eigenvalues of general real matrices (balancing, Hessenberg reduction, Francis QR) and
//! their eigenvectors by inverse iteration.

use super::solve::{ComplexLu, SmallPivot};
use super::{cabs1, cdiv, check_real, max_abs, pow2_scale, sign, Complex64, EPS};

use std::cmp::Ordering;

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

/// Total order of [`eigenvalues`]: |λ|, then Re λ, then −Im λ. Conjugates have bit-identical
/// moduli and real parts, so they stay adjacent whatever the rounding.
pub(super) fn eigenvalue_order(a: &Complex64, b: &Complex64) -> Ordering {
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
