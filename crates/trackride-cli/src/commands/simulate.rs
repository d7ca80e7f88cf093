//! `trackride simulate`: one run, streamed to `timeseries.csv`, with summary,
//! plots and an HTML report.

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use anyhow::Result;
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde_json::Value;
use trackride::error::short_num;
use trackride::simulation::{RunReport, RunSummary, Sample, TimeSeriesCsv};
use trackride::{RoadSpec, RunConfig, Simulation, Vehicle};

use crate::args::{OutArgs, SolverArgs, VehicleArgs};
use crate::common::{input_error, load_vehicle, parse_road, road_pair, road_profile};
use crate::output::Staging;
use crate::plot::{write_chart, write_panels, Panel, Series};
use crate::report::Report;
use crate::space::check_space;
use crate::units::{parse_duration, parse_speed};

/// Arguments of `trackride simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    vehicle: VehicleArgs,
    /// Road spec KIND[:key=value,...]: flat, sine, random, iso8608, step, ramp, bump, halfround,
    /// file:PATH.csv.
    #[arg(long, default_value = "random")]
    road: String,
    /// Forward speed with unit, e.g. 20km/h or 5.5m/s.
    #[arg(long, default_value = "20km/h", value_parser = parse_speed, allow_hyphen_values = true)]
    speed: f64,
    /// Simulated time, e.g. 30s.
    #[arg(long, default_value = "30s", value_parser = parse_duration, allow_hyphen_values = true)]
    duration: f64,
    /// Output sample interval [s].
    #[arg(long, default_value = "0.01", value_parser = parse_duration, allow_hyphen_values = true)]
    dt_out: f64,
    #[command(flatten)]
    solver: SolverArgs,
    /// Skip the SVG plots and the HTML report (time series and summary only).
    #[arg(long)]
    no_plots: bool,
    #[command(flatten)]
    out: OutArgs,
}

/// Bytes per number in timeseries.csv, with its comma, for the size estimate: ryu's
/// shortest text is 17–24 characters for most signals (a one-hour run at 100 Hz writes
/// 274 MB, 16.9 bytes per value).
const CSV_BYTES_PER_VALUE: u64 = 20;

/// Every `keep`-th sample of the plotted signals, so plots stay light for long runs.
struct PlotData {
    keep: u64,
    count: u64,
    t: Vec<f64>,
    z_hull_mm: Vec<f64>,
    pitch_mrad: Vec<f64>,
    /// The whole vehicle's roll \[mrad\], right side down positive (empty for the half model).
    roll_mrad: Vec<f64>,
    acc_seat: Vec<f64>,
    road_mm: Vec<Vec<f64>>,
    defl_mm: Vec<Vec<f64>>,
}

impl PlotData {
    /// For `samples` samples of `wheels` stations; with a roll series if `whole`.
    fn new(samples: u64, wheels: usize, whole: bool) -> Self {
        let keep = samples.div_ceil(20_000).max(1);
        // Their final length, so that they never grow: growing copied each on the sampling
        // thread beside the integrator (28 page faults of the default run's 950).
        let kept = usize::try_from(samples.div_ceil(keep)).unwrap_or(0);
        let series = || Vec::with_capacity(kept);
        PlotData {
            keep,
            count: 0,
            t: series(),
            z_hull_mm: series(),
            pitch_mrad: series(),
            roll_mrad: if whole { series() } else { Vec::new() },
            acc_seat: series(),
            road_mm: (0..wheels).map(|_| series()).collect(),
            defl_mm: (0..wheels).map(|_| series()).collect(),
        }
    }

    fn push(&mut self, s: &Sample) {
        self.count += 1;
        if (self.count - 1) % self.keep != 0 {
            return;
        }
        self.t.push(s.t);
        self.z_hull_mm.push(s.z_hull * 1e3);
        self.pitch_mrad.push(s.pitch * 1e3);
        if let Some(roll) = &s.roll {
            self.roll_mrad.push(roll.roll * 1e3);
        }
        self.acc_seat.push(s.acc_seat);
        for (i, w) in s.wheels.iter().enumerate() {
            self.road_mm[i].push(w.road * 1e3);
            self.defl_mm[i].push(w.susp_defl * 1e3);
        }
    }
}

pub fn run(a: &SimulateArgs) -> Result<()> {
    let vehicle = load_vehicle(&a.vehicle)?;
    let spec = parse_road(&a.road)?;
    let solver = a.solver.settings()?;
    let config = RunConfig {
        speed: a.speed,
        duration: a.duration,
        dt_out: a.dt_out,
        solver,
    };
    config
        .validate()
        .map_err(|e| input_error(format!("command line: {e}")))?;
    let sim = if vehicle.is_whole() {
        let (road, _) = road_pair(&spec, config.road_length())?;
        Simulation::on_tracks(&vehicle, &road, config)
    } else {
        let road = road_profile(&spec, config.road_length())?;
        Simulation::new(&vehicle, &road, config)
    }
    .map_err(|e| match e.is_input_error() {
        true => input_error(format!("{}: {e}", a.vehicle.vehicle)),
        false => anyhow::Error::new(e),
    })?;

    let columns = sim.column_names();
    let samples = (config.duration / config.dt_out + 1e-9).floor() as u64 + 1;
    let dir = a.out.dir("");
    check_space(
        &dir,
        samples.saturating_mul(columns.len() as u64 * CSV_BYTES_PER_VALUE),
        &format!(
            "--duration {} s at --dt-out {} s: timeseries.csv ({samples} rows × {} columns)",
            short_num(config.duration),
            short_num(config.dt_out),
            columns.len()
        ),
    )?;
    let staging = Staging::new(&dir, "simulate")?;
    let mut csv = staging.create("timeseries.csv")?;
    let mut rows = TimeSeriesCsv::new(columns.len());
    rows.write_header(&mut csv, &columns)?;

    let bar = progress_bar(samples, config.duration);
    let labels = wheel_labels(&vehicle);
    let mut plot = PlotData::new(samples, labels.len(), vehicle.is_whole());
    let mut row = Vec::with_capacity(columns.len());
    let mut write_error: Option<std::io::Error> = None;
    let bar_every = (samples / 200).max(1);
    let mut done = 0u64;
    let mut output_time = Duration::ZERO;
    let run_started = Instant::now();
    // The rows are formatted on the sampling thread, beside the integrator. They wait in
    // a bounded batch and are formatted together: formatting a row between every few
    // samples evicts the sampling's code and branch history.
    let batch_rows = 256;
    let mut batch: Vec<f64> = Vec::with_capacity(batch_rows * columns.len());
    let summary = sim.run_pipelined(|s| {
        let started = Instant::now();
        s.values_into(&mut row);
        batch.extend_from_slice(&row);
        if batch.len() >= batch_rows * row.len() && write_error.is_none() {
            if let Err(e) = rows.write_rows(&mut csv, &batch) {
                write_error = Some(e);
            }
            batch.clear();
        }
        plot.push(s);
        done += 1;
        if done % bar_every == 0 {
            bar.set_position(done);
        }
        output_time += started.elapsed();
    });
    let run_time = run_started.elapsed();
    bar.finish_and_clear();
    let summary = summary?;
    let started = Instant::now();
    if write_error.is_none() {
        write_error = rows.write_rows(&mut csv, &batch).err();
    }
    output_time += started.elapsed();
    if let Some(e) = write_error {
        return Err(anyhow::Error::new(e));
    }
    csv.finish()?;
    let timing = Timing {
        integration: run_time,
        output: output_time,
    };

    let report = RunReport::new(
        &vehicle,
        &a.vehicle.vehicle,
        &a.vehicle.set,
        &spec,
        &sim,
        &summary,
    )
    .with_wall_time(timing.integration.as_secs_f64(), timing.output.as_secs_f64());
    let json = report.to_json();
    let path = staging.path("summary.json");
    std::fs::write(&path, report.to_json_text())
        .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", path.display()))?;
    let mut written = vec!["timeseries.csv".to_owned(), "summary.json".to_owned()];
    if !a.no_plots {
        written.extend(write_plots(&staging, &plot, &vehicle, &labels)?);
        write_report(&staging, &report, &json, &vehicle, &spec, &config, &labels)?;
        written.push("report.html".to_owned());
    }
    let out = staging.commit()?;
    if a.out.json {
        outln!("{}", serde_json::to_string_pretty(&json)?);
    } else {
        print_human(&vehicle, &spec, &config, &sim, &summary, &timing, &labels);
        outln!("wrote {}/ ({})", out.display(), written.join(", "));
    }
    Ok(())
}

/// The stations' names as the columns number them: `1`… for the half model, `l1`… then
/// `r1`… for the whole vehicle.
fn wheel_labels(vehicle: &Vehicle) -> Vec<String> {
    let n = vehicle.wheel_count();
    if vehicle.is_whole() {
        ["l", "r"]
            .iter()
            .flat_map(|side| (1..=n).map(move |i| format!("{side}{i}")))
            .collect()
    } else {
        (1..=n).map(|i| i.to_string()).collect()
    }
}

fn progress_bar(samples: u64, duration: f64) -> ProgressBar {
    if !std::io::stderr().is_terminal() || duration < 60.0 {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(samples), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("simulating {bar:40} {percent:>3}%  eta {eta}") {
        bar.set_style(style);
    }
    bar
}

/// Wall time of a run, split so that the integrator's speed is visible apart from the
/// cost of formatting and writing its output.
struct Timing {
    /// In `Simulation::run_pipelined`: the integration, with the samples' model
    /// evaluations, statistics and the sample callback beside it on a second thread.
    integration: Duration,
    /// In the sample callback (on the second thread, so overlapping `integration`) and
    /// the last rows' flush: CSV formatting and writing, plot decimation.
    output: Duration,
}

/// Writes the hull's, the seat's and the road's plots.
// Never inlined, as the plots' other functions: `bench/output_cost.py` reads their costs by name.
#[inline(never)]
fn write_hull_seat_and_road_plots(
    staging: &Staging,
    p: &PlotData,
    vehicle: &Vehicle,
    wheels: &[String],
) -> Result<()> {
    let mut hull = vec![
        Panel::new(
            "(a) angular displacement (pitch, nose-up +)",
            "pitch [mrad]",
            vec![Series::line("pitch", &p.t, &p.pitch_mrad)],
        ),
        Panel::new(
            "(b) vertical displacement (bounce, up +)",
            "z hull [mm]",
            vec![Series::line("z_hull", &p.t, &p.z_hull_mm)],
        ),
    ];
    if !p.roll_mrad.is_empty() {
        hull.push(Panel::new(
            "(c) roll (right side down +)",
            "roll [mrad]",
            vec![Series::line("roll", &p.t, &p.roll_mrad)],
        ));
    }
    write_panels(
        &staging.path("hull_response.svg"),
        &format!("{}: hull response", vehicle.name()),
        "time [s]",
        &hull,
    )?;
    write_chart(
        &staging.path("seat_acceleration.svg"),
        &format!("{}: seat vertical acceleration", vehicle.name()),
        "time [s]",
        "acceleration [m/s²]",
        &[Series::line("acc_seat", &p.t, &p.acc_seat)],
    )?;
    // Front and rear only: six overlaid, delayed copies of one profile hide each other.
    // On both tracks, the front wheels of each side: the two profiles side by side.
    let last = vehicle.wheel_count() - 1;
    let (road, title) = if p.roll_mrad.is_empty() {
        let mut road = vec![Series::line("front wheel (1)", &p.t, &p.road_mm[0])];
        if last > 0 {
            road.push(Series::line(
                format!("rear wheel ({})", last + 1),
                &p.t,
                &p.road_mm[last],
            ));
        }
        (road, "road input under the front and rear wheels")
    } else {
        let right_front = last + 1;
        let road = vec![
            Series::line(format!("left front ({})", wheels[0]), &p.t, &p.road_mm[0]),
            Series::line(
                format!("right front ({})", wheels[right_front]),
                &p.t,
                &p.road_mm[right_front],
            ),
        ];
        (
            road,
            "road input under the front wheels of the left and right tracks",
        )
    };
    write_chart(
        &staging.path("road.svg"),
        title,
        "time [s]",
        "road height [mm]",
        &road,
    )
}

/// Writes the plot of the stations' deflections, a line per wheel.
#[inline(never)]
fn write_deflection_plot(staging: &Staging, p: &PlotData, wheels: &[String]) -> Result<()> {
    let labels: Vec<String> = wheels.iter().map(|i| format!("wheel {i}")).collect();
    let defl: Vec<Series> = p
        .defl_mm
        .iter()
        .zip(&labels)
        .map(|(y, l)| Series::line(l.as_str(), &p.t, y))
        .collect();
    write_chart(
        &staging.path("suspension_deflection.svg"),
        "suspension deflection from static (compression +)",
        "time [s]",
        "deflection [mm]",
        &defl,
    )
}

/// Writes the plots, the stations' deflections (the largest, a line per wheel) on a second
/// thread beside the other three; returns their file names.
#[inline(never)]
fn write_plots(staging: &Staging, p: &PlotData, vehicle: &Vehicle, wheels: &[String]) -> Result<Vec<String>> {
    std::thread::scope(|scope| {
        let deflections = scope.spawn(|| write_deflection_plot(staging, p, wheels));
        let others = write_hull_seat_and_road_plots(staging, p, vehicle, wheels);
        let deflections = deflections
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
        // The first failure in the order the plots are listed.
        others.and(deflections)
    })?;
    Ok([
        "hull_response.svg",
        "seat_acceleration.svg",
        "road.svg",
        "suspension_deflection.svg",
    ]
    .map(String::from)
    .to_vec())
}

#[inline(never)]
fn write_report(
    staging: &Staging,
    report: &RunReport,
    json: &Value,
    vehicle: &Vehicle,
    spec: &RoadSpec,
    config: &RunConfig,
    labels: &[String],
) -> Result<()> {
    let mut r = Report::new(&format!("trackride: {} on {}", vehicle.name(), spec));
    r.paragraph(&format!(
        "{} at {:.1} km/h for {} s on `{}`; displacements are measured from the static equilibrium.",
        vehicle.name(),
        config.speed * 3.6,
        short_num(config.duration),
        spec
    ));
    for w in &report.warnings {
        r.paragraph(&format!("Warning: {w}"));
    }
    r.figure(
        &staging.path("hull_response.svg"),
        if vehicle.is_whole() {
            "Hull pitch, bounce and roll versus time"
        } else {
            "Hull pitch and bounce versus time"
        },
    )?;
    r.figure(
        &staging.path("seat_acceleration.svg"),
        "Seat vertical acceleration",
    )?;
    r.figure(
        &staging.path("road.svg"),
        "Road input under the wheels (after the contact filter)",
    )?;
    r.figure(
        &staging.path("suspension_deflection.svg"),
        "Suspension deflection of each station",
    )?;
    let pct = |fraction: f64| format!("{:.1}", fraction * 100.0);
    let rows: Vec<Vec<String>> = report
        .wheels
        .iter()
        .enumerate()
        .map(|(i, w)| {
            vec![
                labels.get(i).cloned().unwrap_or_default(),
                format!("{:.1}", w.peak_travel * 1e3),
                pct(w.bump_stop_fraction),
                pct(w.rebound_stop_fraction),
                pct(w.lift_off_fraction),
                format!("{:.0}", w.peak_tire_force),
            ]
        })
        .collect();
    r.table(
        "Road wheels",
        &[
            "wheel",
            "peak travel [mm]",
            "bump stop [%]",
            "rebound stop [%]",
            "tyre lift-off [%]",
            "peak tyre force [N]",
        ],
        &rows,
    );
    r.json_table("Summary", json);
    r.write(&staging.path("report.html"))
}

fn print_human(
    vehicle: &Vehicle,
    spec: &RoadSpec,
    config: &RunConfig,
    sim: &Simulation,
    s: &RunSummary,
    timing: &Timing,
    labels: &[String],
) {
    let eq = sim.equilibrium();
    outln!(
        "{} on {} at {:.1} km/h for {} s ({} samples)",
        vehicle.name(),
        spec,
        config.speed * 3.6,
        short_num(config.duration),
        s.samples
    );
    match sim.full_equilibrium() {
        None => outln!(
            "static: hull sinkage {:.1} mm, pitch {:.2} mrad, wheel loads {} N",
            eq.hull_sinkage() * 1e3,
            eq.pitch * 1e3,
            eq.tire_force
                .iter()
                .map(|f| format!("{f:.0}"))
                .collect::<Vec<_>>()
                .join(" ")
        ),
        Some(full) => {
            let loads = |k: usize| {
                full.sides[k]
                    .tire_force
                    .iter()
                    .map(|f| format!("{f:.0}"))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            outln!(
                "static: hull sinkage {:.1} mm, pitch {:.2} mrad, roll {:.2} mrad, wheel loads left {} N, right {} N",
                0.5 * (full.sides[0].hull_sinkage() + full.sides[1].hull_sinkage()) * 1e3,
                full.pitch * 1e3,
                // Rounded first, so that a roll of −1e-15 reads 0.00, not −0.00.
                (full.roll * 1e5).round() / 100.0 + 0.0,
                loads(0),
                loads(1)
            );
        }
    }
    outln!(
        "bounce  rms {:7.2} mm   peak {:7.2} mm",
        s.z_hull.rms * 1e3,
        s.z_hull.peak * 1e3
    );
    outln!(
        "pitch   rms {:7.2} mrad peak {:7.2} mrad",
        s.pitch.rms * 1e3,
        s.pitch.peak * 1e3
    );
    outln!(
        "seat    rms {:7.3} m/s² peak {:7.3} m/s²",
        s.acc_seat.rms,
        s.acc_seat.peak
    );
    if let Some(r) = &s.roll {
        outln!(
            "roll    rms {:7.2} mrad peak {:7.2} mrad",
            r.roll.rms * 1e3,
            r.roll.peak * 1e3
        );
        outln!(
            "seat y  rms {:7.3} m/s² peak {:7.3} m/s² (lateral, with g·roll)",
            r.acc_seat_y.rms,
            r.acc_seat_y.peak
        );
    }
    if let Some(c) = &s.comfort {
        outln!(
            "comfort a_w {:.3} m/s² (W_k, {}), VDV {:.2} m/s^1.75, absorbed power {:.1} W{}",
            c.seat.a_w,
            c.seat.comfort,
            c.seat.vdv,
            c.seat.absorbed_power,
            if c.seat.absorbed_power > trackride::comfort::ABSORBED_POWER_LIMIT_W {
                " (above the 6 W ride limit)"
            } else {
                ""
            }
        );
        outln!(
            "pitch   a_w {:.3} rad/s² (W_e), VDV {:.2} rad/s^1.75",
            c.pitch.a_w,
            c.pitch.vdv
        );
    }
    if let Some(c) = s.roll.as_ref().and_then(|r| r.comfort) {
        outln!(
            "roll    a_w {:.3} rad/s² (W_e); seat lateral a_w {:.3} m/s² (W_d)",
            c.roll.a_w,
            c.seat_y.a_w
        );
        outln!(
            "VTV     {:.3} m/s² ({}; ISO 2631-1 seat axes: y, z, 0.63·roll, 0.40·pitch)",
            c.vibration_total_value,
            c.comfort
        );
    }
    if let Some(k) = &s.shock {
        outln!(
            "shock   peak {:+.2} g / {:+.2} g (30 Hz low-pass){}, ISO 2631-5 D_z {:.2} m/s², S_e {:.3} MPa",
            k.peak_up_g,
            k.peak_down_g,
            if k.peak_up_g >= trackride::comfort::SHOCK_LIMIT_G {
                " (at or above the 2.5 g obstacle limit)"
            } else {
                ""
            },
            k.dz_m_s2,
            k.se_mpa
        );
    }
    outln!("wheel  travel[mm]  bump-stop  rebound-stop  lift-off");
    for (i, w) in s.wheels.iter().enumerate() {
        outln!(
            "{:>5}  {:10.1}  {:8.1}%  {:11.1}%  {:7.1}%",
            labels.get(i).map_or("", String::as_str),
            w.peak_travel * 1e3,
            w.bump_stop_fraction * 100.0,
            w.rebound_stop_fraction * 100.0,
            w.lift_off_fraction * 100.0
        );
    }
    for w in &s.warnings {
        outln!("warning: {w}");
    }
    outln!(
        "solver: {} steps ({} rejected), {} rhs evaluations in {:.1} ms ({:.0}× real time; output {:.1} ms)",
        s.solver.accepted_steps,
        s.solver.rejected_steps,
        s.solver.rhs_evaluations,
        timing.integration.as_secs_f64() * 1e3,
        config.duration / timing.integration.as_secs_f64().max(1e-9),
        timing.output.as_secs_f64() * 1e3
    );
}
