//! A measurement file's header: the `# key: value` facts before the first data-bearing line
//! (the rig's facts, laid over the rig the file is read on), the `state_feedback` gains lines
//! of what ran, and the line of column names.

use std::collections::BTreeMap;

use crate::control::{StatedGains, STATE_FEEDBACK_FACT};
use crate::rig::{Origin, Rig};

use super::error::{line_error, MeasurementError};

/// What a file's header says.
pub(super) struct Header<'a> {
    /// Every fact as written (the last of a key repeated).
    pub facts: BTreeMap<String, String>,
    /// The facts read as a rig's, with where each came from.
    pub rig: Rig,
    /// The gains lines, in time order.
    pub state_feedback: Vec<StatedGains>,
    /// The line of column names.
    pub line: &'a str,
}

/// Reads the header of `text`; a bad fact or gains line is refused with its line.
pub(super) fn read_header(text: &str) -> Result<Header<'_>, MeasurementError> {
    // Facts: the `# key: value` comments before the first data-bearing line.
    let mut facts = BTreeMap::new();
    let mut header_facts = Rig::default();
    let mut state_feedback: Vec<StatedGains> = Vec::new();
    let mut header_line = None;
    for (index, raw) in text.lines().enumerate() {
        let content = raw.trim();
        if let Some(comment) = content.strip_prefix('#') {
            if let Some((key, value)) = comment.split_once(':') {
                let (key, value) = (key.trim(), value.trim());
                if key == STATE_FEEDBACK_FACT {
                    let gains = StatedGains::parse(value, index + 1).map_err(|message| {
                        line_error(index + 1, format!("{STATE_FEEDBACK_FACT}: {message}"))
                    })?;
                    if let Some(before) = state_feedback.last() {
                        if gains.from_secs <= before.from_secs {
                            return Err(line_error(
                                index + 1,
                                format!(
                                    "{STATE_FEEDBACK_FACT}: from_s={} is not after line {}'s from_s={}",
                                    gains.from_secs, before.line, before.from_secs
                                ),
                            ));
                        }
                    }
                    state_feedback.push(gains);
                    continue;
                }
                header_facts.add(key, value, index + 1, Origin::Header)?;
                facts.insert(key.to_string(), value.to_string());
            }
        } else if !content.is_empty() {
            header_line = Some(content);
            break;
        }
    }
    let Some(line) = header_line else {
        return Err(MeasurementError::Line {
            line: text.lines().count(),
            message: "no header line (only comments)".into(),
        });
    };
    Ok(Header {
        facts,
        rig: header_facts,
        state_feedback,
        line,
    })
}
