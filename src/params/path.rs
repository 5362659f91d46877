//! A parameter by its dotted path (`motor.armature_resistance_ohm`): read, set from text,
//! the settable leaf paths, and the unit a path's name carries. The command line's `--set`,
//! the rig facts and the fits' free parameters all go through here.

use crate::error::ParamError;

use super::Params;

impl Params {
    /// Reads a parameter by its dotted path, e.g. `motor.armature_resistance_ohm`.
    pub fn get(&self, path: &str) -> Result<serde_json::Value, ParamError> {
        let tree = serde_json::to_value(self).map_err(|e| ParamError::Invalid(e.to_string()))?;
        let mut node = &tree;
        for key in path.split('.') {
            node = node.get(key).ok_or_else(|| self.unknown_path(path))?;
        }
        if node.is_object() {
            return Err(self.unknown_path(path));
        }
        Ok(node.clone())
    }

    /// Sets one parameter by its dotted path from text (`1.5`, `true`, `brass`), then validates
    /// the result. On any error `self` is unchanged.
    pub fn set(&mut self, path: &str, value_text: &str) -> Result<(), ParamError> {
        let mut tree =
            serde_json::to_value(&*self).map_err(|e| ParamError::Invalid(e.to_string()))?;
        let mut node = &mut tree;
        for key in path.split('.') {
            node = node.get_mut(key).ok_or_else(|| self.unknown_path(path))?;
        }
        if node.is_object() {
            return Err(self.unknown_path(path));
        }
        let new_value = parse_like(node, value_text).ok_or_else(|| ParamError::BadValue {
            path: path.into(),
            text: value_text.into(),
            reason: String::new(),
        })?;
        *node = new_value;
        let candidate: Params = serde_json::from_value(tree).map_err(|e| ParamError::BadValue {
            path: path.into(),
            text: value_text.into(),
            reason: format!(": {e}"),
        })?;
        candidate.validate()?;
        *self = candidate;
        Ok(())
    }

    /// Every settable leaf path, in order.
    pub fn leaf_paths(&self) -> Vec<String> {
        let mut out = Vec::new();
        if let Ok(tree) = serde_json::to_value(self) {
            collect_leaves(&tree, String::new(), &mut out);
        }
        out
    }

    fn unknown_path(&self, path: &str) -> ParamError {
        ParamError::UnknownPath {
            path: path.into(),
            valid: self.leaf_paths(),
        }
    }
}

/// The unit of a parameter, read from its name's suffix (units are in the names).
pub fn unit_of(path: &str) -> &'static str {
    const SUFFIXES: &[(&str, &str)] = &[
        ("_kg_m2", "kg m^2"),
        ("_kg", "kg"),
        ("_nm_s_per_rad", "N m s/rad"),
        ("_nm_per_a", "N m/A"),
        ("_nm", "N m"),
        ("_n", "N"),
        ("_v_per_rad_secs", "V/(rad s)"),
        ("_v_secs_per_rad", "V s/rad"),
        ("_v_per_rad", "V/rad"),
        ("_v_secs_per_m", "V s/m"),
        ("_v_per_m", "V/m"),
        ("_rad_secs_per_m", "rad s/m"),
        ("_rad_per_m", "rad/m"),
        ("_rad_per_s", "rad/s"),
        ("_rad", "rad"),
        ("_m_per_s", "m/s"),
        ("_per_m2", "1/m^2"),
        ("_per_v2", "1/V^2"),
        ("_per_rad2", "1/rad^2"),
        ("_m", "m"),
        ("_v", "V"),
        ("_ohm", "ohm"),
        ("_h", "H"),
        ("_secs", "s"),
        ("_a", "A"),
    ];
    let name = path.rsplit('.').next().unwrap_or(path);
    SUFFIXES
        .iter()
        .find(|(suffix, _)| name.ends_with(suffix))
        .map_or("-", |(_, unit)| unit)
}

fn collect_leaves(node: &serde_json::Value, prefix: String, out: &mut Vec<String>) {
    match node {
        serde_json::Value::Object(map) => {
            for (key, child) in map {
                let path = if prefix.is_empty() {
                    key.clone()
                } else {
                    format!("{prefix}.{key}")
                };
                collect_leaves(child, path, out);
            }
        }
        _ => out.push(prefix),
    }
}

/// Parses `text` as a value of the same JSON kind as `like`.
fn parse_like(like: &serde_json::Value, text: &str) -> Option<serde_json::Value> {
    use serde_json::Value;
    match like {
        Value::Bool(_) => text.parse::<bool>().ok().map(Value::Bool),
        Value::Number(_) => {
            let number: f64 = text.trim().parse().ok()?;
            if !number.is_finite() {
                return None;
            }
            if like.is_u64() {
                if number >= 0.0 && number.fract() == 0.0 && number <= u32::MAX as f64 {
                    return Some(Value::from(number as u64));
                }
                return None;
            }
            serde_json::Number::from_f64(number).map(Value::Number)
        }
        Value::String(_) => Some(Value::String(text.to_string())),
        Value::Null => serde_json::from_str(text).ok(),
        // A list (the reference's steps) is written as JSON:
        // `controller.reference.steps=[{"from_secs":2,"position_m":0.1}]`.
        Value::Array(_) => serde_json::from_str(text).ok().filter(Value::is_array),
        Value::Object(_) => None,
    }
}
