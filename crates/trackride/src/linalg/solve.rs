//! Linear systems: complex and real Gaussian elimination with partial pivoting, and
//! Cholesky factorisation.

use super::{cabs1, cdiv, check_real, mul_pow2, pow2_exponent, Complex64, EPS};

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

/// What [`ComplexLu::factor`] does with a small pivot.
#[derive(Clone, Copy)]
pub(super) enum SmallPivot {
    /// A pivot of size (|re| + |im|) at or below this means singular.
    Reject(f64),
    /// A zero pivot is replaced by this value: a shifted matrix that is singular to working
    /// precision is what inverse iteration wants, as in EISPACK `invit`.
    Replace(f64),
}

/// LU factors of a complex matrix with partial pivoting: L (unit diagonal, not stored) below
/// the diagonal, U on and above it, and the row swapped with each row in turn.
pub(super) struct ComplexLu {
    n: usize,
    lu: Vec<Complex64>,
    swaps: Vec<usize>,
}

impl ComplexLu {
    /// Factors `lu` in place, treating pivots at or below the policy's threshold as it says.
    pub(super) fn factor(mut lu: Vec<Complex64>, n: usize, small: SmallPivot) -> Option<Self> {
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
    pub(super) fn solve_in_place(&self, x: &mut [Complex64], rescale: bool) -> bool {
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
