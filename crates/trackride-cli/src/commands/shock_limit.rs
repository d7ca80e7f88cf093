//! `trackride shock-limit`: the obstacle-limited speed (NRMM) per half-round obstacle
//! height, the lowest speed at which the driver's peak vertical acceleration (30 Hz
//! low-pass) reaches a limit (2.5 g by default), with the scanned curves and the
//! obstacle-crossing curve of limit speed against height.

use anyhow::Result;
use clap::Args;
use rayon::prelude::*;
use serde_json::json;
use trackride::comfort::SHOCK_LIMIT_G;
use trackride::error::short_num;
use trackride::road::Side;
use trackride::study::{ShockCurve, ShockLimit, ShockLimitKind, ShockPoint};
use trackride::Vehicle;

use crate::args::{OutArgs, SolverArgs, ThreadsArgs, VehicleArgs};
use crate::common::{input_error, load_vehicle, write_json, write_table};
use crate::output::Staging;
use crate::plot::{write_chart, Series};
use crate::units::{parse_length_list, parse_positive, parse_speed, QuantityList};

/// Arguments of `trackride shock-limit`.
#[derive(Args, Debug)]
pub struct ShockLimitArgs {
    #[command(flatten)]
    vehicle: VehicleArgs,
    /// Half-round obstacle heights (each the half-circle's radius), e.g. 0.1,0.2m or
    /// 100,200mm.
    #[arg(long, default_value = "0.10,0.15,0.20,0.25,0.30m", value_parser = parse_length_list, allow_hyphen_values = true)]
    heights: QuantityList,
    /// Limit on the driver's upward peak acceleration after the 30 Hz low-pass, e.g.
    /// 2.5g or 24.5m/s².
    #[arg(long, default_value = "2.5g", value_parser = parse_acceleration_g, allow_hyphen_values = true)]
    limit: f64,
    /// Top speed of the vehicle: the scan ends there.
    #[arg(long, default_value = "65km/h", value_parser = parse_speed, allow_hyphen_values = true)]
    max_speed: f64,
    #[command(flatten)]
    solver: SolverArgs,
    /// The obstacles under one track only, `left` or `right` (the other track level): a
    /// whole vehicle's question (`--vehicle bmp1-full`). Default: across both tracks.
    #[arg(long, value_parser = parse_side)]
    side: Option<Side>,
    #[command(flatten)]
    out: OutArgs,
    #[command(flatten)]
    threads: ThreadsArgs,
}

/// `left` or `right`.
fn parse_side(text: &str) -> Result<Side, String> {
    match text.trim() {
        "left" => Ok(Side::Left),
        "right" => Ok(Side::Right),
        _ => Err(format!("`{text}`: expected left or right")),
    }
}

/// An acceleration limit in g from `2.5`, `2.5g` or `24.5m/s²` (`m/s2`), > 0.
pub fn parse_acceleration_g(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let bad = || format!("`{text}`: expected an acceleration limit > 0, e.g. 2.5g or 24.5m/s²");
    let (number, scale) = if let Some(n) = t.strip_suffix("m/s²").or_else(|| t.strip_suffix("m/s2")) {
        (n, 1.0 / 9.81)
    } else {
        (t.strip_suffix(['g', 'G']).unwrap_or(t), 1.0)
    };
    parse_positive(number.trim())
        .map(|v| v * scale)
        .map_err(|_| bad())
}

pub fn run(a: &ShockLimitArgs) -> Result<()> {
    let vehicle = load_vehicle(&a.vehicle)?;
    a.threads.apply()?;
    let heights = &a.heights.0;
    ShockLimit::check_heights(heights).map_err(|e| input_error(format!("--{e}")))?;
    let solver = a.solver.settings()?;
    let mut search = ShockLimit::new(a.limit, a.max_speed, solver)
        .map_err(|e| input_error(format!("--{}", e.to_string().replace('_', "-"))))?;
    if let Some(side) = a.side {
        search = search.on_side(side);
    }
    // Every crossing is checked before any runs: the first one at each height builds the
    // obstacle and the model.
    let mut ran = None;
    for &h in heights {
        search
            .obstacle_spec(h)
            .map_err(|e| input_error(format!("--heights: {e}")))?;
        let prepared = search.prepare(&vehicle, h, search.max_speed()).map_err(|e| {
            if e.key() == Some("side") {
                input_error(format!("--{e}"))
            } else if e.key().is_some_and(|k| k.starts_with("road")) {
                input_error(format!("--heights: {e}"))
            } else if e.is_input_error() {
                input_error(format!("{}: {e}", a.vehicle.vehicle))
            } else {
                anyhow::Error::new(e)
            }
        })?;
        // Every obstacle is a half-round under the same tyres: one pair for all the runs.
        ran = Some(prepared.method());
    }
    let staging = Staging::new(&a.out.dir("shock-limit"), "shock-limit")?;
    let started = std::time::Instant::now();
    // The crossings of each round (the scan, then each bisection step) over the threads.
    let curves = search
        .curves_with(&vehicle, heights, |jobs, run| jobs.par_iter().map(run).collect())
        .map_err(anyhow::Error::new)?;
    let elapsed = started.elapsed().as_secs_f64();

    write_csv(&staging.path("shock_limit.csv"), &curves)?;
    write_scan_csv(&staging.path("shock_scan.csv"), &curves)?;
    let summary = json!({
        "vehicle": vehicle.name(),
        "vehicle_source": a.vehicle.vehicle,
        "overrides": a.vehicle.set,
        "limit_g": a.limit,
        "max_speed_kmh": a.max_speed * 3.6,
        "solver": SolverArgs::record(&solver, ran),
        "obstacle": {"road": "halfround", "at_m": trackride::study::OBSTACLE_AT, "settle_s": trackride::study::SETTLE_TIME, "side": a.side.map_or("both", Side::name)},
        "elapsed_s": elapsed,
        "results": curves,
    });
    write_json(&staging.path("shock_limit.json"), &summary)?;
    write_plots(&staging, a, &vehicle, &curves)?;
    let out = staging.commit()?;
    if a.out.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_human(a, &vehicle, &curves, &out, elapsed);
    }
    Ok(())
}

/// One row per height: the limit and what set it, and the run at the limit.
fn write_csv(path: &std::path::Path, curves: &[ShockCurve]) -> Result<()> {
    let header = [
        "height_m",
        "limit_g",
        "limited_by",
        "speed_kmh",
        "peak_up_g",
        "peak_down_g",
        "dz_m_s2",
        "se_mpa",
        "bump_stop_s",
        "lift_off_s",
        "peak_pitch_rad",
        "evaluations",
    ];
    let rows = curves.iter().map(|c| {
        let p = &c.at_limit;
        let [up, down, dz, se, bump_stop] = crossing_fields(p);
        [
            format!("{:?}", c.height_m),
            format!("{:?}", c.limit_g),
            c.kind.as_str().to_owned(),
            format!("{:?}", c.limit_speed_kmh),
            up,
            down,
            dz,
            se,
            bump_stop,
            format!("{:?}", p.lift_off_s),
            format!("{:?}", p.peak_pitch_rad),
            (c.scanned.len() + c.refined.len()).to_string(),
        ]
    });
    write_table(path, &header, rows)
}

/// The shock figures of a crossing, as both tables write them: peak up and down \[g\],
/// D_z \[m/s²\], S_e \[MPa\] and the bump-stop time \[s\].
fn crossing_fields(p: &ShockPoint) -> [String; 5] {
    [p.peak_up_g, p.peak_down_g, p.dz_m_s2, p.se_mpa, p.bump_stop_s].map(|v| format!("{v:?}"))
}

/// Every scanned crossing: peak against speed per height.
fn write_scan_csv(path: &std::path::Path, curves: &[ShockCurve]) -> Result<()> {
    let header = [
        "height_m",
        "speed_kmh",
        "peak_up_g",
        "peak_down_g",
        "dz_m_s2",
        "se_mpa",
        "bump_stop_s",
    ];
    let rows = curves.iter().flat_map(|c| {
        c.scanned.iter().map(|p| {
            let [up, down, dz, se, bump_stop] = crossing_fields(p);
            [
                format!("{:?}", c.height_m),
                format!("{:?}", p.speed_kmh),
                up,
                down,
                dz,
                se,
                bump_stop,
            ]
        })
    });
    write_table(path, &header, rows)
}

fn write_plots(
    staging: &Staging,
    a: &ShockLimitArgs,
    vehicle: &Vehicle,
    curves: &[ShockCurve],
) -> Result<()> {
    let columns: Vec<(String, Vec<f64>, Vec<f64>)> = curves
        .iter()
        .map(|c| {
            (
                format!("{} m", short_num(c.height_m)),
                c.scanned.iter().map(|p| p.speed_kmh).collect(),
                c.scanned.iter().map(|p| p.peak_up_g).collect(),
            )
        })
        .collect();
    let top = a.max_speed * 3.6;
    let (limit_x, limit_y) = ([0.0, top], [a.limit, a.limit]);
    let mut series: Vec<Series> = columns
        .iter()
        .map(|(label, x, y)| Series::points(label.clone(), x, y))
        .collect();
    series.push(Series::line(
        format!("limit {} g", short_num(a.limit)),
        &limit_x,
        &limit_y,
    ));
    write_chart(
        &staging.path("shock_peak.svg"),
        &format!(
            "{}: peak seat acceleration over half-round obstacles",
            vehicle.name()
        ),
        "speed [km/h]",
        "peak upward acceleration, 30 Hz low-pass [g]",
        &series,
    )?;
    let limited: Vec<&ShockCurve> = curves
        .iter()
        .filter(|c| c.kind != ShockLimitKind::TopSpeed)
        .collect();
    let x: Vec<f64> = limited.iter().map(|c| c.height_m * 1e3).collect();
    let y: Vec<f64> = limited.iter().map(|c| c.limit_speed_kmh).collect();
    let x_end = curves.iter().map(|c| c.height_m * 1e3).fold(0.0, f64::max) * 1.05;
    let (top_x, top_y) = ([0.0, x_end], [top, top]);
    // Heights that never reach the limit below the top speed have no point: with none
    // that do, the chart shows the top speed alone.
    let mut series = Vec::new();
    if !limited.is_empty() {
        series.push(Series::points(format!("{} g peak", short_num(a.limit)), &x, &y));
    }
    series.push(Series::line(format!("top speed {top:.0} km/h"), &top_x, &top_y));
    write_chart(
        &staging.path("shock_limit.svg"),
        &format!(
            "{}: obstacle-limited speed versus half-round height",
            vehicle.name()
        ),
        "obstacle height [mm]",
        "speed [km/h]",
        &series,
    )
}

fn print_human(
    a: &ShockLimitArgs,
    vehicle: &Vehicle,
    curves: &[ShockCurve],
    out: &std::path::Path,
    elapsed: f64,
) {
    outln!(
        "{} obstacle-limited speed: {} g peak at the seat (30 Hz low-pass) over half-round obstacles{}, {} crossings in {:.1} s",
        vehicle.name(),
        short_num(a.limit),
        a.side.map_or(String::new(), |s| format!(" under the {} track", s.name())),
        curves.iter().map(|c| c.scanned.len() + c.refined.len()).sum::<usize>(),
        elapsed
    );
    outln!("height    speed limit           peak at limit   ISO 2631-5 S_e  bump stop");
    for c in curves {
        let p = &c.at_limit;
        let speed = match c.kind {
            ShockLimitKind::Peak => format!("{:5.1} km/h", c.limit_speed_kmh),
            ShockLimitKind::TopSpeed => format!("above {:.0} km/h (top speed)", a.max_speed * 3.6),
            ShockLimitKind::BelowMinimum => "below 5 km/h".to_owned(),
        };
        outln!(
            "{:>4.0} mm  {:<22}  {:+5.2} g         {:6.3} MPa     {:.2} s",
            c.height_m * 1e3,
            speed,
            p.peak_up_g,
            p.se_mpa,
            p.bump_stop_s
        );
    }
    for c in curves {
        for w in &c.at_limit.warnings {
            outln!(
                "warning: {:.0} mm at {:.1} km/h: {w}",
                c.height_m * 1e3,
                c.limit_speed_kmh
            );
        }
    }
    if a.limit != SHOCK_LIMIT_G {
        outln!("note: NRMM's limit is {SHOCK_LIMIT_G} g");
    }
    outln!(
        "wrote {}/ (shock_limit.csv, shock_scan.csv, shock_limit.json, shock_peak.svg, shock_limit.svg)",
        out.display()
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use trackride::study::SHOCK_HEIGHTS;

    #[test]
    fn limits_read_in_g() {
        assert_eq!(parse_acceleration_g("2.5g"), Ok(2.5));
        assert_eq!(parse_acceleration_g("3"), Ok(3.0));
        assert!((parse_acceleration_g("24.525m/s²").unwrap() - 2.5).abs() < 1e-12);
        for bad in ["0g", "-1g", "g", "2.5 furlongs", "nan"] {
            assert!(parse_acceleration_g(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_default_heights_are_the_librarys() {
        let default = parse_length_list("0.10,0.15,0.20,0.25,0.30m").unwrap();
        assert_eq!(default.0, SHOCK_HEIGHTS);
    }
}
