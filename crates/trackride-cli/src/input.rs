//! Bounded reading of input files and of the numeric CSV records (road files, comfort
//! records, rig records). Depends on `csv`, `libc`, std and the library only, so that the fuzz targets and
//! the property tests include this very file (`#[path]`) and exercise the code the
//! binary runs. Errors are one line of text naming the file.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use trackride::short_num;

/// Largest CSV input by default [MiB] (`TRACKRIDE_MAX_INPUT_MB`).
pub const DEFAULT_MAX_INPUT_MB: u64 = 1024;
/// Largest vehicle file by default [MiB] (`TRACKRIDE_MAX_VEHICLE_MB`).
pub const DEFAULT_MAX_VEHICLE_MB: u64 = 16;
/// Longest CSV line by default [KiB] (`TRACKRIDE_MAX_LINE_KB`).
pub const DEFAULT_MAX_LINE_KB: u64 = 1024;
/// Most data rows of a CSV input by default (`TRACKRIDE_MAX_ROWS`).
pub const DEFAULT_MAX_ROWS: u64 = 50_000_000;
/// Largest FMU binary (`trackride fmu --library`) by default [MiB]
/// (`TRACKRIDE_MAX_LIBRARY_MB`): a release build with debug information is about 20.
pub const DEFAULT_MAX_LIBRARY_MB: u64 = 256;

/// What an input may make the tool read.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// File size [bytes].
    pub bytes: u64,
    /// Line length [bytes].
    pub line: usize,
    /// Data rows (lines after the header).
    pub rows: usize,
}

/// An environment variable that raises (or lowers) a limit, with its default.
fn env_limit(var: &str, default: u64) -> Result<u64, String> {
    match std::env::var(var) {
        Err(_) => Ok(default),
        Ok(text) => match text.trim().parse::<u64>() {
            Ok(v) if v > 0 => Ok(v),
            _ => Err(format!(
                "{var}={text}: expected a whole number > 0 (default {default})"
            )),
        },
    }
}

impl Limits {
    /// The limits for CSV inputs, from the environment or the defaults.
    pub fn csv() -> Result<Limits, String> {
        Ok(Limits {
            bytes: env_limit("TRACKRIDE_MAX_INPUT_MB", DEFAULT_MAX_INPUT_MB)?.saturating_mul(1 << 20),
            line: usize::try_from(
                env_limit("TRACKRIDE_MAX_LINE_KB", DEFAULT_MAX_LINE_KB)?.saturating_mul(1 << 10),
            )
            .unwrap_or(usize::MAX),
            rows: usize::try_from(env_limit("TRACKRIDE_MAX_ROWS", DEFAULT_MAX_ROWS)?).unwrap_or(usize::MAX),
        })
    }

    /// The size limit of a vehicle file [bytes].
    pub fn vehicle_bytes() -> Result<u64, String> {
        Ok(env_limit("TRACKRIDE_MAX_VEHICLE_MB", DEFAULT_MAX_VEHICLE_MB)?.saturating_mul(1 << 20))
    }

    /// The size limit of the FMU's binary [bytes].
    pub fn library_bytes() -> Result<u64, String> {
        Ok(env_limit("TRACKRIDE_MAX_LIBRARY_MB", DEFAULT_MAX_LIBRARY_MB)?.saturating_mul(1 << 20))
    }
}

/// Opens `path` for reading only if it is a regular file. The open itself never waits:
/// a named pipe with no writer would otherwise block `open(2)` forever, so the file is
/// opened with `O_NONBLOCK` and the opened handle (not the path, which may change in
/// between) is checked. For a regular file `O_NONBLOCK` changes nothing.
/// `what` names the input (`vehicle file`) in the refusal.
pub fn open_regular(path: &Path, what: &str) -> Result<File, String> {
    use std::os::unix::fs::OpenOptionsExt;
    let name = path.display();
    let not_regular = |meta: &std::fs::Metadata| {
        let kind = if meta.is_dir() {
            "a folder"
        } else {
            "not a regular file (a device, pipe or socket)"
        };
        format!("{name}: is {kind}: the {what} must be a regular file")
    };
    let file = match std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_NOCTTY)
        .open(path)
    {
        Ok(file) => file,
        Err(e) => {
            // A socket cannot be opened at all (ENXIO): say what it is rather than the
            // kernel's "no such device or address".
            return Err(match std::fs::metadata(path) {
                Ok(meta) if !meta.is_file() => not_regular(&meta),
                _ => format!("{name}: cannot read {what}: {e}"),
            });
        }
    };
    let meta = file
        .metadata()
        .map_err(|e| format!("{name}: cannot read {what}: {e}"))?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    Ok(file)
}

/// Reads a whole input file of at most `max` bytes: the one way the tool reads a path
/// it is given. Only a regular file is read ([`open_regular`]): a device (`/dev/zero`),
/// a pipe, a socket or a folder is refused at once, before any byte, and a file that
/// grows past the limit while it is read is refused at the limit.
/// `what` names the input (`vehicle file`), `raise` how to raise the limit.
pub fn read_file(path: &Path, what: &str, max: u64, raise: &str) -> Result<Vec<u8>, String> {
    let name = path.display();
    let file = open_regular(path, what)?;
    let meta = file
        .metadata()
        .map_err(|e| format!("{name}: cannot read {what}: {e}"))?;
    let too_big = || {
        format!(
            "{name}: the {what} is larger than the limit of {} MiB (set {raise} to raise it)",
            max >> 20
        )
    };
    if meta.len() > max {
        return Err(too_big());
    }
    let mut bytes = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
    file.take(max.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| format!("{name}: cannot read {what}: {e}"))?;
    if bytes.len() as u64 > max {
        return Err(too_big());
    }
    Ok(bytes)
}

/// Refuses text with a line longer than `limits.line` or more than `limits.rows` lines
/// after the header, before the CSV parser buffers it.
fn check_lines(bytes: &[u8], name: &str, limits: &Limits) -> Result<(), String> {
    let mut lines = 0usize;
    for line in bytes.split(|&b| b == b'\n') {
        if line.len() > limits.line {
            return Err(format!(
                "{name}: line {} is longer than the limit of {} KiB (set TRACKRIDE_MAX_LINE_KB to raise it)",
                lines + 1,
                limits.line >> 10
            ));
        }
        lines += 1;
    }
    // The header, and the empty piece after a final newline, are not rows.
    let rows = lines.saturating_sub(1 + usize::from(bytes.ends_with(b"\n")));
    if rows > limits.rows {
        return Err(format!(
            "{name}: {rows} rows, more than the limit of {} (set TRACKRIDE_MAX_ROWS to raise it)",
            limits.rows
        ));
    }
    Ok(())
}

/// Index and name of each column called exactly as in `names`; `missing(name)` words
/// the refusal of an absent one.
pub fn named_columns(
    headers: &csv::StringRecord,
    names: &[&str],
    missing: impl Fn(&str) -> String,
) -> Result<Vec<(usize, String)>, String> {
    names
        .iter()
        .map(|c| {
            headers
                .iter()
                .position(|h| h == *c)
                .map(|i| (i, c.to_string()))
                .ok_or_else(|| missing(c))
        })
        .collect()
}

/// Parses the columns of a numeric CSV (the text of file `name`) that `pick` chooses
/// from the header (index and display name each), refusing any cell that is not a
/// finite number with one line naming the file, line and column.
pub fn numeric_columns(
    bytes: &[u8],
    name: &str,
    limits: &Limits,
    pick: impl FnOnce(&csv::StringRecord) -> Result<Vec<(usize, String)>, String>,
) -> Result<Vec<Vec<f64>>, String> {
    check_lines(bytes, name, limits)?;
    let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(bytes);
    let headers = reader.headers().map_err(|e| format!("{name}: {e}"))?.clone();
    let columns = pick(&headers)?;
    let mut values = vec![Vec::new(); columns.len()];
    for (row, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| format!("{name}: {e}"))?;
        for ((index, column), out) in columns.iter().zip(values.iter_mut()) {
            let s = rec.get(*index).unwrap_or("");
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => out.push(v),
                _ => {
                    let shown: String = s.chars().take(40).collect();
                    let more = if shown.len() < s.len() { "…" } else { "" };
                    return Err(format!(
                        "{name}: line {}: {column} = `{shown}{more}`: expected a finite number",
                        row + 2
                    ));
                }
            }
        }
    }
    Ok(values)
}

/// The `x,z` columns of a road file [m].
pub fn road_columns(bytes: &[u8], name: &str, limits: &Limits) -> Result<(Vec<f64>, Vec<f64>), String> {
    let mut cols = numeric_columns(bytes, name, limits, |headers| {
        named_columns(headers, &["x", "z"], |c| {
            format!("{name}: missing column `{c}` (header must contain x,z in metres)")
        })
    })?;
    let z = cols.pop().unwrap_or_default();
    let x = cols.pop().unwrap_or_default();
    Ok((x, z))
}

/// The `t` column and the column `column` of an acceleration record.
pub fn comfort_columns(
    bytes: &[u8],
    name: &str,
    column: &str,
    limits: &Limits,
) -> Result<(Vec<f64>, Vec<f64>), String> {
    let mut cols = numeric_columns(bytes, name, limits, |headers| {
        named_columns(headers, &["t", column], |c| {
            let shown: Vec<String> = headers
                .iter()
                .take(12)
                .map(|h| h.chars().take(40).collect())
                .collect();
            format!("{name}: no column `{c}` (columns: {})", shown.join(", "))
        })
    })?;
    let acc = cols.pop().unwrap_or_default();
    let t = cols.pop().unwrap_or_default();
    Ok((t, acc))
}

/// The sample interval of a time column [s], which must be uniform and increasing (the
/// comfort filters assume a uniform interval).
pub fn uniform_interval(t: &[f64], name: &str) -> Result<f64, String> {
    if t.len() < 2 {
        return Err(format!("{name}: {} samples: at least 2 are needed", t.len()));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(format!(
            "{name}: t from {} to {} s: time must increase",
            short_num(t[0]),
            short_num(t[t.len() - 1])
        ));
    }
    if let Some(k) = (1..t.len()).find(|&k| ((t[k] - t[k - 1]) - dt).abs() > 1e-3 * dt || t[k] <= t[k - 1]) {
        return Err(format!(
            "{name}: line {}: t = {}: samples must be uniformly spaced (interval {} s) and increasing",
            k + 2,
            short_num(t[k]),
            short_num(dt)
        ));
    }
    Ok(dt)
}

/// A column found in a record's header, with the factor to SI.
#[derive(Debug, Clone)]
pub struct Column {
    /// Position in the header.
    pub index: usize,
    /// The name as written.
    pub name: String,
    /// Factor to SI units.
    pub scale: f64,
}

/// The column `quantity`, bare or with one of the unit suffixes in `units`.
fn unit_column(
    headers: &csv::StringRecord,
    name: &str,
    quantity: &str,
    units: &[(&str, f64)],
) -> Result<Column, String> {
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
    let header: String = headers
        .iter()
        .collect::<Vec<_>>()
        .join(",")
        .chars()
        .take(200)
        .collect();
    Err(format!(
        "{name}: missing column `{quantity}` (accepted: {}; header is {header})",
        names.join(", "),
    ))
}

/// A rig record's columns in SI units: time [s], displacement [m], force [N], and a
/// note of the columns and factors used.
pub fn rig_columns(bytes: &[u8], name: &str, limits: &Limits) -> Result<([Vec<f64>; 3], String), String> {
    let mut found: Vec<Column> = Vec::new();
    let cols = numeric_columns(bytes, name, limits, |headers| {
        let times = [("", 1.0), ("s", 1.0), ("ms", 1e-3)];
        let t = unit_column(headers, name, "t", &times)
            .or_else(|_| unit_column(headers, name, "time", &times))?;
        let x = unit_column(
            headers,
            name,
            "displacement",
            &[("", 1.0), ("m", 1.0), ("cm", 1e-2), ("mm", 1e-3)],
        )?;
        let f = unit_column(headers, name, "force", &[("", 1.0), ("n", 1.0), ("kn", 1e3)])?;
        found = vec![t, x, f];
        Ok(found.iter().map(|c| (c.index, c.name.clone())).collect())
    })?;
    let mut scaled = cols
        .into_iter()
        .zip(&found)
        .map(|(v, c)| v.into_iter().map(|x| x * c.scale).collect::<Vec<f64>>());
    let note = found
        .iter()
        .map(|c| format!("{} [×{}]", c.name, c.scale))
        .collect::<Vec<_>>()
        .join(", ");
    let mut next = || scaled.next().unwrap_or_default();
    Ok(([next(), next(), next()], note))
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: Limits = Limits {
        bytes: 1 << 20,
        line: 64,
        rows: 3,
    };

    #[test]
    fn limits_are_checked_before_parsing() {
        assert!(road_columns(b"x,z\n0,0\n1,0\n", "r", &LIMITS).is_ok());
        let e = road_columns(b"x,z\n0,0\n1,0\n2,0\n3,0\n", "r", &LIMITS).unwrap_err();
        assert!(e.contains("TRACKRIDE_MAX_ROWS"), "{e}");
        let long = format!("x,z\n0,{}\n", "1".repeat(100));
        let e = road_columns(long.as_bytes(), "r", &LIMITS).unwrap_err();
        assert!(e.contains("line 2") && e.contains("TRACKRIDE_MAX_LINE_KB"), "{e}");
    }

    #[test]
    fn devices_are_refused_without_reading() {
        let e = read_file(Path::new("/dev/zero"), "road file", 1 << 20, "X").unwrap_err();
        assert!(e.contains("/dev/zero") && e.contains("regular file"), "{e}");
    }

    #[test]
    fn rig_columns_take_units() {
        let (cols, note) = rig_columns(b"time_ms,displacement_mm,force_kN\n0,1,2\n", "r", &LIMITS).unwrap();
        assert_eq!(cols, [vec![0.0], vec![0.001], vec![2000.0]]);
        assert!(note.contains("force_kN"));
    }
}
