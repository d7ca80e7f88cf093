//! The text of a run's time series (`timeseries.csv`): one header of column names, then
//! one row per output sample. Every front end that offers the file writes it through
//! here, so that the CLI's file and the browser's download are the same bytes.

use std::io::{self, Write};

/// Writes a run's samples as CSV: numbers as the shortest text that reads back to the
/// same f64 (Żmij's algorithm, the `zmij` crate, in Ryū's layout), comma-separated, `\n` after each row, no quoting (the column names
/// are plain identifiers and numbers never need it).
///
/// ```
/// use trackride::simulation::TimeSeriesCsv;
/// let columns = vec!["t".to_owned(), "z_hull".to_owned()];
/// let mut csv = TimeSeriesCsv::new(columns.len());
/// let mut text = Vec::new();
/// csv.write_header(&mut text, &columns).unwrap();
/// csv.write_rows(&mut text, &[0.0, -0.25, 0.01, 1e-9]).unwrap();
/// assert_eq!(String::from_utf8(text).unwrap(), "t,z_hull\n0.0,-0.25\n0.01,1e-9\n");
/// ```
pub struct TimeSeriesCsv {
    width: usize,
    number: zmij::Buffer,
}

impl TimeSeriesCsv {
    /// A writer of rows of `width` numbers, one per column.
    pub fn new(width: usize) -> TimeSeriesCsv {
        TimeSeriesCsv {
            width: width.max(1),
            number: zmij::Buffer::new(),
        }
    }

    /// Writes the header line: the column names, comma-separated.
    pub fn write_header(&self, w: &mut impl Write, columns: &[String]) -> io::Result<()> {
        writeln!(w, "{}", columns.join(","))
    }

    /// Writes `values`, consecutive rows of `width` numbers each (a last partial row is
    /// written as it is). Rows are written in batches by the callers because formatting
    /// between every few integration steps evicts the integrator's code and slows it.
    pub fn write_rows(&mut self, w: &mut impl Write, values: &[f64]) -> io::Result<()> {
        for row in values.chunks(self.width) {
            for (j, v) in row.iter().enumerate() {
                if j > 0 {
                    w.write_all(b",")?;
                }
                write_number(w, *v, self.number.format(*v))?;
            }
            w.write_all(b"\n")?;
        }
        Ok(())
    }
}

/// Writes `text`, `v` as `zmij` has it, in the contract's form: `zmij` writes a positive
/// exponent with a `+` (`1e+16`), which the contract (and Ryū, which wrote the file
/// before) does not. Only |v| ≥ 1e16 has one, so the others are not searched (a substring
/// search of every number cost more than formatting it).
fn write_number(w: &mut impl Write, v: f64, text: &str) -> io::Result<()> {
    if v.abs() >= 1e16 {
        if let Some(plus) = text.bytes().position(|b| b == b'+') {
            w.write_all(&text.as_bytes()[..plus])?;
            return w.write_all(&text.as_bytes()[plus + 1..]);
        }
    }
    w.write_all(text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_number_reads_back_exactly() {
        let values = [0.1 + 0.2, -1.0 / 3.0, 6.02e23, -0.0, 5e-324, 123456.789];
        let mut csv = TimeSeriesCsv::new(3);
        let mut text = Vec::new();
        csv.write_rows(&mut text, &values).unwrap();
        let text = String::from_utf8(text).unwrap();
        let read: Vec<f64> = text
            .lines()
            .flat_map(|l| l.split(','))
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(text.lines().count(), 2);
        for (a, b) in values.iter().zip(&read) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    /// Żmij writes what Ryū wrote before it, byte for byte: over random bit patterns
    /// (every exponent, NaNs and infinities) and over a run's magnitudes.
    #[test]
    fn numbers_are_ryus_text() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let mut csv = TimeSeriesCsv::new(1);
        let mut ryu = ryu::Buffer::new();
        for k in 0..400_000 {
            let v = if k % 2 == 0 {
                f64::from_bits(rng.random())
            } else {
                (rng.random::<f64>() - 0.5) * 10f64.powi(rng.random_range(-12..8))
            };
            let mut text = Vec::new();
            csv.write_rows(&mut text, &[v]).unwrap();
            let want = if v.is_finite() {
                ryu.format_finite(v)
            } else {
                ryu.format(v)
            };
            assert_eq!(std::str::from_utf8(&text).unwrap(), format!("{want}\n"), "{v:e}");
        }
    }

    /// The text of the output contract: no `+` in a positive exponent, the exponent form
    /// outside 1e-5 ≤ |v| < 1e16, a `.0` on whole numbers.
    #[test]
    fn numbers_are_written_as_the_contract_has_them() {
        let cases = [
            (1e16, "1e16"),
            (1.234e21, "1.234e21"),
            (-6.02e23, "-6.02e23"),
            (f64::MAX, "1.7976931348623157e308"),
            (9999999999999998.0, "9999999999999998.0"),
            (1e-5, "0.00001"),
            (1e-7, "1e-7"),
            (-2.5e-8, "-2.5e-8"),
            (5e-324, "5e-324"),
            (0.0, "0.0"),
            (-0.0, "-0.0"),
            (100.0, "100.0"),
            (0.1 + 0.2, "0.30000000000000004"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
        ];
        let mut csv = TimeSeriesCsv::new(cases.len());
        let mut text = Vec::new();
        let values: Vec<f64> = cases.iter().map(|c| c.0).collect();
        csv.write_rows(&mut text, &values).unwrap();
        let want: Vec<&str> = cases.iter().map(|c| c.1).collect();
        assert_eq!(String::from_utf8(text).unwrap(), want.join(",") + "\n");
    }
}
