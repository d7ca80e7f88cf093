//! `trackride sweep`: every combination of speeds, roads and vehicle-key values, run in
//! parallel, one row per case in `results.csv` written as the cases finish (so an
//! interrupted sweep loses nothing and `--resume` carries on), then plots and a summary.

mod records;

use std::collections::HashSet;
use std::fs;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ParallelProgressIterator, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde_json::{json, Value};
use trackride::simulation::RunSummary;
use trackride::solver::Method;
use trackride::study::{SweepAxis, SweepPlan, SweepRoad};
use trackride::{RunConfig, Vehicle};

use crate::args::{SolverArgs, ThreadsArgs};
use crate::common::{digest, input_error, parse_road, road_pair_and_digests, vehicle_source, RunFailed};
use crate::output::{self, sweep_folder, FileSet, FolderLock};
use crate::plot::{write_chart, Series};
use crate::space::check_space;
use crate::units::{parse_duration, parse_speed_list, QuantityList};

use records::{open_results, read_table, resumable, Table, RESULTS};

/// Largest number of cases in one sweep: a typo in a list should not start a week of work.
const MAX_CASES: usize = 1_000_000;
/// Arguments of `trackride sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// `bmp1` (built in, complete), `bmp1-seed` (the seed paper's model), `bmp1-full`
    /// (the whole BMP-1 on two tracks, with roll: results.csv gains its roll columns) or
    /// the path of a vehicle TOML file.
    #[arg(long, default_value = "bmp1")]
    vehicle: String,
    /// Vehicle-file key, repeatable. One value (`--set shock_absorber.ratio=0.8`, or an
    /// array `--set "road_wheels.x=[1.5,0,-1.5]"`) overrides the key in every case;
    /// several values separated by commas outside brackets
    /// (`--set shock_absorber.ratio=0.6,0.8,1.0`) make the key a sweep axis with a
    /// column in results.csv. A whole vehicle's side takes its own keys:
    /// `--set "left.shock_absorber.wheels=[]"` (the left dampers failed), or as an axis
    /// `--vary "left.shock_absorber.wheels=[1,6],[]"`.
    #[arg(long = "set", value_name = "KEY=VALUE[,VALUE...]", allow_hyphen_values = true)]
    set: Vec<String>,
    /// Sweep axis, repeatable: every value is a variant and the key gets a column in
    /// results.csv, even with a single value (`--vary shock_absorber.wheels=[1,6],[1,2,5,6]`).
    #[arg(long = "vary", value_name = "KEY=V1,V2,...", allow_hyphen_values = true)]
    vary: Vec<String>,
    /// Speeds, a unit on the last item applies to all: `10,20,30km/h` or `3,5.5m/s`
    /// (bare numbers are refused: km/h and m/s differ by 3.6×).
    #[arg(long, default_value = "10,20,30km/h", value_parser = parse_speed_list, allow_hyphen_values = true)]
    speeds: QuantityList,
    /// Road spec KIND[:key=value,...], repeatable: flat, sine, random, iso8608, step, ramp,
    /// bump, halfround, file:PATH.csv. Each road is generated once and shared by all speeds.
    /// With a whole vehicle, roads of two tracks too: `left=SPEC;right=SPEC`, `side=left`,
    /// `twist:`, random roads with `coherence=isotropic,width=B` or `coherence=c`, files
    /// of `x,z_left,z_right`.
    #[arg(long = "road", default_value = "random")]
    roads: Vec<String>,
    /// Simulated time of each case, e.g. 30s.
    #[arg(long, default_value = "30s", value_parser = parse_duration, allow_hyphen_values = true)]
    duration: f64,
    /// Output sample interval [s].
    #[arg(long, default_value = "0.01", value_parser = parse_duration, allow_hyphen_values = true)]
    dt_out: f64,
    #[command(flatten)]
    solver: SolverArgs,
    /// Output directory. results.csv is written there row by row as cases finish; the
    /// plots and summary.json are added when the sweep is done.
    #[arg(long, default_value = "trackride-sweep")]
    out: PathBuf,
    /// Keep the rows of OUT/results.csv whose status is ok, and run only the missing cases
    /// (refused if the settings or the input files' contents changed). Without it, an
    /// earlier sweep's results.csv is kept as results.<n>.csv and the sweep starts over.
    #[arg(long)]
    resume: bool,
    #[command(flatten)]
    threads: ThreadsArgs,
    /// Print the summary as JSON to stdout instead of the human summary.
    #[arg(long)]
    json: bool,
}

/// Everything checked and prepared before the first case runs: the library's plan and
/// what the front end records beside it.
struct Plan {
    vehicle_name: String,
    /// SHA-256 of the vehicle file, recorded so that `--resume` notices a changed file.
    vehicle_digest: String,
    /// Path and SHA-256 of each road file, likewise.
    road_digests: Vec<(String, String)>,
    /// Each road as the user wrote it (for legends).
    road_texts: Vec<String>,
    sweep: SweepPlan,
}

impl Plan {
    fn variants(&self) -> usize {
        self.sweep.vehicles().len()
    }
    fn variant_label(&self, road: usize, variant: usize) -> String {
        let s = &self.sweep;
        let case = &s.cases()[(road * self.variants() + variant) * s.speeds().len()];
        let mut label = self.road_texts[road].clone();
        for o in &case.overrides {
            label.push(' ');
            label.push_str(&o.to_string());
        }
        label
    }

    /// A short legend entry: the road only if there are several, then each swept value
    /// under the last part of its key (`ratio=0.8`), the whole key where that is ambiguous.
    fn legend_label(&self, road: usize, variant: usize) -> String {
        let s = &self.sweep;
        let case = &s.cases()[(road * self.variants() + variant) * s.speeds().len()];
        let short = |key: &str| key.rsplit('.').next().unwrap_or(key).to_owned();
        let mut parts = Vec::new();
        if s.roads().len() > 1 || s.axes().is_empty() {
            parts.push(self.road_texts[road].clone());
        }
        for (axis, o) in s.axes().iter().zip(&case.overrides) {
            let value = o.written();
            let unique = s
                .axes()
                .iter()
                .filter(|a| short(a.key()) == short(axis.key()))
                .count()
                == 1;
            let key = if unique {
                short(axis.key())
            } else {
                axis.key().to_owned()
            };
            parts.push(format!("{key}={value}"));
        }
        parts.join(" ")
    }
}

/// Checks every input (every variant's vehicle, every road, every speed) before any work.
fn plan(a: &SweepArgs) -> Result<Plan> {
    let mut fixed = Vec::new();
    let mut axes: Vec<SweepAxis> = Vec::new();
    let mut keys: Vec<String> = Vec::new();
    let flags = a
        .set
        .iter()
        .map(|s| ("--set", s))
        .chain(a.vary.iter().map(|s| ("--vary", s)));
    for (flag, text) in flags {
        let axis = SweepAxis::parse(text).map_err(|e| {
            input_error(match e {
                trackride::Error::Input(trackride::error::InputError::InvalidValue {
                    key, allowed, ..
                }) if key == "override" => {
                    format!("{flag} {text}: {allowed}")
                }
                other => format!("{flag} {text}: {other}"),
            })
        })?;
        let key = axis.key().to_owned();
        if keys.contains(&key) {
            return Err(input_error(format!(
                "{flag} {text}: `{key}` is given twice: give each key once (several values separated by commas)"
            )));
        }
        keys.push(key);
        match axis.values() {
            [only] if flag == "--set" => fixed.push(only.clone()),
            _ => axes.push(axis),
        }
    }

    // Refuse an oversized product before building anything for it.
    let n_variants = axes
        .iter()
        .fold(1usize, |n, x| n.saturating_mul(x.values().len()));
    let n_cases = n_variants
        .saturating_mul(a.roads.len())
        .saturating_mul(a.speeds.0.len());
    if n_cases > MAX_CASES {
        return Err(input_error(format!(
            "{} roads × {n_variants} variants × {} speeds = {n_cases} cases: at most {MAX_CASES} per sweep",
            a.roads.len(),
            a.speeds.0.len()
        )));
    }
    let (source, text) = vehicle_source(&a.vehicle)?;
    let vehicle = Vehicle::from_toml(&text, &[]).map_err(|e| input_error(format!("{source}: {e}")))?;

    let speeds = a.speeds.0.clone();
    let base = RunConfig {
        speed: speeds[0],
        duration: a.duration,
        dt_out: a.dt_out,
        solver: a.solver.settings()?,
    };
    for &v in &speeds {
        RunConfig { speed: v, ..base }
            .validate()
            .map_err(|e| input_error(format!("command line: {e}")))?;
    }

    let mut roads = Vec::new();
    let mut road_texts = Vec::new();
    let mut canonical = HashSet::new();
    let mut road_digests = Vec::new();
    // One profile per road, long enough for the fastest case: every speed sees the same terrain.
    let longest = speeds
        .iter()
        .map(|&v| RunConfig { speed: v, ..base }.road_length())
        .fold(0.0, f64::max);
    for text in &a.roads {
        let spec = parse_road(text)?;
        if !canonical.insert(spec.to_string()) {
            return Err(input_error(format!(
                "--road {text}: the same road ({spec}) is given twice: each road once"
            )));
        }
        let (tracks, _, digests) = road_pair_and_digests(&spec, longest)?;
        road_digests.extend(digests);
        roads.push(SweepRoad { spec, tracks });
        road_texts.push(text.trim().to_owned());
    }

    let sweep = SweepPlan::new(&vehicle, &fixed, axes, &speeds, roads, base).map_err(|e| match e {
        // A road whose tracks differ under a half model: the road's flag first.
        trackride::Error::Variant { overrides, error } if error.key() == Some("road") => input_error(
            format!("--{error} (--vehicle {}, variant {overrides})", a.vehicle),
        ),
        e if e.key() == Some("road") => input_error(format!("--{e} (--vehicle {})", a.vehicle)),
        trackride::Error::Variant { overrides, error } => {
            input_error(format!("{source} (variant {overrides}): {error}"))
        }
        trackride::Error::Input(trackride::error::InputError::InvalidValue { ref key, .. })
            if key.starts_with("sweep.") =>
        {
            input_error(format!("command line: {e}"))
        }
        e if e.is_input_error() => input_error(format!("{source}: {e}")),
        e => anyhow::Error::new(e),
    })?;
    Ok(Plan {
        vehicle_name: vehicle.name().to_owned(),
        vehicle_digest: digest(text.as_bytes()),
        road_digests,
        road_texts,
        sweep,
    })
}

/// The fixed inputs that must match for `--resume` to append to a results file.
fn inputs_json(a: &SweepArgs, p: &Plan) -> Value {
    let mut inputs = json!({
        "vehicle": a.vehicle,
        "vehicle_sha256": p.vehicle_digest,
        "road_files_sha256": p.road_digests.iter().map(|(path, d)| (path.clone(), json!(d))).collect::<serde_json::Map<_, _>>(),
        "fixed_overrides": fixed_overrides(p),
        "duration_s": p.sweep.base().duration,
        "dt_out_s": p.sweep.base().dt_out,
        "rtol": a.solver.rtol,
        "atol": a.solver.atol,
        "solver": p.sweep.base().solver.method.resolved().name(),
    });
    // A fixed step decides the figures as the tolerances do an adaptive method's.
    if let (Method::Rk4 { dt }, Some(map)) = (p.sweep.base().solver.method.resolved(), inputs.as_object_mut())
    {
        map.insert("dt_s".into(), json!(dt));
    }
    inputs
}

/// Bytes of results.csv per case, for the size estimate (a row is about 300).
const RESULT_BYTES_PER_CASE: u64 = 600;

/// The command line that carries on this sweep: the same arguments, with `--resume`.
fn resume_command() -> String {
    let mut args: Vec<String> = std::env::args_os()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    if !args.iter().any(|a| a == "--resume") {
        args.push("--resume".into());
    }
    args.iter().map(|a| shell_quote(a)).collect::<Vec<_>>().join(" ")
}

/// `text` as one word for a POSIX shell.
fn shell_quote(text: &str) -> String {
    let plain = !text.is_empty()
        && text
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./:=,+@%".contains(c));
    if plain {
        text.to_owned()
    } else {
        format!("'{}'", text.replace('\'', "'\\''"))
    }
}

fn progress_bar(len: usize) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("sweep {bar:40} {pos}/{len} cases  eta {eta}") {
        bar.set_style(style);
    }
    bar
}

/// Counts of one sweep.
struct Counts {
    run: usize,
    skipped: usize,
    failed: Vec<(String, String)>,
}

pub fn run(a: &SweepArgs) -> Result<()> {
    let p = plan(a)?;
    a.threads.apply()?;
    let started = Instant::now();
    check_space(
        &a.out,
        (p.sweep.cases().len() as u64).saturating_mul(RESULT_BYTES_PER_CASE),
        &format!("{} cases: results.csv", p.sweep.cases().len()),
    )?;
    if a.resume {
        // Refused before sweep_folder, which may create the folder or write its marker.
        resumable(&p.sweep.header(), &inputs_json(a, &p), &a.out)?;
    }
    sweep_folder(&a.out)?;
    // Held to the end: a second sweep into this folder is refused, and a run of another
    // command cannot replace the folder under this one.
    let _lock = FolderLock::for_sweep(&a.out)?;
    let results_path = a.out.join(RESULTS);
    let (mut writer, done) = open_results(&p.sweep.header(), &inputs_json(a, &p), a.resume, &a.out)?;
    let total = p.sweep.cases().len();
    let recorded = Arc::new(AtomicUsize::new(done.len()));
    {
        let (recorded, results, command) = (recorded.clone(), results_path.clone(), resume_command());
        output::set_interrupt_note(Some(Box::new(move || {
            format!(
                "interrupted: {} of {total} cases are done and recorded in {}; carry on with: {command}",
                recorded.load(Ordering::Relaxed),
                results.display()
            )
        })));
    }
    let todo: Vec<usize> = (0..total)
        .filter(|&i| !done.contains(&p.sweep.cases()[i].id))
        .collect();
    let mut counts = Counts {
        run: 0,
        skipped: total - todo.len(),
        failed: Vec::new(),
    };

    // Workers run the cases; this thread is the single writer and flushes every row.
    let stop = AtomicBool::new(false);
    let bar = progress_bar(todo.len());
    let (tx, rx) = mpsc::channel::<(usize, Result<RunSummary, String>)>();
    let mut write_error: Option<anyhow::Error> = None;
    std::thread::scope(|scope| {
        let (p, todo, stop, bar) = (&p, &todo, &stop, bar.clone());
        scope.spawn(move || {
            todo.par_iter().progress_with(bar).for_each_with(tx, |tx, &i| {
                if !stop.load(Ordering::Relaxed) {
                    // The receiver lives until every sender is gone.
                    let _ = tx.send((i, p.sweep.run_case(i).map_err(|e| e.to_string())));
                }
            });
        });
        for (i, result) in rx {
            if write_error.is_some() {
                continue;
            }
            let r = p.sweep.row(i, &result);
            // A signal's clean-up waits for the row: results.csv never ends in half a row.
            let written = output::guarded(|| {
                writer
                    .write_record(&r)
                    .and_then(|()| writer.flush().map_err(Into::into))
            });
            if let Err(e) = written {
                write_error =
                    Some(anyhow::Error::new(e).context(format!("cannot write {}", results_path.display())));
                stop.store(true, Ordering::Relaxed);
                continue;
            }
            counts.run += 1;
            if result.is_ok() {
                recorded.fetch_add(1, Ordering::Relaxed);
            }
            if let Err(message) = result {
                counts.failed.push((p.sweep.cases()[i].id.clone(), message));
            }
        }
    });
    bar.finish_and_clear();
    if let Some(e) = write_error {
        return Err(e);
    }
    drop(writer);
    let elapsed = started.elapsed().as_secs_f64();

    let table = read_table(&results_path, &p.sweep)?;
    let mut files = FileSet::new();
    let plots = write_plots(&mut files, &a.out, &p, &table)?;
    let summary = summary_json(a, &p, &counts, elapsed, &plots);
    let mut w = files.create(&a.out.join("summary.json"), "--out")?;
    w.write_all((serde_json::to_string_pretty(&summary)? + "\n").as_bytes())?;
    w.finish()?;
    // Plots of an earlier sweep that this one has no data for would describe other cases.
    for (file, ..) in CHARTS {
        if !plots.iter().any(|p| p == file) {
            let old = a.out.join(file);
            if fs::symlink_metadata(&old).is_ok_and(|m| m.is_file()) {
                fs::remove_file(&old).with_context(|| format!("cannot remove {}", old.display()))?;
            }
        }
    }
    files.commit()?;
    let out = a.out.clone();
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_human(&p, &counts, elapsed, &table, &out, &plots);
    }
    output::set_interrupt_note(None);
    if !counts.failed.is_empty() {
        return Err(RunFailed(format!(
            "{} of {total} cases failed (status column of {}); rerun with --resume to run only those again",
            counts.failed.len(),
            results_path.display()
        ))
        .into());
    }
    Ok(())
}

/// The versus-speed plots: file, title, y label, scale of the value.
const CHARTS: [(&str, &str, &str, f64); 3] = [
    (
        "sweep_a_w.svg",
        "seat vibration a_w (ISO 2631-1 W_k) versus speed",
        "a_w [m/s²]",
        1.0,
    ),
    (
        "sweep_absorbed_power.svg",
        "absorbed power at the seat versus speed",
        "absorbed power [W]",
        1.0,
    ),
    (
        "sweep_z_hull_rms.svg",
        "hull bounce RMS versus speed",
        "z hull RMS [mm]",
        1e3,
    ),
];

/// Writes the versus-speed plots into `files` (renamed into `dir` together with the
/// summary); returns the file names written.
fn write_plots(files: &mut FileSet, dir: &Path, p: &Plan, table: &Table) -> Result<Vec<String>> {
    let ns = p.sweep.speeds().len();
    let mut written = Vec::new();
    for (k, (file, title, y_label, scale)) in CHARTS.into_iter().enumerate() {
        // Per variant: (speed km/h, value), sorted by speed, finite only.
        let mut lines: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
        for road in 0..p.sweep.roads().len() {
            for variant in 0..p.variants() {
                let first = (road * p.variants() + variant) * ns;
                let mut pts: Vec<(f64, f64)> = (first..first + ns)
                    .filter_map(|i| {
                        table
                            .get(&i)
                            .map(|v| (p.sweep.cases()[i].speed * 3.6, v[k] * scale))
                    })
                    .filter(|(_, y)| y.is_finite())
                    .collect();
                if pts.is_empty() {
                    continue;
                }
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let (x, y) = pts.into_iter().unzip();
                lines.push((p.legend_label(road, variant), x, y));
            }
        }
        if lines.is_empty() {
            continue;
        }
        let title = if lines.len() == 1 {
            format!("{}: {title} ({})", p.vehicle_name, lines[0].0)
        } else if p.sweep.roads().len() == 1 && !p.sweep.axes().is_empty() {
            format!("{}: {title} on {}", p.vehicle_name, p.road_texts[0])
        } else {
            format!("{}: {title}", p.vehicle_name)
        };
        let series: Vec<Series> = lines
            .iter()
            .map(|(label, x, y)| Series::points(label.as_str(), x, y))
            .collect();
        let target = dir.join(file);
        drop(files.create(&target, "--out")?);
        write_chart(
            files.temp_path(&target).unwrap_or(&target),
            &title,
            "speed [km/h]",
            y_label,
            &series,
        )?;
        written.push(file.to_owned());
    }
    Ok(written)
}

fn summary_json(a: &SweepArgs, p: &Plan, c: &Counts, elapsed: f64, plots: &[String]) -> Value {
    json!({
        "vehicle": p.vehicle_name,
        "vehicle_source": a.vehicle,
        "fixed_overrides": fixed_overrides(p),
        "axes": p.sweep.axes().iter().map(|x| json!({
            "key": x.key(),
            "values": x.values().iter().map(|o| o.written()).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "speeds_kmh": p.sweep.speeds_kmh(),
        "roads": p.sweep.roads().iter().map(|r| r.spec.to_string()).collect::<Vec<_>>(),
        "duration_s": p.sweep.base().duration,
        "dt_out_s": p.sweep.base().dt_out,
        "solver": SolverArgs::record(&p.sweep.base().solver, None),
        "cases": p.sweep.cases().len(),
        "run": c.run,
        "skipped": c.skipped,
        "failed": c.failed.len(),
        "failures": c.failed.iter().map(|(id, m)| json!({"case_id": id, "status": m})).collect::<Vec<_>>(),
        "results": RESULTS,
        "plots": plots,
        "threads": rayon::current_num_threads(),
        "elapsed_s": elapsed,
    })
}

fn print_human(p: &Plan, c: &Counts, elapsed: f64, table: &Table, out: &Path, plots: &[String]) {
    outln!(
        "{} sweep: {} cases ({} run, {} skipped as already done, {} failed) in {:.1} s on {} threads",
        p.vehicle_name,
        p.sweep.cases().len(),
        c.run,
        c.skipped,
        c.failed.len(),
        elapsed,
        rayon::current_num_threads()
    );
    let ns = p.sweep.speeds().len();
    let labels: Vec<String> = (0..p.sweep.roads().len())
        .flat_map(|r| (0..p.variants()).map(move |v| (r, v)))
        .map(|(r, v)| p.variant_label(r, v))
        .collect();
    let width = labels
        .iter()
        .map(|l| l.chars().count())
        .max()
        .unwrap_or(0)
        .clamp(7, 60);
    let heading: String = p
        .sweep
        .speeds_kmh()
        .iter()
        .map(|v| format!("{:>10}", format!("{v}km/h")))
        .collect();
    outln!("absorbed power at the seat [W]");
    outln!("{:width$}{heading}", "variant");
    for (k, label) in labels.iter().enumerate() {
        let cells: String = (k * ns..(k + 1) * ns)
            .map(|i| match table.get(&i) {
                Some(v) if v[1].is_finite() && v[1].abs() < 1e5 => format!("{:>10.3}", v[1]),
                Some(v) if v[1].is_finite() => format!("{:>10.3e}", v[1]),
                Some(_) => format!("{:>10}", "-"),
                None => format!("{:>10}", "failed"),
            })
            .collect();
        let shown: String = if label.chars().count() > width {
            label.chars().take(width - 1).chain(['…']).collect()
        } else {
            label.clone()
        };
        outln!("{shown:width$}{cells}");
    }
    for (id, message) in c.failed.iter().take(5) {
        outln!("failed: {id}: {message}");
    }
    if c.failed.len() > 5 {
        outln!(
            "failed: … and {} more (status column of {RESULTS})",
            c.failed.len() - 5
        );
    }
    let mut files = vec![RESULTS.to_owned(), "summary.json".into()];
    files.extend(plots.iter().cloned());
    outln!("wrote {}/ ({})", out.display(), files.join(", "));
}

/// The fixed overrides as `section.key=value` texts, as the inputs and the summary record them.
fn fixed_overrides(p: &Plan) -> Vec<String> {
    p.sweep.fixed().iter().map(ToString::to_string).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_lists_share_the_last_unit() {
        let v = parse_speed_list("10,20,30km/h").unwrap().0;
        assert_eq!(v.len(), 3);
        assert!((v[0] - 10.0 / 3.6).abs() < 1e-12 && (v[2] - 30.0 / 3.6).abs() < 1e-12);
        assert_eq!(parse_speed_list("3, 5.5m/s").unwrap().0, vec![3.0, 5.5]);
        assert_eq!(parse_speed_list("36kph,10m/s").unwrap().0, vec![10.0, 10.0]);
        assert!(parse_speed_list("10,20").unwrap_err().contains("10,20km/h"));
        assert!(parse_speed_list("10,x,20km/h").is_err());
        assert!(parse_speed_list("10,0km/h").is_err());
        assert!(parse_speed_list("10,20furlongs").is_err());
    }
}
