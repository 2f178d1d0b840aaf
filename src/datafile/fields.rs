//! Checked field readers: one place for the checks every data file needs, with one message form.

use std::fmt::Display;

/// A field of a data file holds a value that is not allowed there.
///
/// Displayed as `FILE: KEY: expected EXPECTED, found FOUND`, e.g.
/// `trains/x.toml: car[2].bogie.mass: expected a finite value > 0, found -1`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {key}: expected {expected}, found {found}")]
pub struct FieldError {
    /// The file (path or resource name).
    pub file: String,
    /// The key as a dotted path (`deck.section.E`, `car[1].count`), or `line N` in a table.
    pub key: String,
    /// What the field must hold.
    pub expected: String,
    /// What it holds.
    pub found: String,
}

impl FieldError {
    /// `expected …, found …`: the problem without file and key, for error types that carry those
    /// in fields of their own.
    pub fn problem(&self) -> String {
        format!("expected {}, found {}", self.expected, self.found)
    }
}

/// The checked readers of one file: each returns the value when it is allowed, and otherwise a
/// [`FieldError`] naming this file, the key, what was expected and what came.
#[derive(Debug, Clone, Copy)]
pub struct Fields<'a> {
    file: &'a str,
}

impl<'a> Fields<'a> {
    /// Readers for the file `file` (as it should appear in messages).
    pub fn new(file: &'a str) -> Self {
        Self { file }
    }

    /// The file's name as given.
    pub fn file(&self) -> &'a str {
        self.file
    }

    /// An error at `key` of this file.
    pub fn error(&self, key: impl Into<String>, expected: impl Into<String>, found: impl Display) -> FieldError {
        FieldError { file: self.file.to_string(), key: key.into(), expected: expected.into(), found: found.to_string() }
    }

    /// A finite number (not NaN, not ±inf).
    pub fn finite(&self, key: &str, v: f64) -> Result<f64, FieldError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.error(key, "a finite number", v))
        }
    }

    /// A finite number > 0.
    pub fn positive(&self, key: &str, v: f64) -> Result<f64, FieldError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.error(key, "a finite value > 0", v))
        }
    }

    /// A finite number ≥ 0.
    pub fn non_negative(&self, key: &str, v: f64) -> Result<f64, FieldError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.error(key, "a finite value >= 0", v))
        }
    }

    /// A number in the closed interval `[lo, hi]`; `unit` is appended to the bounds in the message
    /// (empty for a dimensionless value).
    pub fn within(&self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, FieldError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(v)
        } else {
            let u = if unit.is_empty() { String::new() } else { format!(" {unit}") };
            Err(self.error(key, format!("a value in [{lo}, {hi}]{u}"), v))
        }
    }

    /// A number with `|v| < bound` (an open interval around 0).
    pub fn magnitude_below(&self, key: &str, v: f64, bound: f64, unit: &str) -> Result<f64, FieldError> {
        if v.is_finite() && v.abs() < bound {
            Ok(v)
        } else {
            let u = if unit.is_empty() { String::new() } else { format!(" {unit}") };
            Err(self.error(key, format!("a value with |value| < {bound}{u}"), v))
        }
    }

    /// An integer count in `[min, max]`; `why` states the reason of the upper limit (shown when it
    /// is exceeded).
    pub fn count(&self, key: &str, n: usize, min: usize, max: usize, why: &str) -> Result<usize, FieldError> {
        if n < min {
            Err(self.error(key, format!("at least {min}"), n))
        } else if n > max {
            Err(self.error(key, format!("at most {max} ({why})"), n))
        } else {
            Ok(n)
        }
    }

    /// A size derived from several fields (a number of elements, nodes, points), computed by the
    /// caller in floating point so that it cannot overflow, checked against `max` before anything of
    /// that size is allocated. `what` names the size and how it follows from the fields, `why` the
    /// reason of the limit.
    pub fn derived_size(&self, key: &str, n: f64, max: usize, what: &str, why: &str) -> Result<usize, FieldError> {
        if n.is_finite() && n >= 0.0 && n <= max as f64 {
            Ok(n as usize)
        } else {
            let found = if n.is_finite() { format!("{n:.0}") } else { n.to_string() };
            Err(self.error(key, format!("{what} of at most {max} ({why})"), found))
        }
    }

    /// A list with at least one entry; `what` names an entry in the message.
    pub fn non_empty<'l, T>(&self, key: &str, list: &'l [T], what: &str) -> Result<&'l [T], FieldError> {
        if list.is_empty() {
            Err(self.error(key, format!("at least one {what}"), "none"))
        } else {
            Ok(list)
        }
    }

    /// One of the `known` names (compared without regard to ASCII case); returns the known spelling.
    pub fn known<'k>(&self, key: &str, value: &str, known: &[&'k str]) -> Result<&'k str, FieldError> {
        known
            .iter()
            .find(|k| k.eq_ignore_ascii_case(value))
            .copied()
            .ok_or_else(|| self.error(key, format!("one of {}", known.join(", ")), format!("`{value}`")))
    }
}

/// `prefix.name`, the dotted path of a key inside a table.
pub fn dotted(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_file_key_expected_and_found() {
        let f = Fields::new("t.toml");
        assert_eq!(f.positive("car[1].mass", 2.0), Ok(2.0));
        let e = f.positive("car[1].mass", -1.0).unwrap_err();
        assert_eq!(e.to_string(), "t.toml: car[1].mass: expected a finite value > 0, found -1");
        assert!(f.positive("a", f64::NAN).is_err() && f.non_negative("a", f64::INFINITY).is_err());
        assert_eq!(f.non_negative("a", 0.0), Ok(0.0));
        let e = f.within("contact.friction", 5.0, 0.0, 1.0, "").unwrap_err();
        assert_eq!(e.problem(), "expected a value in [0, 1], found 5");
        assert!(f.within("x", f64::NAN, 0.0, 1.0, "m").unwrap_err().expected.ends_with("] m"));
        assert!(f.magnitude_below("x", -0.2, 0.2, "rad").is_err() && f.magnitude_below("x", 0.19, 0.2, "rad").is_ok());
        let e = f.count("car[1].count", 1_000_000_000_000, 1, 100, "the longest trains").unwrap_err();
        assert_eq!(e.to_string(), "t.toml: car[1].count: expected at most 100 (the longest trains), found 1000000000000");
        assert!(f.count("n", 0, 1, 5, "").unwrap_err().expected == "at least 1");
        assert!(f.derived_size("deck.element_length", f64::INFINITY, 10, "nodes", "memory").is_err());
        assert_eq!(f.derived_size("d", 10.0, 10, "nodes", "memory"), Ok(10));
        let e = f.derived_size("d", 1e12, 10, "deck nodes", "memory").unwrap_err();
        assert!(e.found == "1000000000000" && e.expected.contains("at most 10"), "{e}");
        let e = f.known("contact.wheel_profile", "s1003", &["S1002"]).unwrap_err();
        assert_eq!(e.to_string(), "t.toml: contact.wheel_profile: expected one of S1002, found `s1003`");
        assert_eq!(f.known("k", "uic60", &["UIC60", "60E1"]), Ok("UIC60"));
        let empty: [f64; 0] = [];
        assert_eq!(f.non_empty("deck.spans", &empty, "span").unwrap_err().problem(), "expected at least one span, found none");
        assert_eq!(dotted("", "a"), "a");
        assert_eq!(dotted("deck", "a"), "deck.a");
    }
}
