//! The Dormand–Prince 5(4) coefficients and Shampine's dense-output weights, as
//! in Hairer's `cdopri` and `contd5`.
//!
//! Each row of the stage matrix is an array, so that a formula can destructure
//! exactly the coefficients it uses; the zero entries (a72, e2, d2) are left out
//! rather than multiplied, which keeps the arithmetic that of `dopri5.f`.

/// The Butcher tableau of the Dormand–Prince 5(4) pair.
#[derive(Debug, Clone, Copy)]
pub(super) struct DormandPrince {
    /// Nodes c2…c5 [-]; c1 = 0 and c6 = c7 = 1.
    pub c: [f64; 4],
    /// Row 2 of the stage matrix: a21.
    pub a2: [f64; 1],
    /// Row 3: a31, a32.
    pub a3: [f64; 2],
    /// Row 4: a41…a43.
    pub a4: [f64; 3],
    /// Row 5: a51…a54.
    pub a5: [f64; 4],
    /// Row 6: a61…a65.
    pub a6: [f64; 5],
    /// Row 7, the fifth-order weights b1, b3…b6 (b2 = b7 = 0): the last stage is
    /// evaluated at the solution, which makes it the next step's first (FSAL).
    pub a7: [f64; 5],
    /// Error weights e1, e3…e7 (e2 = 0): fifth- minus fourth-order weights.
    pub e: [f64; 6],
}

/// The coefficients of `dopri5.f`.
pub(super) const DOPRI5: DormandPrince = DormandPrince {
    c: [0.2, 0.3, 0.8, 8.0 / 9.0],
    a2: [0.2],
    a3: [3.0 / 40.0, 9.0 / 40.0],
    a4: [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
    a5: [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
    ],
    a6: [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    ],
    a7: [
        35.0 / 384.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
    e: [
        71.0 / 57600.0,
        -71.0 / 16695.0,
        71.0 / 1920.0,
        -17253.0 / 339200.0,
        22.0 / 525.0,
        -1.0 / 40.0,
    ],
};

/// Shampine's (1986) fifth-order-continuous dense output: the weights d1, d3…d7
/// (d2 = 0) of the slopes in the fourth coefficient of `contd5`.
pub(super) const SHAMPINE: [f64; 6] = [
    -12715105075.0 / 11282082432.0,
    87487479700.0 / 32700410799.0,
    -10690763975.0 / 1880347072.0,
    701980252875.0 / 199316789632.0,
    -1453857185.0 / 822651844.0,
    69997945.0 / 29380423.0,
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_coefficients_are_consistent() {
        let t = DOPRI5;
        let sum = |r: &[f64]| r.iter().sum::<f64>();
        // Each row of the stage matrix sums to its node (c6 = c7 = 1).
        let rows: [(&[f64], f64); 6] = [
            (&t.a2, t.c[0]),
            (&t.a3, t.c[1]),
            (&t.a4, t.c[2]),
            (&t.a5, t.c[3]),
            (&t.a6, 1.0),
            (&t.a7, 1.0),
        ];
        for (k, (row, c)) in rows.iter().enumerate() {
            assert!((sum(row) - c).abs() < 1e-14, "row {}: {} vs {c}", k + 2, sum(row));
        }
        // The fifth-order weights integrate t^q exactly for q < 5 (at nodes 0, c3…c6).
        let nodes = [0.0, t.c[1], t.c[2], t.c[3], 1.0];
        for q in 1..5 {
            let quad: f64 = t.a7.iter().zip(nodes).map(|(b, c)| b * c.powi(q)).sum();
            assert!((quad - 1.0 / (q + 1) as f64).abs() < 1e-14, "q {q}: {quad}");
        }
        // The error weights are a difference of two consistent sets of weights, and
        // the dense output is exact on a constant slope: both sum to zero.
        assert!(sum(&t.e).abs() < 1e-16, "{}", sum(&t.e));
        assert!(sum(&SHAMPINE).abs() < 1e-14, "{}", sum(&SHAMPINE));
    }
}
