//! The sweep's record in its folder: results.csv (one row per finished case) and
//! sweep_inputs.json (the settings and input files it was run with). Kept apart from
//! the running so that what `--resume` accepts can be read in one place; nothing here
//! knows the command's arguments, only the header and settings it is given.

use std::collections::{HashMap, HashSet};
use std::fs::{self, File, OpenOptions};
use std::path::Path;

use anyhow::{Context, Result};
use serde_json::Value;
use trackride::study::SweepPlan;

use crate::common::{input_error, read_csv_input};
use crate::output::replace_file;

/// Results file in the output directory, one row per case.
pub(super) const RESULTS: &str = "results.csv";
/// Fixed inputs of the sweep that wrote `results.csv`, checked by `--resume`.
pub(super) const INPUTS: &str = "sweep_inputs.json";
/// The method of every sweep whose record holds no `solver` (those written before
/// `--solver` reached the sweep).
const RECORDED_BEFORE_SOLVER: &str = "dopri5";
/// An existing results file: header, complete records, and whether an unfinished last
/// line (a row cut off by an interruption) follows them. Reading never changes the file.
pub(super) struct Results {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
    unfinished: usize,
}

/// Reads `path` if it exists (bounded as every CSV input).
fn read_results(path: &Path) -> Result<Option<Results>> {
    let name = path.display();
    match fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(input_error(format!("{name}: cannot read: {e}"))),
        Ok(m) if !m.is_file() => {
            return Err(input_error(format!(
                "{name}: is not a regular file: give another --out"
            )))
        }
        Ok(_) => {}
    }
    let (mut bytes, _) = read_csv_input(path, "results file")?;
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let unfinished = bytes.len() - complete;
    bytes.truncate(complete);
    if bytes.is_empty() {
        return Ok(None);
    }
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(bytes.as_slice());
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| input_error(format!("{name}: {e}")))?
        .iter()
        .map(String::from)
        .collect();
    let mut rows = Vec::new();
    for (k, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| input_error(format!("{name}: {e}")))?;
        if rec.len() != header.len() {
            return Err(input_error(format!(
                "{name}: line {}: {} fields, the header has {}: fix or remove the line, or run without --resume",
                k + 2,
                rec.len(),
                header.len()
            )));
        }
        rows.push(rec.iter().map(String::from).collect());
    }
    Ok(Some(Results {
        header,
        rows,
        unfinished,
    }))
}

/// CSV text of a header and rows.
fn csv_text(header: &[String], rows: &[Vec<String>]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for r in rows {
        w.write_record(r)?;
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// The smallest `n` for which neither `results.<n>.csv` nor `sweep_inputs.<n>.json` exists.
fn free_generation(dir: &Path) -> u32 {
    (1..)
        .find(|n| {
            !dir.join(format!("results.{n}.csv")).exists()
                && !dir.join(format!("sweep_inputs.{n}.json")).exists()
        })
        .unwrap_or(u32::MAX)
}

/// The record of the sweep that `--resume` carries on, checked whole before anything in
/// the folder changes: results.csv with this sweep's header, and sweep_inputs.json with
/// this sweep's settings and input files. A record that is missing, unreadable or does
/// not match is refused: resuming it would mix rows of other settings with new ones.
pub(super) fn resumable(header: &[String], inputs: &Value, dir: &Path) -> Result<Results> {
    let path = dir.join(RESULTS);
    let inputs_path = dir.join(INPUTS);
    let start_over = "run without --resume to start over";
    let results = read_results(&path)?.ok_or_else(|| {
        input_error(format!(
            "{}: missing or empty: there is no sweep to resume in {} ({start_over})",
            path.display(),
            dir.display()
        ))
    })?;
    if results.header != header {
        return Err(input_error(format!(
            "{}: header differs from this sweep's columns (file: {}; this sweep: {}): use the same --vary/multi-value --set keys as the run that wrote it, or {start_over}",
            path.display(),
            results.header.join(","),
            header.join(",")
        )));
    }
    let unreadable = |why: String| {
        input_error(format!(
            "{}: {why}: the record of the sweep's settings is needed to resume it ({start_over})",
            inputs_path.display()
        ))
    };
    // Bounded as every input: the record is a few hundred bytes.
    let bytes =
        crate::input::read_file(&inputs_path, "sweep record", 1 << 20, "a smaller file").map_err(|e| {
            let why = e
                .strip_prefix(&format!("{}: ", inputs_path.display()))
                .unwrap_or(&e)
                .to_owned();
            unreadable(why)
        })?;
    let text = String::from_utf8(bytes)
        .map_err(|e| unreadable(format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to())))?;
    let old: Value = serde_json::from_str(&text).map_err(|e| unreadable(format!("not JSON ({e})")))?;
    let Some(old) = old.as_object() else {
        return Err(unreadable("not a JSON object".into()));
    };
    let new = inputs.as_object().into_iter().flatten();
    // Records written before the integrator could be chosen hold no `solver`: those
    // sweeps all ran Dormand–Prince 5(4), and resume as such.
    let before_solver = Value::from(RECORDED_BEFORE_SOLVER);
    let shown = |v: Option<&Value>| match v {
        Some(v) => v.to_string(),
        None => "nothing".to_owned(),
    };
    for (k, v) in new {
        let recorded = old.get(k).or(match k.as_str() {
            "solver" => Some(&before_solver),
            _ => None,
        });
        if recorded == Some(v) {
            continue;
        }
        if k == "vehicle_sha256" || k == "road_files_sha256" {
            return Err(input_error(format!(
                "{}: written with other input files ({k} differs: the vehicle or a road file changed since): resume with the same files, or {start_over}",
                path.display()
            )));
        }
        return Err(input_error(format!(
            "{}: written with {k} = {}, this sweep has {k} = {} (record {}): resume with the same settings, or {start_over}",
            path.display(),
            shown(recorded),
            shown(Some(v)),
            inputs_path.display()
        )));
    }
    if let Some(k) = old.keys().find(|k| inputs.get(k.as_str()).is_none()) {
        return Err(unreadable(format!(
            "holds `{k}`, which this trackride does not record"
        )));
    }
    Ok(results)
}

/// Opens results.csv for this sweep: new (header only) or, with `--resume`, the kept
/// rows of the old one. Returns the writer and the ids already done. Nothing in the
/// folder changes before every check has passed; a new sweep keeps the rows of an
/// earlier one as `results.<n>.csv`.
pub(super) fn open_results(
    header: &[String],
    inputs: &Value,
    resume: bool,
    dir: &Path,
) -> Result<(csv::Writer<File>, HashSet<String>)> {
    let path = dir.join(RESULTS);
    let inputs_path = dir.join(INPUTS);
    let inputs_text = serde_json::to_string_pretty(inputs)? + "\n";
    let mut done = HashSet::new();
    if resume {
        let Results { rows, unfinished, .. } = resumable(header, inputs, dir)?;
        let status = header.len() - 1;
        let mut kept = Vec::new();
        for r in &rows {
            if r[status] == "ok" && done.insert(r[0].clone()) {
                kept.push(r.clone());
            }
        }
        if unfinished > 0 {
            errln!(
                "note: {}: dropping an unfinished last row ({unfinished} bytes)",
                path.display()
            );
        }
        if kept.len() != rows.len() || unfinished > 0 {
            // Failed cases run again: drop their old rows so that each case appears once.
            // Replaced by a rename, so that an interruption here keeps the old file whole.
            replace_file(dir, RESULTS, &csv_text(header, &kept)?)?;
        }
        // The record matches this sweep (resumable checked it): it stays as it is.
        let file = OpenOptions::new()
            .append(true)
            .open(&path)
            .with_context(|| format!("cannot append to {}", path.display()))?;
        return Ok((csv::Writer::from_writer(file), done));
    }
    if fs::symlink_metadata(&path).is_ok_and(|m| m.len() > 0) {
        // A new sweep never destroys an earlier one's rows: they are moved aside.
        let n = free_generation(dir);
        let kept = dir.join(format!("results.{n}.csv"));
        fs::rename(&path, &kept).with_context(|| format!("cannot move {} aside", path.display()))?;
        if inputs_path.exists() {
            fs::rename(&inputs_path, dir.join(format!("sweep_inputs.{n}.json")))
                .with_context(|| format!("cannot move {} aside", inputs_path.display()))?;
        }
        errln!(
            "note: kept the earlier results as {} (use --resume to carry on a sweep instead of starting over)",
            kept.display()
        );
    }
    replace_file(dir, INPUTS, inputs_text.as_bytes())?;
    replace_file(dir, RESULTS, &csv_text(header, &[])?)?;
    let file = OpenOptions::new()
        .append(true)
        .open(&path)
        .with_context(|| format!("cannot append to {}", path.display()))?;
    Ok((csv::Writer::from_writer(file), done))
}

/// Figures of the ok cases of this sweep, from results.csv (old and new rows alike):
/// case index → (a_w, absorbed power [W], z_hull RMS [m]).
pub(super) type Table = HashMap<usize, [f64; 3]>;

pub(super) fn read_table(path: &Path, sweep: &SweepPlan) -> Result<Table> {
    let (header, rows) = read_results(path)?
        .map(|r| (r.header, r.rows))
        .unwrap_or_default();
    let col = |c: &str| header.iter().position(|h| h == c);
    let (Some(aw), Some(pw), Some(z), Some(st)) = (
        col("a_w"),
        col("absorbed_power"),
        col("z_hull_rms"),
        col("status"),
    ) else {
        return Ok(Table::new());
    };
    let index: HashMap<&str, usize> = sweep
        .cases()
        .iter()
        .enumerate()
        .map(|(i, c)| (c.id.as_str(), i))
        .collect();
    let value = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
    Ok(rows
        .iter()
        .filter(|r| r[st] == "ok")
        .filter_map(|r| {
            index
                .get(r[0].as_str())
                .map(|&i| (i, [value(&r[aw]), value(&r[pw]), value(&r[z])]))
        })
        .collect())
}
