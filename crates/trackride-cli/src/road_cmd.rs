//! `trackride road`: sample a road spec on a grid and write `x,z` CSV (the format
//! `--road file:PATH.csv` reads back), with a plot beside it.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use serde_json::json;

use crate::common::{input_error, parse_road, road_profile};
use crate::plot::{write_chart, Series};
use crate::units::parse_length;

/// Arguments of `trackride road`.
#[derive(Args, Debug)]
pub struct RoadArgs {
    /// Road spec KIND[:key=value,...].
    #[arg(long, default_value = "random")]
    road: String,
    /// Profile length from X = 0 [m].
    #[arg(long, default_value = "500", value_parser = parse_length, allow_hyphen_values = true)]
    length: f64,
    /// Sample spacing [m].
    #[arg(long, default_value = "0.02", value_parser = parse_length, allow_hyphen_values = true)]
    dx: f64,
    /// Output CSV file (an SVG plot is written beside it).
    #[arg(long, default_value = "road.csv")]
    out: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(a: &RoadArgs) -> Result<()> {
    let spec = parse_road(&a.road)?;
    if a.length / a.dx > 5e7 {
        return Err(input_error(format!(
            "--length {} / --dx {}: at most 5e7 samples",
            a.length, a.dx
        )));
    }
    let road = road_profile(&spec, a.length + a.dx)?;
    let n = (a.length / a.dx + 1e-9).floor() as usize + 1;
    let x: Vec<f64> = (0..n).map(|k| k as f64 * a.dx).collect();
    let z: Vec<f64> = x.iter().map(|&x| road.height(x)).collect();
    let mean = z.iter().sum::<f64>() / n as f64;
    let rms = (z.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64).sqrt();
    let (lo, hi) = z.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
        (l.min(*v), h.max(*v))
    });

    // Write to a temporary file, then rename: a failed run leaves no partial profile.
    let tmp = a.out.with_extension(format!("csv.tmp-{}", std::process::id()));
    let svg = a.out.with_extension("svg");
    let result = (|| -> Result<()> {
        if let Some(dir) = a.out.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        }
        let mut w = std::io::BufWriter::new(
            std::fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?,
        );
        writeln!(w, "x,z")?;
        for (x, z) in x.iter().zip(&z) {
            writeln!(w, "{x},{z:.9e}")?;
        }
        w.flush()?;
        let zmm: Vec<f64> = z.iter().map(|v| v * 1e3).collect();
        write_chart(
            &svg,
            &format!("road profile {spec}"),
            "distance X [m]",
            "height z [mm]",
            &[Series::line("z", &x, &zmm)],
        )?;
        std::fs::rename(&tmp, &a.out).with_context(|| format!("cannot write {}", a.out.display()))?;
        Ok(())
    })();
    if result.is_err() {
        std::fs::remove_file(&tmp).ok();
    }
    result?;
    let summary = json!({
        "road": spec.to_string(), "length_m": a.length, "dx_m": a.dx, "samples": n,
        "mean_m": mean, "std_m": rms, "min_m": lo, "max_m": hi,
        "csv": a.out.display().to_string(), "plot": svg.display().to_string(),
    });
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!("{spec}: {n} samples over {} m (dx {} m)", a.length, a.dx);
        println!(
            "std {:.2} mm, min {:.2} mm, max {:.2} mm",
            rms * 1e3,
            lo * 1e3,
            hi * 1e3
        );
        println!("wrote {} and {}", a.out.display(), svg.display());
    }
    Ok(())
}
