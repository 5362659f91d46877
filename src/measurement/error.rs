//! Why a measurement file was refused, with the line that is wrong.

use crate::rig::RigError;

/// Why a measurement file was refused. Line numbers count from 1, comment lines included.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MeasurementError {
    #[error("the file is empty")]
    Empty,
    #[error("the file is {bytes} bytes, over the limit of {limit} bytes")]
    TooLarge { bytes: usize, limit: usize },
    #[error("line {line}: {message}")]
    Line { line: usize, message: String },
    #[error("the header has no column `{column}` (it has: {found})")]
    MissingColumn { column: String, found: String },
    #[error("the header names column `{column}` twice")]
    DuplicateColumn { column: String },
    #[error("missing fact `# {key}: ...` before the header (or in the rig file)")]
    MissingFact { key: String },
    #[error("{0}")]
    Rig(#[from] RigError),
    #[error("fact `{key}`: {message}")]
    BadFact { key: String, message: String },
    #[error("only {samples} samples; a fit needs at least {minimum}")]
    TooFewSamples { samples: usize, minimum: usize },
    #[error("the time steps are irregular: {message}")]
    Irregular { message: String },
    #[error("bad column mapping: {0}")]
    Mapping(String),
    #[error("span: {0}")]
    Span(String),
}

pub(crate) fn line_error(line: usize, message: impl Into<String>) -> MeasurementError {
    MeasurementError::Line {
        line,
        message: message.into(),
    }
}
