//! The value checks every scenario section goes through, and the one for call arguments.
//!
//! Each scenario check returns a [`ConfigError::Invalid`] with the field's full dotted path
//! (`sensing.occlusion.mean_duration`), the value as given and what is accepted, in one wording
//! (`must be a finite number > 0 [s]`). A section's `validate` takes its own path and passes
//! `path.field` down, so no error is re-labelled on the way up.

use super::error::{ConfigError, SimError};

/// `field` must be finite; `unit` (may be empty) is named in the reason.
pub(crate) fn finite(field: &str, v: f64, unit: &str) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::invalid(field, v, with_unit("must be a finite number", unit)))
    }
}

/// `field` must be finite and > 0.
pub(crate) fn positive(field: &str, v: f64, unit: &str) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(field, v, with_unit("must be a finite number > 0", unit)))
    }
}

/// `field` must be finite and >= 0.
pub(crate) fn non_negative(field: &str, v: f64, unit: &str) -> Result<(), ConfigError> {
    at_least(field, v, 0.0, unit)
}

/// `field` must be finite and >= `lo`.
pub(crate) fn at_least(field: &str, v: f64, lo: f64, unit: &str) -> Result<(), ConfigError> {
    if v.is_finite() && v >= lo {
        Ok(())
    } else {
        Err(ConfigError::invalid(field, v, with_unit(&format!("must be a finite number >= {lo}"), unit)))
    }
}

/// `field` must lie in `[lo, hi]` (NaN does not).
pub(crate) fn within(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), ConfigError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(ConfigError::invalid(field, v, with_unit(&format!("must be in [{lo}, {hi}]"), unit)))
    }
}

/// `field`, a range `[lo, hi]`, must have `min <= lo <= hi <= max` (both finite); named
/// `field[0]` or `field[1]` by the end that is wrong, `field` when they are out of order.
pub(crate) fn ordered_range(field: &str, r: [f64; 2], min: f64, max: f64, unit: &str) -> Result<(), ConfigError> {
    for (i, v) in r.iter().enumerate() {
        within(&format!("{field}[{i}]"), *v, min, max, unit)?;
    }
    low_not_above_high(field, r)
}

/// The order check both ranges share: `field` named as a whole when `r[0] > r[1]`.
fn low_not_above_high<T: PartialOrd + std::fmt::Display>(field: &str, r: [T; 2]) -> Result<(), ConfigError> {
    if r[0] > r[1] {
        return Err(ConfigError::invalid(
            field,
            format!("[{}, {}]", r[0], r[1]),
            "must be [low, high] with low <= high",
        ));
    }
    Ok(())
}

/// `field`, a count range `[lo, hi]`, must have `min <= lo <= hi <= max`.
pub(crate) fn ordered_count_range(field: &str, r: [usize; 2], min: usize, max: usize) -> Result<(), ConfigError> {
    for (i, v) in r.iter().enumerate() {
        count_within(&format!("{field}[{i}]"), *v, min, max, "")?;
    }
    low_not_above_high(field, r)
}

/// `field`, a point `[x, y]`, must have two finite coordinates.
pub(crate) fn finite_pair(field: &str, v: [f64; 2]) -> Result<(), ConfigError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ConfigError::invalid(field, format!("[{}, {}]", v[0], v[1]), "must be two finite numbers"))
    }
}

/// `field`, a count, must lie in `lo..=hi`.
pub(crate) fn count_within(field: &str, v: usize, lo: usize, hi: usize, unit: &str) -> Result<(), ConfigError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(ConfigError::invalid(field, v, with_unit(&format!("must be in {lo}..={hi}"), unit)))
    }
}

/// `path.field`, the dotted path of a field inside the section at `path`.
pub(crate) fn join(path: &str, field: &str) -> String {
    format!("{path}.{field}")
}

/// Refuses a non-finite argument of a simulation call by name (a [`SimError`], not a
/// scenario error: the scenario is fine, the call is not).
pub(crate) fn finite_input(what: &'static str, value: f64) -> Result<f64, SimError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SimError::NonFinite { what, value })
    }
}

fn with_unit(reason: &str, unit: &str) -> String {
    if unit.is_empty() {
        reason.to_string()
    } else {
        format!("{reason} [{unit}]")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_check_names_field_value_and_accepted_range() {
        let cases = [
            (finite("a.b", f64::NAN, "m"), "a.b", "NaN", "must be a finite number [m]"),
            (positive("a.b", 0.0, "s"), "a.b", "0", "must be a finite number > 0 [s]"),
            (non_negative("a.b", -1.0, ""), "a.b", "-1", "must be a finite number >= 0"),
            (at_least("a.b", 0.5, 1.0, ""), "a.b", "0.5", "must be a finite number >= 1"),
            (within("a.b", 1.5, 0.0, 1.0, ""), "a.b", "1.5", "must be in [0, 1]"),
            (finite_pair("a.b", [1.0, f64::INFINITY]), "a.b", "[1, inf]", "must be two finite numbers"),
            (count_within("a.b", 1001, 0, 1000, "steps"), "a.b", "1001", "must be in 0..=1000 [steps]"),
        ];
        for (result, field, value, reason) in cases {
            let expected = ConfigError::Invalid { field: field.into(), value: value.into(), reason: reason.into() };
            assert_eq!(result, Err(expected));
        }
        assert_eq!(positive("a", 1.0, "s"), Ok(()));
        assert_eq!(ordered_range("r", [0.1, 0.2], 0.0, 1.0, "m"), Ok(()));
        assert_eq!(
            ordered_range("r", [0.1, 2.0], 0.0, 1.0, "m"),
            Err(ConfigError::invalid("r[1]", 2.0, "must be in [0, 1] [m]"))
        );
        assert_eq!(
            ordered_range("r", [0.3, 0.2], 0.0, 1.0, "m"),
            Err(ConfigError::invalid("r", "[0.3, 0.2]", "must be [low, high] with low <= high"))
        );
        assert_eq!(ordered_count_range("n", [3, 8], 3, 64), Ok(()));
        assert_eq!(ordered_count_range("n", [2, 8], 3, 64), Err(ConfigError::invalid("n[0]", 2, "must be in 3..=64")));
        assert!(ordered_count_range("n", [9, 8], 3, 64).is_err());
        assert_eq!(within("a", f64::NAN, 0.0, 1.0, ""), Err(ConfigError::invalid("a", f64::NAN, "must be in [0, 1]")));
        assert!(matches!(finite_input("heading", f64::NAN), Err(SimError::NonFinite { what: "heading", .. })));
        assert_eq!(finite_input("heading", 0.5), Ok(0.5));
    }
}
