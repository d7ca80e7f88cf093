//! `trackride damper`: the virtual rig (`bench`) and identification from rig records
//! (`fit`). The arguments live beside each command's code, so that this file only
//! dispatches and neither command imports it.

mod bench;
mod fit;

use anyhow::Result;
use clap::Subcommand;

/// `trackride damper ...`
#[derive(Subcommand, Debug)]
pub enum DamperCommand {
    /// Virtual rig: drive the vehicle's damper with sinusoidal strokes, write records,
    /// loops and peak force against peak velocity.
    Bench(bench::BenchArgs),
    /// Identify a damper from rig records (CSV `t,displacement,force`; unit suffixes such
    /// as `displacement_mm`, `force_kN` are understood).
    Fit(fit::FitArgs),
}

pub fn run(cmd: &DamperCommand) -> Result<()> {
    match cmd {
        DamperCommand::Bench(a) => bench::run(a),
        DamperCommand::Fit(a) => fit::run(a),
    }
}
