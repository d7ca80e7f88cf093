//! The transcendental functions of the library, from one portable implementation (the
//! `libm` crate, pure Rust) on every target. `f64::sin` and its kin call the platform's
//! C library natively (glibc on Linux) and a different implementation in WebAssembly;
//! the two differ in the last bit for some arguments, and an adaptive integration turns
//! a last-bit difference into one of the order of its tolerance (a_w of the default run
//! moved by 4e-7, a bump run's by 7e-4). With one implementation, a run gives the same
//! bits natively, in a browser and on any other platform, so that the page's files are
//! the CLI's. Arithmetic, `sqrt`, `mul_add` and `powi` are exact or the same everywhere
//! and stay as they are.

/// `f64` methods of the same names as `std`'s, prefixed `p` for portable.
pub(crate) trait PortableMath: Sized {
    fn psin(self) -> f64;
    fn pcos(self) -> f64;
    fn psin_cos(self) -> (f64, f64);
    fn ptan(self) -> f64;
    fn pasin(self) -> f64;
    fn pacos(self) -> f64;
    fn patan(self) -> f64;
    fn patan2(self, x: f64) -> f64;
    fn ptanh(self) -> f64;
    fn pexp(self) -> f64;
    fn pexp_m1(self) -> f64;
    fn pln(self) -> f64;
    fn plog10(self) -> f64;
    fn plog2(self) -> f64;
    fn ppowf(self, y: f64) -> f64;
    fn phypot(self, y: f64) -> f64;
}

impl PortableMath for f64 {
    #[inline]
    fn psin(self) -> f64 {
        libm::sin(self)
    }
    #[inline]
    fn pcos(self) -> f64 {
        libm::cos(self)
    }
    #[inline]
    fn psin_cos(self) -> (f64, f64) {
        libm::sincos(self)
    }
    #[inline]
    fn ptan(self) -> f64 {
        libm::tan(self)
    }
    #[inline]
    fn pasin(self) -> f64 {
        libm::asin(self)
    }
    #[inline]
    fn pacos(self) -> f64 {
        libm::acos(self)
    }
    #[inline]
    fn patan(self) -> f64 {
        libm::atan(self)
    }
    #[inline]
    fn patan2(self, x: f64) -> f64 {
        libm::atan2(self, x)
    }
    #[inline]
    fn ptanh(self) -> f64 {
        libm::tanh(self)
    }
    #[inline]
    fn pexp(self) -> f64 {
        libm::exp(self)
    }
    #[inline]
    fn pexp_m1(self) -> f64 {
        libm::expm1(self)
    }
    #[inline]
    fn pln(self) -> f64 {
        libm::log(self)
    }
    #[inline]
    fn plog10(self) -> f64 {
        libm::log10(self)
    }
    #[inline]
    fn plog2(self) -> f64 {
        libm::log2(self)
    }
    #[inline]
    fn ppowf(self, y: f64) -> f64 {
        libm::pow(self, y)
    }
    #[inline]
    fn phypot(self, y: f64) -> f64 {
        libm::hypot(self, y)
    }
}

/// Threads the machine runs at once (one in WebAssembly, which has none to spare).
pub(crate) fn cores() -> usize {
    if cfg!(target_family = "wasm") {
        1
    } else {
        std::thread::available_parallelism().map_or(1, |t| t.get())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn portable_functions_agree_with_the_platform_to_an_ulp() {
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        for k in 1..2000 {
            let x = k as f64 * 0.00731 - 7.0;
            let p = x.abs() + 0.5;
            for (a, b) in [
                (x.psin(), x.sin()),
                (x.pcos(), x.cos()),
                (x.pexp(), x.exp()),
                (x.patan(), x.atan()),
                (p.pln(), p.ln()),
                (p.ppowf(-0.2), p.powf(-0.2)),
                (x.phypot(p), x.hypot(p)),
                ((x / 8.0).pasin(), (x / 8.0).asin()),
            ] {
                assert!(ulps(a, b) <= 1, "{x}: {a} against {b}");
            }
        }
    }

    /// Every transcendental call of the library's own code goes through this module: one
    /// `x.sin()` left in a model would make the page's files differ from the CLI's again.
    /// Test modules (after `#[cfg(test)]`, and files named `*tests*.rs`) may use `std`'s.
    #[test]
    fn the_library_calls_no_platform_function_outside_its_tests() {
        let names = [
            "sin", "cos", "sin_cos", "tan", "asin", "acos", "atan", "atan2", "tanh", "sinh", "cosh", "exp",
            "exp_m1", "exp2", "ln", "ln_1p", "log", "log10", "log2", "powf", "hypot", "cbrt",
        ];
        let mut stack = vec![std::path::PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/src"
        ))];
        let mut found = Vec::new();
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                let file = path.file_name().unwrap().to_string_lossy().into_owned();
                if path.is_dir() {
                    stack.push(path);
                    continue;
                }
                if !file.ends_with(".rs") || file.contains("test") || file == "math.rs" {
                    continue;
                }
                let text = std::fs::read_to_string(&path).unwrap();
                let code = text.split("#[cfg(test)]").next().unwrap_or("");
                for (i, line) in code.lines().enumerate() {
                    if line.trim_start().starts_with("//") {
                        continue;
                    }
                    for name in names {
                        if line.contains(&format!(".{name}(")) {
                            found.push(format!("{}:{}: .{name}(", path.display(), i + 1));
                        }
                    }
                }
            }
        }
        assert!(found.is_empty(), "platform maths outside math.rs: {found:#?}");
    }
}
