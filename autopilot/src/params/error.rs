//! Why a parameter value was refused, worded for the pilot who typed it.

use std::fmt;

/// A refused parameter write; the parameter keeps its old value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// No parameter has this name.
    #[error("unknown parameter {0}")]
    Unknown(String),
    /// NaN or infinite.
    #[error("{name}: not a finite number")]
    NotFinite { name: &'static str },
    /// Outside the parameter's range.
    #[error("{name}: {} outside {}..{}", Num(*.value), Num(*.min), Num(*.max))]
    OutOfRange {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    /// A fraction for an integer parameter.
    #[error("{name}: {} is not a whole number", Num(*.value))]
    NotInteger { name: &'static str, value: f64 },
    /// In range but not one of the values an enum with gaps takes.
    #[error("{name}: {} is not one of {}", Num(*.value), Values(values))]
    NotAValue {
        name: &'static str,
        value: f64,
        values: &'static [f64],
    },
}

impl ParamError {
    /// The parameter's name, known or not.
    pub fn name(&self) -> &str {
        match self {
            ParamError::Unknown(name) => name,
            ParamError::NotFinite { name }
            | ParamError::OutOfRange { name, .. }
            | ParamError::NotInteger { name, .. }
            | ParamError::NotAValue { name, .. } => name,
        }
    }
}

/// A value as a person writes it: shortest form, an exponent only when very large or small
/// (a status line has 50 characters).
struct Num(f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        let a = v.abs();
        if v == 0.0 || (1e-4..1e9).contains(&a) || !v.is_finite() {
            write!(f, "{v}")
        } else {
            write!(f, "{v:e}")
        }
    }
}

/// An enum's values as a person lists them: "0, 2, 3".
struct Values<'a>(&'a [f64]);

impl fmt::Display for Values<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, v) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            Num(*v).fmt(f)?;
        }
        Ok(())
    }
}
