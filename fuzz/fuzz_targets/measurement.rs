//! The measurement-file parser on arbitrary bytes: it returns a record or an error, never
//! panics, and a record it returns keeps the file format's promises (finite values within
//! the sensor ranges, time increasing) and survives writing and reading back.
//!
//! An input whose first line starts with `map ` is a column and unit mapping
//! (`map t=time:ms,x=pos:mm`) followed by the file, so the mapped import is fuzzed too.

#![no_main]

use libfuzzer_sys::fuzz_target;
use pendulab::measurement::{ColumnMapping, Record};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let parsed = match text.strip_prefix("map ") {
        Some(rest) => {
            let (mapping, file) = rest.split_once('\n').unwrap_or((rest, ""));
            match ColumnMapping::parse(mapping) {
                Ok(mapping) => Record::from_csv_mapped(file, &mapping),
                Err(_) => return,
            }
        }
        None => Record::from_csv(text),
    };
    let Ok(record) = parsed else {
        return;
    };
    assert!(record.len() >= pendulab::measurement::MIN_SAMPLES);
    assert!(record.time_secs.windows(2).all(|w| w[1] > w[0]));
    // Within the rig's ranges (the thesis cart's, or the header's), with one converter step
    // and the file's six decimals of room.
    let model = record.rig.model().expect("a parsed record's rig makes a cart");
    let interface = &model.interface;
    let steps = interface.steps(&model.effects.quantization);
    let within = |values: &[f64], range: f64, step: f64| {
        values.iter().all(|v| v.abs() <= range + step + 1e-6)
    };
    assert!(within(&record.control_v, interface.control_range_v, steps[0]));
    assert!(within(&record.position_m, interface.position_range_m, steps[1]));
    assert!(within(&record.angle_rad, interface.angle_range_rad, steps[2]));
    let again = Record::from_csv(&record.to_csv()).expect("a parsed record reads back");
    assert_eq!(again.len(), record.len());
});
