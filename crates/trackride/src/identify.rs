//! Damper identification from sinusoidal rig records, as the seed did for the BMP-1
//! absorber (servo-hydraulic rig, 1–5 Hz, 10–50 mm, gas force removed, peak force
//! against peak velocity, average coefficient = slope of the trend line at 3 Hz), made
//! robust to noise and extended with a frequency-dependent model.
//!
//! Sign convention as everywhere in the crate: displacement, velocity and force are
//! rebound (extension) positive, compression negative. Units are SI (s, m, m/s, N).
//!
//! # Per record ([`analyse`])
//!
//! 1. **Validation.** At least 64 samples, strictly increasing finite times, finite
//!    displacement and force of the same length, a displacement range above 1 µm, then
//!    (after detection) at least one whole cycle and at least 16 samples per cycle.
//!    Each refusal is an [`Error::InvalidValue`] keyed `record.<name>.<column>`.
//! 2. **Frequency.** A first guess from the zero crossings (with hysteresis, so that
//!    noise near zero counts once) of the mean-removed displacement, refined by the
//!    frequency whose least-squares fit `a·sin ωt + b·cos ωt + c` leaves the smallest
//!    residual (a scan of the main lobe, then golden section). Records with fewer than
//!    three crossings are scanned over 0.25 to 4 cycles per record length instead.
//! 3. **Whole cycles only.** The analysis uses the longest run of whole cycles from the
//!    first sample: averages over whole cycles carry no partial-cycle bias, and the
//!    harmonics below are orthogonal there.
//! 4. **Velocity.** The displacement is fitted by least squares with a constant, the
//!    fundamental and harmonics up to the 5th at the detected frequency, and that
//!    series is differentiated analytically. Rig strokes are periodic, so this loses
//!    nothing, whereas a finite difference amplifies displacement noise by about
//!    ω_sample/ω (hundreds of times at typical sampling rates). The amplitude and
//!    phase are the fundamental's; the offset is the constant (mean displacement).
//! 5. **Gas force** ([`GasForceOption::Auto`]). At the turning points the piston
//!    velocity is zero, and so is a static hydraulic force, so the load cell reads the
//!    gas force alone. The estimate is the mean force at every zero crossing of the
//!    fitted velocity (force interpolated linearly between samples). Top and bottom
//!    turning points come in pairs, so a stroke-dependent gas rate (`rate·x`) averages
//!    out of the estimate; what remains of it in the hydraulic force is proportional to
//!    displacement, in quadrature with velocity, and averages out of the velocity fits.
//!    **Bias:** a frequency-dependent damper's force lags the velocity, so at the
//!    turning points it is not zero (positive at the top, negative at the bottom, not
//!    cancelling when the sides differ). For such dampers give the gas force measured
//!    statically with [`GasForceOption::Known`]; [`RecordResidual::series_offset`]
//!    shows the size of the bias after a fit.
//! 6. **Peaks.** Peak velocities are the extremes of the fitted velocity series. Peak
//!    forces are not the raw sample extremes, which noise biases upwards by two to
//!    three standard deviations: the cycles are folded onto one period, and a
//!    quadratic is fitted by least squares to all points within ±3 % of a period of the
//!    extreme; its vertex is the peak.
//!
//! # Across records ([`fit`])
//!
//! * **Table.** All records' (velocity, hydraulic force) points are pooled, each record
//!   weighted equally whatever its length or sampling rate. Pooling all frequencies is
//!   the seed's *average* characteristic: for a static damper every record lies on the
//!   same curve, and for a frequency-dependent one the pooled fit averages the loops
//!   (the frequency dependence is the series model's job, below). Knots are 0 and
//!   17 fractions (0.02 to 1, denser at low speed where valves open) of the largest
//!   measured velocity on each side, rounded to 3 significant digits; a knot interval
//!   holding fewer than 8 points is merged with its neighbour. The force at the knots
//!   is the least-squares piecewise-linear fit through (0, 0); a pool-adjacent-violators
//!   pass then makes it non-decreasing, and a minimum slope of 10⁻³ of the mean slope
//!   makes it strictly increasing, so that it can serve as a valve (whose inverse must
//!   exist).
//! * **Bilinear.** Least-squares slope through the origin per side, `c = Σ F·v / Σ v²`.
//! * **Average coefficient.** The records at the tested frequency nearest the requested
//!   one (within 2 % of it); the slope through the origin of their |peak force| against
//!   |peak velocity|, both sides together.
//! * **Series model.** A [`SeriesDamper`]: valve characteristic in series with a
//!   stiffness per side, fitted to all frequencies at once.
//!   - *Valve for given stiffnesses.* The element's equation dF/dt = k(F)·(v − D⁻¹(F))
//!     integrated over short intervals (about 1 % of a period) reads
//!     ∫ D⁻¹(F) dt = ∫ v dt − Δ(F/k(F)), which is linear in the inverse characteristic
//!     g = D⁻¹. So g is fitted by least squares as a piecewise-linear function of force
//!     (knots at 18 nearly uniform fractions of the largest force per side), made
//!     increasing as above but no more than 20 times steeper than its mean slope, and
//!     the valve is its inverse. No derivative of the noisy force is needed, and the fast
//!     change of the force right after it changes sign (on the relaxation time c/k, a
//!     few milliseconds, where k jumps) is followed sample by sample.
//!   - *Score.* [`bench::run_test`] at each record's frequency and amplitude (no gas
//!     force, one cycle after its settling cycles, 256 samples) against the measured
//!     hydraulic force aligned by the stroke's phase, each record weighted equally. A gas
//!     rate shared by all records (times the stroke: the gas spring is in parallel and
//!     its rate is not removed by a constant gas force, yet it would otherwise be taken
//!     for compliance) and a constant per record are profiled out by linear least
//!     squares; they are reported as `DamperFit::gas_rate` and
//!     `RecordResidual::series_offset`.
//!   - *Search.* In p = (log10 k_rebound, log10 k_compression): a coarse scan in half
//!     decades with equal stiffnesses (each side keeps its own best), then
//!     Levenberg–Marquardt on the residuals (forward differences of 0.01 decade; the two
//!     sides are strongly coupled through the shared valve and the zero crossings, so
//!     the two 1-D searches are not run separately). The range is
//!     [0.2, 100]·ω_max·c_max (within 10⁴…10⁹ N/m): softer, even the highest frequency's
//!     steepest valve segment acts as a spring; stiffer, the element lags the valve by
//!     less than 1/(2π·100) of a period, which the rig cannot resolve and which costs the
//!     explicit integrator steps in proportion to k. Static data end at the upper bound
//!     after the scan alone. The valve is then refitted to the forces less the gas
//!     corrections and the search repeated, until the corrections settle (at most 4
//!     phases). About 20–40 evaluations of all records: 1–2.5 s for 25 records in
//!     release.
//!   - *Limits.* The per-record constants cannot tell a wrong gas force from valve
//!     asymmetry well. With a good gas force they stay within a few newtons; large ones
//!     that grow with frequency mean the turning-point estimate is biased (a
//!     frequency-dependent damper with [`GasForceOption::Auto`]): give the gas force
//!     measured statically with [`GasForceOption::Known`] instead.
//!
//! [`bench::run_test`]: crate::bench::run_test

use serde::Serialize;

use crate::bench::{run_test, GasForce, RigPeaks, RigTest};
use crate::damper::{Damper, SeriesDamper, ShockAbsorber};
use crate::error::{Error, Result};
use crate::linalg;

use std::f64::consts::{PI, TAU};

/// Fewest samples a record may have.
const MIN_SAMPLES: usize = 64;
/// Fewest samples per stroke cycle: the 5th harmonic needs more than 10, and the
/// peak fits need several points within ±3 % of a period.
const MIN_SAMPLES_PER_CYCLE: f64 = 16.0;
/// Smallest displacement range \[m\] that counts as a stroke.
const MIN_RANGE: f64 = 1e-6;
/// Harmonics of the displacement fit that gives the velocity.
const VELOCITY_HARMONICS: usize = 5;
/// Half-width of the window of the peak-force fits [cycles].
const PEAK_HALF_WIDTH: f64 = 0.03;
/// Length of the intervals of the series valve's integral equation [cycles].
const VALVE_INTERVAL: f64 = 0.01;
/// Knots of the table fit as fractions of the largest velocity on each side.
const KNOT_FRACTIONS: [f64; 17] = [
    0.02, 0.04, 0.06, 0.08, 0.1, 0.13, 0.16, 0.2, 0.25, 0.3, 0.37, 0.45, 0.55, 0.65, 0.77, 0.9, 1.0,
];
/// Knots of the series valve's inverse as fractions of the largest force on each side:
/// nearly uniform, since a valve's kinks are spread over its force range.
const FORCE_KNOT_FRACTIONS: [f64; 18] = [
    0.04, 0.08, 0.12, 0.17, 0.22, 0.28, 0.34, 0.4, 0.46, 0.52, 0.58, 0.64, 0.7, 0.76, 0.82, 0.88, 0.94, 1.0,
];
/// Fewest points a knot interval of the table fit must hold.
const MIN_POINTS_PER_INTERVAL: usize = 8;
/// Samples per cycle of the simulated rig records of the series fit.
const SIM_SAMPLES: usize = 256;
/// Search range of the series stiffnesses as multiples of ω_max·c_max [-]: below, even
/// the softest valve segment at the top frequency acts as a spring; above, the element
/// lags the valve by less than 1/(2π·100) of a period.
const STIFFNESS_LOW: f64 = 0.2;
const STIFFNESS_HIGH: f64 = 100.0;
/// Absolute limits of that range [N/m].
const STIFFNESS_MIN: f64 = 1e4;
const STIFFNESS_MAX: f64 = 1e9;

/// One measured rig record: sample times t \[s\], piston displacement \[m\] and load-cell
/// force \[N\], rebound (extension) positive, gas force included as the rig measured it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeasuredRecord {
    /// Name used in messages and results, e.g. the file stem `rig_3hz_30mm`.
    pub name: String,
    /// Sample times \[s\], strictly increasing (any origin).
    pub t: Vec<f64>,
    /// Piston displacement \[m\], extension positive (any mid-stroke offset).
    pub displacement: Vec<f64>,
    /// Force \[N\], rebound (tension) positive; a gas spring pushing out reads negative.
    pub force: Vec<f64>,
}

/// How the gas force is handled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum GasForceOption {
    /// Estimate it as the mean force at the stroke's turning points (velocity zero).
    /// Unbiased for static dampers, biased for frequency-dependent ones (see module doc).
    Auto,
    /// Remove this gas force \[N\], rebound positive (measured statically, for example).
    Known(f64),
}

/// Analysis of one record over its whole cycles.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordAnalysis {
    /// The record's name.
    pub name: String,
    /// Detected stroke frequency \[Hz\].
    pub frequency: f64,
    /// Detected stroke amplitude \[m\] (of the fundamental).
    pub amplitude: f64,
    /// Mean displacement \[m\], extension positive.
    pub offset: f64,
    /// Phase \[rad\] of the fundamental: displacement ≈ offset + amplitude·sin(2πf·t + phase),
    /// t on the record's own time axis.
    pub phase: f64,
    /// Gas force removed \[N\], rebound positive (estimated or given).
    pub gas_force: f64,
    /// Sample times used (the whole cycles) \[s\].
    pub t: Vec<f64>,
    /// Measured displacement at those times \[m\].
    pub displacement: Vec<f64>,
    /// Piston velocity [m/s], rebound positive: derivative of the harmonic fit.
    pub velocity: Vec<f64>,
    /// Hydraulic force \[N\], rebound positive: measured force − gas force.
    pub hydraulic_force: Vec<f64>,
    /// Peak velocities and forces per side from the analysed signals (compression negative).
    pub peaks: RigPeaks,
    /// Number of whole cycles used.
    pub cycles: f64,
}

/// How well the fitted models reproduce one record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordResidual {
    /// The record's name.
    pub name: String,
    /// Detected stroke frequency \[Hz\].
    pub frequency: f64,
    /// Detected stroke amplitude \[m\].
    pub amplitude: f64,
    /// RMS of the measured hydraulic force \[N\] (the scale of the relative errors).
    pub rms_force: f64,
    /// RMS error \[N\] of the table model (table force at the measured velocity), after
    /// removing the fitted gas rate (`DamperFit::gas_rate`).
    pub rms_table: f64,
    /// RMS error \[N\] of the series model (rig simulation aligned in phase), after
    /// removing the fitted gas rate and this record's `series_offset`.
    pub rms_series: f64,
    /// `rms_table / rms_force` [-].
    pub relative_table: f64,
    /// `rms_series / rms_force` [-].
    pub relative_series: f64,
    /// Constant force \[N\] fitted with the series model on top of the removed gas force.
    /// A few newtons for a good gas force; hundreds, growing with frequency, flag a
    /// biased turning-point estimate ([`GasForceOption::Auto`] on a frequency-dependent
    /// damper): give [`GasForceOption::Known`] then.
    pub series_offset: f64,
}

/// Result of fitting across records.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DamperFit {
    /// Mean gas force over the records \[N\], rebound positive.
    pub gas_force: f64,
    /// Fitted table characteristic, velocity [m/s] → force \[N\]: strictly increasing
    /// velocity and force, 0 N at 0 m/s.
    #[serde(serialize_with = "serialize_damper")]
    pub table: Damper,
    /// (compression, rebound) coefficients [N·s/m], least squares through the origin.
    pub bilinear: (f64, f64),
    /// Slope of the trend line of |peak force| against |peak velocity| at
    /// `trend_frequency`, both sides together [N·s/m].
    pub average_coefficient: f64,
    /// The tested frequency actually used for `average_coefficient` (nearest) \[Hz\].
    pub trend_frequency: f64,
    /// Records used for `average_coefficient`.
    pub trend_records: Vec<String>,
    /// Frequency-dependent model (valve table in series with a stiffness per side).
    #[serde(serialize_with = "serialize_series")]
    pub series: SeriesDamper,
    /// Gas-spring rate [N/m] fitted with the series model (force per metre of extension,
    /// in parallel with the damper; the gas force's displacement-dependent part).
    pub gas_rate: f64,
    /// Gas force \[N\] as the series model sees it: `gas_force` plus the mean of the
    /// residuals' `series_offset`. Close to `gas_force` when that is right; see the module
    /// doc's limits for why it does not repair a biased turning-point estimate.
    pub series_gas_force: f64,
    /// Per record: errors of the table and series models against the hydraulic force.
    pub residuals: Vec<RecordResidual>,
}

/// A table characteristic as plain vectors, for serialisation.
#[derive(Serialize)]
struct TableView<'a> {
    velocity: &'a [f64],
    force: &'a [f64],
}

fn serialize_damper<S: serde::Serializer>(d: &Damper, s: S) -> std::result::Result<S::Ok, S::Error> {
    match d {
        Damper::Table { velocity, force } => TableView { velocity, force }.serialize(s),
        Damper::Linear { coefficient } => TableView {
            velocity: &[-1.0, 0.0, 1.0],
            force: &[-coefficient, 0.0, *coefficient],
        }
        .serialize(s),
        Damper::Bilinear { compression, rebound } => TableView {
            velocity: &[-1.0, 0.0, 1.0],
            force: &[-compression, 0.0, *rebound],
        }
        .serialize(s),
    }
}

#[derive(Serialize)]
struct SeriesView<'a> {
    #[serde(serialize_with = "serialize_damper")]
    valve: &'a Damper,
    stiffness_rebound: f64,
    stiffness_compression: f64,
}

fn serialize_series<S: serde::Serializer>(d: &SeriesDamper, s: S) -> std::result::Result<S::Ok, S::Error> {
    SeriesView {
        valve: &d.valve,
        stiffness_rebound: d.stiffness_rebound,
        stiffness_compression: d.stiffness_compression,
    }
    .serialize(s)
}

// ---------------------------------------------------------------------------------
// Per-record analysis
// ---------------------------------------------------------------------------------

/// Analyses one rig record: checks it, detects frequency, amplitude and phase, keeps the
/// whole cycles, derives the velocity, removes the gas force and reads the peaks.
pub fn analyse(record: &MeasuredRecord, gas: GasForceOption) -> Result<RecordAnalysis> {
    validate(record)?;
    let name = &record.name;
    let n = record.t.len();
    let t0 = record.t[0];
    // Times from the first sample keep the trigonometric arguments small.
    let tau: Vec<f64> = record.t.iter().map(|t| t - t0).collect();
    let duration = tau[n - 1];
    let dt = duration / (n - 1) as f64;

    let frequency = detect_frequency(&tau, &record.displacement);
    let samples_per_cycle = 1.0 / (frequency * dt);
    // Half a sample of tolerance: a record of exactly two cycles must count as two.
    let available = (duration + 0.5 * dt) * frequency;
    if available.is_nan() || available < 1.0 {
        return Err(Error::invalid(
            format!("record.{name}.t"),
            format!(
                "{duration} s, {:.3} cycles of the detected {frequency:.4} Hz stroke",
                duration * frequency
            ),
            "at least one whole stroke cycle",
        ));
    }
    if samples_per_cycle < MIN_SAMPLES_PER_CYCLE {
        return Err(Error::invalid(
            format!("record.{name}.t"),
            format!("{samples_per_cycle:.1} samples per cycle of the detected {frequency:.4} Hz stroke"),
            format!("at least {MIN_SAMPLES_PER_CYCLE} samples per stroke cycle"),
        ));
    }
    let cycles = available.floor();
    let end = cycles / frequency;
    let used = tau.partition_point(|&x| x < end - 0.5 * dt);
    let omega = TAU * frequency;

    let harmonics = VELOCITY_HARMONICS.min(((samples_per_cycle - 1.0) / 2.0).floor() as usize);
    let stroke =
        Fourier::fit(&tau[..used], &record.displacement[..used], omega, harmonics).ok_or_else(|| {
            Error::invalid(
                format!("record.{name}.displacement"),
                "a stroke the harmonic fit cannot resolve",
                "a periodic stroke sampled at least 16 times per cycle",
            )
        })?;
    let (s1, c1) = (stroke.coef[1], stroke.coef[2]);
    let amplitude = s1.hypot(c1);
    let phase = wrap_angle(c1.atan2(s1) - omega * t0);
    let offset = stroke.coef[0];
    let velocity: Vec<f64> = tau[..used].iter().map(|&x| stroke.derivative(x)).collect();

    let gas_force = match gas {
        GasForceOption::Known(g) => {
            if !g.is_finite() {
                return Err(Error::invalid(
                    "gas_force",
                    g,
                    "a finite force in N (rebound positive)",
                ));
            }
            g
        }
        GasForceOption::Auto => turning_point_force(&stroke, &tau, &record.force, cycles as usize, end)
            .ok_or_else(|| {
                Error::invalid(
                    format!("record.{name}.displacement"),
                    "no turning point found",
                    "a stroke whose velocity changes sign",
                )
            })?,
    };
    let hydraulic_force: Vec<f64> = record.force[..used].iter().map(|f| f - gas_force).collect();

    // Peaks: velocity from the analytic series on a fine grid, force from folded fits.
    let grid = 4096;
    let (mut v_max, mut v_min) = (f64::NEG_INFINITY, f64::INFINITY);
    for k in 0..grid {
        let v = stroke.derivative(k as f64 / grid as f64 / frequency);
        v_max = v_max.max(v);
        v_min = v_min.min(v);
    }
    let fold: Vec<f64> = tau[..used].iter().map(|&x| (x * frequency).fract()).collect();
    let peaks = RigPeaks {
        frequency,
        amplitude,
        peak_velocity_rebound: v_max,
        peak_force_rebound: folded_peak(&fold, &hydraulic_force, 1.0, samples_per_cycle),
        peak_velocity_compression: v_min,
        peak_force_compression: folded_peak(&fold, &hydraulic_force, -1.0, samples_per_cycle),
    };

    Ok(RecordAnalysis {
        name: name.clone(),
        frequency,
        amplitude,
        offset,
        phase,
        gas_force,
        t: record.t[..used].to_vec(),
        displacement: record.displacement[..used].to_vec(),
        velocity,
        hydraulic_force,
        peaks,
        cycles,
    })
}

/// The checks that need no detection, in the order a reader would fix them.
fn validate(r: &MeasuredRecord) -> Result<()> {
    let name = &r.name;
    let n = r.t.len();
    for (column, len) in [("displacement", r.displacement.len()), ("force", r.force.len())] {
        if len != n {
            return Err(Error::invalid(
                format!("record.{name}.{column}"),
                format!("{len} samples"),
                format!("as many samples as t ({n})"),
            ));
        }
    }
    if n < MIN_SAMPLES {
        return Err(Error::invalid(
            format!("record.{name}.t"),
            format!("{n} samples"),
            format!("at least {MIN_SAMPLES} samples"),
        ));
    }
    for (column, values) in [
        ("t", &r.t),
        ("displacement", &r.displacement),
        ("force", &r.force),
    ] {
        if let Some(i) = values.iter().position(|x| !x.is_finite()) {
            return Err(Error::invalid(
                format!("record.{name}.{column}"),
                format!("{} at sample {}", values[i], i + 1),
                "finite numbers only",
            ));
        }
    }
    if let Some(i) = r.t.windows(2).position(|w| w[1] <= w[0]) {
        return Err(Error::invalid(
            format!("record.{name}.t"),
            format!("{} s at sample {} after {} s", r.t[i + 1], i + 2, r.t[i]),
            "strictly increasing times",
        ));
    }
    let (lo, hi) = r
        .displacement
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    if hi - lo <= MIN_RANGE {
        return Err(Error::invalid(
            format!("record.{name}.displacement"),
            format!("range {} m", hi - lo),
            format!("a stroke: a displacement range above {MIN_RANGE} m"),
        ));
    }
    Ok(())
}

/// Stroke frequency \[Hz\] of a validated record (tau from 0).
fn detect_frequency(tau: &[f64], x: &[f64]) -> f64 {
    let n = tau.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let y: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let duration = tau[tau.len() - 1];
    let rss = |f: f64| sine_fit(tau, &y, TAU * f).1;
    let crossings = hysteresis_crossings(tau, &y);
    let (lo, hi, steps) = if crossings.len() >= 3 {
        // Half periods between the first and last crossing; the residual's main lobe is
        // about 1/duration wide, far wider than this guess's error.
        let f0 = (crossings.len() - 1) as f64 / (2.0 * (crossings[crossings.len() - 1] - crossings[0]));
        let w = (0.5 / duration).min(0.5 * f0);
        (f0 - w, f0 + w, 20)
    } else {
        (0.25 / duration, 4.0 / duration, 240)
    };
    let step = (hi - lo) / steps as f64;
    let best = (0..=steps)
        .map(|k| lo + k as f64 * step)
        .map(|f| (f, rss(f)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(lo, |(f, _)| f);
    golden_min(rss, (best - step).max(0.5 * lo), best + step, 60)
}

/// Times of the zero crossings of `y`, counting a crossing only once the signal has gone
/// from below −h to above +h (or back), h = 30 % of the sine-equivalent amplitude.
fn hysteresis_crossings(tau: &[f64], y: &[f64]) -> Vec<f64> {
    let rms = (y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64).sqrt();
    let h = 0.3 * std::f64::consts::SQRT_2 * rms;
    let mut out = Vec::new();
    let mut state = 0i8; // +1 above +h, −1 below −h, 0 not yet known
    let mut last_change = None;
    for k in 0..y.len() {
        if k > 0 && (y[k - 1] < 0.0) != (y[k] < 0.0) {
            let s = y[k - 1] / (y[k - 1] - y[k]);
            last_change = Some(tau[k - 1] + s * (tau[k] - tau[k - 1]));
        }
        let now = if y[k] > h {
            1
        } else if y[k] < -h {
            -1
        } else {
            continue;
        };
        if state != 0 && now != state {
            if let Some(tc) = last_change {
                out.push(tc);
            }
        }
        state = now;
    }
    out
}

/// Least-squares fit y ≈ a·sin ωτ + b·cos ωτ + c: coefficients and residual sum of squares.
fn sine_fit(tau: &[f64], y: &[f64], omega: f64) -> ([f64; 3], f64) {
    let mut m = [0.0; 9];
    let mut r = [0.0; 3];
    let mut yy = 0.0;
    for (&t, &v) in tau.iter().zip(y) {
        let (s, c) = (omega * t).sin_cos();
        let b = [s, c, 1.0];
        for i in 0..3 {
            r[i] += b[i] * v;
            for j in 0..3 {
                m[3 * i + j] += b[i] * b[j];
            }
        }
        yy += v * v;
    }
    match solve_normal(m.to_vec(), r.to_vec(), 3) {
        Some(x) => {
            let explained: f64 = x.iter().zip(&r).map(|(a, b)| a * b).sum();
            ([x[0], x[1], x[2]], (yy - explained).max(0.0))
        }
        None => ([0.0; 3], yy),
    }
}

/// Mean force at the stroke's turning points (zeros of the fitted velocity) over the
/// whole cycles, force interpolated linearly between samples.
fn turning_point_force(stroke: &Fourier, tau: &[f64], force: &[f64], cycles: usize, end: f64) -> Option<f64> {
    let period = TAU / stroke.omega;
    let grid = 720;
    let mut roots = Vec::new();
    let v = |x: f64| stroke.derivative(x);
    for k in 0..grid {
        let (a, b) = (
            k as f64 * period / grid as f64,
            (k + 1) as f64 * period / grid as f64,
        );
        let (va, vb) = (v(a), v(b));
        if (va < 0.0) != (vb < 0.0) {
            let (mut lo, mut hi, mut vlo) = (a, b, va);
            for _ in 0..50 {
                let mid = 0.5 * (lo + hi);
                let vm = v(mid);
                if (vm < 0.0) == (vlo < 0.0) {
                    lo = mid;
                    vlo = vm;
                } else {
                    hi = mid;
                }
            }
            roots.push(0.5 * (lo + hi));
        }
    }
    let last = tau[tau.len() - 1];
    let (mut sum, mut count) = (0.0, 0usize);
    for j in 0..cycles {
        for &r in &roots {
            let x = r + j as f64 * period;
            if x > end || x > last {
                continue;
            }
            let k = tau.partition_point(|&s| s <= x).clamp(1, tau.len() - 1);
            let s = (x - tau[k - 1]) / (tau[k] - tau[k - 1]);
            sum += force[k - 1] + s * (force[k] - force[k - 1]);
            count += 1;
        }
    }
    (count > 0).then(|| sum / count as f64)
}

/// Peak of `sign·y` (times `sign`) over folded phases in [0, 1): a quadratic fitted to
/// the points within ±[`PEAK_HALF_WIDTH`] of the smoothed extreme.
fn folded_peak(phase: &[f64], y: &[f64], sign: f64, samples_per_cycle: f64) -> f64 {
    let bins = ((samples_per_cycle / 3.0).round() as usize).clamp(8, 200);
    let mut sum = vec![0.0; bins];
    let mut count = vec![0usize; bins];
    for (&p, &v) in phase.iter().zip(y) {
        let b = ((p * bins as f64) as usize).min(bins - 1);
        sum[b] += sign * v;
        count[b] += 1;
    }
    let mean: Vec<Option<f64>> = (0..bins)
        .map(|b| (count[b] > 0).then(|| sum[b] / count[b] as f64))
        .collect();
    // Three-bin circular smoothing before the arg-max, so one noisy bin cannot win.
    let mut best = (0usize, f64::NEG_INFINITY);
    for b in 0..bins {
        let near = [(b + bins - 1) % bins, b, (b + 1) % bins];
        let vals: Vec<f64> = near.iter().filter_map(|&i| mean[i]).collect();
        if vals.is_empty() {
            continue;
        }
        let s = vals.iter().sum::<f64>() / vals.len() as f64;
        if s > best.1 {
            best = (b, s);
        }
    }
    let centre = (best.0 as f64 + 0.5) / bins as f64;
    let half = PEAK_HALF_WIDTH.max(1.5 / bins as f64);
    let mut m = [0.0; 9];
    let mut r = [0.0; 3];
    let mut used = 0;
    let mut raw_max = f64::NEG_INFINITY;
    for (&p, &v) in phase.iter().zip(y) {
        let d = (p - centre + 0.5).rem_euclid(1.0) - 0.5;
        if d.abs() > half {
            continue;
        }
        let b = [1.0, d, d * d];
        for i in 0..3 {
            r[i] += b[i] * sign * v;
            for j in 0..3 {
                m[3 * i + j] += b[i] * b[j];
            }
        }
        used += 1;
        raw_max = raw_max.max(sign * v);
    }
    let q = if used >= 4 {
        solve_normal(m.to_vec(), r.to_vec(), 3)
    } else {
        None
    };
    let value = match q {
        Some(q) => {
            let at = |d: f64| q[0] + q[1] * d + q[2] * d * d;
            let vertex = if q[2] < 0.0 {
                (-q[1] / (2.0 * q[2])).clamp(-half, half)
            } else {
                0.0
            };
            at(vertex).max(at(-half)).max(at(half))
        }
        None => raw_max,
    };
    sign * value
}

// ---------------------------------------------------------------------------------
// Fit across records
// ---------------------------------------------------------------------------------

/// Fits the table, bilinear, average-coefficient and series models to analysed records.
/// `trend_frequency` \[Hz\] selects the records of the average coefficient (nearest tested).
pub fn fit(analyses: &[RecordAnalysis], trend_frequency: f64) -> Result<DamperFit> {
    if analyses.is_empty() {
        return Err(Error::invalid("records", 0, "at least one analysed record"));
    }
    if !(trend_frequency.is_finite() && trend_frequency > 0.0) {
        return Err(Error::invalid(
            "trend_frequency",
            trend_frequency,
            "a frequency > 0 Hz",
        ));
    }
    for a in analyses {
        let n = a.t.len();
        if n < MIN_SAMPLES
            || a.velocity.len() != n
            || a.hydraulic_force.len() != n
            || a.displacement.len() != n
            || !(a.frequency > 0.0 && a.amplitude > 0.0)
        {
            return Err(Error::invalid(
                format!("record.{}", a.name),
                format!("{n} samples at {} Hz, {} m", a.frequency, a.amplitude),
                "a record as `analyse` returns it (equal lengths, at least 64 samples)",
            ));
        }
    }
    let gas_force = analyses.iter().map(|a| a.gas_force).sum::<f64>() / analyses.len() as f64;

    let mut points = Vec::new();
    for a in analyses {
        let w = 1.0 / a.t.len() as f64;
        points.extend(
            a.velocity
                .iter()
                .zip(&a.hydraulic_force)
                .map(|(&v, &f)| (v, f, w)),
        );
    }
    let table = fit_table(&points)?;

    let (mut fv, mut vv) = ([0.0; 2], [0.0; 2]);
    for &(v, f, w) in &points {
        let side = usize::from(v >= 0.0);
        fv[side] += w * f * v;
        vv[side] += w * v * v;
    }
    let bilinear = (fv[0] / vv[0], fv[1] / vv[1]);

    let nearest = analyses
        .iter()
        .map(|a| a.frequency)
        .min_by(|a, b| {
            (a - trend_frequency)
                .abs()
                .total_cmp(&(b - trend_frequency).abs())
        })
        .unwrap_or(trend_frequency);
    let group: Vec<&RecordAnalysis> = analyses
        .iter()
        .filter(|a| (a.frequency - nearest).abs() <= 0.02 * nearest)
        .collect();
    let (mut fv, mut vv) = (0.0, 0.0);
    for a in &group {
        let p = &a.peaks;
        for (v, f) in [
            (p.peak_velocity_rebound, p.peak_force_rebound),
            (p.peak_velocity_compression, p.peak_force_compression),
        ] {
            fv += f.abs() * v.abs();
            vv += v * v;
        }
    }
    let average_coefficient = fv / vv;
    let trend_frequency = group.iter().map(|a| a.frequency).sum::<f64>() / group.len() as f64;

    let mut data: Vec<SeriesData> = analyses.iter().map(SeriesData::new).collect();
    let model = fit_series(&mut data, &table)?;

    let residuals = data
        .iter()
        .zip(&model.sims)
        .zip(&model.offsets)
        .map(|((d, sim), &offset)| {
            let a = d.a;
            let n = a.t.len() as f64;
            let rms = |e: &mut dyn Iterator<Item = f64>| (e.map(|x| x * x).sum::<f64>() / n).sqrt();
            // The gas rate is the gas spring's, not the damper's: both models are scored
            // without it.
            let less_gas: Vec<f64> = a
                .hydraulic_force
                .iter()
                .zip(&d.stroke)
                .map(|(f, x)| f - model.rate * x)
                .collect();
            let rms_force = rms(&mut a.hydraulic_force.iter().copied());
            let rms_table = rms(&mut a
                .velocity
                .iter()
                .zip(&less_gas)
                .map(|(&v, &f)| f - table.force(v)));
            let rms_series = rms(&mut d
                .theta
                .iter()
                .zip(&less_gas)
                .map(|(&th, &f)| f - offset - periodic_interp(sim, th)));
            let scale = rms_force.max(f64::MIN_POSITIVE);
            RecordResidual {
                name: a.name.clone(),
                frequency: a.frequency,
                amplitude: a.amplitude,
                rms_force,
                rms_table,
                rms_series,
                relative_table: rms_table / scale,
                relative_series: rms_series / scale,
                series_offset: offset,
            }
        })
        .collect();

    Ok(DamperFit {
        gas_force,
        table,
        bilinear,
        average_coefficient,
        trend_frequency,
        trend_records: group.iter().map(|a| a.name.clone()).collect(),
        series: model.damper,
        gas_rate: model.rate,
        series_gas_force: gas_force + model.offsets.iter().sum::<f64>() / model.offsets.len() as f64,
        residuals,
    })
}

/// Least-squares piecewise-linear characteristic through (0, 0) of weighted points
/// (velocity [m/s], force \[N\], weight), made strictly increasing (see module doc).
fn fit_table(points: &[(f64, f64, f64)]) -> Result<Damper> {
    let knots = knots_for(points.iter().map(|p| p.0), &KNOT_FRACTIONS, "velocities", "m/s")?;
    let mut lsq = PiecewiseLsq::new(knots);
    for &(v, f, w) in points {
        lsq.add(&[(v, 1.0)], f, w);
    }
    let (knots, force) = lsq.solve_increasing(1e-3)?;
    Damper::try_table(knots, force)
}

/// Knots 0 and `fractions` of the largest sample on each side, rounded to 3
/// significant digits, with sparse intervals merged. `what`/`unit` name the samples.
fn knots_for(
    samples: impl Iterator<Item = f64> + Clone,
    fractions: &[f64],
    what: &str,
    unit: &str,
) -> Result<Vec<f64>> {
    let hi = samples.clone().fold(0.0, f64::max);
    let lo = samples.clone().fold(0.0, f64::min);
    if !(hi > 0.0 && lo < 0.0) {
        return Err(Error::invalid(
            "records",
            format!("{what} from {lo} to {hi} {unit}"),
            "strokes with both rebound and compression",
        ));
    }
    let mut knots: Vec<f64> = fractions.iter().rev().map(|r| round_sig(r * lo, 3)).collect();
    knots.push(0.0);
    knots.extend(fractions.iter().map(|r| round_sig(r * hi, 3)));
    knots.dedup();
    merge_sparse_knots(&mut knots, samples);
    Ok(knots)
}

/// Removes knots until every interval holds at least [`MIN_POINTS_PER_INTERVAL`] samples;
/// the zero knot and the outermost knots stay.
fn merge_sparse_knots(knots: &mut Vec<f64>, samples: impl Iterator<Item = f64> + Clone) {
    while knots.len() > 3 {
        let n = knots.len();
        let mut count = vec![0usize; n - 1];
        for x in samples.clone() {
            let i = knots.partition_point(|&k| k <= x).clamp(1, n - 1);
            count[i - 1] += 1;
        }
        let Some(i) = count.iter().position(|&c| c < MIN_POINTS_PER_INTERVAL) else {
            return;
        };
        // Interval i spans knots i..i+1: drop its outer end (away from zero) unless that
        // is the outermost knot, else its inner end unless that is zero.
        let removable = |j: usize| j != 0 && j != n - 1 && knots[j] != 0.0;
        let (outer, inner) = if knots[i + 1] > 0.0 {
            (i + 1, i)
        } else {
            (i, i + 1)
        };
        if removable(outer) {
            knots.remove(outer);
        } else if removable(inner) {
            knots.remove(inner);
        } else {
            return;
        }
    }
}

/// Weighted least squares for a piecewise-linear function y(x) with fixed knots and
/// y(0) = 0, from observations that are linear in it: Σ c·y(x) over an observation's
/// terms = rhs. A point observation is one term with c = 1; the series valve uses sums.
struct PiecewiseLsq {
    knots: Vec<f64>,
    zero: usize,
    ata: Vec<f64>,
    atb: Vec<f64>,
    row: Vec<f64>,
}

impl PiecewiseLsq {
    fn new(knots: Vec<f64>) -> PiecewiseLsq {
        let zero = knots.iter().position(|&k| k == 0.0).unwrap_or(0);
        let m = knots.len();
        PiecewiseLsq {
            knots,
            zero,
            ata: vec![0.0; m * m],
            atb: vec![0.0; m],
            row: vec![0.0; m],
        }
    }

    fn add(&mut self, terms: &[(f64, f64)], rhs: f64, w: f64) {
        let n = self.knots.len();
        let (mut first, mut last) = (n - 1, 0);
        for &(x, c) in terms {
            // Hat functions, extended linearly beyond the end knots (as Damper::force).
            let i = self.knots.partition_point(|&k| k <= x).clamp(1, n - 1);
            let s = (x - self.knots[i - 1]) / (self.knots[i] - self.knots[i - 1]);
            self.row[i - 1] += c * (1.0 - s);
            self.row[i] += c * s;
            first = first.min(i - 1);
            last = last.max(i);
        }
        if first > last {
            return;
        }
        self.row[self.zero] = 0.0;
        for a in first..=last {
            let ra = self.row[a];
            if ra == 0.0 {
                continue;
            }
            self.atb[a] += w * ra * rhs;
            for b in first..=last {
                self.ata[a * n + b] += w * ra * self.row[b];
            }
        }
        for r in &mut self.row[first..=last] {
            *r = 0.0;
        }
    }

    /// Knots and values, non-decreasing by pool-adjacent-violators, then strictly
    /// increasing by a minimum slope of `min_slope` times the mean slope, y(0) = 0 exactly.
    fn solve_increasing(self, min_slope: f64) -> Result<(Vec<f64>, Vec<f64>)> {
        let n = self.knots.len();
        let z = self.zero;
        // Drop the fixed zero knot's row and column.
        let keep: Vec<usize> = (0..n).filter(|&i| i != z).collect();
        let m = keep.len();
        let mut a = vec![0.0; m * m];
        let mut b = vec![0.0; m];
        for (r, &i) in keep.iter().enumerate() {
            b[r] = self.atb[i];
            for (c, &j) in keep.iter().enumerate() {
                a[r * m + c] = self.ata[i * n + j];
            }
        }
        let weights: Vec<f64> = (0..m).map(|r| a[r * m + r]).collect();
        let x = solve_normal(a, b, m).ok_or_else(|| {
            Error::invalid(
                "records",
                format!("{n} knots"),
                "data spread over the tested range",
            )
        })?;
        let mut y = Vec::with_capacity(n);
        let mut w = Vec::with_capacity(n);
        for i in 0..n {
            if i == z {
                y.push(0.0);
                w.push(f64::INFINITY);
            } else {
                let r = if i < z { i } else { i - 1 };
                y.push(x[r]);
                w.push(weights[r]);
            }
        }
        pool_adjacent_violators(&mut y, &w);
        y[z] = 0.0;
        let k = &self.knots;
        let mean_slope = (y[n - 1] - y[0]) / (k[n - 1] - k[0]);
        let min_slope = min_slope * mean_slope.max(f64::MIN_POSITIVE);
        for i in z + 1..n {
            y[i] = y[i].max(y[i - 1] + min_slope * (k[i] - k[i - 1]));
        }
        for i in (0..z).rev() {
            y[i] = y[i].min(y[i + 1] - min_slope * (k[i + 1] - k[i]));
        }
        Ok((self.knots, y))
    }
}

/// Weighted isotonic (non-decreasing) regression in place.
fn pool_adjacent_violators(y: &mut [f64], w: &[f64]) {
    // Blocks of (mean, weight, length).
    let mut blocks: Vec<(f64, f64, usize)> = Vec::with_capacity(y.len());
    for (&v, &wt) in y.iter().zip(w) {
        blocks.push((v, wt, 1));
        while blocks.len() >= 2 && blocks[blocks.len() - 2].0 > blocks[blocks.len() - 1].0 {
            let (b_mean, b_w, b_n) = blocks.pop().unwrap_or((0.0, 0.0, 0));
            let a = blocks.last_mut().map_or((0.0, 0.0, 0), |a| *a);
            let merged = if a.1.is_infinite() {
                a.0
            } else if b_w.is_infinite() {
                b_mean
            } else {
                (a.0 * a.1 + b_mean * b_w) / (a.1 + b_w)
            };
            if let Some(last) = blocks.last_mut() {
                *last = (merged, a.1 + b_w, a.2 + b_n);
            }
        }
    }
    let mut i = 0;
    for (mean, _, len) in blocks {
        for v in &mut y[i..i + len] {
            *v = mean;
        }
        i += len;
    }
}

/// Per-record data of the series fit.
struct SeriesData<'a> {
    a: &'a RecordAnalysis,
    /// Stroke phase of each sample [cycles, 0..1): displacement ≈ A·sin(2π·theta).
    theta: Vec<f64>,
    /// Samples per interval of the valve equation (about 1 % of a period, at least 1).
    interval: usize,
    /// Displacement from the mean \[m\].
    stroke: Vec<f64>,
    /// Hydraulic force less the current gas corrections (rate·stroke + offset) \[N\].
    force: Vec<f64>,
}

impl<'a> SeriesData<'a> {
    fn new(a: &'a RecordAnalysis) -> SeriesData<'a> {
        let omega = TAU * a.frequency;
        let theta =
            a.t.iter()
                .map(|&t| ((omega * t + a.phase) / TAU).rem_euclid(1.0))
                .collect();
        let n = a.t.len();
        let dt = (a.t[n - 1] - a.t[0]) / (n - 1) as f64;
        let interval = ((VALVE_INTERVAL / (a.frequency * dt)).round() as usize).max(1);
        let stroke = a.displacement.iter().map(|x| x - a.offset).collect();
        SeriesData {
            a,
            theta,
            interval,
            stroke,
            force: a.hydraulic_force.clone(),
        }
    }
}

/// The rig record of the series element for one analysed record: one cycle of
/// [`SIM_SAMPLES`] forces \[N\] at displacement phases k/SIM_SAMPLES.
fn simulate(sd: &SeriesDamper, a: &RecordAnalysis) -> Result<Vec<f64>> {
    let test = RigTest {
        frequency: a.frequency,
        amplitude: a.amplitude,
        cycles: 1,
        samples_per_cycle: SIM_SAMPLES,
    };
    let mut force = run_test(&ShockAbsorber::Series(sd.clone()), &test, GasForce::default())?.force;
    force.truncate(SIM_SAMPLES);
    Ok(force)
}

/// Linear interpolation of one period sampled at phases k/len, at phase `theta` [cycles].
fn periodic_interp(y: &[f64], theta: f64) -> f64 {
    let n = y.len();
    let u = theta.rem_euclid(1.0) * n as f64;
    let k = (u.floor() as usize).min(n - 1);
    let s = u - k as f64;
    y[k] * (1.0 - s) + y[(k + 1) % n] * s
}

/// The valve that goes with a stiffness pair. The element's equation
/// dF/dt = k(F)·(v − D⁻¹(F)) integrated over a short interval reads
/// ∫ D⁻¹(F) dt = ∫ v dt − Δ(F/k(F)) (F/k is continuous where k jumps at F = 0), which is
/// linear in the inverse characteristic g = D⁻¹. So g is fitted by least squares as a
/// piecewise-linear function of force (trapezoidal rule over the samples, intervals of
/// about 1 % of a period, the equation divided by the interval's length so that it
/// reads in m/s), and the valve is its inverse. No derivative of the noisy force is
/// needed, and the fast changes of the force right after it changes sign (on the
/// relaxation time c/k, a few milliseconds) are followed sample by sample.
fn series_valve(data: &[SeriesData], kr: f64, kc: f64) -> Result<Damper> {
    let forces = data.iter().flat_map(|d| d.force.iter().copied());
    let knots = knots_for(forces, &FORCE_KNOT_FRACTIONS, "forces", "N")?;
    let mut lsq = PiecewiseLsq::new(knots);
    let compliance = |f: f64| if f >= 0.0 { f / kr } else { f / kc };
    let mut terms = Vec::new();
    for d in data {
        let (t, v, f) = (&d.a.t, &d.a.velocity, &d.force);
        let n = t.len();
        let intervals = (n - 1) / d.interval;
        let w = 1.0 / intervals as f64;
        for j in 0..intervals {
            let (s, e) = (j * d.interval, (j + 1) * d.interval);
            let length = t[e] - t[s];
            terms.clear();
            let mut travel = 0.0;
            for i in s..e {
                let h = 0.5 * (t[i + 1] - t[i]) / length;
                travel += h * (v[i] + v[i + 1]);
                terms.push((f[i], h));
                terms.push((f[i + 1], h));
            }
            let rhs = travel - (compliance(f[e]) - compliance(f[s])) / length;
            lsq.add(&terms, rhs, w);
        }
    }
    // D⁻¹ at least 5 % of its mean slope: a valve at most 20 times steeper than its mean
    // slope. Steeper segments are not physical, and near zero velocity they would make the
    // rig's settling (10 relaxation times c/k) and the integration needlessly long.
    let (force, velocity) = lsq.solve_increasing(0.05)?;
    Damper::try_table(velocity, force)
}

/// One evaluation of a stiffness pair: the model, its simulated records, the gas
/// corrections that fit them best, and the remaining errors.
struct SeriesFit {
    damper: SeriesDamper,
    /// Simulated rig force per record, one cycle (see [`simulate`]).
    sims: Vec<Vec<f64>>,
    /// Gas-spring rate [N/m].
    rate: f64,
    /// Constant force per record \[N\] on top of the removed gas force.
    offsets: Vec<f64>,
    /// Errors of all samples \[N\], each scaled by √(1/record length) so that records
    /// weigh equally in their sum of squares.
    residuals: Vec<f64>,
    /// Sums of squared `residuals` of the samples with rebound / compression force [N²].
    error: (f64, f64),
}

/// Evaluates the series model with this stiffness pair: valve from the corrected forces
/// ([`series_valve`]), rig simulations, then the gas rate and offsets profiled out of
/// the errors (they are linear, so least squares gives them at once).
fn series_error(data: &[SeriesData], kr: f64, kc: f64) -> Result<SeriesFit> {
    let valve = series_valve(data, kr, kc)?;
    let damper = SeriesDamper::try_new(valve, kr, kc)?;
    let sims = data
        .iter()
        .map(|d| simulate(&damper, d.a))
        .collect::<Result<Vec<_>>>()?;
    let (rate, offsets) = gas_corrections(data, &sims);
    let (mut er, mut ec) = (0.0, 0.0);
    let mut residuals = Vec::with_capacity(data.iter().map(|d| d.a.t.len()).sum());
    for ((d, sim), &offset) in data.iter().zip(&sims).zip(&offsets) {
        let w = (1.0 / d.a.t.len() as f64).sqrt();
        for ((&th, &f), &x) in d.theta.iter().zip(&d.a.hydraulic_force).zip(&d.stroke) {
            let e = w * (f - rate * x - offset - periodic_interp(sim, th));
            residuals.push(e);
            if f >= 0.0 {
                er += e * e;
            } else {
                ec += e * e;
            }
        }
    }
    Ok(SeriesFit {
        damper,
        sims,
        rate,
        offsets,
        residuals,
        error: (er, ec),
    })
}

/// Stiffness search (see module doc): coarse scan, then Levenberg–Marquardt in
/// (log10 k_rebound, log10 k_compression), in two phases, the valve of the second fitted
/// to forces less the first phase's gas corrections.
fn fit_series(data: &mut [SeriesData], table: &Damper) -> Result<SeriesFit> {
    let c_max = match table {
        Damper::Table { velocity, force } => velocity
            .windows(2)
            .zip(force.windows(2))
            .map(|(v, f)| (f[1] - f[0]) / (v[1] - v[0]))
            .fold(1.0, f64::max),
        other => other.zero_velocity_coefficient().max(1.0),
    };
    let omega_max = data.iter().map(|d| TAU * d.a.frequency).fold(0.0, f64::max);
    let scale = omega_max * c_max;
    let lo = (STIFFNESS_LOW * scale)
        .clamp(STIFFNESS_MIN, STIFFNESS_MAX / 10.0)
        .log10();
    let hi = (STIFFNESS_HIGH * scale)
        .clamp(10.0 * STIFFNESS_MIN, STIFFNESS_MAX)
        .log10();
    let eval_at = |data: &[SeriesData], p: [f64; 2]| series_error(data, 10f64.powf(p[0]), 10f64.powf(p[1]));

    // Coarse scan in half decades, both sides equal, each side keeping its own best.
    let mut grid = Vec::new();
    let mut x = lo;
    while x < hi - 1e-9 {
        grid.push(x);
        x += 0.5;
    }
    grid.push(hi);
    let mut best = [(f64::INFINITY, lo); 2];
    let mut last = None;
    for &x in &grid {
        let fit = eval_at(data, [x, x])?;
        for (side, e) in [fit.error.0, fit.error.1].into_iter().enumerate() {
            if e < best[side].0 {
                best[side] = (e, x);
            }
        }
        last = Some(fit);
    }
    let mut p = [best[0].1, best[1].1];
    // Both sides best at the upper bound: the data show no compliance (a static damper),
    // and refining would only spend the most expensive evaluations confirming it.
    let compliant = p[0] < hi || p[1] < hi;
    let mut fit = match (compliant, last) {
        (false, Some(fit)) => fit,
        _ => eval_at(data, p)?,
    };
    // Phases: stiffness search with the valve fitted to the current corrected forces, then
    // new gas corrections from its model, until the corrections settle (1 N, 1 % of the
    // rate) or after 4 phases.
    for phase in 0..4 {
        if compliant {
            fit = levenberg_marquardt(
                &|p| eval_at(data, p),
                p,
                fit,
                [lo, hi],
                if phase == 0 { 6 } else { 3 },
            )?;
            p = [
                fit.damper.stiffness_rebound.log10(),
                fit.damper.stiffness_compression.log10(),
            ];
        }
        let mut change: f64 = 0.0;
        for (d, &offset) in data.iter_mut().zip(&fit.offsets) {
            for ((f, &h), &x) in d.force.iter_mut().zip(&d.a.hydraulic_force).zip(&d.stroke) {
                let corrected = h - fit.rate * x - offset;
                change = change.max((corrected - *f).abs());
                *f = corrected;
            }
        }
        fit = eval_at(data, p)?;
        // `change` covers both corrections: 1 N of offset, or the rate over the stroke.
        if change < 1.0 {
            break;
        }
    }
    Ok(fit)
}

/// Levenberg–Marquardt on the residuals of `eval` over p = (log10 k_r, log10 k_c) within
/// `bounds`, from `p` whose evaluation is `at_p`: forward-difference Jacobian (0.01
/// decade), steps of at most half a decade, at most `iterations` Jacobians.
fn levenberg_marquardt(
    eval: &dyn Fn([f64; 2]) -> Result<SeriesFit>,
    mut p: [f64; 2],
    mut at_p: SeriesFit,
    bounds: [f64; 2],
    iterations: usize,
) -> Result<SeriesFit> {
    let sse = |f: &SeriesFit| f.error.0 + f.error.1;
    let mut lambda = 1e-2;
    let h = 0.01;
    for _ in 0..iterations {
        let mut jac = Vec::with_capacity(2);
        for i in 0..2 {
            let mut q = p;
            // Step inwards at the upper bound.
            q[i] = if p[i] + h <= bounds[1] { p[i] + h } else { p[i] - h };
            let fq = eval(q)?;
            let col: Vec<f64> = fq
                .residuals
                .iter()
                .zip(&at_p.residuals)
                .map(|(a, b)| (a - b) / (q[i] - p[i]))
                .collect();
            jac.push(col);
        }
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let a = [
            dot(&jac[0], &jac[0]),
            dot(&jac[0], &jac[1]),
            dot(&jac[1], &jac[1]),
        ];
        let g = [dot(&jac[0], &at_p.residuals), dot(&jac[1], &at_p.residuals)];
        let mut moved = false;
        let mut step_size: f64 = 0.0;
        for _ in 0..4 {
            let damped = [a[0] * (1.0 + lambda), a[1], a[1], a[2] * (1.0 + lambda)];
            let Some(x) = linalg::solve_spd(&damped, &g, 2) else {
                lambda *= 4.0;
                continue;
            };
            let mut step = [-x[0], -x[1]];
            let longest = step[0].abs().max(step[1].abs());
            if longest > 0.5 {
                step = [0.5 * step[0] / longest, 0.5 * step[1] / longest];
            }
            let q = [
                (p[0] + step[0]).clamp(bounds[0], bounds[1]),
                (p[1] + step[1]).clamp(bounds[0], bounds[1]),
            ];
            step_size = (q[0] - p[0]).abs().max((q[1] - p[1]).abs());
            if step_size < 1e-9 {
                break;
            }
            let fq = eval(q)?;
            if sse(&fq) < sse(&at_p) {
                p = q;
                at_p = fq;
                lambda = (lambda / 4.0).max(1e-6);
                moved = true;
                break;
            }
            lambda *= 4.0;
        }
        // Converged: a step below 0.1 % in stiffness, or no better point nearby.
        if !moved || step_size < 4e-4 {
            break;
        }
    }
    Ok(at_p)
}

/// Least-squares gas corrections of the series model's residuals e = F_h − sim: one
/// rate [N/m] shared by all records (the gas spring) times the stroke, plus a constant
/// per record \[N\]. Records are weighted equally. Returns (rate, offsets).
fn gas_corrections(data: &[SeriesData], sims: &[Vec<f64>]) -> (f64, Vec<f64>) {
    let mut means = Vec::with_capacity(data.len());
    let (mut sxe, mut sxx) = (0.0, 0.0);
    for (d, sim) in data.iter().zip(sims) {
        let n = d.a.t.len() as f64;
        let e: Vec<f64> = d
            .theta
            .iter()
            .zip(&d.a.hydraulic_force)
            .map(|(&th, &f)| f - periodic_interp(sim, th))
            .collect();
        let (me, mx) = (e.iter().sum::<f64>() / n, d.stroke.iter().sum::<f64>() / n);
        for (&ei, &xi) in e.iter().zip(&d.stroke) {
            sxe += (xi - mx) * (ei - me) / n;
            sxx += (xi - mx) * (xi - mx) / n;
        }
        means.push((me, mx));
    }
    let rate = if sxx > 0.0 { sxe / sxx } else { 0.0 };
    (rate, means.iter().map(|(me, mx)| me - rate * mx).collect())
}

// ---------------------------------------------------------------------------------
// Vehicle-file output
// ---------------------------------------------------------------------------------

/// A `[shock_absorber]` section of a vehicle file with the fitted `model`: `"table"`
/// (`velocity`, `force`), `"bilinear"` (`compression`, `rebound`), `"series"` (valve
/// `velocity`, `force`, `stiffness_rebound`, `stiffness_compression`) or `"linear"`
/// (`coefficient` = the average coefficient). Stations `wheels = [1, 6]` and
/// `ratio = 1.0` are the BMP-1's; edit them for another vehicle. Units: m/s, N, N·s/m,
/// N/m, rebound positive. An unknown model is an error naming the allowed ones.
pub fn to_shock_absorber_toml(fit: &DamperFit, model: &str) -> Result<String> {
    let mut s = String::from("[shock_absorber]\n");
    s += &format!(
        "# identified from {} rig records; gas force removed {} N (mean)\n",
        fit.residuals.len(),
        fmt_num(fit.gas_force, 4)
    );
    s += "wheels = [1, 6]\nratio = 1.0\n";
    let table = |d: &Damper, s: &mut String| {
        if let Damper::Table { velocity, force } = d {
            *s += &format!("velocity = {}  # m/s, rebound positive\n", fmt_array(velocity, 4));
            *s += &format!("force = {}  # N, rebound positive\n", fmt_array(force, 6));
        }
    };
    match model {
        "table" => {
            s += "model = \"table\"\n";
            table(&fit.table, &mut s);
        }
        "bilinear" => {
            s += "model = \"bilinear\"\n";
            s += &format!("compression = {}  # N·s/m\n", fmt_num(fit.bilinear.0, 5));
            s += &format!("rebound = {}  # N·s/m\n", fmt_num(fit.bilinear.1, 5));
        }
        "linear" => {
            s += "model = \"linear\"\n";
            s += &format!(
                "coefficient = {}  # N·s/m, average at {} Hz\n",
                fmt_num(fit.average_coefficient, 5),
                fmt_num(fit.trend_frequency, 3)
            );
        }
        "series" => {
            s += "model = \"series\"\n";
            table(&fit.series.valve, &mut s);
            s += &format!(
                "stiffness_rebound = {}  # N/m\n",
                fmt_num(fit.series.stiffness_rebound, 4)
            );
            s += &format!(
                "stiffness_compression = {}  # N/m\n",
                fmt_num(fit.series.stiffness_compression, 4)
            );
        }
        other => {
            return Err(Error::invalid(
                "model",
                other,
                "one of table, bilinear, series, linear",
            ));
        }
    }
    Ok(s)
}

/// `x` rounded to `sig` significant digits.
fn round_sig(x: f64, sig: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = x.abs().log10().floor() as i32;
    let scale = 10f64.powi(sig - 1 - e);
    (x * scale).round() / scale
}

/// A TOML float with `sig` significant digits ({:?} always writes a '.' or an exponent).
fn fmt_num(x: f64, sig: i32) -> String {
    format!("{:?}", round_sig(x, sig))
}

/// A TOML array of strictly increasing numbers, with `sig` significant digits or more
/// where fewer would make neighbours equal.
fn fmt_array(values: &[f64], sig: i32) -> String {
    let mut digits = sig;
    let rounded = loop {
        let r: Vec<f64> = values.iter().map(|&x| round_sig(x, digits)).collect();
        if digits >= 17 || r.windows(2).all(|w| w[1] > w[0]) {
            break r;
        }
        digits += 1;
    };
    let items: Vec<String> = rounded.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

// ---------------------------------------------------------------------------------
// Numerics
// ---------------------------------------------------------------------------------

/// A periodic least-squares fit y(τ) = c₀ + Σₖ sₖ·sin kωτ + cₖ·cos kωτ.
struct Fourier {
    omega: f64,
    /// [c₀, s₁, c₁, s₂, c₂, …]
    coef: Vec<f64>,
}

impl Fourier {
    fn basis(omega: f64, tau: f64, harmonics: usize, out: &mut [f64]) {
        out[0] = 1.0;
        let (s1, c1) = (omega * tau).sin_cos();
        let (mut s, mut c) = (s1, c1);
        for k in 0..harmonics {
            out[1 + 2 * k] = s;
            out[2 + 2 * k] = c;
            // Angle addition instead of a sin/cos call per harmonic.
            let (sn, cn) = (s * c1 + c * s1, c * c1 - s * s1);
            s = sn;
            c = cn;
        }
    }

    fn fit(tau: &[f64], y: &[f64], omega: f64, harmonics: usize) -> Option<Fourier> {
        let m = 1 + 2 * harmonics;
        let mut ata = vec![0.0; m * m];
        let mut aty = vec![0.0; m];
        let mut b = vec![0.0; m];
        for (&t, &v) in tau.iter().zip(y) {
            Fourier::basis(omega, t, harmonics, &mut b);
            for i in 0..m {
                aty[i] += b[i] * v;
                for j in 0..=i {
                    ata[i * m + j] += b[i] * b[j];
                }
            }
        }
        for i in 0..m {
            for j in 0..i {
                ata[j * m + i] = ata[i * m + j];
            }
        }
        solve_normal(ata, aty, m).map(|coef| Fourier { omega, coef })
    }

    fn derivative(&self, tau: f64) -> f64 {
        let (s1, c1) = (self.omega * tau).sin_cos();
        let (mut s, mut c) = (s1, c1);
        let mut d = 0.0;
        for k in 0..(self.coef.len() - 1) / 2 {
            let kw = (k + 1) as f64 * self.omega;
            d += kw * (self.coef[1 + 2 * k] * c - self.coef[2 + 2 * k] * s);
            let (sn, cn) = (s * c1 + c * s1, c * c1 - s * s1);
            s = sn;
            c = cn;
        }
        d
    }
}

/// Solves the normal equations `a·x = b` (row-major n×n, symmetric) with a ridge of 10⁻¹²
/// of the largest diagonal, so that a nearly rank-deficient basis still gives finite
/// coefficients. None if the matrix is not positive definite.
fn solve_normal(mut a: Vec<f64>, b: Vec<f64>, n: usize) -> Option<Vec<f64>> {
    let scale = (0..n).map(|i| a[i * n + i]).fold(0.0, f64::max);
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    for i in 0..n {
        a[i * n + i] += 1e-12 * scale;
    }
    linalg::solve_spd(&a, &b, n)
}

/// Minimum of a unimodal function on [lo, hi] by golden section.
fn golden_min(f: impl Fn(f64) -> f64, lo: f64, hi: f64, iters: usize) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (lo, hi);
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..iters {
        if f1 < f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = f(x2);
        }
    }
    if f1 < f2 {
        x1
    } else {
        x2
    }
}

/// Angle wrapped to (−π, π].
fn wrap_angle(x: f64) -> f64 {
    let y = (x + PI).rem_euclid(TAU) - PI;
    if y <= -PI {
        y + TAU
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::RigRecord;
    use crate::vehicle::Vehicle;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    use rand_pcg::Pcg64Mcg;
    use std::sync::OnceLock;

    const FREQUENCIES: [f64; 5] = [1.0, 2.0, 3.0, 4.0, 5.0];
    const AMPLITUDES: [f64; 5] = [0.01, 0.02, 0.03, 0.04, 0.05];
    const GAS: GasForce = GasForce {
        preload: -250.0,
        rate: -1500.0,
    };

    fn bmp1_valve() -> Damper {
        Damper::try_from_spec(&Vehicle::bmp1().shock_absorber).unwrap()
    }

    /// Rig records of `absorber` at 1–5 Hz × 10–50 mm with Gaussian noise (σ_x \[m\], σ_F \[N\]).
    fn rig_records(
        absorber: &ShockAbsorber,
        gas: GasForce,
        noise: (f64, f64),
        seed: u64,
    ) -> Vec<MeasuredRecord> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let nx = Normal::new(0.0, noise.0.max(1e-300)).unwrap();
        let nf = Normal::new(0.0, noise.1.max(1e-300)).unwrap();
        let mut out = Vec::new();
        for f in FREQUENCIES {
            for a in AMPLITUDES {
                let rec: RigRecord = run_test(absorber, &RigTest::new(f, a), gas).unwrap();
                let displacement = rec.displacement.iter().map(|x| x + nx.sample(&mut rng)).collect();
                let force = rec.force.iter().map(|x| x + nf.sample(&mut rng)).collect();
                out.push(MeasuredRecord {
                    name: format!("rig_{f}hz_{}mm", a * 1e3),
                    t: rec.t,
                    displacement,
                    force,
                });
            }
        }
        out
    }

    fn analyse_all(records: &[MeasuredRecord], gas: GasForceOption) -> Vec<RecordAnalysis> {
        records.iter().map(|r| analyse(r, gas).unwrap()).collect()
    }

    /// The noisy static BMP-1 data set and its fit, shared by several tests.
    fn static_fit() -> &'static (Vec<RecordAnalysis>, DamperFit) {
        static FIT: OnceLock<(Vec<RecordAnalysis>, DamperFit)> = OnceLock::new();
        FIT.get_or_init(|| {
            let absorber = ShockAbsorber::Static(bmp1_valve());
            let records = rig_records(&absorber, GAS, (0.05e-3, 30.0), 11);
            let analyses = analyse_all(&records, GasForceOption::Auto);
            let start = std::time::Instant::now();
            let fit = fit(&analyses, 3.0).unwrap();
            eprintln!("static fit of {} records: {:?}", analyses.len(), start.elapsed());
            (analyses, fit)
        })
    }

    #[test]
    fn static_table_round_trip_with_noise_and_gas_force() {
        let (analyses, fit) = static_fit();
        let truth = bmp1_valve();
        let v_max = analyses
            .iter()
            .map(|a| a.peaks.peak_velocity_rebound)
            .fold(0.0, f64::max);
        let v_min = analyses
            .iter()
            .map(|a| a.peaks.peak_velocity_compression)
            .fold(0.0, f64::min);
        // The tested range: 2π·5 Hz·50 mm either way.
        assert!((v_max - 0.5 * PI).abs() < 0.01 * 0.5 * PI && (v_min + 0.5 * PI).abs() < 0.01 * 0.5 * PI);
        let (mut worst_n, mut worst_rel): (f64, f64) = (0.0, 0.0);
        for k in 0..=400 {
            let v = v_min + (v_max - v_min) * k as f64 / 400.0;
            let (want, got) = (truth.force(v), fit.table.force(v));
            let err = (got - want).abs();
            worst_n = worst_n.max(err);
            if want.abs() > 0.0 {
                worst_rel = worst_rel.max(err / want.abs());
            }
            assert!(
                err <= (0.03 * want.abs()).max(50.0),
                "at {v} m/s: {got} N, want {want} N"
            );
        }
        let gas_error = fit.gas_force - GAS.preload;
        eprintln!(
            "table: worst {worst_n:.1} N, worst relative {:.2} %; gas force error {gas_error:.1} N",
            100.0 * worst_rel
        );
        assert!(gas_error.abs() < 50.0, "gas force {}", fit.gas_force);
        for a in analyses {
            assert!(
                (a.gas_force - GAS.preload).abs() < 100.0,
                "{}: gas force {}",
                a.name,
                a.gas_force
            );
        }
        // A static damper needs no compliance: the search ends at its upper bound.
        assert!(
            fit.series.stiffness_compression > 3e7 && fit.series.stiffness_rebound > 3e7,
            "{:?}",
            fit.series
        );
    }

    #[test]
    fn detects_frequency_amplitude_and_velocity_on_noisy_records() {
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let noise = Normal::new(0.0, 0.05e-3).unwrap();
        // (frequency Hz, amplitude m, cycles recorded, sampling Hz, phase rad, offset m, t0 s)
        let cases = [
            (2.37, 0.023, 2.6, 500.0, 0.7, 0.003, 100.0),
            (1.0, 0.010, 1.3, 1000.0, -2.0, -0.002, 0.0),
            (4.6, 0.047, 20.2, 2000.0, 3.0, 0.0, 5.0),
            (0.7, 0.015, 3.0, 64.0, 1.1, 0.001, -7.0),
        ];
        for (f, a, cycles, fs, phase, offset, t0) in cases {
            let n = (cycles * fs / f) as usize;
            let w = TAU * f;
            let t: Vec<f64> = (0..n).map(|k| t0 + k as f64 / fs).collect();
            let displacement: Vec<f64> = t
                .iter()
                .map(|&t| offset + a * (w * t + phase).sin() + noise.sample(&mut rng))
                .collect();
            let force = t
                .iter()
                .map(|&t| 8000.0 * a * w * (w * t + phase).cos())
                .collect();
            let r = MeasuredRecord {
                name: format!("{f}hz"),
                t,
                displacement,
                force,
            };
            let an = analyse(&r, GasForceOption::Known(0.0)).unwrap();
            let v_peak = a * w;
            eprintln!(
                "{f} Hz {a} m: frequency {:+.4} %, amplitude {:+.4} %, peak velocity {:+.4} % / {:+.4} %, offset {:+.2e} m",
                100.0 * (an.frequency / f - 1.0),
                100.0 * (an.amplitude / a - 1.0),
                100.0 * (an.peaks.peak_velocity_rebound / v_peak - 1.0),
                100.0 * (-an.peaks.peak_velocity_compression / v_peak - 1.0),
                an.offset - offset
            );
            assert!((an.frequency / f - 1.0).abs() < 0.005, "{f}: {}", an.frequency);
            assert!((an.amplitude / a - 1.0).abs() < 0.005, "{a}: {}", an.amplitude);
            assert!((an.peaks.peak_velocity_rebound / v_peak - 1.0).abs() < 0.01);
            assert!((an.peaks.peak_velocity_compression / v_peak + 1.0).abs() < 0.01);
            assert_eq!(an.cycles, ((n - 1) as f64 / fs * f + 1e-6).floor());
            assert!((an.offset - offset).abs() < 1e-4);
            // Phase on the record's own time axis: the fundamental rebuilds the stroke.
            for &t in &an.t {
                let x = an.offset + an.amplitude * (TAU * an.frequency * t + an.phase).sin();
                assert!(
                    (x - offset - a * (w * t + phase).sin()).abs() < 0.005 * a,
                    "phase at {t}"
                );
            }
            // Sample-wise velocity, not only the peaks.
            for (&t, &v) in an.t.iter().zip(&an.velocity) {
                assert!((v - v_peak * (w * t + phase).cos()).abs() < 0.01 * v_peak);
            }
        }
    }

    #[test]
    fn series_round_trip_recovers_the_stiffnesses() {
        let (kr, kc) = (4.0e6, 1.5e6);
        let sd = SeriesDamper::try_new(bmp1_valve(), kr, kc).unwrap();
        let records = rig_records(&ShockAbsorber::Series(sd), GAS, (0.01e-3, 5.0), 5);
        // The force lags the velocity, so the turning-point estimate would be biased:
        // the gas force measured statically is given instead.
        let analyses = analyse_all(&records, GasForceOption::Known(GAS.preload));
        let start = std::time::Instant::now();
        let fit = fit(&analyses, 3.0).unwrap();
        let elapsed = start.elapsed();
        let (er, ec) = (
            fit.series.stiffness_rebound / kr - 1.0,
            fit.series.stiffness_compression / kc - 1.0,
        );
        eprintln!(
            "series fit {elapsed:?}: k_rebound {:.4e} ({:+.1} %), k_compression {:.4e} ({:+.1} %)",
            fit.series.stiffness_rebound,
            100.0 * er,
            fit.series.stiffness_compression,
            100.0 * ec
        );
        assert!(er.abs() < 0.2 && ec.abs() < 0.2, "{:?}", fit.series);
        eprintln!(
            "gas rate {:.1} N/m, series gas force {:.1} N",
            fit.gas_rate, fit.series_gas_force
        );
        assert!(
            (fit.gas_rate - GAS.rate).abs() < 300.0,
            "gas rate {}",
            fit.gas_rate
        );
        // The valve comes back too, within the table test's tolerance.
        let truth = bmp1_valve();
        for k in 0..=200 {
            let v = -1.5 + 3.0 * k as f64 / 200.0;
            let (want, got) = (truth.force(v), fit.series.valve.force(v));
            assert!(
                (got - want).abs() <= (0.05 * want.abs()).max(80.0),
                "valve at {v}: {got} vs {want}"
            );
        }
        for r in &fit.residuals {
            eprintln!(
                "  {:>14}: table {:7.1} N ({:5.2} %), series {:6.1} N ({:5.2} %)",
                r.name,
                r.rms_table,
                100.0 * r.relative_table,
                r.rms_series,
                100.0 * r.relative_series
            );
            if r.frequency > 3.5 {
                assert!(r.rms_series < 0.5 * r.rms_table, "{r:?}");
            }
            assert!(r.rms_series < 40.0, "{r:?}");
            assert!(r.series_offset.abs() < 20.0, "{r:?}");
        }
    }

    #[test]
    fn average_coefficient_of_a_linear_damper() {
        let c = 12_000.0;
        let records = rig_records(
            &ShockAbsorber::Static(Damper::Linear { coefficient: c }),
            GAS,
            (0.05e-3, 30.0),
            9,
        );
        let analyses = analyse_all(&records, GasForceOption::Auto);
        let fit = fit(&analyses, 3.0).unwrap();
        eprintln!(
            "average coefficient {:.1} N·s/m at {} Hz",
            fit.average_coefficient, fit.trend_frequency
        );
        assert!(
            (fit.average_coefficient / c - 1.0).abs() < 0.01,
            "{}",
            fit.average_coefficient
        );
        assert!((fit.trend_frequency - 3.0).abs() < 0.01);
        assert_eq!(fit.trend_records.len(), 5);
        assert!(
            fit.trend_records.iter().all(|n| n.starts_with("rig_3hz")),
            "{:?}",
            fit.trend_records
        );
        assert!((fit.bilinear.0 / c - 1.0).abs() < 0.01 && (fit.bilinear.1 / c - 1.0).abs() < 0.01);
        // The nearest tested frequency is used when the requested one was not tested.
        let other = super::fit(&analyses, 4.4).unwrap();
        assert!((other.trend_frequency - 4.0).abs() < 0.01);
        assert!(super::fit(&analyses, 0.0).is_err());
        assert!(super::fit(&[], 3.0).is_err());
    }

    fn refusal(r: &MeasuredRecord) -> (String, String, String) {
        match analyse(r, GasForceOption::Auto) {
            Err(Error::InvalidValue { key, value, allowed }) => (key, value, allowed),
            other => panic!("{}: expected a refusal, got {other:?}", r.name),
        }
    }

    #[test]
    fn bad_records_are_refused_with_the_record_and_the_problem() {
        let good = || {
            let t: Vec<f64> = (0..400).map(|k| k as f64 * 0.005).collect();
            let displacement = t.iter().map(|t| 0.02 * (TAU * 2.0 * t).sin()).collect();
            let force = t.iter().map(|t| 3000.0 * (TAU * 2.0 * t).cos()).collect();
            MeasuredRecord {
                name: "bad".into(),
                t,
                displacement,
                force,
            }
        };
        assert!(analyse(&good(), GasForceOption::Auto).is_ok());
        let mut short = good();
        short.t.truncate(40);
        short.displacement.truncate(40);
        short.force.truncate(40);
        let mut backwards = good();
        backwards.t[100] = backwards.t[99];
        let mut nan = good();
        nan.force[17] = f64::NAN;
        let mut flat = good();
        flat.displacement.iter_mut().for_each(|x| *x = 0.01);
        let mut partial = good();
        // 0.6 of a 0.5-s cycle at 1 kHz.
        partial.t = (0..300).map(|k| k as f64 * 0.001).collect();
        partial.displacement = partial.t.iter().map(|t| 0.02 * (TAU * 2.0 * t).sin()).collect();
        partial.force = vec![0.0; 300];
        let mut coarse = good();
        // 10 samples per cycle.
        coarse.t = (0..100).map(|k| k as f64 * 0.05).collect();
        coarse.displacement = coarse.t.iter().map(|t| 0.02 * (TAU * 2.0 * t).sin()).collect();
        coarse.force = vec![0.0; 100];
        let mut ragged = good();
        ragged.force.pop();
        let cases = [
            (short, "record.bad.t", "at least 64 samples"),
            (backwards, "record.bad.t", "strictly increasing"),
            (nan, "record.bad.force", "finite"),
            (flat, "record.bad.displacement", "range above"),
            (partial, "record.bad.t", "at least one whole stroke cycle"),
            (coarse, "record.bad.t", "samples per stroke cycle"),
            (ragged, "record.bad.force", "as many samples as t"),
        ];
        for (r, key, allowed) in cases {
            let (k, value, a) = refusal(&r);
            eprintln!("{k} = {value}: {a}");
            assert_eq!(k, key);
            assert!(a.contains(allowed), "{k} = {value}: {a}");
        }
        let e = analyse(&good(), GasForceOption::Known(f64::NAN)).unwrap_err();
        assert!(e.to_string().contains("gas_force"), "{e}");
        let (_, value, _) = refusal(&{
            let mut r = good();
            r.t[100] = r.t[99];
            r
        });
        assert!(value.contains("sample 101"), "{value}");
    }

    #[test]
    fn toml_section_parses_as_the_vehicle_shock_absorber_for_every_model() {
        let (_, fit) = static_fit();
        let base = Vehicle::bmp1().to_toml();
        let at = base.find("[shock_absorber]").unwrap();
        for model in ["table", "bilinear", "series", "linear"] {
            let section = to_shock_absorber_toml(fit, model).unwrap();
            let text = format!("{}{}", &base[..at], section);
            let v = Vehicle::from_toml(&text, &[]).unwrap_or_else(|e| panic!("{model}: {e}\n{section}"));
            let absorber = ShockAbsorber::try_from_spec(&v.shock_absorber).unwrap();
            match (model, &absorber) {
                ("series", ShockAbsorber::Series(s)) => {
                    assert!((s.stiffness_rebound / fit.series.stiffness_rebound - 1.0).abs() < 1e-3);
                    assert!((s.valve.force(0.7) - fit.series.valve.force(0.7)).abs() < 1.0);
                }
                ("table", ShockAbsorber::Static(d)) => {
                    for v in [-1.5, -0.3, -0.05, 0.05, 0.3, 1.5] {
                        assert!((d.force(v) - fit.table.force(v)).abs() < 1.0, "{v}");
                    }
                }
                ("bilinear", ShockAbsorber::Static(d)) => {
                    assert!((d.force(-1.0) + fit.bilinear.0).abs() < 1.0);
                    assert!((d.force(1.0) - fit.bilinear.1).abs() < 1.0);
                }
                ("linear", ShockAbsorber::Static(d)) => {
                    assert!((d.force(1.0) - fit.average_coefficient).abs() < 1.0);
                }
                _ => panic!("{model}: {absorber:?}"),
            }
        }
        assert!(to_shock_absorber_toml(fit, "magic").is_err());
    }

    #[test]
    fn fit_serialises() {
        let (_, fit) = static_fit();
        let text = toml::to_string(&fit.residuals.first()).unwrap_or_default();
        assert!(text.contains("rms_series"), "{text}");
        let mut s = String::new();
        let v = toml::Value::try_from(fit).unwrap();
        s += &v.to_string();
        assert!(s.contains("stiffness_rebound") && s.contains("velocity"), "{s}");
    }

    #[test]
    fn pava_and_table_helpers() {
        let mut y = [0.0, 3.0, 1.0, 2.0, 5.0];
        pool_adjacent_violators(&mut y, &[1.0; 5]);
        assert_eq!(y, [0.0, 2.0, 2.0, 2.0, 5.0]);
        let mut y = [-1.0, 1.0, 0.0, 2.0];
        pool_adjacent_violators(&mut y, &[1.0, 1.0, f64::INFINITY, 1.0]);
        assert_eq!(y, [-1.0, 0.0, 0.0, 2.0]);
        assert_eq!(fmt_array(&[1.00001, 1.00002], 4), "[1.00001, 1.00002]");
        assert_eq!(fmt_num(4.0e6, 4), "4000000.0");
        assert_eq!(round_sig(-0.031415, 3), -0.0314);
    }
}
