//! `trackride damper fit`: damper identification from rig records.

use std::path::Path;

use anyhow::{Context, Result};
use serde_json::json;
use trackride::bench::{run_test, GasForce, RigTest};
use trackride::identify::{
    analyse, fit as fit_records, to_shock_absorber_toml, GasForceOption, MeasuredRecord,
};
use trackride::{ShockAbsorber, Vehicle};

use crate::common::{input_error, load_vehicle, read_numeric_csv, write_json};
use crate::damper_cmd::{peak_lines, FitArgs};
use crate::output::Staging;
use crate::plot::{write_chart, Series};
use crate::VehicleArgs;

/// One loop to draw: label, displacement [mm], velocity [m/s], force [kN].
type Loop = (String, Vec<f64>, Vec<f64>, Vec<f64>);

/// A column found in a record's header, with the factor to SI.
struct Column {
    index: usize,
    name: String,
    scale: f64,
}

fn find_column(
    headers: &csv::StringRecord,
    path: &str,
    quantity: &str,
    units: &[(&str, f64)],
) -> Result<Column> {
    for (i, h) in headers.iter().enumerate() {
        let h_lower = h.trim().to_ascii_lowercase();
        for (suffix, scale) in units {
            let want = if suffix.is_empty() {
                quantity.to_owned()
            } else {
                format!("{quantity}_{suffix}")
            };
            if h_lower == want {
                return Ok(Column {
                    index: i,
                    name: h.trim().to_owned(),
                    scale: *scale,
                });
            }
        }
    }
    let names: Vec<String> = units
        .iter()
        .map(|(s, _)| {
            if s.is_empty() {
                quantity.to_owned()
            } else {
                format!("{quantity}_{s}")
            }
        })
        .collect();
    Err(input_error(format!(
        "{path}: missing column `{quantity}` (accepted: {}; header is {})",
        names.join(", "),
        headers.iter().collect::<Vec<_>>().join(",")
    )))
}

/// Reads one record; returns it with a note of the columns and units used.
fn read_record(path: &Path) -> Result<(MeasuredRecord, String)> {
    let name = path.display().to_string();
    let mut found: Vec<Column> = Vec::new();
    let cols = read_numeric_csv(path, |headers| {
        let t = find_column(headers, &name, "t", &[("", 1.0), ("s", 1.0), ("ms", 1e-3)])
            .or_else(|_| find_column(headers, &name, "time", &[("", 1.0), ("s", 1.0), ("ms", 1e-3)]))?;
        let x = find_column(
            headers,
            &name,
            "displacement",
            &[("", 1.0), ("m", 1.0), ("cm", 1e-2), ("mm", 1e-3)],
        )?;
        let f = find_column(headers, &name, "force", &[("", 1.0), ("n", 1.0), ("kn", 1e3)])?;
        found = vec![t, x, f];
        Ok(found.iter().map(|c| (c.index, c.name.clone())).collect())
    })?;
    let scaled: Vec<Vec<f64>> = cols
        .into_iter()
        .zip(&found)
        .map(|(v, c)| v.into_iter().map(|x| x * c.scale).collect())
        .collect();
    let note = found
        .iter()
        .map(|c| format!("{} [×{}]", c.name, c.scale))
        .collect::<Vec<_>>()
        .join(", ");
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or(name);
    let mut it = scaled.into_iter();
    let (t, displacement, force) = (
        it.next().unwrap_or_default(),
        it.next().unwrap_or_default(),
        it.next().unwrap_or_default(),
    );
    Ok((
        MeasuredRecord {
            name: stem,
            t,
            displacement,
            force,
        },
        note,
    ))
}

fn gas_option(text: &str) -> Result<GasForceOption> {
    if text.eq_ignore_ascii_case("auto") {
        return Ok(GasForceOption::Auto);
    }
    let n = text.trim().trim_end_matches('N').trim();
    match n.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(GasForceOption::Known(v)),
        _ => Err(input_error(format!(
            "--gas-force {text}: `auto` or a force in N, e.g. -250"
        ))),
    }
}

pub fn fit(a: &FitArgs) -> Result<()> {
    let gas = gas_option(&a.gas_force)?;
    if !(a.frequency.is_finite() && a.frequency > 0.0) {
        return Err(input_error(format!(
            "--frequency {}: a frequency > 0 Hz",
            a.frequency
        )));
    }
    if !["table", "bilinear", "series", "linear"].contains(&a.model.as_str()) {
        return Err(input_error(format!(
            "--model {}: one of table, bilinear, series, linear",
            a.model
        )));
    }
    let vehicle = load_vehicle(&VehicleArgs {
        vehicle: a.vehicle.clone(),
        set: Vec::new(),
    })?;
    let mut analyses = Vec::new();
    let mut notes = Vec::new();
    for path in &a.records {
        let (rec, note) = read_record(path)?;
        let an = analyse(&rec, gas).map_err(|e| input_error(format!("{}: {e}", path.display())))?;
        notes.push((path.display().to_string(), note));
        analyses.push(an);
    }
    let fitted = fit_records(&analyses, a.frequency).map_err(|e| match e.is_input_error() {
        true => input_error(format!("damper fit: {e}")),
        false => anyhow::Error::new(e),
    })?;
    let section = to_shock_absorber_toml(&fitted, &a.model).map_err(anyhow::Error::new)?;
    let fitted_vehicle = vehicle_with_section(&vehicle, &section)?;

    let staging = Staging::new(&a.out.dir("damper-fit"))?;
    std::fs::write(staging.path("damper.toml"), &section).context("cannot write damper.toml")?;
    for m in ["table", "bilinear", "series", "linear"] {
        let text = to_shock_absorber_toml(&fitted, m).map_err(anyhow::Error::new)?;
        std::fs::write(staging.path(&format!("damper_{m}.toml")), text)?;
    }
    std::fs::write(staging.path("vehicle_fitted.toml"), fitted_vehicle.to_toml())?;
    let summary = json!({
        "records": notes.iter().map(|(p, n)| json!({"file": p, "columns": n})).collect::<Vec<_>>(),
        "gas_force_option": a.gas_force,
        "gas_force": fitted.gas_force,
        "gas_rate_n_per_m": fitted.gas_rate,
        "bilinear": {"compression": fitted.bilinear.0, "rebound": fitted.bilinear.1},
        "average_coefficient": fitted.average_coefficient,
        "trend_frequency_hz": fitted.trend_frequency,
        "series": {
            "stiffness_rebound": fitted.series.stiffness_rebound,
            "stiffness_compression": fitted.series.stiffness_compression,
        },
        "fit": &fitted,
        "per_record": analyses.iter().map(|an| json!({
            "name": an.name, "frequency_hz": an.frequency, "amplitude_m": an.amplitude,
            "gas_force": an.gas_force, "cycles": an.cycles, "peaks": an.peaks,
        })).collect::<Vec<_>>(),
    });
    write_json(&staging.path("summary.json"), &summary)?;
    write_fit_plots(&staging, &analyses, &fitted)?;
    let out = staging.commit()?;
    if a.out.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        for (p, n) in &notes {
            println!("read {p}: {n}");
        }
        println!(
            "{} records, gas force removed {:.0} N (mean)",
            analyses.len(),
            fitted.gas_force
        );
        println!(
            "bilinear: compression {:.0} N·s/m, rebound {:.0} N·s/m",
            fitted.bilinear.0, fitted.bilinear.1
        );
        println!(
            "average damping coefficient at {:.2} Hz (trend line of peak force against peak velocity): {:.0} N·s/m",
            fitted.trend_frequency, fitted.average_coefficient
        );
        println!(
            "series model: stiffness rebound {:.3e} N/m, compression {:.3e} N/m",
            fitted.series.stiffness_rebound, fitted.series.stiffness_compression
        );
        println!("  record              f[Hz]  A[mm]   rms table[N]  rms series[N]");
        for r in &fitted.residuals {
            println!(
                "  {:<18} {:5.2}  {:5.1}   {:12.1}  {:13.1}",
                r.name,
                r.frequency,
                r.amplitude * 1e3,
                r.rms_table,
                r.rms_series
            );
        }
        println!(
            "wrote {}/ (damper.toml [{}], damper_*.toml, vehicle_fitted.toml, summary.json, *.svg)",
            out.display(),
            a.model
        );
    }
    Ok(())
}

/// The vehicle with its damper characteristic replaced by the fitted one; the stations
/// and the installation ratio stay the vehicle's.
fn vehicle_with_section(vehicle: &Vehicle, section: &str) -> Result<Vehicle> {
    let fitted: toml::Table = section.parse().context("fitted section")?;
    let mut doc: toml::Table = vehicle.to_toml().parse().context("vehicle")?;
    let mut sa = fitted
        .get("shock_absorber")
        .and_then(|v| v.as_table())
        .cloned()
        .unwrap_or_default();
    if let Some(old) = doc.get("shock_absorber").and_then(|v| v.as_table()) {
        for key in ["wheels", "ratio"] {
            if let Some(v) = old.get(key) {
                sa.insert(key.into(), v.clone());
            }
        }
    }
    doc.insert("shock_absorber".into(), toml::Value::Table(sa));
    Vehicle::from_toml(&toml::to_string(&doc)?, &[])
        .map_err(|e| anyhow::anyhow!("fitted vehicle is invalid: {e}"))
}

fn write_fit_plots(
    staging: &Staging,
    analyses: &[trackride::identify::RecordAnalysis],
    fitted: &trackride::identify::DamperFit,
) -> Result<()> {
    let mut freqs: Vec<f64> = analyses
        .iter()
        .map(|a| (a.frequency * 100.0).round() / 100.0)
        .collect();
    freqs.sort_by(f64::total_cmp);
    freqs.dedup();
    let series_model = ShockAbsorber::Series(fitted.series.clone());
    for &f in &freqs {
        let group: Vec<_> = analyses
            .iter()
            .filter(|a| ((a.frequency * 100.0).round() / 100.0) == f)
            .collect();
        // Measured hydraulic force and the series model driven with the same stroke.
        let mut data: Vec<Loop> = Vec::new();
        let mut model: Vec<Loop> = Vec::new();
        for an in &group {
            let label = format!("{:.0} mm", an.amplitude * 1e3);
            data.push((
                format!("{label} measured"),
                an.displacement.iter().map(|x| (x - an.offset) * 1e3).collect(),
                an.velocity.clone(),
                an.hydraulic_force.iter().map(|v| v * 1e-3).collect(),
            ));
            let rec = run_test(
                &series_model,
                &RigTest::new(an.frequency, an.amplitude),
                GasForce::default(),
            )
            .map_err(anyhow::Error::new)?;
            model.push((
                format!("{label} series model"),
                rec.displacement.iter().map(|x| x * 1e3).collect(),
                rec.velocity.clone(),
                rec.force.iter().map(|v| v * 1e-3).collect(),
            ));
        }
        // About 48 markers per loop: enough to compare, few enough to see the model line.
        let thin = |v: &[f64]| {
            let step = (v.len() / 48).max(1);
            v.iter().step_by(step).copied().collect::<Vec<f64>>()
        };
        let thinned: Vec<Loop> = data
            .iter()
            .map(|(l, x, v, f)| (l.clone(), thin(x), thin(v), thin(f)))
            .collect();
        let mut fd: Vec<Series> = Vec::new();
        let mut fv: Vec<Series> = Vec::new();
        for (l, x, v, force) in &thinned {
            fd.push(Series::points(l.as_str(), x, force));
            fv.push(Series::points(l.as_str(), v, force));
        }
        for (l, x, v, force) in &model {
            fd.push(Series::line(l.as_str(), x, force));
            fv.push(Series::line(l.as_str(), v, force));
        }
        write_chart(
            &staging.path(&format!("fit_force_displacement_{f}hz.svg")),
            &format!("{f} Hz: measured (gas force removed, markers) and fitted series model (lines)"),
            "displacement [mm] (rebound +)",
            "force [kN] (rebound +)",
            &fd,
        )?;
        write_chart(
            &staging.path(&format!("fit_force_velocity_{f}hz.svg")),
            &format!("{f} Hz: measured (gas force removed, markers) and fitted series model (lines)"),
            "velocity [m/s] (rebound +)",
            "force [kN] (rebound +)",
            &fv,
        )?;
    }
    // Peak force against peak velocity per frequency, with the fitted table.
    let peaks: Vec<_> = analyses.iter().map(|a| a.peaks).collect();
    let pts = peak_lines(&freqs, &peaks, " measured");
    let vmax = analyses
        .iter()
        .map(|a| {
            a.peaks
                .peak_velocity_rebound
                .max(-a.peaks.peak_velocity_compression)
        })
        .fold(0.0, f64::max);
    let vs: Vec<f64> = (0..=200).map(|k| -vmax + 2.0 * vmax * k as f64 / 200.0).collect();
    let table: Vec<f64> = vs.iter().map(|&v| fitted.table.force(v) * 1e-3).collect();
    let trend: Vec<f64> = vs
        .iter()
        .map(|&v| fitted.average_coefficient * v * 1e-3)
        .collect();
    let mut series: Vec<Series> = pts
        .iter()
        .map(|(l, v, f)| Series::points(l.as_str(), v, f))
        .collect();
    series.push(Series::line("fitted table", &vs, &table));
    let trend_label = format!(
        "trend at {:.1} Hz: {:.0} N·s/m",
        fitted.trend_frequency, fitted.average_coefficient
    );
    series.push(Series::line(trend_label, &vs, &trend));
    write_chart(
        &staging.path("fit_peak_force_velocity.svg"),
        "peak force against peak velocity: measured and fitted",
        "peak velocity [m/s] (rebound +)",
        "peak force [kN]",
        &series,
    )?;
    Ok(())
}
