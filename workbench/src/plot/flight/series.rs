//! A drawn series and its name in the CSV beside the PNG.
//!
//! A raw series is one logged column as it is, named `topic.field` (pyulog's flattened
//! field name, so it can be compared with `ulog2csv`'s output); a derived series is computed
//! from raw ones and named without a dot, unit last (`altitude_m`, `roll_deg`).
//! Only finite samples are kept: NaN means "not used" in PX4's setpoints and unused
//! actuator channels, and what is not drawn is not written.

use super::topics::{Column, Topics};

/// One series as drawn: its name and its finite samples.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// `topic.field` for a raw series, a dot-free name with its unit last when derived.
    pub name: String,
    /// Sample times, s from the log's start.
    pub t_s: Vec<f64>,
    /// The values drawn, one per time.
    pub values: Vec<f64>,
}

impl Series {
    /// The logged column `topic.field` unchanged, or None when the log lacks it.
    pub fn raw(src: &dyn Topics, topic: &str, field: &str) -> Option<Self> {
        let Column { t_s, values } = src.column(topic, field)?;
        Some(Self::derived(format!("{topic}.{field}"), t_s, values))
    }

    /// A computed series under `name` (no dot, unit last).
    pub fn derived(name: impl Into<String>, t_s: Vec<f64>, values: Vec<f64>) -> Self {
        let (t_s, values) = t_s
            .into_iter()
            .zip(values)
            .filter(|(t, v)| t.is_finite() && v.is_finite())
            .unzip();
        Self {
            name: name.into(),
            t_s,
            values,
        }
    }

    /// The same samples under a derived name with each value mapped by `f`.
    pub fn map(&self, name: impl Into<String>, f: impl Fn(f64) -> f64) -> Self {
        let values = self.values.iter().map(|&v| f(v)).collect();
        Self::derived(name, self.t_s.clone(), values)
    }

    /// Whether there is nothing to draw.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}
