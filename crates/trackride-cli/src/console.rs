//! Standard output and error, and the text of the messages written there.
//!
//! Lines go through `outln!`/`errln!` rather than `println!`/`eprintln!`: a closed pipe
//! or a full disk must end the run with its exit status, never with a panic.

use std::fmt;
use std::io::{self, Write};
use std::sync::{Mutex, MutexGuard, OnceLock};

/// `message` with every decimal number of more than 6 significant digits (float noise
/// such as `5.6000000000000005`, or `1e300` written out in 301 digits, as values echoed
/// by a spec's display reach a message) rewritten by [`trackride::short_num`].
/// Numbers inside words and paths (`run_1234567.csv`) and integers that fit in 20
/// digits (seeds, line numbers) are left alone.
pub fn shorten_numbers(message: &str) -> String {
    let chars: Vec<char> = message.chars().collect();
    let mut out = String::with_capacity(message.len());
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let boundary =
            i == 0 || !(chars[i - 1].is_alphanumeric() || matches!(chars[i - 1], '_' | '/' | '.' | '\\'));
        if !(c.is_ascii_digit() && boundary) {
            out.push(c);
            i += 1;
            continue;
        }
        let mut end = i;
        while end < chars.len() && (chars[end].is_ascii_digit() || chars[end] == '.') {
            end += 1;
        }
        // A trailing dot ends a sentence, not the number.
        while end > i && chars[end - 1] == '.' {
            end -= 1;
        }
        let token: String = chars[i..end].iter().collect();
        let mut exp_end = end;
        if end < chars.len() && matches!(chars[end], 'e' | 'E') {
            let mut k = end + 1;
            if k < chars.len() && matches!(chars[k], '+' | '-') {
                k += 1;
            }
            let digits = k;
            while k < chars.len() && chars[k].is_ascii_digit() {
                k += 1;
            }
            if k > digits {
                exp_end = k;
            }
        }
        let digits = token.chars().filter(char::is_ascii_digit).collect::<String>();
        let significant = digits.trim_start_matches('0').len();
        let dots = token.matches('.').count();
        let noisy = match dots {
            0 => token.len() > 20,
            1 => significant > 6 || token.len() > 12,
            _ => false,
        };
        let whole: String = chars[i..exp_end].iter().collect();
        match whole.parse::<f64>() {
            Ok(v) if noisy => out.push_str(&trackride::short_num(v)),
            _ => out.push_str(&whole),
        }
        i = exp_end;
    }
    out
}

/// The first error writing to standard output, if any.
fn stdout_error() -> MutexGuard<'static, Option<io::Error>> {
    static ERROR: OnceLock<Mutex<Option<io::Error>>> = OnceLock::new();
    ERROR
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner())
}

/// Writes a line to standard output. The first failure is kept for [`finish_stdout`]
/// and later lines are dropped: a closed pipe or a full disk never panics.
pub fn outln(args: fmt::Arguments) {
    let mut error = stdout_error();
    if error.is_some() {
        return;
    }
    let mut out = io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.write_all(b"\n")) {
        *error = Some(e);
    }
}

/// Writes a line to standard error, ignoring failure (there is nowhere left to report it).
pub fn errln(args: fmt::Arguments) {
    let mut err = io::stderr().lock();
    let _ = err.write_fmt(args).and_then(|()| err.write_all(b"\n"));
}

/// Flushes standard output and returns its first write error.
pub fn finish_stdout() -> Option<io::Error> {
    let flushed = io::stdout().lock().flush();
    let mut error = stdout_error();
    error.take().or(flushed.err())
}

/// `println!` that cannot panic (see [`outln`]).
macro_rules! outln {
    ($($t:tt)*) => { $crate::console::outln(format_args!($($t)*)) };
}

/// `eprintln!` that cannot panic (see [`errln`]).
macro_rules! errln {
    ($($t:tt)*) => { $crate::console::errln(format_args!($($t)*)) };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_in_messages_are_shortened() {
        let long = format!("speed = 2777{} m/s", "0".repeat(290));
        assert_eq!(shorten_numbers(&long), "speed = 2.777e293 m/s");
        assert_eq!(shorten_numbers("t = 5.6000000000000005 s."), "t = 5.6 s.");
        assert_eq!(shorten_numbers("dx=0.000000000000001 m"), "dx=1e-15 m");
        assert_eq!(shorten_numbers("x = 1.2345678e-9"), "x = 1.23457e-9");
        let kept = "line 1234567 of run_123.4567891.csv in /tmp/12.3456789/x, seed=18446744073709551615, 0.5, v2.0.1";
        assert_eq!(shorten_numbers(kept), kept);
        assert_eq!(shorten_numbers("ünïcödé 3.14159265 ✓"), "ünïcödé 3.14159 ✓");
    }
}
