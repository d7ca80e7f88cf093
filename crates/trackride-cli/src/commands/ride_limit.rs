//! `trackride ride-limit`: the ride-limited speed on each road, the speed at which the
//! NRMM absorbed power at the seat reaches a limit (6 W by default), and the classic
//! plot of that speed versus terrain roughness, NRMM's: the RMS elevation once the
//! 10-ft moving average is subtracted (`study::nrmm_roughness`), beside the raw RMS
//! height of the whole road.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use anyhow::Result;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde_json::{json, Value};
use trackride::comfort::ABSORBED_POWER_LIMIT_W;
use trackride::error::short_num;
use trackride::study::{
    LimitKind, RideLimit, RideLimitRoad, RideLimitRow, SpeedLimit, METRES_PER_INCH, NRMM_BASE_LENGTH,
    NRMM_DETRENDING,
};
use trackride::{RoadSpec, Vehicle};

use crate::args::{OutArgs, SolverArgs, ThreadsArgs, VehicleArgs};
use crate::common::{input_error, load_vehicle, parse_road, road_pair, write_json, write_table};
use crate::output::Staging;
use crate::plot::{write_chart, Series};
use crate::units::{parse_length, parse_positive, parse_speed};

/// Arguments of `trackride ride-limit`.
#[derive(Args, Debug)]
pub struct RideLimitArgs {
    #[command(flatten)]
    vehicle: VehicleArgs,
    /// Road spec, repeatable (default: ISO 8608 classes B, C, D and E). Random roads
    /// (random, iso8608) are averaged over the realisations seed=1..=SEEDS, which replace
    /// the spec's seed. With a whole vehicle (`--vehicle bmp1-full`), roads of two tracks
    /// too: `left=SPEC;right=SPEC`, random roads with `coherence=isotropic,width=B`, `coherence=measured,width=B` or
    /// `coherence=c` (both tracks redrawn with each seed), files of `x,z_left,z_right`.
    #[arg(
        long = "road",
        default_values = ["iso8608:class=B", "iso8608:class=C", "iso8608:class=D", "iso8608:class=E"]
    )]
    roads: Vec<String>,
    /// Absorbed-power limit at the seat [W], e.g. 6 or 6W.
    #[arg(long, default_value_t = ABSORBED_POWER_LIMIT_W, value_parser = parse_power, allow_hyphen_values = true)]
    power: f64,
    /// Road realisations averaged per speed on random roads.
    #[arg(long, default_value_t = 3, value_parser = clap::builder::RangedI64ValueParser::<u64>::new().range(1..=1000), allow_hyphen_values = true)]
    seeds: u64,
    /// Distance simulated at every speed (the same terrain at each speed), e.g. 300m.
    #[arg(long, default_value = "300m", value_parser = parse_length, allow_hyphen_values = true)]
    distance: f64,
    /// Top speed of the vehicle: the search stops there.
    #[arg(long, default_value = "65km/h", value_parser = parse_speed, allow_hyphen_values = true)]
    max_speed: f64,
    /// Lowest speed searched: the search starts there and steps up by 25 %.
    #[arg(long, default_value = "2km/h", value_parser = parse_speed, allow_hyphen_values = true)]
    min_speed: f64,
    /// Speeds evaluated inside the bracket of the crossing, through which the local
    /// power law P ∝ v^b is fitted that gives the limit.
    #[arg(long, default_value_t = trackride::study::INTERIOR_SPEEDS as u64, value_parser = clap::builder::RangedI64ValueParser::<u64>::new().range(1..=trackride::study::MAX_INTERIOR_SPEEDS as i64), allow_hyphen_values = true)]
    interior_speeds: u64,
    #[command(flatten)]
    solver: SolverArgs,
    #[command(flatten)]
    out: OutArgs,
    #[command(flatten)]
    threads: ThreadsArgs,
}

/// Power in W from `6` or `6W`, > 0.
pub fn parse_power(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let number = t.strip_suffix(['W', 'w']).unwrap_or(t);
    parse_positive(number).map_err(|_| format!("`{text}`: expected a power limit > 0 in W, e.g. 6 or 6W"))
}

/// True for a road read from a file, under both tracks or under one: one realisation,
/// read here (the library reads no files).
fn reads_file(spec: &RoadSpec) -> bool {
    match spec {
        RoadSpec::File { .. } => true,
        RoadSpec::TwoTrack { left, right } => reads_file(left) || reads_file(right),
        _ => false,
    }
}

/// One road of the search, as the user wrote it and as the library runs it.
struct RoadJob {
    text: String,
    road: RideLimitRoad,
}

/// The outcome for one road.
struct RoadResult {
    limit: SpeedLimit,
    seconds: f64,
    /// Where the runs at the limit leave the model's validity: (seed, warning).
    warnings: Vec<(String, String)>,
}

fn progress(roads: usize) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("ride-limit {spinner} {msg}  {elapsed}") {
        bar.set_style(style);
    }
    bar.set_message(format!("0/{roads} roads, 0 evaluations"));
    bar.enable_steady_tick(Duration::from_millis(200));
    bar
}

pub fn run(a: &RideLimitArgs) -> Result<()> {
    let vehicle = load_vehicle(&a.vehicle)?;
    a.threads.apply()?;
    if a.min_speed >= a.max_speed {
        return Err(input_error(format!(
            "--min-speed {:.1} km/h: must be below --max-speed {:.1} km/h",
            a.min_speed * 3.6,
            a.max_speed * 3.6
        )));
    }
    let solver = a.solver.settings()?;
    let search = RideLimit::new(
        a.power,
        a.min_speed,
        a.max_speed,
        a.distance,
        solver,
        a.interior_speeds as usize,
    )
    .map_err(|e| input_error(e.to_string()))?;
    for (flag, v) in [("--min-speed", a.min_speed), ("--max-speed", a.max_speed)] {
        search
            .config(v)
            .validate()
            .map_err(|e| input_error(format!("{flag} with --distance {} m: {e}", short_num(a.distance))))?;
    }
    let mut jobs = Vec::new();
    for text in &a.roads {
        let spec = parse_road(text)?;
        let road = if reads_file(&spec) {
            let (tracks, _) = road_pair(&spec, a.distance)?;
            RideLimitRoad::from_tracks(spec.clone(), tracks, a.distance)
        } else {
            RideLimitRoad::new(&spec, a.seeds, a.distance)
                .map_err(|e| input_error(format!("--road {spec}: {e}")))?
        };
        road.check_vehicle(&vehicle)
            .map_err(|e| input_error(format!("--{e} (--vehicle {})", a.vehicle.vehicle)))?;
        jobs.push(RoadJob {
            text: text.trim().to_owned(),
            road,
        });
    }

    // Checked (and the staging folder made) before the search: a refused --out costs nothing.
    let staging = Staging::new(&a.out.dir("ride-limit"), "ride-limit")?;
    let bar = progress(jobs.len());
    let (evaluations, finished) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let results: Vec<Result<RoadResult>> = jobs
        .par_iter()
        .map(|job| {
            let started = std::time::Instant::now();
            let mut last_speed = a.min_speed;
            let limit = search
                .search(|v| {
                    last_speed = v;
                    let p = search.mean_power_with(&vehicle, &job.road, v, |profiles, power| {
                        profiles.par_iter().map(power).collect()
                    });
                    let n = evaluations.fetch_add(1, Ordering::Relaxed) + 1;
                    bar.set_message(format!(
                        "{}/{} roads, {n} evaluations",
                        finished.load(Ordering::Relaxed),
                        jobs.len()
                    ));
                    p
                })
                .map_err(|e| {
                    let is_input = e.is_input_error();
                    let context = format!("--road {}: at {:.2} km/h", job.text, last_speed * 3.6);
                    if is_input {
                        input_error(format!("{context}: {e}"))
                    } else {
                        anyhow::Error::new(e).context(context)
                    }
                })?;
            let warnings = search
                .warnings_at(&vehicle, &job.road, limit.speed)
                .map_err(anyhow::Error::new)?
                .into_iter()
                .map(|(k, w)| {
                    let seed = if job.road.spec.is_stochastic() {
                        format!("seed={}", k + 1)
                    } else {
                        String::new()
                    };
                    (seed, w.to_string())
                })
                .collect();
            finished.fetch_add(1, Ordering::Relaxed);
            Ok(RoadResult {
                limit,
                seconds: started.elapsed().as_secs_f64(),
                warnings,
            })
        })
        .collect();
    bar.finish_and_clear();
    let results = results.into_iter().collect::<Result<Vec<_>>>()?;

    write_csv(&staging.path("ride_limit.csv"), &jobs, &results)?;
    let summary = summary_json(a, &search, &vehicle, &jobs, &results);
    write_json(&staging.path("ride_limit.json"), &summary)?;
    write_plot(&staging, a, &vehicle, &jobs, &results)?;
    let out = staging.commit()?;
    if a.out.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_human(a, &vehicle, &jobs, &results, &out);
    }
    Ok(())
}

fn write_csv(path: &std::path::Path, jobs: &[RoadJob], results: &[RoadResult]) -> Result<()> {
    let header = [
        "road",
        "roughness_rms_m",
        "speed_kmh",
        "limited_by",
        "absorbed_power_w",
        "evaluations",
        "speed_error_kmh",
        "exponent",
        "roughness_nrmm_m",
        "roughness_nrmm_in",
        "roughness_rms_left_m",
        "roughness_rms_right_m",
    ];
    let rows = jobs.iter().zip(results).map(|(job, r)| {
        let row = RideLimitRow::new(&job.road, &r.limit);
        [
            row.road,
            format!("{:?}", row.roughness_rms_m),
            format!("{:?}", row.speed_kmh),
            row.limited_by.as_str().to_owned(),
            format!("{:?}", row.absorbed_power_w),
            row.evaluations.to_string(),
            row.speed_error_kmh.map_or(String::new(), |e| format!("{e:?}")),
            row.exponent.map_or(String::new(), |b| format!("{b:?}")),
            format!("{:?}", row.roughness_nrmm_m),
            format!("{:?}", row.roughness_nrmm_in),
            row.roughness_rms_left_m
                .map_or(String::new(), |r| format!("{r:?}")),
            row.roughness_rms_right_m
                .map_or(String::new(), |r| format!("{r:?}")),
        ]
    });
    write_table(path, &header, rows)
}

/// A row of `ride_limit.json`: the library's record and how its search went here.
#[derive(serde::Serialize)]
struct JsonRow {
    #[serde(flatten)]
    row: RideLimitRow,
    elapsed_s: f64,
    warnings: Vec<Value>,
}

fn summary_json(
    a: &RideLimitArgs,
    search: &RideLimit,
    vehicle: &Vehicle,
    jobs: &[RoadJob],
    results: &[RoadResult],
) -> Value {
    let rows: Vec<Value> = jobs
        .iter()
        .zip(results)
        .map(|(job, r)| {
            json!(JsonRow {
                row: RideLimitRow::new(&job.road, &r.limit),
                elapsed_s: r.seconds,
                warnings: r
                    .warnings
                    .iter()
                    .map(|(seed, w)| json!({"seed": seed, "warning": w}))
                    .collect(),
            })
        })
        .collect();
    json!({
        "vehicle": vehicle.name(),
        "vehicle_source": a.vehicle.vehicle,
        "overrides": a.vehicle.set,
        "power_limit_w": a.power,
        "distance_m": a.distance,
        "seeds": a.seeds,
        "solver": SolverArgs::record(&search.solver, None),
        "min_speed_kmh": a.min_speed * 3.6,
        "max_speed_kmh": a.max_speed * 3.6,
        "interior_speeds": a.interior_speeds,
        "roughness_nrmm": {"detrending": NRMM_DETRENDING, "base_length_m": NRMM_BASE_LENGTH},
        "results": rows,
    })
}

fn write_plot(
    staging: &Staging,
    a: &RideLimitArgs,
    vehicle: &Vehicle,
    jobs: &[RoadJob],
    results: &[RoadResult],
) -> Result<()> {
    // NRMM's axis: the detrended RMS elevation in inches; each road's point is its own
    // legend entry, which gives it in millimetres too.
    let mut pts: Vec<(f64, f64)> = jobs
        .iter()
        .zip(results)
        .map(|(j, r)| (j.road.roughness_nrmm / METRES_PER_INCH, r.limit.speed * 3.6))
        .collect();
    pts.sort_by(|p, q| p.0.total_cmp(&q.0));
    let (x, y): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
    let top = a.max_speed * 3.6;
    let x_end = x.last().copied().unwrap_or(0.0).max(0.1) * 1.05;
    let (top_x, top_y) = ([0.0, x_end], [top, top]);
    let mut series = vec![
        Series::line(format!("{} W absorbed power", a.power), &x, &y),
        Series::line(format!("top speed {top:.0} km/h"), &top_x, &top_y),
    ];
    for (x, y) in x.chunks(1).zip(y.chunks(1)) {
        series.push(Series::points(
            format!("{:.3} in = {:.1} mm", x[0], x[0] * METRES_PER_INCH * 1e3),
            x,
            y,
        ));
    }
    write_chart(
        &staging.path("ride_limit.svg"),
        &format!(
            "{}: ride-limited speed versus NRMM terrain roughness",
            vehicle.name()
        ),
        "terrain roughness: RMS elevation, 10-ft (3.05 m) moving average subtracted [in]",
        "speed [km/h]",
        &series,
    )
}

/// The road as the user wrote it, unless that hides which seeds were run.
fn shown_road(job: &RoadJob) -> &str {
    if job.road.spec.is_stochastic() {
        &job.road.label
    } else {
        &job.text
    }
}

fn print_human(
    a: &RideLimitArgs,
    vehicle: &Vehicle,
    jobs: &[RoadJob],
    results: &[RoadResult],
    out: &std::path::Path,
) {
    outln!(
        "{} ride-limited speed: absorbed power {} W at the seat, {} m per run, {} realisation(s) of random roads (seeds 1-{})",
        vehicle.name(),
        short_num(a.power),
        short_num(a.distance),
        a.seeds,
        a.seeds
    );
    let width = jobs
        .iter()
        .map(|j| shown_road(j).chars().count())
        .max()
        .unwrap_or(4)
        .max(4);
    outln!(
        "{:width$}  {:>9}  {:>17}  ride-limited speed",
        "road",
        "roughness",
        "NRMM roughness"
    );
    for (job, r) in jobs.iter().zip(results) {
        let l = &r.limit;
        let text = match l.kind {
            LimitKind::Power => match (l.speed_error, l.exponent) {
                (Some(e), Some(b)) => format!(
                    "{:5.1} ± {:.1} km/h (absorbed power ∝ v^{b:.1} about the limit)",
                    l.speed * 3.6,
                    e * 3.6
                ),
                _ => format!(
                    "{:5.1} km/h (interpolated: absorbed power {:.2} W)",
                    l.speed * 3.6,
                    l.power_at_speed
                ),
            },
            LimitKind::TopSpeed => format!(
                "above the vehicle's top speed of {:.0} km/h: limited by top speed ({:.2} W at {:.0} km/h)",
                a.max_speed * 3.6,
                l.power_at_speed,
                a.max_speed * 3.6
            ),
            LimitKind::BelowMinimum => format!(
                "below the minimum speed of {:.1} km/h: already {:.2} W there",
                a.min_speed * 3.6,
                l.power_at_speed
            ),
        };
        outln!(
            "{:width$}  {:>6.1} mm  {:>5.1} mm {:>5.3} in  {text}",
            shown_road(job),
            job.road.roughness * 1e3,
            job.road.roughness_nrmm * 1e3,
            job.road.roughness_nrmm / METRES_PER_INCH
        );
    }
    outln!("roughness: RMS height of the whole road; NRMM roughness: {NRMM_DETRENDING}");
    for job in jobs {
        if let Some([left, right]) = job.road.roughness_sides {
            outln!(
                "{}: the tracks differ, the mean of both shown: RMS height {:.1} mm left, {:.1} mm right",
                shown_road(job),
                left * 1e3,
                right * 1e3
            );
        }
    }
    for (job, r) in jobs.iter().zip(results) {
        for (seed, w) in &r.warnings {
            let at = if seed.is_empty() {
                String::new()
            } else {
                format!(", {seed}")
            };
            outln!(
                "warning: {} at {:.1} km/h{at}: {w}",
                shown_road(job),
                r.limit.speed * 3.6
            );
        }
    }
    outln!(
        "wrote {}/ (ride_limit.csv, ride_limit.json, ride_limit.svg)",
        out.display()
    );
}
