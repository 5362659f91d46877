//! The validation helpers every parameter type uses: each takes the parameter's dotted path
//! and its value, and says in a [`ParamError`] what is wrong with it. A module of its own, at
//! the bottom of the imports, so that the parameter types need not import the configuration
//! that aggregates them.

use crate::error::ParamError;

/// A positive finite number.
pub fn check_positive(path: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            path: path.into(),
            value,
            reason: "must be a positive finite number".into(),
        })
    }
}

/// Zero or a positive finite number.
pub fn check_non_negative(path: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            path: path.into(),
            value,
            reason: "must be zero or a positive finite number".into(),
        })
    }
}

/// A finite number.
pub fn check_finite(path: &str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            path: path.into(),
            value,
            reason: "must be a finite number".into(),
        })
    }
}

/// A finite number in [low, high].
pub fn check_range(path: &str, value: f64, low: f64, high: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= low && value <= high {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            path: path.into(),
            value,
            reason: format!("must lie in [{low}, {high}]"),
        })
    }
}
