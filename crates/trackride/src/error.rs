//! Typed errors of the library. Each says what was wrong, where (key), the value
//! and what is allowed, so that a front end can render one clear line.

use thiserror::Error;

/// Every failure the library can report.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A value is outside what the physics or the numerics allow.
    #[error("{key} = {value}: {allowed}")]
    InvalidValue {
        /// Dotted key, e.g. `torsion_bar.diameter` or `road.sine.amplitude`.
        key: String,
        /// The offending value as the user wrote it.
        value: String,
        /// What would have been accepted.
        allowed: String,
    },
    /// A key that the schema does not know.
    #[error("unknown key `{key}`{}", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default())]
    UnknownKey {
        /// Dotted key as written.
        key: String,
        /// The nearest valid key, if one is close.
        suggestion: Option<String>,
    },
    /// A required key is absent.
    #[error("missing key `{key}`: {allowed}")]
    MissingKey {
        /// Dotted key.
        key: String,
        /// What is expected there.
        allowed: String,
    },
    /// Text that could not be parsed at all (TOML syntax, malformed spec).
    #[error("{message}")]
    Parse {
        /// Human-readable description including the location.
        message: String,
    },
    /// A state variable became NaN or infinite during integration.
    #[error("state `{state}` became non-finite at t = {time} s")]
    NonFiniteState {
        /// Simulated time of the first non-finite state \[s\].
        time: f64,
        /// Name of the state variable, e.g. `z_wheel_3`.
        state: String,
    },
    /// The adaptive integrator could not meet its tolerance.
    #[error("step size fell below {min_step:e} s at t = {time} s: tolerance cannot be met (state `{state}` limits the step)")]
    StepSizeTooSmall {
        /// Simulated time where the step collapsed \[s\].
        time: f64,
        /// Smallest step allowed \[s\].
        min_step: f64,
        /// State with the largest scaled error in the last rejected step.
        state: String,
    },
    /// The integrator exceeded its step budget.
    #[error("more than {max_steps} steps before t = {time} s")]
    TooManySteps {
        /// Simulated time reached \[s\].
        time: f64,
        /// The step budget.
        max_steps: u64,
    },
    /// A numerical method (eigenvalues, a linear solve) failed.
    #[error("numerics failed: {what}")]
    Numerics {
        /// What failed.
        what: String,
    },
    /// Newton's method for the static equilibrium did not converge.
    #[error(
        "static equilibrium not found after {iterations} Newton iterations (residual {residual:e} N): {hint}"
    )]
    EquilibriumNotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Largest force residual at the end \[N\].
        residual: f64,
        /// Likely cause.
        hint: String,
    },
}

/// Shorthand result type of the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Builds an [`Error::InvalidValue`].
    pub fn invalid(key: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        Error::InvalidValue {
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// Builds an [`Error::UnknownKey`], suggesting the nearest of `known` if it is close.
    pub fn unknown_key(key: impl Into<String>, written: &str, known: &[&str]) -> Self {
        Error::UnknownKey {
            key: key.into(),
            suggestion: nearest(written, known).map(str::to_owned),
        }
    }

    /// True for errors caused by the input (exit status 2), false for failed runs (1).
    pub fn is_input_error(&self) -> bool {
        !matches!(
            self,
            Error::NonFiniteState { .. }
                | Error::StepSizeTooSmall { .. }
                | Error::TooManySteps { .. }
                | Error::EquilibriumNotConverged { .. }
                | Error::Numerics { .. }
        )
    }
}

/// The candidate closest to `written` by Jaro–Winkler similarity, if reasonably close.
pub fn nearest<'a>(written: &str, candidates: &[&'a str]) -> Option<&'a str> {
    candidates
        .iter()
        .map(|c| (strsim::jaro_winkler(written, c), *c))
        .filter(|(s, _)| *s > 0.7)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
}
