//! Ride-comfort metrics of a sampled acceleration signal: the ISO 2631-1 frequency
//! weightings W_k, W_d and W_e, the weighted RMS a_w, crest factor, maximum transient
//! vibration value (MTVV), vibration dose value (VDV), and the NATO Reference Mobility
//! Model (NRMM) absorbed power.
//!
//! Both filters are defined in the analog domain (ISO 2631-1:1997 Annex A; NRMM), and
//! the metrics must not depend on the rate at which a simulation happens to be sampled.
//! The bilinear transform, even pre-warped per section, compresses the response towards
//! Nyquist (W_k at 20 Hz sampled at 100 Hz comes out 8 % low, W_d 13 %), so each
//! first- or second-order analog section is discretised instead as follows:
//!
//! * poles by impulse invariance, `z = exp(s·dt)`, which maps them exactly;
//! * zeros chosen so that |H(e^{jωdt})|² matches the analog |H(jω)|² exactly at DC and
//!   in the least-squares sense (relative error) over 0 < f ≤ min(0.3·fs, 100 Hz)
//!   (after M. Vicanek, "Matched second order digital filters", 2016, with a fit in
//!   place of his three-point match, which is 2–5 % off at 0.2·fs);
//! * a pole above 0.4·fs (W_k's 100 Hz band limit when fs < 250 Hz) is clamped to
//!   0.4·fs, since impulse invariance would fold it back below Nyquist; the zeros are
//!   still fitted to the true, unclamped section, so what is lost is only the response
//!   near Nyquist, beyond the band that the sample rate resolves.
//!
//! The magnitude then stays within 0.4 % of the analog weighting at every one-third-octave
//! band up to min(0.25·fs, 80 Hz), for sample rates from 50 Hz upwards, and the phase
//! departs from a pure delay by under 1.5°, which is what the waveform metrics (peak,
//! MTVV, VDV) care about.

use crate::error::{Error, Result};
use std::f64::consts::{PI, SQRT_2};

/// Absorbed-power ride limit usually applied with the NRMM \[W\].
pub const ABSORBED_POWER_LIMIT_W: f64 = 6.0;

/// Integration time of the running RMS behind the MTVV (ISO 2631-1 6.3.1) \[s\].
pub const MTVV_WINDOW: f64 = 1.0;

/// Lower a_w bounds [m/s²] of [`COMFORT_LABELS`] 1.. (boundary values belong to the upper class).
///
/// ISO 2631-1 Annex C gives overlapping ranges (below 0.315, 0.315–0.63, 0.5–1, 0.8–1.6,
/// 1.25–2.5 and above 2 m/s²); each boundary here is the geometric mean of an overlap, so
/// that a level is given the class it is nearer to on the logarithmic scale the ranges
/// are laid on.
pub const COMFORT_BOUNDS: [f64; 5] = [0.315, 0.5612, 0.8944, SQRT_2, 2.2361];

/// ISO 2631-1 Annex C reactions to a_w, from lowest to highest [-].
pub const COMFORT_LABELS: [&str; 6] = [
    "not uncomfortable",
    "a little uncomfortable",
    "fairly uncomfortable",
    "uncomfortable",
    "very uncomfortable",
    "extremely uncomfortable",
];

/// Metres per foot, for the NRMM filter that is defined on ft/s².
const FOOT: f64 = 0.3048;
/// Highest pole frequency that impulse invariance is trusted with, as a fraction of fs.
const POLE_LIMIT: f64 = 0.4;
/// Top of the zero fit as a fraction of fs: above it a biquad cannot follow 1/f slopes.
const FIT_FRACTION: f64 = 0.3;
/// Top of the zero fit \[Hz\]: the ISO band ends here, and fitting further at high rates
/// would trade accuracy in the band for accuracy where the weighting is negligible.
const FIT_LIMIT_HZ: f64 = 100.0;
/// Points of the zero fit, enough to make the fit independent of the grid.
const FIT_POINTS: usize = 400;

/// ISO 2631-1 frequency weighting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Weighting {
    /// W_k: vertical (z) acceleration of a seated or standing person [m/s²].
    Wk,
    /// W_d: horizontal (x, y) acceleration of a seated or standing person [m/s²].
    Wd,
    /// W_e: rotational (roll, pitch, yaw) acceleration of a seated person [rad/s²].
    We,
}

/// Analog section n(s)/d(s), coefficients in ascending powers of s (s in rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Analog {
    num: [f64; 3],
    den: [f64; 3],
}

impl Analog {
    /// |H(jω)|².
    fn gain2(&self, w: f64) -> f64 {
        poly_mag2(&self.num, w) / poly_mag2(&self.den, w)
    }
}

/// |c0 + c1·jω + c2·(jω)²|².
fn poly_mag2(c: &[f64; 3], w: f64) -> f64 {
    let re = c[0] - c[2] * w * w;
    let im = c[1] * w;
    re * re + im * im
}

/// 1 + s/(q·ω) + s²/ω², the normalised second-order factor of ISO 2631-1 Annex A.
fn quadratic(f_hz: f64, q: f64) -> [f64; 3] {
    let w = 2.0 * PI * f_hz;
    [1.0, 1.0 / (q * w), 1.0 / (w * w)]
}

impl Weighting {
    /// Short name as printed in ISO 2631-1, e.g. `W_k` [-].
    pub fn name(self) -> &'static str {
        match self {
            Weighting::Wk => "W_k",
            Weighting::Wd => "W_d",
            Weighting::We => "W_e",
        }
    }

    /// Analog gain |H(j2πf)| of the weighting at frequency `f_hz` \[Hz\] [-].
    pub fn gain(self, f_hz: f64) -> f64 {
        let w = 2.0 * PI * f_hz.abs();
        self.sections().iter().map(|s| s.gain2(w)).product::<f64>().sqrt()
    }

    /// Weighted signal a_w(t) of `a` [m/s² or rad/s²] sampled every `dt` \[s\], in the units of `a`.
    pub fn filter(self, a: &[f64], dt: f64) -> Result<Vec<f64>> {
        weighted(a, dt, self)
    }

    /// The Annex A sections: band limits, acceleration–velocity transition, upward step.
    fn sections(self) -> Vec<Analog> {
        // (f1, f2, f3, f4, Q4) [Hz, -] and the upward step (f5, Q5, f6, Q6), W_k only.
        let (f1, f2, f3, f4, q4, step) = match self {
            Weighting::Wk => (0.4, 100.0, 12.5, 12.5, 0.63, Some((2.37, 0.91, 3.35, 0.91))),
            Weighting::Wd => (0.4, 100.0, 2.0, 2.0, 0.63, None),
            Weighting::We => (0.4, 100.0, 1.0, 1.0, 0.63, None),
        };
        let butterworth = 1.0 / SQRT_2;
        let mut s = vec![
            // High pass 1/(1 + √2·ω1/s + ω1²/s²) = s²/(ω1² + √2·ω1·s + s²) scaled by 1/ω1².
            Analog {
                num: [0.0, 0.0, quadratic(f1, butterworth)[2]],
                den: quadratic(f1, butterworth),
            },
            Analog {
                num: [1.0, 0.0, 0.0],
                den: quadratic(f2, butterworth),
            },
            Analog {
                num: [1.0, 1.0 / (2.0 * PI * f3), 0.0],
                den: quadratic(f4, q4),
            },
        ];
        if let Some((f5, q5, f6, q6)) = step {
            // Annex A's factor (ω5/ω6)² makes the step 1 at high frequency and
            // (f5/f6)² ≈ 0.5 at low frequency, which is what Table 3 shows.
            let k = (f5 / f6) * (f5 / f6);
            let n = quadratic(f5, q5);
            s.push(Analog {
                num: [k * n[0], k * n[1], k * n[2]],
                den: quadratic(f6, q6),
            });
        }
        s
    }
}

/// The NRMM absorbed-power filter H(s) = 14.5·s·(s+44) / ((s+63)(s²+24s+750)) on ft/s².
fn absorbed_power_sections() -> [Analog; 2] {
    [
        Analog {
            num: [0.0, 44.0, 1.0],
            den: [750.0, 24.0, 1.0],
        },
        Analog {
            num: [14.5, 0.0, 0.0],
            den: [63.0, 1.0, 0.0],
        },
    ]
}

/// One digital section y/x = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    /// Discretises `s` for sample rate `fs` \[Hz\] (see the module documentation).
    fn design(s: &Analog, fs: f64) -> Biquad {
        let dt = 1.0 / fs;
        let w_max = 2.0 * PI * POLE_LIMIT * fs;
        let second_order = s.den[2] != 0.0;
        let a = if second_order {
            let w0 = (s.den[0] / s.den[2]).sqrt();
            let zeta = s.den[1] / (2.0 * w0 * s.den[2]);
            let w0 = w0.min(w_max);
            let r = (-zeta * w0 * dt).exp();
            let c = if zeta < 1.0 {
                (w0 * dt * (1.0 - zeta * zeta).sqrt()).cos()
            } else {
                (w0 * dt * (zeta * zeta - 1.0).sqrt()).cosh()
            };
            [-2.0 * r * c, r * r]
        } else {
            let p = (s.den[0] / s.den[1]).min(w_max);
            [-(-p * dt).exp(), 0.0]
        };

        // Squared magnitudes as polynomials in x = sin²(ω·dt/2) are linear in their
        // coefficients, so matching |B|² = |H|²·|A|² is a linear least-squares problem.
        let top = (FIT_FRACTION * fs).min(FIT_LIMIT_HZ);
        let grid: Vec<(f64, f64)> = (1..=FIT_POINTS)
            .map(|k| {
                let f = top * k as f64 / FIT_POINTS as f64;
                let x = (PI * f * dt).sin().powi(2);
                (x, s.gain2(2.0 * PI * f) * denominator_mag2(a, x))
            })
            .collect();
        let dc = s.gain2(0.0) * denominator_mag2(a, 0.0);
        let b = match (second_order, s.num[0] == 0.0, s.num[1] == 0.0) {
            (true, true, true) => {
                // Double zero at DC, k·(1 − z⁻¹)²: |B|² = 16·k²·x².
                let k2 = fit_scale(&grid, |x| 16.0 * x * x);
                let k = k2.max(0.0).sqrt();
                [k, -2.0 * k, k]
            }
            (true, ..) => {
                let (c1, c2) = fit_quadratic(&grid, dc);
                numerator_from_squared(dc, c1, c2)
            }
            (false, true, _) => {
                // k·(1 − z⁻¹): |B|² = 4·k²·x.
                let k = fit_scale(&grid, |x| 4.0 * x).max(0.0).sqrt();
                [k, -k, 0.0]
            }
            (false, false, _) => {
                // |b0 + b1 z⁻¹|² = (b0+b1)²·(1 − x) + (b0−b1)²·x = dc + d·x.
                let d = fit_scale_offset(&grid, dc, |x| x);
                let s0 = dc.sqrt();
                let s1 = (dc + d).max(0.0).sqrt();
                [(s0 + s1) / 2.0, (s0 - s1) / 2.0, 0.0]
            }
        };
        Biquad { b, a }
    }
}

/// |1 + a1 z⁻¹ + a2 z⁻²|² at x = sin²(ω·dt/2).
fn denominator_mag2(a: [f64; 2], x: f64) -> f64 {
    let at_dc = (1.0 + a[0] + a[1]).powi(2);
    let at_nyquist = (1.0 - a[0] + a[1]).powi(2);
    at_dc * (1.0 - x) + at_nyquist * x - 16.0 * a[1] * x * (1.0 - x)
}

/// Scale k minimising Σ (k·basis(x)/t − 1)² over the grid of (x, target t).
fn fit_scale(grid: &[(f64, f64)], basis: impl Fn(f64) -> f64) -> f64 {
    fit_scale_offset(grid, 0.0, basis)
}

/// Scale k minimising Σ ((c0 + k·basis(x))/t − 1)² over the grid of (x, target t).
fn fit_scale_offset(grid: &[(f64, f64)], c0: f64, basis: impl Fn(f64) -> f64) -> f64 {
    let (mut uu, mut ur) = (0.0, 0.0);
    for &(x, t) in grid {
        let u = basis(x) / t;
        uu += u * u;
        ur += u * (1.0 - c0 / t);
    }
    if uu > 0.0 {
        ur / uu
    } else {
        0.0
    }
}

/// (c1, c2) minimising Σ ((c0 + c1·x + c2·x²)/t − 1)² over the grid of (x, target t).
fn fit_quadratic(grid: &[(f64, f64)], c0: f64) -> (f64, f64) {
    // x is rescaled to [0, 1] because x and x² are nearly proportional at high fs.
    let x_max = grid.iter().map(|g| g.0).fold(0.0, f64::max);
    let (mut uu, mut uv, mut vv, mut ur, mut vr) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(x, t) in grid {
        let xs = x / x_max;
        let (u, v, r) = (xs / t, xs * xs / t, 1.0 - c0 / t);
        uu += u * u;
        uv += u * v;
        vv += v * v;
        ur += u * r;
        vr += v * r;
    }
    let det = uu * vv - uv * uv;
    let c1 = (ur * vv - vr * uv) / det;
    let c2 = (vr * uu - ur * uv) / det;
    (c1 / x_max, c2 / (x_max * x_max))
}

/// Minimum-phase b0..b2 whose |B|² is c0 + c1·x + c2·x² (x = sin²(ω·dt/2)).
fn numerator_from_squared(c0: f64, c1: f64, c2: f64) -> [f64; 3] {
    // In Vicanek's terms |B|² = B0·cos² + B1·sin² + B2·sin²ω, with B0 = (b0+b1+b2)²,
    // B1 = (b0−b1+b2)², B2 = −4·b0·b2. Clamping keeps a valid filter should the fit
    // ever ask for a negative squared magnitude; it does not for these sections.
    let big_b2 = -c2 / 4.0;
    let s0 = c0.max(0.0).sqrt();
    let s1 = (c0 + c1 + c2).max(0.0).sqrt();
    let w = (s0 + s1) / 2.0;
    let b0 = (w + (w * w + big_b2).max(0.0).sqrt()) / 2.0;
    if b0 == 0.0 {
        return [0.0; 3];
    }
    [b0, (s0 - s1) / 2.0, -big_b2 / (4.0 * b0)]
}

/// Cascade of digital sections with their states.
#[derive(Debug, Clone)]
struct Cascade {
    sections: Vec<Biquad>,
}

impl Cascade {
    fn new(analog: &[Analog], fs: f64) -> Cascade {
        Cascade {
            sections: analog.iter().map(|s| Biquad::design(s, fs)).collect(),
        }
    }

    /// Filters `x` from rest.
    fn run(&self, x: &[f64]) -> Vec<f64> {
        let mut state = CascadeState::at_rest(self.clone());
        x.iter().map(|&v| state.step(v)).collect()
    }
}

/// A cascade with its section states, filtering one sample at a time.
#[derive(Debug, Clone)]
struct CascadeState {
    cascade: Cascade,
    /// (z1, z2) per section.
    z: Vec<[f64; 2]>,
}

impl CascadeState {
    fn at_rest(cascade: Cascade) -> CascadeState {
        let z = vec![[0.0; 2]; cascade.sections.len()];
        CascadeState { cascade, z }
    }

    /// The next output for input `x` (transposed direct form II, which keeps f64
    /// round-off small for poles close to z = 1).
    #[inline]
    fn step(&mut self, x: f64) -> f64 {
        let mut v = x;
        for (s, z) in self.cascade.sections.iter().zip(&mut self.z) {
            let out = s.b[0] * v + z[0];
            z[0] = s.b[1] * v - s.a[0] * out + z[1];
            z[1] = s.b[2] * v - s.a[1] * out;
            v = out;
        }
        v
    }
}

/// Rejects what no metric can be computed from, and returns the sample rate \[Hz\].
fn validate(a: &[f64], dt: f64) -> Result<f64> {
    let fs = sample_rate(dt)?;
    check_record(
        a.len() as u64,
        a.iter().copied().enumerate().find(|(_, v)| !v.is_finite()),
    )?;
    Ok(fs)
}

/// The sample rate \[Hz\] of interval `dt` \[s\], if both are finite and positive.
fn sample_rate(dt: f64) -> Result<f64> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid(
            "comfort.dt",
            dt,
            "a finite sampling interval > 0 s",
        ));
    }
    let fs = 1.0 / dt;
    if !fs.is_finite() {
        return Err(Error::invalid(
            "comfort.dt",
            dt,
            "a sampling interval whose inverse is finite",
        ));
    }
    Ok(fs)
}

/// Rejects a record of `len` samples, or one whose first non-finite sample is `bad`
/// (index, value).
fn check_record(len: u64, bad: Option<(usize, f64)>) -> Result<()> {
    if len < 2 {
        return Err(Error::invalid(
            "comfort.signal",
            format!("{len} samples"),
            "at least 2 samples",
        ));
    }
    if let Some((i, v)) = bad {
        return Err(Error::invalid(
            format!("comfort.signal[{i}]"),
            v,
            "finite accelerations (m/s² or rad/s²)",
        ));
    }
    Ok(())
}

/// Frequency-weighted signal a_w(t) [units of `a`] of `a` [m/s² or rad/s²] sampled every `dt` \[s\].
///
/// The filter starts from rest, so the first second or so carries the start-up transient
/// of the 0.4 Hz band limit.
pub fn weighted(a: &[f64], dt: f64, weighting: Weighting) -> Result<Vec<f64>> {
    let fs = validate(a, dt)?;
    Ok(Cascade::new(&weighting.sections(), fs).run(a))
}

/// NRMM absorbed power \[W\] of the vertical seat acceleration `a` [m/s²] sampled every `dt` \[s\].
///
/// The mean of the squared output of the NRMM filter driven by the acceleration in ft/s²,
/// so a sinusoid of RMS A [ft/s²] at f gives |H(j2πf)|²·A², e.g. 0.196 W at 4 Hz for A = 1.
pub fn absorbed_power(a: &[f64], dt: f64) -> Result<f64> {
    let fs = validate(a, dt)?;
    let in_feet: Vec<f64> = a.iter().map(|v| v / FOOT).collect();
    let y = Cascade::new(&absorbed_power_sections(), fs).run(&in_feet);
    let p = mean_square(&y);
    finite("absorbed power", p, a.iter().fold(0.0_f64, |m, v| m.max(v.abs())))?;
    Ok(p)
}

/// ISO 2631-1 Annex C reaction to the weighted RMS `a_w` [m/s²], per [`COMFORT_BOUNDS`] [-].
///
/// A NaN level is labelled "extremely uncomfortable", so that it is never taken for comfort.
pub fn comfort_label(a_w: f64) -> &'static str {
    if a_w.is_nan() {
        return COMFORT_LABELS[COMFORT_LABELS.len() - 1];
    }
    let class = COMFORT_BOUNDS.iter().take_while(|&&b| a_w >= b).count();
    COMFORT_LABELS[class]
}

/// ISO 2631-1 and NRMM ride-comfort metrics of one acceleration record.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ComfortMetrics {
    /// Weighted RMS acceleration a_w [m/s²] (whole record).
    pub a_w: f64,
    /// Crest factor: peak |a_w(t)| over a_w [-] (0 for a record that is zero throughout).
    pub crest_factor: f64,
    /// Maximum transient vibration value: largest 1 s running RMS of a_w(t) [m/s²].
    pub mtvv: f64,
    /// Vibration dose value (∫a_w⁴ dt)^{1/4} [m/s^1.75].
    pub vdv: f64,
    /// NATO Reference Mobility Model absorbed power (vertical) \[W\].
    pub absorbed_power: f64,
    /// ISO 2631-1 Annex C comfort label for a_w.
    pub comfort: &'static str,
}

/// Ride-comfort metrics of `a` [m/s² or rad/s²] sampled every `dt` \[s\] under `weighting`.
///
/// The absorbed power is always computed from the unweighted `a` taken as a vertical seat
/// acceleration in m/s²; it means nothing for a horizontal or rotational record. The
/// MTVV uses the preceding 1 s (round(1/dt) samples, at least one) and only full windows,
/// so a record shorter than 1 s gives MTVV = a_w.
pub fn comfort_metrics(a: &[f64], dt: f64, weighting: Weighting) -> Result<ComfortMetrics> {
    let mut meter = ComfortMeter::new(dt, weighting)?;
    for &v in a {
        meter.push(v);
    }
    meter.finish()
}

/// [`comfort_metrics`] computed as the samples arrive, in memory that does not grow with
/// the record: the filter states, running sums and one MTVV window of running energies.
/// A simulation feeds it sample by sample, so an hour-long run keeps no signal history.
///
/// The figures are bit-for-bit those of [`comfort_metrics`] on the whole record: the
/// same operations run in the same order.
#[derive(Debug, Clone)]
pub struct ComfortMeter {
    dt: f64,
    weighting: CascadeState,
    power: CascadeState,
    /// Samples pushed.
    n: u64,
    /// MTVV window in samples, round(MTVV_WINDOW/dt), at least 1.
    window: usize,
    /// Running sum of a_w(t)² (the prefix sum of the MTVV and the a_w sum at once).
    energy: f64,
    /// The last `window` values of `energy`, oldest first once full.
    recent: std::collections::VecDeque<f64>,
    /// Largest energy over `window` consecutive samples so far.
    window_energy: f64,
    peak_weighted: f64,
    sum_fourth: f64,
    power_energy: f64,
    /// Largest |a| pushed, for the overflow message.
    peak_input: f64,
    /// First non-finite sample (index, value).
    bad: Option<(usize, f64)>,
}

impl ComfortMeter {
    /// A meter for samples every `dt` \[s\] weighted by `weighting`; the absorbed power
    /// takes the samples as a vertical seat acceleration in m/s².
    ///
    /// # Errors
    /// [`Error::InvalidValue`] (key `comfort.dt`) unless dt and 1/dt are finite and > 0.
    pub fn new(dt: f64, weighting: Weighting) -> Result<ComfortMeter> {
        let fs = sample_rate(dt)?;
        let window = ((MTVV_WINDOW / dt).round() as usize).max(1);
        Ok(ComfortMeter {
            dt,
            weighting: CascadeState::at_rest(Cascade::new(&weighting.sections(), fs)),
            power: CascadeState::at_rest(Cascade::new(&absorbed_power_sections(), fs)),
            n: 0,
            window,
            energy: 0.0,
            recent: std::collections::VecDeque::with_capacity(window.min(1 << 20) + 1),
            window_energy: 0.0,
            peak_weighted: 0.0,
            sum_fourth: 0.0,
            power_energy: 0.0,
            peak_input: 0.0,
            bad: None,
        })
    }

    /// Adds the next sample \[m/s² or rad/s²\].
    pub fn push(&mut self, a: f64) {
        if !a.is_finite() && self.bad.is_none() {
            self.bad = Some((self.n as usize, a));
        }
        self.peak_input = self.peak_input.max(a.abs());
        // The energy before this sample is the prefix sum that the window starts from.
        self.recent.push_back(self.energy);
        let aw = self.weighting.step(a);
        self.energy += aw * aw;
        self.peak_weighted = self.peak_weighted.max(aw.abs());
        self.sum_fourth += aw.powi(4);
        let p = self.power.step(a / FOOT);
        self.power_energy += p * p;
        self.n += 1;
        if self.recent.len() == self.window {
            let start = self.recent.pop_front().unwrap_or(0.0);
            self.window_energy = self.window_energy.max(self.energy - start);
        }
    }

    /// The metrics of everything pushed.
    ///
    /// # Errors
    /// [`Error::InvalidValue`] for fewer than 2 samples, a non-finite sample (key
    /// `comfort.signal[i]`), or a record large enough to overflow the VDV or the power.
    pub fn finish(&self) -> Result<ComfortMetrics> {
        check_record(self.n, self.bad)?;
        let n = self.n as f64;
        let a_w = (self.energy / n).sqrt();
        let crest_factor = if a_w > 0.0 { self.peak_weighted / a_w } else { 0.0 };
        // A record shorter than the window is one window.
        let (window, energy) = if (self.n as usize) < self.window {
            (self.n as usize, self.energy)
        } else {
            (self.window, self.window_energy)
        };
        let mtvv = (energy / window as f64).sqrt();
        let vdv = (self.sum_fourth * self.dt).powf(0.25);
        finite("vibration dose value", vdv, self.peak_input)?;
        let absorbed_power = self.power_energy / n;
        finite("absorbed power", absorbed_power, self.peak_input)?;
        Ok(ComfortMetrics {
            a_w,
            crest_factor,
            mtvv,
            vdv,
            absorbed_power,
            comfort: comfort_label(a_w),
        })
    }
}

fn mean_square(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64
}

/// Fails when a finite input (largest |a| = `peak`) overflowed on its way to `what`
/// (|a| beyond ~1e75).
fn finite(what: &str, value: f64, peak: f64) -> Result<()> {
    if value.is_finite() {
        return Ok(());
    }
    Err(Error::invalid(
        "comfort.signal",
        format!("peak |a| = {peak:e}"),
        format!("accelerations small enough for the {what} to be finite"),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streaming_meter_gives_the_whole_record_figures_bit_for_bit() {
        // Whole-record reference, written out from the definitions.
        fn reference(a: &[f64], dt: f64, w: Weighting) -> ComfortMetrics {
            let aw = weighted(a, dt, w).unwrap();
            let a_w = mean_square(&aw).sqrt();
            let peak = aw.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let window = ((MTVV_WINDOW / dt).round() as usize).clamp(1, aw.len());
            ComfortMetrics {
                a_w,
                crest_factor: if a_w > 0.0 { peak / a_w } else { 0.0 },
                mtvv: max_running_rms(&aw, window),
                vdv: (aw.iter().map(|v| v.powi(4)).sum::<f64>() * dt).powf(0.25),
                absorbed_power: absorbed_power(a, dt).unwrap(),
                comfort: comfort_label(a_w),
            }
        }
        // A burst in the middle makes the MTVV window matter; the noise is a fixed LCG.
        let mut state = 12345_u64;
        let mut noise = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for (n, dt) in [(3001, 0.01), (50, 0.01), (2, 0.001), (20_000, 0.002)] {
            let a: Vec<f64> = (0..n)
                .map(|k| {
                    let t = k as f64 * dt;
                    let burst = if (t - 0.4 * n as f64 * dt).abs() < 0.5 {
                        3.0
                    } else {
                        0.0
                    };
                    (2.0 * PI * 4.0 * t).sin() + burst * (2.0 * PI * 11.0 * t).sin() + 0.3 * noise()
                })
                .collect();
            for w in [Weighting::Wk, Weighting::Wd, Weighting::We] {
                let want = reference(&a, dt, w);
                let mut meter = ComfortMeter::new(dt, w).unwrap();
                for &v in &a {
                    meter.push(v);
                }
                assert_eq!(meter.finish().unwrap(), want, "{n} samples at {dt} s, {w:?}");
                assert_eq!(comfort_metrics(&a, dt, w).unwrap(), want);
            }
        }
        // The meter refuses what the batch function refuses, with the same key.
        let mut m = ComfortMeter::new(0.01, Weighting::Wk).unwrap();
        m.push(1.0);
        assert!(m.finish().is_err());
        m.push(f64::NAN);
        m.push(2.0);
        match m.finish() {
            Err(Error::InvalidValue { key, .. }) => assert_eq!(key, "comfort.signal[1]"),
            other => panic!("{other:?}"),
        }
        assert!(ComfortMeter::new(0.0, Weighting::Wk).is_err());
    }

    /// Largest RMS over any `window` consecutive samples of `x` (1 ≤ window ≤ x.len()),
    /// from prefix sums of the whole record.
    fn max_running_rms(x: &[f64], window: usize) -> f64 {
        // Prefix sums lose only eps·(total energy) per window, negligible next to the largest
        // window's energy, which is the one that is reported.
        let mut prefix = Vec::with_capacity(x.len() + 1);
        prefix.push(0.0);
        let mut sum = 0.0;
        for v in x {
            sum += v * v;
            prefix.push(sum);
        }
        let best = prefix
            .iter()
            .zip(&prefix[window..])
            .map(|(lo, hi)| hi - lo)
            .fold(0.0_f64, f64::max);
        (best / window as f64).sqrt()
    }

    /// ISO 2631-1:1997 Table 3 at the nominal one-third-octave band centres [Hz, ×1000].
    const TABLE3_WK: [(f64, f64); 23] = [
        (0.5, 418.0),
        (0.63, 459.0),
        (0.8, 477.0),
        (1.0, 482.0),
        (1.25, 484.0),
        (1.6, 494.0),
        (2.0, 531.0),
        (2.5, 631.0),
        (3.15, 804.0),
        (4.0, 967.0),
        (5.0, 1039.0),
        (6.3, 1054.0),
        (8.0, 1036.0),
        (10.0, 988.0),
        (12.5, 902.0),
        (16.0, 768.0),
        (20.0, 636.0),
        (25.0, 513.0),
        (31.5, 405.0),
        (40.0, 314.0),
        (50.0, 246.0),
        (63.0, 186.0),
        (80.0, 132.0),
    ];
    /// As [`TABLE3_WK`] for W_d, except 10 Hz: the table prints 212, which its own
    /// neighbours (253 at 8 Hz, 161 at 12.5 Hz, both following 2/f) and Annex A
    /// contradict; Annex A gives 201.7 there, used here.
    const TABLE3_WD: [(f64, f64); 23] = [
        (0.5, 853.0),
        (0.63, 944.0),
        (0.8, 992.0),
        (1.0, 1011.0),
        (1.25, 1008.0),
        (1.6, 968.0),
        (2.0, 890.0),
        (2.5, 776.0),
        (3.15, 642.0),
        (4.0, 512.0),
        (5.0, 409.0),
        (6.3, 323.0),
        (8.0, 253.0),
        (10.0, 202.0),
        (12.5, 161.0),
        (16.0, 125.0),
        (20.0, 100.0),
        (25.0, 80.0),
        (31.5, 63.2),
        (40.0, 49.4),
        (50.0, 38.8),
        (63.0, 29.5),
        (80.0, 21.1),
    ];

    fn max_table_deviation(w: Weighting, table: &[(f64, f64)]) -> f64 {
        table
            .iter()
            .map(|&(f, g)| (w.gain(f) / (g / 1000.0) - 1.0).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn analog_weightings_match_iso_2631_table_3() {
        let wk = max_table_deviation(Weighting::Wk, &TABLE3_WK);
        let wd = max_table_deviation(Weighting::Wd, &TABLE3_WD);
        assert!(wk < 0.01, "W_k deviates {:.2} %", 100.0 * wk);
        assert!(wd < 0.01, "W_d deviates {:.2} %", 100.0 * wd);
        // The printed 10 Hz W_d value really is off, not the filter.
        let printed = 0.212;
        assert!(Weighting::Wd.gain(10.0) / printed < 0.96);
    }

    #[test]
    fn analog_weightings_match_the_issue_anchors() {
        let anchors = [
            (Weighting::Wk, 1.0, 0.482),
            (Weighting::Wk, 2.0, 0.531),
            (Weighting::Wk, 4.0, 0.967),
            (Weighting::Wk, 8.0, 1.036),
            (Weighting::Wk, 16.0, 0.769),
            (Weighting::Wk, 31.5, 0.405),
            (Weighting::Wd, 1.0, 1.011),
            (Weighting::Wd, 4.0, 0.512),
            (Weighting::Wd, 8.0, 0.253),
        ];
        for (w, f, g) in anchors {
            let got = w.gain(f);
            assert!(
                (got / g - 1.0).abs() < 0.01,
                "{} at {f} Hz: {got}, expected {g}",
                w.name()
            );
        }
    }

    #[test]
    fn weightings_have_the_annex_a_asymptotes() {
        // Far below the band W_k and W_d share the high pass and differ by the upward
        // step's (f5/f6)²; at f = f3 = f4 the transition is Q4·√2, times the band limits.
        let step = (2.37_f64 / 3.35).powi(2);
        assert!((Weighting::Wk.gain(0.04) / Weighting::Wd.gain(0.04) / step - 1.0).abs() < 1e-3);
        let at_f4 =
            |f: f64| 0.63 * SQRT_2 / (1.0 + (0.4 / f).powi(4)).sqrt() / (1.0 + (f / 100.0).powi(4)).sqrt();
        assert!((Weighting::We.gain(1.0) / at_f4(1.0) - 1.0).abs() < 1e-9);
        assert!((Weighting::Wd.gain(2.0) / at_f4(2.0) - 1.0).abs() < 1e-9);
        assert_eq!(Weighting::Wk.gain(0.0), 0.0);
    }

    /// Complex response of the digital cascade at f \[Hz\] for sample rate fs \[Hz\].
    fn digital_response(c: &Cascade, f: f64, fs: f64) -> (f64, f64) {
        let w = 2.0 * PI * f / fs;
        let eval = |p: [f64; 3]| {
            let re = p[0] + p[1] * w.cos() + p[2] * (2.0 * w).cos();
            let im = -(p[1] * w.sin() + p[2] * (2.0 * w).sin());
            (re, im)
        };
        let mul = |x: (f64, f64), y: (f64, f64)| (x.0 * y.0 - x.1 * y.1, x.0 * y.1 + x.1 * y.0);
        let div = |x: (f64, f64), y: (f64, f64)| {
            let d = y.0 * y.0 + y.1 * y.1;
            ((x.0 * y.0 + x.1 * y.1) / d, (x.1 * y.0 - x.0 * y.1) / d)
        };
        c.sections.iter().fold((1.0, 0.0), |h, s| {
            mul(h, div(eval(s.b), eval([1.0, s.a[0], s.a[1]])))
        })
    }

    #[test]
    fn digital_weightings_follow_the_analog_at_any_rate() {
        for fs in [
            50.0, 64.0, 100.0, 128.0, 200.0, 250.0, 256.0, 400.0, 1000.0, 2048.0, 10_000.0,
        ] {
            for w in [Weighting::Wk, Weighting::Wd, Weighting::We] {
                let c = Cascade::new(&w.sections(), fs);
                for &(f, _) in TABLE3_WK.iter().filter(|(f, _)| *f <= 0.25 * fs) {
                    let (re, im) = digital_response(&c, f, fs);
                    let err = re.hypot(im) / w.gain(f) - 1.0;
                    assert!(
                        err.abs() < 0.005,
                        "{} fs {fs} f {f}: {:.3} %",
                        w.name(),
                        100.0 * err
                    );
                }
            }
            let c = Cascade::new(&absorbed_power_sections(), fs);
            for f in [0.5, 1.0, 2.0, 4.0, 8.0, 16.0]
                .into_iter()
                .filter(|f| *f <= 0.25 * fs)
            {
                let (re, im) = digital_response(&c, f, fs);
                let err = re.hypot(im) / analog_absorbed_gain(f) - 1.0;
                assert!(
                    err.abs() < 0.005,
                    "absorbed power fs {fs} f {f}: {:.3} %",
                    100.0 * err
                );
            }
        }
    }

    #[test]
    fn digital_sections_are_stable_and_finite_from_1_hz_to_100_khz() {
        let mut fs = 1.0;
        while fs <= 1.0e5 {
            let mut all = Weighting::Wk.sections();
            all.extend(absorbed_power_sections());
            for s in Cascade::new(&all, fs).sections {
                assert!(s.b.iter().chain(&s.a).all(|c| c.is_finite()), "fs {fs}: {s:?}");
                // Both roots of z² + a1 z + a2 inside the unit circle.
                assert!(
                    s.a[1].abs() < 1.0 && s.a[0].abs() < 1.0 + s.a[1],
                    "fs {fs}: {s:?}"
                );
            }
            fs *= 1.37;
        }
    }

    fn analog_absorbed_gain(f: f64) -> f64 {
        let w = 2.0 * PI * f;
        absorbed_power_sections()
            .iter()
            .map(|s| s.gain2(w))
            .product::<f64>()
            .sqrt()
    }

    fn sine(amplitude: f64, f: f64, fs: f64, duration: f64) -> Vec<f64> {
        let n = (duration * fs).round() as usize;
        (0..n)
            .map(|i| amplitude * (2.0 * PI * f * i as f64 / fs).sin())
            .collect()
    }

    #[test]
    fn sinusoid_metrics_have_their_closed_forms() {
        // A sine switched on at t = 0 rings the weighting (W_e at 2 Hz peaks 29 % above
        // steady state in the first second), which is real but not what is tested here:
        // the envelope rises as sin² over the first `fade` seconds, slowly enough to
        // excite no start-up transient, and the closed forms below integrate it.
        let (fs, duration, fade, amplitude) = (1000.0, 100.0, 10.0, 1.3);
        for (w, f) in [
            (Weighting::Wk, 1.0),
            (Weighting::Wk, 4.0),
            (Weighting::Wk, 8.0),
            (Weighting::Wk, 16.0),
            (Weighting::Wd, 1.0),
            (Weighting::Wd, 4.0),
            (Weighting::We, 2.0),
        ] {
            let a: Vec<f64> = sine(amplitude, f, fs, duration)
                .iter()
                .enumerate()
                .map(|(i, v)| v * (0.5 * PI * (i as f64 / fs / fade).min(1.0)).sin().powi(2))
                .collect();
            let m = comfort_metrics(&a, 1.0 / fs, w).unwrap();
            let peak = w.gain(f) * amplitude;
            // ∫ envelope² dt and ∫ envelope⁴ dt: ∫₀¹ sin⁴(πu/2) du = 3/8, ∫₀¹ sin⁸ = 35/128.
            let e2 = duration - fade + 3.0 / 8.0 * fade;
            let e4 = duration - fade + 35.0 / 128.0 * fade;
            let rms = peak * (e2 / duration / 2.0).sqrt();
            let vdv = peak * (3.0 / 8.0 * e4).powf(0.25);
            let steady = peak / SQRT_2;
            let tag = format!("{} {f} Hz", w.name());
            assert!((m.a_w / rms - 1.0).abs() < 0.01, "{tag}: a_w {} vs {rms}", m.a_w);
            assert!((m.vdv / vdv - 1.0).abs() < 0.01, "{tag}: vdv {} vs {vdv}", m.vdv);
            assert!(
                (m.mtvv / steady - 1.0).abs() < 0.01,
                "{tag}: mtvv {} vs {steady}",
                m.mtvv
            );
            let crest = peak / rms;
            assert!(
                (m.crest_factor / crest - 1.0).abs() < 0.02,
                "{tag}: crest {} vs {crest}",
                m.crest_factor
            );
            assert_eq!(m.comfort, comfort_label(m.a_w));
        }
    }

    #[test]
    fn switched_on_sinusoid_keeps_a_w_and_vdv() {
        // Over 100 s the start-up transient is worth < 0.5 % of a_w and VDV.
        let (fs, duration, amplitude) = (1000.0, 100.0, 1.3);
        for (w, f) in [(Weighting::Wk, 4.0), (Weighting::Wd, 1.0), (Weighting::We, 2.0)] {
            let a = sine(amplitude, f, fs, duration);
            let m = comfort_metrics(&a, 1.0 / fs, w).unwrap();
            let g = w.gain(f);
            let rms = g * amplitude / SQRT_2;
            let vdv = (3.0 / 8.0 * duration).powf(0.25) * g * amplitude;
            assert!(
                (m.a_w / rms - 1.0).abs() < 0.005,
                "{}: a_w {} vs {rms}",
                w.name(),
                m.a_w
            );
            assert!(
                (m.vdv / vdv - 1.0).abs() < 0.005,
                "{}: vdv {} vs {vdv}",
                w.name(),
                m.vdv
            );
            // Steady state alone, after 10 s: crest √2.
            let aw = weighted(&a, 1.0 / fs, w).unwrap();
            let tail = &aw[10_000..];
            let peak = tail.iter().fold(0.0_f64, |p, v| p.max(v.abs()));
            let crest = peak / mean_square(tail).sqrt();
            assert!((crest / SQRT_2 - 1.0).abs() < 0.02, "{}: crest {crest}", w.name());
        }
    }

    #[test]
    fn absorbed_power_of_a_one_foot_per_s2_rms_sinusoid() {
        // Convention: power = mean(output²), so RMS 1 ft/s² at f gives |H(j2πf)|² W.
        let fs = 1000.0;
        for (f, expected) in [(2.0, 0.0382), (4.0, 0.196), (8.0, 0.079)] {
            let a = sine(SQRT_2 * FOOT, f, fs, 100.0);
            let p = absorbed_power(&a, 1.0 / fs).unwrap();
            assert!((p / expected - 1.0).abs() < 0.02, "{f} Hz: {p} W vs {expected} W");
            let analog = analog_absorbed_gain(f).powi(2);
            assert!(
                (p / analog - 1.0).abs() < 0.005,
                "{f} Hz: {p} W vs analog {analog} W"
            );
        }
    }

    /// 0.7, 2.3, 5.1, 11.3 and 19.7 Hz, none harmonic of another, sampled at `fs`.
    fn multitone(fs: f64) -> Vec<f64> {
        let tones = [
            (0.5, 0.7, 0.3),
            (0.8, 2.3, 1.1),
            (1.0, 5.1, 2.0),
            (0.6, 11.3, 0.4),
            (0.4, 19.7, 1.7),
        ];
        let n = (60.0 * fs) as usize;
        (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                tones
                    .iter()
                    .map(|(a, f, p)| a * (2.0 * PI * f * t + p).sin())
                    .sum()
            })
            .collect()
    }

    #[test]
    fn metrics_do_not_depend_on_the_sample_rate() {
        let (slow, fast) = (multitone(100.0), multitone(1000.0));
        for w in [Weighting::Wk, Weighting::Wd, Weighting::We] {
            let a = comfort_metrics(&slow, 0.01, w).unwrap();
            let b = comfort_metrics(&fast, 0.001, w).unwrap();
            for (what, x, y) in [
                ("a_w", a.a_w, b.a_w),
                ("vdv", a.vdv, b.vdv),
                ("mtvv", a.mtvv, b.mtvv),
                ("absorbed power", a.absorbed_power, b.absorbed_power),
            ] {
                assert!(
                    (x / y - 1.0).abs() < 0.01,
                    "{} {what}: {x} at 100 Hz, {y} at 1 kHz",
                    w.name()
                );
            }
        }
    }

    #[test]
    fn labels_change_at_the_documented_bounds() {
        assert_eq!(comfort_label(0.0), "not uncomfortable");
        assert_eq!(comfort_label(0.3149), "not uncomfortable");
        for (i, &b) in COMFORT_BOUNDS.iter().enumerate() {
            assert_eq!(comfort_label(b * (1.0 - 1e-9)), COMFORT_LABELS[i]);
            assert_eq!(comfort_label(b), COMFORT_LABELS[i + 1]);
        }
        assert_eq!(comfort_label(0.4), "a little uncomfortable");
        assert_eq!(comfort_label(0.7), "fairly uncomfortable");
        assert_eq!(comfort_label(1.2), "uncomfortable");
        assert_eq!(comfort_label(2.0), "very uncomfortable");
        assert_eq!(comfort_label(10.0), "extremely uncomfortable");
        assert_eq!(comfort_label(f64::NAN), "extremely uncomfortable");
        // Each bound is the geometric mean of the two overlapping Annex C ranges.
        let overlaps = [(0.5, 0.63), (0.8, 1.0), (1.25, 1.6), (2.0, 2.5)];
        for (b, (lo, hi)) in COMFORT_BOUNDS[1..].iter().zip(overlaps) {
            assert!((b / f64::sqrt(lo * hi) - 1.0).abs() < 1e-4);
        }
    }

    #[test]
    fn bad_input_is_rejected_with_its_key() {
        let key = |r: Result<ComfortMetrics>| match r {
            Err(Error::InvalidValue { key, .. }) => key,
            other => panic!("expected InvalidValue, got {other:?}"),
        };
        let ok = [0.0, 1.0, 0.0];
        assert_eq!(key(comfort_metrics(&[], 0.01, Weighting::Wk)), "comfort.signal");
        assert_eq!(
            key(comfort_metrics(&[1.0], 0.01, Weighting::Wk)),
            "comfort.signal"
        );
        assert_eq!(
            key(comfort_metrics(&[0.0, f64::NAN], 0.01, Weighting::Wk)),
            "comfort.signal[1]"
        );
        assert_eq!(
            key(comfort_metrics(&[f64::INFINITY, 0.0], 0.01, Weighting::Wd)),
            "comfort.signal[0]"
        );
        for dt in [0.0, -0.01, f64::NAN, f64::INFINITY, 1e-320] {
            assert_eq!(
                key(comfort_metrics(&ok, dt, Weighting::We)),
                "comfort.dt",
                "dt = {dt}"
            );
        }
        assert!(weighted(&[], 0.01, Weighting::Wk).is_err());
        assert!(absorbed_power(&ok, -1.0).is_err());
        assert_eq!(
            key(comfort_metrics(&[1e200, -1e200], 0.01, Weighting::Wk)),
            "comfort.signal"
        );
    }

    #[test]
    fn short_and_silent_records() {
        let fs = 1000.0;
        let a = sine(1.0, 6.0, fs, 0.5);
        let m = comfort_metrics(&a, 1.0 / fs, Weighting::Wk).unwrap();
        assert!((m.mtvv - m.a_w).abs() < 1e-12 * m.a_w, "{m:?}");
        let z = comfort_metrics(&[0.0; 10], 0.01, Weighting::Wk).unwrap();
        assert_eq!(
            (z.a_w, z.crest_factor, z.mtvv, z.vdv, z.absorbed_power),
            (0.0, 0.0, 0.0, 0.0, 0.0)
        );
        assert_eq!(z.comfort, "not uncomfortable");
    }

    #[test]
    fn mtvv_picks_the_loudest_second() {
        // 10 s of 4 Hz at amplitude 1 with 2 s at amplitude 3 in the middle.
        let fs = 500.0;
        let a: Vec<f64> = (0..5000)
            .map(|i| {
                let t = i as f64 / fs;
                let amp = if (4.0..6.0).contains(&t) { 3.0 } else { 1.0 };
                amp * (2.0 * PI * 4.0 * t).sin()
            })
            .collect();
        let m = comfort_metrics(&a, 1.0 / fs, Weighting::Wk).unwrap();
        let loud = Weighting::Wk.gain(4.0) * 3.0 / SQRT_2;
        assert!((m.mtvv / loud - 1.0).abs() < 0.01, "{} vs {loud}", m.mtvv);
        assert!(m.mtvv > 1.5 * m.a_w);
    }
}
