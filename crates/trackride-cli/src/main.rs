//! `trackride`: command-line front end of the trackride library.
//!
//! Exit status: 0 ok, 2 bad input or usage (one line naming the file, key, value and
//! what is allowed), 1 a run that failed (solver or equilibrium, a sweep with failed
//! cases, an output that could not be written), 130 and 143 interrupted by SIGINT and
//! SIGTERM (staging folders removed), 141 standard output closed by its reader (a
//! broken pipe: quietly, as `cat` and the other Unix tools, which die of SIGPIPE).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

// First, so that its `outln!` and `errln!` are in scope in the modules below.
#[macro_use]
mod console;
mod args;
mod commands;
mod common;
mod input;
mod output;
mod plot;
mod report;
mod space;
mod units;

use commands::{comfort, damper, fmu, modes, ride_limit, road, shock_limit, simulate, suspension, sweep};
use common::InputError;

/// Ride dynamics of tracked vehicles: hull bounce and pitch of a half-vehicle model
/// with torsion-bar suspension and hydraulic shock absorbers (built-in: BMP-1).
#[derive(Parser, Debug)]
#[command(name = "trackride", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Simulate a run over a road: time series, summary, plots and an HTML report.
    #[command(allow_negative_numbers = true)]
    Simulate(simulate::SimulateArgs),
    /// Write a road profile (x, z) to CSV.
    #[command(allow_negative_numbers = true)]
    Road(road::RoadArgs),
    /// Torsion-bar characteristic: force and stiffness versus wheel travel.
    Suspension(suspension::SuspensionArgs),
    /// Modes of the model linearised about its static equilibrium.
    Modes(modes::ModesArgs),
    /// Frequency response (bounce, pitch, seat acceleration) to a sinusoidal road.
    #[command(allow_negative_numbers = true)]
    Frf(modes::FrfArgs),
    /// Ride comfort (ISO 2631-1, absorbed power) of an acceleration record.
    Comfort(comfort::ComfortArgs),
    /// Shock absorber: virtual test rig and identification from rig records.
    Damper {
        #[command(subcommand)]
        command: damper::DamperCommand,
    },
    /// Run every combination of speeds, roads and vehicle-key values in parallel:
    /// results.csv (one row per case, written as cases finish; --resume), plots, summary.
    #[command(allow_negative_numbers = true)]
    Sweep(sweep::SweepArgs),
    /// Ride-limited speed (absorbed power at the seat reaching a limit, 6 W) on each
    /// road, and the plot of that speed versus terrain roughness.
    #[command(allow_negative_numbers = true)]
    RideLimit(ride_limit::RideLimitArgs),
    /// Obstacle-limited speed (the peak seat acceleration over a half-round obstacle
    /// reaching a limit, 2.5 g) per obstacle height, and NRMM's obstacle-crossing curve.
    #[command(allow_negative_numbers = true)]
    ShockLimit(shock_limit::ShockLimitArgs),
    /// Write an FMI 2.0 co-simulation FMU of the vehicle (for Simulink, Dymola,
    /// OpenModelica, FMPy).
    Fmu(fmu::FmuArgs),
}

/// Parses the command line; usage errors become one line and exit status 2.
fn parse_cli() -> Result<Cli, ExitCode> {
    match Cli::try_parse() {
        Ok(cli) => Ok(cli),
        Err(e) if !e.use_stderr() => {
            // --help and --version: print as clap formats them.
            let printed = e.print().err();
            match printed.or_else(console::finish_stdout) {
                Some(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(ExitCode::from(BROKEN_PIPE)),
                Some(e) => {
                    errln!("error: cannot write to standard output: {e}");
                    Err(ExitCode::from(1))
                }
                None => Err(ExitCode::SUCCESS),
            }
        }
        Err(e) => {
            let text = e.render().to_string();
            let line: Vec<&str> = text
                .lines()
                .map(str::trim)
                .filter(|l| {
                    !l.is_empty() && !l.starts_with("For more information") && !l.starts_with("Usage:")
                })
                .collect();
            errln!("{}", output::with_shown_paths(&line.join(" ")));
            Err(ExitCode::from(2))
        }
    }
}

/// Exit status when standard output's reader has gone (128 + SIGPIPE, as a shell
/// reports a tool killed by the signal).
const BROKEN_PIPE: u8 = 141;

fn main() -> ExitCode {
    let cli = match parse_cli() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    output::install_signal_handlers();
    let result = match &cli.command {
        Command::Simulate(a) => simulate::run(a),
        Command::Road(a) => road::run(a),
        Command::Suspension(a) => suspension::run(a),
        Command::Damper { command } => damper::run(command),
        Command::Comfort(a) => comfort::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::RideLimit(a) => ride_limit::run(a),
        Command::ShockLimit(a) => shock_limit::run(a),
        Command::Modes(a) => modes::modes(a),
        Command::Frf(a) => modes::frf(a),
        Command::Fmu(a) => fmu::run(a),
    };
    let stdout = console::finish_stdout();
    match result {
        Ok(()) => match stdout {
            None => ExitCode::SUCCESS,
            Some(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::from(BROKEN_PIPE),
            Some(e) => {
                errln!("error: cannot write to standard output: {e}");
                ExitCode::from(1)
            }
        },
        Err(e) => {
            let input = e.downcast_ref::<InputError>().is_some()
                || e.downcast_ref::<trackride::Error>()
                    .is_some_and(|e| e.is_input_error());
            // The library's message as it is, its keys named as the flags that set them.
            let message = flag_words(&format!("{e:#}").replace(['\n', '\r'], " "));
            errln!("error: {}", output::with_shown_paths(&message));
            if input {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

/// The library's keys of run settings, as the flags that set them: the library speaks of
/// its fields, the user typed flags.
const FLAG_OF_KEY: [(&str, &str); 6] = [
    ("dt_out = ", "--dt-out = "),
    ("solver = ", "--solver = "),
    ("solver.rtol = ", "--rtol = "),
    ("solver.atol = ", "--atol = "),
    ("solver.dt = ", "--dt = "),
    ("override = ", "--set "),
];

/// `message` with the library's keys of run settings replaced by their flags.
fn flag_words(message: &str) -> String {
    let mut text = message.to_owned();
    for (key, flag) in FLAG_OF_KEY {
        text = text.replace(key, flag);
    }
    text
}
