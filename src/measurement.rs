//! Measured runs: the CSV file format of a closed-loop identification experiment (Figure 5.2)
//! and its import, with a column and unit mapping for files in other conventions.
//!
//! The file: `# key: value` comment lines with the rig's facts in the vocabulary of
//! [`crate::rig`] (at least `stick_length_m` and `sample_time_s`, unless a rig file given
//! with the file states them), a header line, then one line per sample with the columns `t`
//! (s), `vc` (V, what the computer sent), `x` (m, measured position) and `phi` (rad, measured
//! angle), and optionally `r` (m, the position reference the controller tracked). Further
//! columns are ignored. What controller ran may be stated by repeatable fact lines
//! `# state_feedback: from_s=0 kx=17 kphi=62 kxd=15 kphid=7` (the gains in force from that
//! time on, [`StatedGains`]), so that the run can be replayed on a model. The header's facts
//! are laid over the rig the caller names (the thesis's cart by default), and the data must lie
//! within that rig's ranges. A malformed file is refused with the line that is wrong; the
//! caller's record stays as it was (parsing never touches it).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::control::{StatedGains, STATE_FEEDBACK_FACT};
use crate::params::Params;
use crate::rig::{Origin, Rig};

mod error;
mod header;
mod trace;
use error::line_error;
pub use error::MeasurementError;
use header::{read_header, Header};
pub use trace::{trace_csv, TRACE_COLUMNS};

/// Largest file accepted, bytes: 64 MiB, ten minutes at 1 kHz with room to spare (600,000
/// rows of about 40 bytes are 24 MB), about two hours at 100 Hz.
pub const MAX_FILE_BYTES: usize = 64 << 20;
/// Fewest samples a record may have: 2 s at 10 ms, shorter than any fit can use.
pub const MIN_SAMPLES: usize = 200;
/// Largest relative deviation of a time step from the median step before the record counts as
/// irregularly sampled.
pub const MAX_STEP_DEVIATION: f64 = 0.05;

/// Unit of the time column.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeUnit {
    #[default]
    S,
    Ms,
}

/// Unit of the position column.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LengthUnit {
    #[default]
    M,
    Cm,
    Mm,
}

/// Unit of the angle column.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AngleUnit {
    #[default]
    Rad,
    Deg,
}

impl TimeUnit {
    fn to_si(self) -> f64 {
        match self {
            Self::S => 1.0,
            Self::Ms => 1e-3,
        }
    }
}

impl LengthUnit {
    fn to_si(self) -> f64 {
        match self {
            Self::M => 1.0,
            Self::Cm => 1e-2,
            Self::Mm => 1e-3,
        }
    }
}

impl AngleUnit {
    fn to_si(self) -> f64 {
        match self {
            Self::Rad => 1.0,
            Self::Deg => std::f64::consts::PI / 180.0,
        }
    }
}

/// Which header names hold the four signals, and in which units. The default reads the
/// native format (`t,vc,x,phi` in s, V, m, rad).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ColumnMapping {
    pub time: String,
    pub control: String,
    pub position: String,
    pub angle: String,
    /// The position reference's column, read when the header has it (in the position's unit).
    pub reference: String,
    pub time_unit: TimeUnit,
    pub position_unit: LengthUnit,
    pub angle_unit: AngleUnit,
}

impl Default for ColumnMapping {
    fn default() -> Self {
        Self {
            time: "t".into(),
            control: "vc".into(),
            position: "x".into(),
            angle: "phi".into(),
            reference: "r".into(),
            time_unit: TimeUnit::S,
            position_unit: LengthUnit::M,
            angle_unit: AngleUnit::Rad,
        }
    }
}

impl ColumnMapping {
    /// Parses a mapping written as `signal=column` pairs separated by commas, with optional
    /// units after a colon: `t=time:ms,x=pos:mm,phi=angle:deg,vc=u`. Signals not named keep
    /// their defaults.
    pub fn parse(text: &str) -> Result<Self, MeasurementError> {
        let mut mapping = Self::default();
        for pair in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (signal, rest) = pair.split_once('=').ok_or_else(|| {
                MeasurementError::Mapping(format!("`{pair}` is not signal=column"))
            })?;
            let (column, unit) = match rest.split_once(':') {
                Some((column, unit)) => (column.trim(), Some(unit.trim())),
                None => (rest.trim(), None),
            };
            if column.is_empty() {
                return Err(MeasurementError::Mapping(format!(
                    "`{pair}` names no column"
                )));
            }
            let bad_unit = |unit: &str, allowed: &str| {
                MeasurementError::Mapping(format!("unit `{unit}` for {signal}: use {allowed}"))
            };
            match signal.trim() {
                "t" => {
                    mapping.time = column.into();
                    mapping.time_unit = match unit {
                        None | Some("s") => TimeUnit::S,
                        Some("ms") => TimeUnit::Ms,
                        Some(other) => return Err(bad_unit(other, "s or ms")),
                    };
                }
                "vc" => {
                    mapping.control = column.into();
                    if let Some(other) = unit.filter(|u| *u != "V") {
                        return Err(bad_unit(other, "V"));
                    }
                }
                "x" => {
                    mapping.position = column.into();
                    mapping.position_unit = match unit {
                        None | Some("m") => LengthUnit::M,
                        Some("cm") => LengthUnit::Cm,
                        Some("mm") => LengthUnit::Mm,
                        Some(other) => return Err(bad_unit(other, "m, cm or mm")),
                    };
                }
                "phi" => {
                    mapping.angle = column.into();
                    mapping.angle_unit = match unit {
                        None | Some("rad") => AngleUnit::Rad,
                        Some("deg") => AngleUnit::Deg,
                        Some(other) => return Err(bad_unit(other, "rad or deg")),
                    };
                }
                "r" => {
                    mapping.reference = column.into();
                    if unit.is_some() {
                        return Err(bad_unit(unit.unwrap_or_default(), "the unit of x"));
                    }
                }
                other => {
                    return Err(MeasurementError::Mapping(format!(
                        "unknown signal `{other}`: use t, vc, x, phi or r"
                    )))
                }
            }
        }
        Ok(mapping)
    }
}

/// A measured closed-loop run, in SI units, uniformly sampled, with the rig it ran on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The rig's facts: the rig the file was read with, the header's facts laid over it.
    pub rig: Rig,
    /// Half-length is half of this: the whole stick, m (fact `stick_length_m`).
    pub stick_length_m: f64,
    /// T_s, s (fact `sample_time_s`).
    pub sample_time_secs: f64,
    /// Cart mass when the file states it, kg (fact `cart_mass_kg`).
    pub cart_mass_kg: Option<f64>,
    /// Stick mass when the file states it, kg (fact `stick_mass_kg`).
    pub stick_mass_kg: Option<f64>,
    /// Every `# key: value` fact of the file, as written.
    pub facts: BTreeMap<String, String>,
    /// t, s.
    pub time_secs: Vec<f64>,
    /// V_c sent, V.
    pub control_v: Vec<f64>,
    /// Measured position, m.
    pub position_m: Vec<f64>,
    /// Measured angle, rad.
    pub angle_rad: Vec<f64>,
    /// The position reference the controller tracked, m (the file's `r` column), if stated.
    #[serde(default)]
    pub reference_m: Option<Vec<f64>>,
    /// The state-feedback gains that ran, in time order (the `state_feedback` fact lines).
    #[serde(default)]
    pub state_feedback: Vec<StatedGains>,
}

impl Record {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_secs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.time_secs.is_empty()
    }

    /// Duration from the first to the last sample, s.
    pub fn duration_secs(&self) -> f64 {
        match (self.time_secs.first(), self.time_secs.last()) {
            (Some(first), Some(last)) => last - first,
            _ => 0.0,
        }
    }

    /// Parses a file in the native format, of the thesis's cart unless its header says
    /// otherwise.
    pub fn from_csv(text: &str) -> Result<Self, MeasurementError> {
        Self::from_csv_mapped(text, &ColumnMapping::default())
    }

    /// Parses a file whose columns and units `mapping` names, of the thesis's cart unless its
    /// header says otherwise.
    pub fn from_csv_mapped(text: &str, mapping: &ColumnMapping) -> Result<Self, MeasurementError> {
        Self::from_csv_on(text, mapping, &Rig::thesis())
    }

    /// Parses a file recorded on `rig` (a built-in rig or a rig file), whose header's facts
    /// override the rig's, with the columns and units `mapping` names.
    pub fn from_csv_on(
        text: &str,
        mapping: &ColumnMapping,
        rig: &Rig,
    ) -> Result<Self, MeasurementError> {
        if text.len() > MAX_FILE_BYTES {
            return Err(MeasurementError::TooLarge {
                bytes: text.len(),
                limit: MAX_FILE_BYTES,
            });
        }
        if text.trim().is_empty() {
            return Err(MeasurementError::Empty);
        }
        let Header {
            facts,
            rig: header_facts,
            state_feedback,
            line: header_line,
        } = read_header(text)?;
        let mut rig = rig.clone();
        rig.overlay(&header_facts);
        for key in ["stick_length_m", "sample_time_s"] {
            if rig.number(key).is_none() {
                return Err(MeasurementError::MissingFact { key: key.into() });
            }
        }
        let model = rig.model()?;
        let ranges = Ranges::of(&rig, &model);
        let delimiter = [b',', b';', b'\t']
            .into_iter()
            .find(|d| header_line.as_bytes().contains(d))
            .unwrap_or(b',');
        // The csv reader takes a last comment line without its line end for a record of one
        // cell: every line gets its end.
        let terminated;
        let body = if text.ends_with('\n') {
            text
        } else {
            terminated = format!("{text}\n");
            terminated.as_str()
        };
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .delimiter(delimiter)
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(body.as_bytes());
        let wanted = [
            mapping.time.as_str(),
            mapping.control.as_str(),
            mapping.position.as_str(),
            mapping.angle.as_str(),
        ];
        let scales = [
            mapping.time_unit.to_si(),
            1.0,
            mapping.position_unit.to_si(),
            mapping.angle_unit.to_si(),
        ];
        let header = reader
            .headers()
            .map_err(|error| line_error(csv_line(&error), error.to_string()))?
            .clone();
        let names: Vec<&str> = header.iter().collect();
        let mut positions = [0_usize; 4];
        for (signal, column) in wanted.iter().enumerate() {
            let mut found = names.iter().enumerate().filter(|(_, n)| *n == column);
            positions[signal] = match (found.next(), found.next()) {
                (Some((i, _)), None) => i,
                (Some(_), Some(_)) => {
                    return Err(MeasurementError::DuplicateColumn {
                        column: column.to_string(),
                    })
                }
                (None, _) => {
                    return Err(MeasurementError::MissingColumn {
                        column: column.to_string(),
                        found: names.join(", "),
                    })
                }
            };
        }
        let reference_column = match names
            .iter()
            .enumerate()
            .filter(|(_, n)| **n == mapping.reference)
            .map(|(i, _)| i)
            .collect::<Vec<_>>()[..]
        {
            [] => None,
            [i] => Some(i),
            _ => {
                return Err(MeasurementError::DuplicateColumn {
                    column: mapping.reference.clone(),
                })
            }
        };
        let mut reference_m = Vec::new();
        let mut columns = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
        for row in reader.records() {
            let row = row.map_err(|error| line_error(csv_line(&error), error.to_string()))?;
            let line = row.position().map_or(0, |p| p.line() as usize);
            if row.len() != names.len() {
                return Err(line_error(
                    line,
                    format!("{} cells where the header has {}", row.len(), names.len()),
                ));
            }
            for (signal, &position) in positions.iter().enumerate() {
                let cell = &row[position];
                let value: f64 = cell.parse().map_err(|_| {
                    line_error(
                        line,
                        format!("`{cell}` in column `{}` is not a number", wanted[signal]),
                    )
                })?;
                if !value.is_finite() {
                    return Err(line_error(
                        line,
                        format!("`{cell}` in column `{}` is not finite", wanted[signal]),
                    ));
                }
                columns[signal].push(value * scales[signal]);
            }
            if let Some(position) = reference_column {
                let cell = &row[position];
                let value = cell
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        line_error(
                            line,
                            format!(
                                "`{cell}` in column `{}` is not a finite number",
                                mapping.reference
                            ),
                        )
                    })?;
                reference_m.push(value * mapping.position_unit.to_si());
            }
            let i = columns[0].len() - 1;
            ranges.check(line, columns[1][i], columns[2][i], columns[3][i])?;
            if i > 0 && columns[0][i] <= columns[0][i - 1] {
                return Err(line_error(line, "time does not increase"));
            }
        }
        let [time_secs, control_v, position_m, angle_rad] = columns;
        let record = Self {
            stick_length_m: model.stick.length_m,
            sample_time_secs: model.interface.sample_time_secs,
            cart_mass_kg: rig.number("cart_mass_kg"),
            stick_mass_kg: rig.number("stick_mass_kg"),
            rig,
            facts,
            time_secs,
            control_v,
            position_m,
            angle_rad,
            reference_m: reference_column.map(|_| reference_m),
            state_feedback,
        };
        record.check_sampling()?;
        Ok(record)
    }

    /// Every `factor`-th sample of the record, for fitting at a lower rate where the dynamics
    /// allow: x and φ as sampled, the command averaged over the `factor` samples it held for
    /// (the coarse zero-order hold that gives the cart the same impulse), the rig's
    /// `sample_time_s` the coarse one. A last block shorter than `factor` is dropped.
    pub fn decimated(&self, factor: usize) -> Result<Self, MeasurementError> {
        let factor = factor.max(1);
        let blocks = self.len() / factor;
        if blocks < MIN_SAMPLES {
            return Err(MeasurementError::TooFewSamples {
                samples: blocks,
                minimum: MIN_SAMPLES,
            });
        }
        let every = |values: &[f64]| (0..blocks).map(|b| values[b * factor]).collect::<Vec<_>>();
        let control_v = (0..blocks)
            .map(|b| {
                self.control_v[b * factor..(b + 1) * factor]
                    .iter()
                    .sum::<f64>()
                    / factor as f64
            })
            .collect();
        let sample_time_secs = self.sample_time_secs * factor as f64;
        let mut facts = self.facts.clone();
        facts.insert("sample_time_s".into(), format!("{sample_time_secs}"));
        let mut rig = self.rig.clone();
        rig.add(
            "sample_time_s",
            &format!("{sample_time_secs}"),
            0,
            Origin::Header,
        )?;
        Ok(Self {
            rig,
            stick_length_m: self.stick_length_m,
            sample_time_secs,
            cart_mass_kg: self.cart_mass_kg,
            stick_mass_kg: self.stick_mass_kg,
            facts,
            time_secs: every(&self.time_secs),
            control_v,
            position_m: every(&self.position_m),
            angle_rad: every(&self.angle_rad),
            reference_m: self.reference_m.as_deref().map(every),
            state_feedback: self.state_feedback.clone(),
        })
    }

    /// The stretch of the record from `from_secs` to `to_secs` after its first sample (the
    /// sample at `from_secs` included, the one at `to_secs` not): a part to fit on and a part
    /// to check the fit on.
    pub fn span(&self, from_secs: f64, to_secs: f64) -> Result<Self, MeasurementError> {
        let start = self.time_secs.first().copied().unwrap_or(0.0);
        let half_step = 0.5 * self.sample_time_secs;
        let keep: Vec<usize> = (0..self.len())
            .filter(|&k| {
                let t = self.time_secs[k] - start;
                t >= from_secs - half_step && t < to_secs - half_step
            })
            .collect();
        if !(from_secs.is_finite() && to_secs.is_finite() && from_secs < to_secs) {
            return Err(MeasurementError::Span(format!(
                "{from_secs} to {to_secs} s is not a stretch of time"
            )));
        }
        if keep.len() < MIN_SAMPLES {
            return Err(MeasurementError::Span(format!(
                "{from_secs} to {to_secs} s holds {} samples of the record's {} ({:.3} s long); a fit needs at least {MIN_SAMPLES}",
                keep.len(),
                self.len(),
                self.duration_secs()
            )));
        }
        let pick = |values: &[f64]| keep.iter().map(|&k| values[k]).collect::<Vec<f64>>();
        Ok(Self {
            rig: self.rig.clone(),
            stick_length_m: self.stick_length_m,
            sample_time_secs: self.sample_time_secs,
            cart_mass_kg: self.cart_mass_kg,
            stick_mass_kg: self.stick_mass_kg,
            facts: self.facts.clone(),
            time_secs: pick(&self.time_secs),
            control_v: pick(&self.control_v),
            position_m: pick(&self.position_m),
            angle_rad: pick(&self.angle_rad),
            reference_m: self.reference_m.as_deref().map(pick),
            state_feedback: self.state_feedback.clone(),
        })
    }

    /// [`Record::span`] with the record's data before it: the record from its first sample to
    /// `to_secs`, and the number of its samples before `from_secs` (where the stretch begins).
    /// What a prediction of the stretch starts from: the data before each moment, the
    /// stretch's first moment too.
    pub fn span_with_past(
        &self,
        from_secs: f64,
        to_secs: f64,
    ) -> Result<(Self, usize), MeasurementError> {
        let stretch = self.span(from_secs, to_secs)?;
        let with_past = self.span(0.0, to_secs)?;
        let first = with_past.len() - stretch.len();
        Ok((with_past, first))
    }

    /// `base` with the facts `facts` (written as a file's header would) laid over it: the rig
    /// of a record made in code (a simulated run).
    pub fn rig_with_facts(
        base: &Rig,
        facts: &BTreeMap<String, String>,
    ) -> Result<Rig, MeasurementError> {
        let mut header = Rig::default();
        for (key, value) in facts {
            header.add(key, value, 0, Origin::Header)?;
        }
        let mut rig = base.clone();
        rig.overlay(&header);
        Ok(rig)
    }

    fn check_sampling(&self) -> Result<(), MeasurementError> {
        if self.len() < MIN_SAMPLES {
            return Err(MeasurementError::TooFewSamples {
                samples: self.len(),
                minimum: MIN_SAMPLES,
            });
        }
        let ts = self.sample_time_secs;
        for (i, pair) in self.time_secs.windows(2).enumerate() {
            let step = pair[1] - pair[0];
            if (step - ts).abs() > MAX_STEP_DEVIATION * ts {
                return Err(MeasurementError::Irregular {
                    message: format!(
                        "step {step:.6} s between samples {} and {} where sample_time_s is {ts} s",
                        i + 1,
                        i + 2
                    ),
                });
            }
        }
        Ok(())
    }

    /// The record in the native format, facts first. Times are written exactly (the shortest
    /// decimal that reads back to the same value): rounded, a step at the edge of the
    /// sampling tolerance could cross it, and the file would not read back (found by the
    /// measurement fuzz target, a 0.5 ms shift of one sample in a file mapped from ms).
    pub fn to_csv(&self) -> String {
        let mut text = String::new();
        for (key, value) in &self.facts {
            let _ = writeln!(text, "# {key}: {value}");
        }
        for gains in &self.state_feedback {
            let _ = writeln!(text, "# {STATE_FEEDBACK_FACT}: {}", gains.to_fact_text());
        }
        text.push_str(match self.reference_m {
            Some(_) => "t,vc,x,phi,r\n",
            None => "t,vc,x,phi\n",
        });
        for i in 0..self.len() {
            let _ = write!(
                text,
                "{},{:.6},{:.6},{:.6}",
                self.time_secs[i], self.control_v[i], self.position_m[i], self.angle_rad[i]
            );
            if let Some(reference_m) = &self.reference_m {
                let _ = write!(text, ",{:.6}", reference_m[i]);
            }
            text.push('\n');
        }
        text
    }
}

/// The line a csv error points at (0 when it has none).
fn csv_line(error: &csv::Error) -> usize {
    error.position().map_or(0, |p| p.line() as usize)
}

/// The rig's ranges of the three signals, each with room for one step of its converter, and
/// the facts they came from, for the message.
struct Ranges {
    control_v: f64,
    position_m: f64,
    angle_rad: f64,
    limits: [f64; 3],
    origins: [String; 3],
}

impl Ranges {
    fn of(rig: &Rig, model: &Params) -> Self {
        let interface = &model.interface;
        let steps = interface.steps(&model.effects.quantization);
        let limits = [
            interface.control_range_v,
            interface.position_range_m,
            interface.angle_range_rad,
        ];
        let origin = |key: &str| match rig.fact(key) {
            Some(fact) => format!("`{key}` of the {}", fact.origin),
            None => format!("`{key}`, the simulator's default"),
        };
        // Up to the next multiple of 1e-6: the written file's six decimals then never round a
        // value that was accepted beyond the limit (`to_csv` must read back).
        let edge = |value: f64| (value * 1e6).ceil() / 1e6;
        Self {
            control_v: edge(limits[0] + steps[0]),
            position_m: edge(limits[1] + steps[1]),
            angle_rad: edge(limits[2] + steps[2]),
            limits,
            origins: [
                origin("control_limit_v"),
                origin("position_range_m"),
                origin("angle_range_rad"),
            ],
        }
    }

    fn check(&self, line: usize, vc: f64, x: f64, phi: f64) -> Result<(), MeasurementError> {
        let how = "state the rig's own with a `# key: value` line or a rig file (`--rig`)";
        if vc.abs() > self.control_v {
            return Err(line_error(
                line,
                format!(
                    "control voltage {vc} V is outside the DAC's ±{} V ({}; {how})",
                    self.limits[0], self.origins[0]
                ),
            ));
        }
        if x.abs() > self.position_m {
            return Err(line_error(
                line,
                format!(
                    "position {x} m is outside the ±{} m track (is the unit mm or cm? {}; {how})",
                    self.limits[1], self.origins[1]
                ),
            ));
        }
        if phi.abs() > self.angle_rad {
            return Err(line_error(
                line,
                format!(
                    "angle {phi} rad is outside the sensor's ±{} rad (is the unit degrees? {}; {how})",
                    self.limits[2], self.origins[2]
                ),
            ));
        }
        Ok(())
    }
}
