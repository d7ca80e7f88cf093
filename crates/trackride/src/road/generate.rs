//! Random roads on a grid: the Ornstein–Uhlenbeck process's exact update and ISO 8608
//! harmonic superposition, both seeded so that one seed gives the same bits everywhere.

use std::f64::consts::PI;

use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64Mcg;
use realfft::num_complex::Complex;
use realfft::RealFftPlanner;

use super::*;

/// Exact discretisation of the Ornstein–Uhlenbeck process on X_k = k·dx, k = 0..n, from
/// z[0] = 0 (no Euler error whatever dx is).
pub(super) fn ou_grid(rho: f64, sigma: f64, seed: u64, dx: f64, n: usize) -> Vec<f64> {
    let a = (-rho * dx).exp();
    // 1 − e^{−2ρdx} via expm1: a fine grid would otherwise lose digits to cancellation.
    let b = sigma * (-(-2.0 * rho * dx).exp_m1()).sqrt();
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut z = Vec::with_capacity(n);
    let mut zk = 0.0;
    z.push(zk);
    for _ in 1..n {
        let xi: f64 = rng.sample(StandardNormal);
        zk = a * zk + b * xi;
        z.push(zk);
    }
    z
}

/// One harmonic of the ISO road: FFT bin k (frequency k/L), amplitude \[m\], phase \[rad\].
#[derive(Debug, Clone, Copy)]
pub(super) struct Harmonic {
    pub(super) bin: usize,
    pub(super) amplitude: f64,
    pub(super) phase: f64,
}

/// Harmonics of an ISO 8608 road of FFT period `period` \[m\] with bins below `nyquist_bin`.
///
/// Bin k stands for the band [(k − ½)/L, (k + ½)/L]; its variance a²/2 is the class PSD
/// integrated over that band clipped to [n_min, n_max]. This tends to the textbook
/// a = sqrt(2·G_d(n_k)·Δn) as Δn → 0, but makes the total variance exactly
/// G_d(n0)·n0²·(1/n_min − 1/n_max) for any period: with the minimum 100 m period the
/// point rule would overstate it by some 60 %, as G_d changes fourfold between the first
/// two bins. Phases are drawn in order of increasing k, uniform in [0, 2π).
pub(super) fn iso8608_harmonics(
    class: IsoClass,
    seed: u64,
    period: f64,
    nyquist_bin: usize,
) -> Vec<Harmonic> {
    let c = class.reference_psd() * ISO_N0 * ISO_N0; // G_d(n) = c / n²
    let k_lo = (ISO_N_MIN * period + 0.5).floor().max(1.0) as usize;
    let k_hi = ((ISO_N_MAX * period + 0.5).floor() as usize).min(nyquist_bin.saturating_sub(1));
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let mut out = Vec::with_capacity(k_hi.saturating_sub(k_lo) + 1);
    for k in k_lo..=k_hi {
        let lo = ((k as f64 - 0.5) / period).max(ISO_N_MIN);
        let hi = ((k as f64 + 0.5) / period).min(ISO_N_MAX);
        let phase = rng.random::<f64>() * TAU;
        if hi > lo {
            let variance = c * (1.0 / lo - 1.0 / hi);
            out.push(Harmonic {
                bin: k,
                amplitude: (2.0 * variance).sqrt(),
                phase,
            });
        }
    }
    out
}

/// Period \[m\] and FFT size of the ISO road: N = 2^p nodes of exactly dx, period N·dx ≥
/// max(length + margin, 100 m).
pub(super) fn iso8608_period(dx: f64, length: f64) -> Result<(f64, usize)> {
    let required = (length + ISO_PERIOD_MARGIN).max(ISO_MIN_PERIOD);
    let cells = (required / dx).ceil();
    if cells > MAX_GRID_POINTS as f64 {
        return Err(Error::invalid(
            "road.length",
            length,
            format!("at most {MAX_GRID_POINTS} grid points of dx = {dx} m: shorten the run or coarsen dx"),
        ));
    }
    let n = (cells as usize).next_power_of_two();
    Ok((n as f64 * dx, n))
}

/// ISO 8608 road on X_k = k·dx over [0, length], unfaded and the full period, for tests.
pub(super) fn iso8608_unfaded(class: IsoClass, seed: u64, dx: f64, length: f64) -> Result<Vec<f64>> {
    let (period, n) = iso8608_period(dx, length)?;
    let mut spectrum = vec![Complex::new(0.0, 0.0); n / 2 + 1];
    for h in iso8608_harmonics(class, seed, period, n / 2) {
        // realfft's inverse is unnormalised: x_j = Σ_k X_k e^{+2πi kj/N} over the full
        // Hermitian spectrum, so bin k with X_k = (a/2)e^{iφ} yields a·cos(2πkj/N + φ).
        spectrum[h.bin] = Complex::from_polar(0.5 * h.amplitude, h.phase);
    }
    let mut z = vec![0.0; n];
    RealFftPlanner::<f64>::new()
        .plan_fft_inverse(n)
        .process(&mut spectrum, &mut z)
        .map_err(|e| Error::invalid("road.iso8608", e, "an inverse FFT that succeeds"))?;
    Ok(z)
}

/// ISO 8608 road on X_k = k·dx over [0, length], faded in over the first 5 m.
pub(super) fn iso8608_grid(class: IsoClass, seed: u64, dx: f64, length: f64) -> Result<Vec<f64>> {
    let keep = grid_points(length, dx)?;
    let mut z = iso8608_unfaded(class, seed, dx, length)?;
    z.truncate(keep);
    for (k, zk) in z.iter_mut().enumerate() {
        let x = k as f64 * dx;
        if x >= ISO_FADE_LENGTH {
            break;
        }
        *zk *= 0.5 * (1.0 - (PI * x / ISO_FADE_LENGTH).cos());
    }
    Ok(z)
}
