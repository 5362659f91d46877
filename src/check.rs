//! The validation helpers every parameter type uses: each takes the parameter's dotted path
//! and its value, and says in a [`ParamError`] what is wrong with it. A module of its own, at
//! the bottom of the imports, so that the parameter types need not import the configuration
//! that aggregates them.

use crate::error::ParamError;

/// `Ok` when `valid`, else the out-of-range error of `path` = `value` with `reason`.
fn require(
    valid: bool,
    path: &str,
    value: f64,
    reason: impl FnOnce() -> String,
) -> Result<(), ParamError> {
    if valid {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            path: path.into(),
            value,
            reason: reason(),
        })
    }
}

/// A positive finite number.
pub fn check_positive(path: &str, value: f64) -> Result<(), ParamError> {
    require(value.is_finite() && value > 0.0, path, value, || {
        "must be a positive finite number".into()
    })
}

/// Zero or a positive finite number.
pub fn check_non_negative(path: &str, value: f64) -> Result<(), ParamError> {
    require(value.is_finite() && value >= 0.0, path, value, || {
        "must be zero or a positive finite number".into()
    })
}

/// A finite number.
pub fn check_finite(path: &str, value: f64) -> Result<(), ParamError> {
    require(value.is_finite(), path, value, || {
        "must be a finite number".into()
    })
}

/// A finite number in [low, high].
pub fn check_range(path: &str, value: f64, low: f64, high: f64) -> Result<(), ParamError> {
    let inside = value.is_finite() && value >= low && value <= high;
    require(inside, path, value, || {
        format!("must lie in [{low}, {high}]")
    })
}

/// A finite number at least another parameter's value (a static friction at least its
/// sliding one).
pub fn check_at_least(
    path: &str,
    value: f64,
    other_path: &str,
    other: f64,
) -> Result<(), ParamError> {
    require(value.is_finite() && value >= other, path, value, || {
        format!("must be finite and at least `{other_path}` ({other})")
    })
}

/// The item of `all` whose name is `name`, or the names there are: what parsing an id from a
/// file or the command line needs (an effect, a locus parameter).
pub fn by_name<T: Copy>(
    all: &[T],
    name_of: impl Fn(T) -> &'static str,
    name: &str,
) -> Result<T, Vec<String>> {
    all.iter()
        .copied()
        .find(|item| name_of(*item) == name)
        .ok_or_else(|| all.iter().map(|item| name_of(*item).to_string()).collect())
}
