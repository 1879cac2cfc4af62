//! The rules a configured number is checked against, written once for the scenario file, the
//! model's parameters, the laws' gains and the networks, so that every face names a bad value
//! the same way: "`laws.ch4.rho` must lie in (0, 1), got 1.5".

use std::fmt;

/// What a configured number must satisfy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// Any finite number.
    Finite,
    /// Finite and ≥ 0 (a gain of 0 switches its term off).
    NonNegative,
    /// Finite and > 0.
    Positive,
    /// In the open interval (0, 1).
    OpenUnit,
}

impl Rule {
    /// Whether `value` satisfies the rule (NaN satisfies none).
    pub fn holds(self, value: f64) -> bool {
        match self {
            Rule::Finite => value.is_finite(),
            Rule::NonNegative => value.is_finite() && value >= 0.0,
            Rule::Positive => value.is_finite() && value > 0.0,
            Rule::OpenUnit => value > 0.0 && value < 1.0,
        }
    }

    /// `Ok` if `value` satisfies the rule, else the error naming `field`.
    pub fn check(self, field: &str, value: f64) -> Result<(), BadValue> {
        if self.holds(value) {
            Ok(())
        } else {
            Err(BadValue {
                field: field.to_owned(),
                value,
                rule: self,
            })
        }
    }

    /// [`Rule::check`] on both wheels' (or both axes') values of one field.
    pub fn check2(self, field: &str, values: [f64; 2]) -> Result<(), BadValue> {
        self.check(field, values[0])?;
        self.check(field, values[1])
    }
}

impl fmt::Display for Rule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Rule::Finite => "must be finite",
            Rule::NonNegative => "must be finite and ≥ 0",
            Rule::Positive => "must be finite and > 0",
            Rule::OpenUnit => "must lie in (0, 1)",
        })
    }
}

/// A configured number that breaks its rule, with the field's dotted name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{field}` {rule}, got {value}")]
pub struct BadValue {
    /// The field's dotted name (`laws.ch4.rho`).
    pub field: String,
    /// The value given.
    pub value: f64,
    /// The rule it breaks.
    pub rule: Rule,
}

/// Field names under a common prefix (`laws.ch4` + `rho` → `laws.ch4.rho`); the joined name is
/// built only when a check fails.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fields<'a> {
    pub prefix: &'a str,
}

impl Fields<'_> {
    pub(crate) fn check(&self, name: &str, value: f64, rule: Rule) -> Result<(), BadValue> {
        rule.check(name, value).map_err(|e| self.named(e))
    }

    pub(crate) fn check2(&self, name: &str, values: [f64; 2], rule: Rule) -> Result<(), BadValue> {
        rule.check2(name, values).map_err(|e| self.named(e))
    }

    fn named(&self, mut e: BadValue) -> BadValue {
        e.field = format!("{}.{}", self.prefix, e.field);
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_reject_nan_and_name_the_field() {
        for rule in [
            Rule::Finite,
            Rule::NonNegative,
            Rule::Positive,
            Rule::OpenUnit,
        ] {
            assert!(!rule.holds(f64::NAN), "{rule}");
        }
        assert!(Rule::NonNegative.holds(0.0) && !Rule::Positive.holds(0.0));
        assert!(!Rule::OpenUnit.holds(1.0) && Rule::OpenUnit.holds(0.5));
        let e = Fields { prefix: "laws.ch4" }
            .check("rho", 1.5, Rule::OpenUnit)
            .unwrap_err();
        assert_eq!(e.to_string(), "`laws.ch4.rho` must lie in (0, 1), got 1.5");
    }
}
