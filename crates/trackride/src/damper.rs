//! Hydraulic shock-absorber characteristics D(v): piston velocity v [m/s] to force
//! [N], both rebound (extension) positive. All are passive: F·v ≥ 0 and D(0) = 0.

use crate::error::{Error, Result};
use crate::vehicle::{non_negative, DamperModel, ShockAbsorberSpec};

/// A static (velocity-only) damper characteristic.
#[derive(Debug, Clone, PartialEq)]
pub enum Damper {
    /// F = c·v.
    Linear {
        /// Coefficient [N·s/m].
        coefficient: f64,
    },
    /// F = c_r·v in rebound (v > 0), c_c·v in compression (v < 0).
    Bilinear {
        /// Compression coefficient [N·s/m].
        compression: f64,
        /// Rebound coefficient [N·s/m].
        rebound: f64,
    },
    /// Piecewise-linear table, extrapolated with the end segments' slopes.
    Table {
        /// Piston velocities [m/s], strictly increasing.
        velocity: Vec<f64>,
        /// Forces [N] at those velocities.
        force: Vec<f64>,
    },
}

impl Damper {
    /// Builds the characteristic from the vehicle file's `[shock_absorber]` section.
    pub fn try_from_spec(s: &ShockAbsorberSpec) -> Result<Damper> {
        let need = |key: &str, v: Option<f64>| {
            v.ok_or_else(|| Error::MissingKey {
                key: format!("shock_absorber.{key}"),
                allowed: format!("required by model = \"{}\" (N·s/m)", model_name(s.model)),
            })
        };
        match s.model {
            DamperModel::Linear => {
                let c = need("coefficient", s.coefficient)?;
                non_negative("shock_absorber.coefficient", c, "N·s/m")?;
                Ok(Damper::Linear { coefficient: c })
            }
            DamperModel::Bilinear => {
                let c = need("compression", s.compression)?;
                let r = need("rebound", s.rebound)?;
                non_negative("shock_absorber.compression", c, "N·s/m")?;
                non_negative("shock_absorber.rebound", r, "N·s/m")?;
                Ok(Damper::Bilinear {
                    compression: c,
                    rebound: r,
                })
            }
            DamperModel::Table => {
                let missing = |key: &str| Error::MissingKey {
                    key: format!("shock_absorber.{key}"),
                    allowed: "required by model = \"table\" (arrays of equal length)".into(),
                };
                let v = s.velocity.clone().ok_or_else(|| missing("velocity"))?;
                let f = s.force.clone().ok_or_else(|| missing("force"))?;
                Damper::try_table(v, f)
            }
        }
    }

    /// Builds and checks a table characteristic.
    pub fn try_table(velocity: Vec<f64>, force: Vec<f64>) -> Result<Damper> {
        if velocity.len() < 2 {
            return Err(Error::invalid(
                "shock_absorber.velocity",
                format!("{velocity:?}"),
                "at least 2 points",
            ));
        }
        if force.len() != velocity.len() {
            return Err(Error::invalid(
                "shock_absorber.force",
                format!("{} values", force.len()),
                format!("as many values as shock_absorber.velocity ({})", velocity.len()),
            ));
        }
        for (i, w) in velocity.windows(2).enumerate() {
            if w[1] <= w[0] || w[1].is_nan() {
                return Err(Error::invalid(
                    format!("shock_absorber.velocity[{}]", i + 2),
                    w[1],
                    format!("strictly greater than the previous velocity ({})", w[0]),
                ));
            }
        }
        for (i, w) in force.windows(2).enumerate() {
            if w[1] < w[0] {
                return Err(Error::invalid(
                    format!("shock_absorber.force[{}]", i + 2),
                    w[1],
                    format!(
                        "not less than the previous force ({}): a passive damper's force grows with velocity",
                        w[0]
                    ),
                ));
            }
        }
        let first = velocity[0];
        let last = velocity[velocity.len() - 1];
        if first > 0.0 || last < 0.0 {
            return Err(Error::invalid(
                "shock_absorber.velocity",
                format!("[{first}, …, {last}]"),
                "a range that contains 0 (compression negative, rebound positive)",
            ));
        }
        let d = Damper::Table { velocity, force };
        let f0 = d.force(0.0);
        let scale = d.force(last).abs().max(d.force(first).abs()).max(1.0);
        if f0.abs() > 1e-6 * scale {
            return Err(Error::invalid(
                "shock_absorber.force",
                format!("{f0} N at zero velocity"),
                "0 N at zero velocity (remove the gas force first)",
            ));
        }
        Ok(d)
    }

    /// Damper force [N] at piston velocity v [m/s], both rebound positive.
    #[inline]
    pub fn force(&self, v: f64) -> f64 {
        match self {
            Damper::Linear { coefficient } => coefficient * v,
            Damper::Bilinear { compression, rebound } => {
                if v >= 0.0 {
                    rebound * v
                } else {
                    compression * v
                }
            }
            Damper::Table { velocity, force } => {
                let n = velocity.len();
                // Index of the first knot above v, clamped to an end segment so that
                // extrapolation uses the end slopes. Measured tables are short (≈10 knots),
                // where a branch-free count beats a binary search's mispredicted branches.
                let above = if n <= 32 {
                    velocity.iter().map(|&x| usize::from(x <= v)).sum()
                } else {
                    velocity.partition_point(|&x| x <= v)
                };
                let i = above.clamp(1, n - 1);
                let (v0, v1) = (velocity[i - 1], velocity[i]);
                let (f0, f1) = (force[i - 1], force[i]);
                f0 + (f1 - f0) * (v - v0) / (v1 - v0)
            }
        }
    }

    /// Slope dF/dv at zero velocity [N·s/m], used to linearise the model (rebound side).
    pub fn zero_velocity_coefficient(&self) -> f64 {
        match self {
            Damper::Linear { coefficient } => *coefficient,
            Damper::Bilinear { compression, rebound } => 0.5 * (compression + rebound),
            Damper::Table { .. } => {
                let h = 1e-6;
                (self.force(h) - self.force(-h)) / (2.0 * h)
            }
        }
    }
}

fn model_name(m: DamperModel) -> &'static str {
    match m {
        DamperModel::Linear => "linear",
        DamperModel::Bilinear => "bilinear",
        DamperModel::Table => "table",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::Vehicle;

    #[test]
    fn table_interpolates_and_extrapolates_linearly() {
        let d = Damper::try_from_spec(&Vehicle::bmp1().shock_absorber).unwrap();
        assert_eq!(d.force(0.0), 0.0);
        assert!((d.force(0.1) - 1500.0).abs() < 1e-9);
        assert!((d.force(0.15) - 2050.0).abs() < 1e-9);
        assert!((d.force(-1.6) + 10000.0).abs() < 1e-9);
        // End slopes: rebound (7000-5800)/0.6 = 2000 N·s/m, compression (−8000+10000)/0.6.
        assert!((d.force(2.2) - 8200.0).abs() < 1e-9);
        assert!((d.force(-2.2) + 12000.0).abs() < 1e-9);
    }

    #[test]
    fn every_model_is_dissipative() {
        let models = [
            Damper::Linear { coefficient: 5000.0 },
            Damper::Bilinear {
                compression: 9000.0,
                rebound: 4000.0,
            },
            Damper::try_from_spec(&Vehicle::bmp1().shock_absorber).unwrap(),
        ];
        for d in &models {
            for i in -300..=300 {
                let v = i as f64 * 0.01;
                assert!(d.force(v) * v >= 0.0, "{d:?} at {v}");
            }
        }
    }

    #[test]
    fn bad_tables_are_refused() {
        assert!(Damper::try_table(vec![0.0], vec![0.0]).is_err());
        assert!(Damper::try_table(vec![-1.0, 1.0], vec![-1.0, 0.0, 1.0]).is_err());
        assert!(Damper::try_table(vec![-1.0, 1.0, 0.5], vec![-1.0, 1.0, 2.0]).is_err());
        assert!(Damper::try_table(vec![-1.0, 1.0], vec![1.0, -1.0]).is_err());
        assert!(Damper::try_table(vec![-1.0, 1.0], vec![-100.0, 300.0]).is_err());
        assert!(Damper::try_table(vec![0.5, 1.0], vec![100.0, 300.0]).is_err());
        assert!(Damper::try_table(vec![-1.0, 0.0, 1.0], vec![-100.0, 0.0, 300.0]).is_ok());
    }
}
