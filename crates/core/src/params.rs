//! Parameter descriptors and values, validated all at once.
//!
//! Every module (simulator, planner, view) declares its parameters once as
//! [`ParamDescriptor`]s; the CLI and the app list, edit and validate them
//! generically through [`ParamValues`].

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What kind of number a parameter holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ParamKind {
    /// A real number.
    Real,
    /// A whole number (stored as `f64`, must have no fractional part).
    Integer,
    /// A flag: `0` or `1` (also `true` / `false` when parsed).
    Bool,
}

/// One parameter of a module.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamDescriptor {
    /// Name, e.g. `"segment_duration"`.
    pub name: String,
    /// One sentence for the "?" button and `list`.
    pub description: String,
    /// Unit, e.g. `"s"`, or empty for dimensionless.
    pub unit: String,
    /// Kind of value.
    pub kind: ParamKind,
    /// Default value.
    pub default: f64,
    /// Smallest valid value (inclusive).
    pub min: f64,
    /// Largest valid value (inclusive).
    pub max: f64,
}

impl ParamDescriptor {
    /// A real parameter.
    pub fn real(
        name: &str,
        description: &str,
        unit: &str,
        default: f64,
        min: f64,
        max: f64,
    ) -> Self {
        Self {
            name: name.into(),
            description: description.into(),
            unit: unit.into(),
            kind: ParamKind::Real,
            default,
            min,
            max,
        }
    }

    /// An integer parameter.
    pub fn integer(name: &str, description: &str, default: u64, min: u64, max: u64) -> Self {
        Self {
            kind: ParamKind::Integer,
            ..Self::real(
                name,
                description,
                "",
                default as f64,
                min as f64,
                max as f64,
            )
        }
    }

    /// A flag.
    pub fn flag(name: &str, description: &str, default: bool) -> Self {
        Self {
            kind: ParamKind::Bool,
            ..Self::real(
                name,
                description,
                "",
                f64::from(u8::from(default)),
                0.0,
                1.0,
            )
        }
    }

    /// Checks one value against this descriptor.
    pub fn check(&self, value: f64) -> Result<(), String> {
        if !value.is_finite() {
            return Err(format!("{} = {value} is not a finite number", self.name));
        }
        if value < self.min || value > self.max {
            return Err(format!(
                "{} = {value} is outside its range [{}, {}]",
                self.name, self.min, self.max
            ));
        }
        if matches!(self.kind, ParamKind::Integer | ParamKind::Bool) && value.fract() != 0.0 {
            return Err(format!("{} = {value} must be a whole number", self.name));
        }
        Ok(())
    }

    /// Parses a value written by a user (`"3"`, `"1e-6"`, `"true"`).
    pub fn parse(&self, text: &str) -> Result<f64, String> {
        let t = text.trim();
        let v = match (self.kind, t) {
            (ParamKind::Bool, "true" | "yes" | "on") => 1.0,
            (ParamKind::Bool, "false" | "no" | "off") => 0.0,
            _ => t
                .parse::<f64>()
                .map_err(|_| format!("{} = {t:?} is not a number", self.name))?,
        };
        self.check(v).map(|()| v)
    }
}

/// One problem with a set of parameter values.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct ParamError {
    /// The parameter's name.
    pub name: String,
    /// What is wrong, naming the parameter.
    pub message: String,
}

/// Values by parameter name. Missing names take their defaults.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ParamValues(pub BTreeMap<String, f64>);

impl ParamValues {
    /// Every descriptor at its default.
    pub fn defaults(descriptors: &[ParamDescriptor]) -> Self {
        Self(
            descriptors
                .iter()
                .map(|d| (d.name.clone(), d.default))
                .collect(),
        )
    }

    /// Sets a value.
    pub fn set(&mut self, name: &str, value: f64) -> &mut Self {
        self.0.insert(name.to_string(), value);
        self
    }

    /// The value of `name`, or its default among `descriptors`.
    ///
    /// # Panics
    /// If `name` is not among `descriptors`: that is a bug in the module.
    pub fn get(&self, descriptors: &[ParamDescriptor], name: &str) -> f64 {
        self.0.get(name).copied().unwrap_or_else(|| {
            descriptors
                .iter()
                .find(|d| d.name == name)
                .unwrap_or_else(|| panic!("module asked for undeclared parameter {name:?}"))
                .default
        })
    }

    /// Parses `NAME=VALUE` assignments (as the CLI's `--param` takes them)
    /// against `descriptors`; every error at once, each naming the
    /// assignment or the parameter. Unknown names get the nearest valid one
    /// as a hint; an error whose `name` is not among `descriptors` is such
    /// an unknown name (or an assignment without `=`, whose `name` is the
    /// whole text).
    pub fn parse_assignments<S: AsRef<str>>(
        pairs: &[S],
        descriptors: &[ParamDescriptor],
    ) -> Result<Self, Vec<ParamError>> {
        let mut values = Self::default();
        let mut errors = Vec::new();
        for pair in pairs {
            let pair = pair.as_ref();
            let Some((name, text)) = pair.split_once('=') else {
                errors.push(ParamError {
                    name: pair.to_string(),
                    message: format!("{pair:?}: expected NAME=VALUE"),
                });
                continue;
            };
            let name = name.trim();
            match descriptors.iter().find(|d| d.name == name) {
                Some(d) => match d.parse(text) {
                    Ok(v) => {
                        values.set(name, v);
                    }
                    Err(message) => errors.push(ParamError {
                        name: name.to_string(),
                        message,
                    }),
                },
                None => errors.push(unknown(name, descriptors)),
            }
        }
        if errors.is_empty() {
            Ok(values)
        } else {
            Err(errors)
        }
    }

    /// Checks every value: unknown names (with the nearest valid one),
    /// non-finite numbers, values out of range. Returns every error.
    pub fn validate(&self, descriptors: &[ParamDescriptor]) -> Result<(), Vec<ParamError>> {
        let mut errors = Vec::new();
        for (name, &value) in &self.0 {
            match descriptors.iter().find(|d| &d.name == name) {
                Some(d) => {
                    if let Err(message) = d.check(value) {
                        errors.push(ParamError {
                            name: name.clone(),
                            message,
                        });
                    }
                }
                None => errors.push(unknown(name, descriptors)),
            }
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }
}

/// "unknown parameter", with the nearest valid name as a hint.
fn unknown(name: &str, descriptors: &[ParamDescriptor]) -> ParamError {
    let names: Vec<&str> = descriptors.iter().map(|d| d.name.as_str()).collect();
    let hint = nearest(name, &names)
        .map(|n| format!("; did you mean {n:?}?"))
        .unwrap_or_default();
    ParamError {
        name: name.to_string(),
        message: format!("unknown parameter {name:?}{hint}"),
    }
}

/// The candidate closest to `word` by edit distance, if it is close enough
/// to be a plausible typo.
pub fn nearest<'a>(word: &str, candidates: &[&'a str]) -> Option<&'a str> {
    candidates
        .iter()
        .map(|c| (edit_distance(word, c), *c))
        .filter(|(d, c)| *d <= (c.len().max(word.len()) / 2).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn descriptors() -> Vec<ParamDescriptor> {
        vec![
            ParamDescriptor::real("tolerance", "Gap tolerance.", "", 1e-6, 1e-12, 1.0),
            ParamDescriptor::integer("max_iterations", "Rounds.", 30, 1, 10_000),
            ParamDescriptor::flag("verbose", "Talk.", false),
        ]
    }

    #[test]
    fn every_error_is_returned_not_just_the_first() {
        let mut v = ParamValues::default();
        v.set("tolerance", 5.0)
            .set("max_iterations", 2.5)
            .set("tolerence", 1.0);
        let errors = v.validate(&descriptors()).unwrap_err();
        assert_eq!(errors.len(), 3, "{errors:?}");
        let unknown = errors.iter().find(|e| e.name == "tolerence").unwrap();
        assert!(
            unknown.message.contains("did you mean \"tolerance\""),
            "{}",
            unknown.message
        );
    }

    #[test]
    fn assignments_are_parsed_with_every_error_at_once() {
        let d = descriptors();
        let v = ParamValues::parse_assignments(&["tolerance=1e-3", " verbose = on"], &d).unwrap();
        assert_eq!(v.get(&d, "tolerance"), 1e-3);
        assert_eq!(v.get(&d, "verbose"), 1.0);
        let e = ParamValues::parse_assignments(&["tolerence=1", "max_iterations=x", "nothing"], &d)
            .unwrap_err();
        assert_eq!(e.len(), 3, "{e:?}");
        assert!(e[0].message.contains("did you mean \"tolerance\""), "{e:?}");
        assert!(
            e[1].message
                .contains("max_iterations = \"x\" is not a number"),
            "{e:?}"
        );
        assert!(
            e[2].message.contains("\"nothing\": expected NAME=VALUE"),
            "{e:?}"
        );
    }

    #[test]
    fn defaults_fill_missing_values() {
        let d = descriptors();
        let v = ParamValues::default();
        assert_eq!(v.get(&d, "max_iterations"), 30.0);
        assert!(ParamValues::defaults(&d).validate(&d).is_ok());
    }

    #[test]
    fn parse_accepts_flags_and_rejects_nan() {
        let d = descriptors();
        assert_eq!(d[2].parse("true"), Ok(1.0));
        assert!(d[0].parse("NaN").is_err());
        assert!(d[1].parse("abc").unwrap_err().contains("not a number"));
    }
}
