//! Settings from parameter values with every error at once: each
//! parameter against its range (unknown names with the nearest valid one),
//! then the checks across fields that each settings struct writes by hand
//! beside its table (e.g. `min_duration ≤ max_duration`).

use quadplan_core::params::ParamTable;
use quadplan_core::{ParamError, ParamValues, PlannerError};

/// A failed check across fields: its error, and the parameters it read.
#[derive(Clone, Debug)]
pub(crate) struct CrossCheck {
    /// What is wrong, named after the first parameter read.
    pub error: ParamError,
    /// The parameters the check read (full names).
    pub reads: [String; 2],
}

/// The failed check when `lo` (a parameter's full name and value) is
/// above `hi`; `None` when it is not.
pub(crate) fn at_most(lo: (&str, f64), hi: (&str, f64)) -> Option<CrossCheck> {
    (lo.1 > hi.1).then(|| CrossCheck {
        error: ParamError {
            name: lo.0.to_string(),
            message: format!("{} = {} is above {} = {}", lo.0, lo.1, hi.0, hi.1),
        },
        reads: [lo.0.to_string(), hi.0.to_string()],
    })
}

/// Settings `T` from `params`: every parameter checked against its
/// descriptor, then `cross` on the values as read (a failed check that
/// read a parameter already wrong is left out: it would repeat that
/// error); every error at once, as [`PlannerError::Params`].
pub(crate) fn settings<T: ParamTable>(
    params: &ParamValues,
    cross: impl FnOnce(&T) -> Vec<CrossCheck>,
) -> Result<T, PlannerError> {
    let mut descriptors = Vec::new();
    T::describe_params("", &mut descriptors);
    let mut errors = params.validate(&descriptors).err().unwrap_or_default();
    // Reading does not need valid values (every conversion is total); the
    // values are only used when every check passed.
    let read = T::read_params(params, "");
    let failed = cross(&read);
    let wrong = |name: &str| errors.iter().any(|e| e.name == name);
    let kept: Vec<ParamError> = failed
        .into_iter()
        .filter(|c| !c.reads.iter().any(|n| wrong(n)))
        .map(|c| c.error)
        .collect();
    errors.extend(kept);
    if errors.is_empty() {
        Ok(read)
    } else {
        Err(PlannerError::Params(errors))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tree::SamplingSettings;

    fn errors_of(pairs: &[(&str, f64)]) -> Vec<String> {
        let mut v = ParamValues::default();
        for (k, x) in pairs {
            v.set(k, *x);
        }
        match settings::<SamplingSettings>(&v, SamplingSettings::cross_check) {
            Ok(_) => Vec::new(),
            Err(PlannerError::Params(list)) => list.into_iter().map(|e| e.message).collect(),
            Err(e) => panic!("{e}"),
        }
    }

    #[test]
    fn ranges_and_checks_across_fields_are_reported_at_once_without_repeats() {
        assert!(errors_of(&[("min_duration", 0.2), ("max_duration", 0.3)]).is_empty());
        let e = errors_of(&[
            ("min_duration", 2.0),
            ("max_duration", 1.0),
            ("goal_bias", 3.0),
        ]);
        assert_eq!(
            e,
            [
                "goal_bias = 3 is outside its range [0, 1]",
                "min_duration = 2 is above max_duration = 1"
            ]
        );
        // A check that read a value already wrong would only repeat it.
        let e = errors_of(&[("min_duration", 20.0), ("max_duration", 1.0)]);
        assert_eq!(e, ["min_duration = 20 is outside its range [0.001, 10]"]);
    }
}
