use super::general::eigenvalue_order;
use super::*;
use std::cmp::Ordering;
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
        let scale = lambda.norm_sqr() * masses.iter().fold(0.0, |m: f64, &x| m.max(x)) + inf_norm(&k, dof);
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

/// Least squares min ‖a·x − b‖² + λ‖x‖² for a row-major `rows`×`cols` matrix `a`, λ =
/// `ridge` times the largest squared column norm: see `LeastSquares::solve`. Also
/// `None` if the lengths do not match.
fn least_squares(a: &[f64], b: &[f64], rows: usize, cols: usize, ridge: f64) -> Option<Vec<f64>> {
    if rows.checked_mul(cols) != Some(a.len()) || b.len() != rows {
        return None;
    }
    let mut lsq = LeastSquares::new(cols);
    for (r, &rhs) in b.iter().enumerate() {
        lsq.add(&a[r * cols..(r + 1) * cols], rhs, 1.0);
    }
    lsq.solve(ridge).map(|(x, _)| x)
}

/// AᵀA and Aᵀb of a row-major rows×cols `a`: the normal equations Cholesky solves.
fn normal_equations(a: &[f64], b: &[f64], rows: usize, cols: usize) -> (Vec<f64>, Vec<f64>) {
    let mut ata = vec![0.0; cols * cols];
    let mut atb = vec![0.0; cols];
    for r in 0..rows {
        for i in 0..cols {
            atb[i] += a[r * cols + i] * b[r];
            for j in 0..cols {
                ata[i * cols + j] += a[r * cols + i] * a[r * cols + j];
            }
        }
    }
    (ata, atb)
}

fn max_error(x: &[f64], exact: &[f64]) -> f64 {
    x.iter().zip(exact).fold(0.0, |m, (a, b)| m.max((a - b).abs()))
}

#[test]
fn least_squares_exactly_determined() {
    // x = (1, −2, 3) of a system with one exact solution: QR solves it like elimination.
    let a = [2.0, 1.0, -1.0, -3.0, -1.0, 2.0, -2.0, 1.0, 2.0];
    let exact = [1.0, -2.0, 3.0];
    let b: Vec<f64> = (0..3)
        .map(|i| (0..3).map(|j| a[3 * i + j] * exact[j]).sum())
        .collect();
    let x = least_squares(&a, &b, 3, 3, 0.0).unwrap();
    assert!(max_error(&x, &exact) < 1e-14, "{x:?}");
}

#[test]
fn least_squares_line_fit_closed_form() {
    // y = 2 + 3t at t = 0..=99 plus ±1 in the pattern (+, −, −, +) per four points, whose
    // sum and first moment vanish over each four: orthogonal to the basis (1, t), so the
    // fit is exactly (2, 3) with residual 100. More rows than a block, so the blocked
    // reduction is exercised too.
    let rows = 100;
    let mut a = Vec::new();
    let mut b = Vec::new();
    for k in 0..rows {
        let t = k as f64;
        let e = [1.0, -1.0, -1.0, 1.0][k % 4];
        a.extend([1.0, t]);
        b.push(2.0 + 3.0 * t + e);
    }
    let x = least_squares(&a, &b, rows, 2, 0.0).unwrap();
    assert!(max_error(&x, &[2.0, 3.0]) < 1e-13, "{x:?}");
    let mut lsq = LeastSquares::new(2);
    for k in 0..rows {
        lsq.add(&a[2 * k..2 * k + 2], b[k], 1.0);
    }
    let (_, rss) = lsq.solve(0.0).unwrap();
    assert!((rss - rows as f64).abs() < 1e-10, "{rss}");
    // A weight is a repeated row: weight 4 on the first twelve groups of four is each of
    // their points four times, and their residuals stay orthogonal to the basis.
    let mut weighted = LeastSquares::new(2);
    for k in 0..rows {
        weighted.add(&a[2 * k..2 * k + 2], b[k], if k < 48 { 4.0 } else { 1.0 });
    }
    let (x, _) = weighted.solve(0.0).unwrap();
    assert!(max_error(&x, &[2.0, 3.0]) < 1e-13, "{x:?}");
}

#[test]
fn least_squares_ridge_closed_form() {
    // A = 2·I: ‖Ax − b‖² + λ‖x‖² is least at x = 2b/(4 + λ); λ = ridge · 4 (the largest
    // squared column norm), and the minimum is Σ b²·λ/(4 + λ).
    let a = [2.0, 0.0, 0.0, 2.0];
    let b = [1.0, -3.0];
    let ridge = 0.25;
    let lambda = ridge * 4.0;
    let mut lsq = LeastSquares::new(2);
    lsq.add(&a[..2], b[0], 1.0);
    lsq.add(&a[2..], b[1], 1.0);
    assert_eq!(lsq.column_sq(), &[4.0, 4.0]);
    let (x, min) = lsq.solve(ridge).unwrap();
    assert!(max_error(&x, &[2.0 / 5.0, -6.0 / 5.0]) < 1e-15, "{x:?}");
    assert!((min - 10.0 * lambda / (4.0 + lambda)).abs() < 1e-14, "{min}");
}

#[test]
fn least_squares_nearly_singular_beats_normal_equations() {
    // Läuchli's matrix [[1, 1], [ε, 0], [0, ε]], ε = 1e-7, b = A·(1, 1): x = (1, 1)
    // exactly. cond(A) ≈ √2/ε ≈ 1.4e7, but AᵀA = [[1+ε², 1], [1, 1+ε²]] has cond ≈ 2e14
    // and 1 + ε² keeps only two of its digits of ε²: Cholesky on the normal equations
    // loses about 14 digits, QR (backward stable, zero residual) about 7 at most.
    let eps = 1e-7;
    let a = [1.0, 1.0, eps, 0.0, 0.0, eps];
    let b = [2.0, eps, eps];
    let exact = [1.0, 1.0];
    let (ata, atb) = normal_equations(&a, &b, 3, 2);
    let cholesky = solve_spd(&ata, &atb, 2).unwrap();
    let qr = least_squares(&a, &b, 3, 2, 0.0).unwrap();
    let (e_chol, e_qr) = (max_error(&cholesky, &exact), max_error(&qr, &exact));
    eprintln!("Läuchli ε = 1e-7: Cholesky error {e_chol:.3e}, QR error {e_qr:.3e}");
    assert!(e_chol > 1e-4, "{e_chol}");
    assert!(e_qr < 1e-12, "{e_qr}");

    // A degree-7 polynomial through 50 points on [0, 1], coefficients all 1 and exact
    // data: AᵀA is close to 50 times the Hilbert matrix of order 8 (cond ≈ 1.5e10), A's
    // condition its square root.
    let (rows, cols) = (50, 8);
    let mut a = Vec::new();
    let mut b = Vec::new();
    for k in 0..rows {
        let t = k as f64 / (rows - 1) as f64;
        let powers: Vec<f64> = (0..cols).map(|p| t.powi(p as i32)).collect();
        b.push(powers.iter().sum());
        a.extend(powers);
    }
    let exact = vec![1.0; cols];
    let (ata, atb) = normal_equations(&a, &b, rows, cols);
    let cholesky = solve_spd(&ata, &atb, cols).unwrap();
    let qr = least_squares(&a, &b, rows, cols, 0.0).unwrap();
    let (e_chol, e_qr) = (max_error(&cholesky, &exact), max_error(&qr, &exact));
    eprintln!("degree-7 polynomial, 50 points: Cholesky error {e_chol:.3e}, QR error {e_qr:.3e}");
    assert!(e_qr < 1e-8 && e_chol > 100.0 * e_qr, "{e_qr} vs {e_chol}");
}

#[test]
fn least_squares_refusals() {
    assert_eq!(least_squares(&[1.0, 2.0], &[1.0], 1, 1, 0.0), None, "lengths");
    assert_eq!(
        least_squares(&[1.0, 2.0], &[1.0, 2.0], 2, 1, -1.0),
        None,
        "negative ridge"
    );
    assert_eq!(least_squares(&[f64::NAN], &[1.0], 1, 1, 0.0), None);
    assert_eq!(least_squares(&[1.0], &[f64::INFINITY], 1, 1, 0.0), None);
    assert_eq!(
        least_squares(&[0.0, 0.0], &[1.0, 1.0], 2, 1, 1e-12),
        None,
        "no data"
    );
    // Rank-deficient: a zero column; only the ridge makes it solvable.
    let a = [1.0, 0.0, 2.0, 0.0];
    assert_eq!(least_squares(&a, &[1.0, 2.0], 2, 2, 0.0), None);
    let x = least_squares(&a, &[1.0, 2.0], 2, 2, 1e-12).unwrap();
    assert!((x[0] - 1.0).abs() < 1e-11 && x[1] == 0.0, "{x:?}");
    let mut lsq = LeastSquares::new(1);
    lsq.add(&[1.0], 1.0, -1.0);
    assert!(lsq.solve(0.0).is_none(), "negative weight");
    assert_eq!(least_squares(&[], &[], 0, 0, 0.0), Some(vec![]));
}
