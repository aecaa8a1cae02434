//! The tables of a vector set and the header that describes them.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// What a column is to the loop it records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// Given to the loop on this step.
    Input,
    /// The loop's own state after this step (what it carries to the next).
    State,
    /// What the loop gave on this step.
    Output,
}

/// One column: its name (units in the name where a reader could doubt them), unit, role and
/// meaning. Flags are 0 or 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Column {
    /// The CSV header's name for it.
    pub name: String,
    /// SI unit (`rad/s`, `m/s^2`), `norm` for normalized torque or thrust, `1` for a pure
    /// number or a flag.
    pub unit: String,
    /// Input, state or output.
    pub role: Role,
    /// One line: what it is.
    pub meaning: String,
}

impl Column {
    /// A column.
    pub fn new(name: &str, unit: &str, role: Role, meaning: &str) -> Column {
        Column {
            name: name.to_owned(),
            unit: unit.to_owned(),
            role,
            meaning: meaning.to_owned(),
        }
    }

    /// Three columns `{prefix}_{a}{suffix}` for the axes `axes` (`["x", "y", "z"]` for body
    /// axes, `["n", "e", "d"]` for NED), with the axis named in each meaning.
    pub fn axes(
        prefix: &str,
        axes: &[&str],
        suffix: &str,
        unit: &str,
        role: Role,
        meaning: &str,
    ) -> Vec<Column> {
        axes.iter()
            .map(|a| {
                Column::new(
                    &format!("{prefix}_{a}{suffix}"),
                    unit,
                    role,
                    &format!("{meaning} ({a})"),
                )
            })
            .collect()
    }
}

/// One loop's steps: a row per step, a value per column.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The loop (`rate`, `attitude`, `velocity`, `allocation`); the file is `{name}.csv`.
    pub name: String,
    /// How often the loop steps, Hz.
    pub rate_hz: f64,
    /// The columns, in file order.
    pub columns: Vec<Column>,
    /// The steps, each as wide as `columns`.
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// An empty table.
    pub fn new(name: &str, rate_hz: f64, columns: Vec<Column>) -> Table {
        Table {
            name: name.to_owned(),
            rate_hz,
            columns,
            rows: Vec::new(),
        }
    }

    /// The file this table is written to.
    pub fn file_name(&self) -> String {
        format!("{}.csv", self.name)
    }

    /// The index of the column called `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }

    /// Row `row`'s value in column `name`; panics on a name the table lacks (a replay's
    /// programming error, not bad input: [`super::read`] has checked the file's shape).
    pub fn value(&self, row: usize, name: &str) -> f64 {
        let col = self
            .column(name)
            .unwrap_or_else(|| panic!("table {} has no column {name}", self.name));
        self.rows[row][col]
    }
}

/// What `vectors.json` holds: where the vectors came from, the rates, the parameters, and
/// each table's columns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// [`super::FORMAT`].
    pub format: String,
    /// The airframe flown (`quad-x`, `hexa-x` or the file given).
    pub airframe: String,
    /// The simulator's seed.
    pub seed: u64,
    /// The plant's sensor preset.
    pub sensors: String,
    /// What the flight did, in one line.
    pub flight: String,
    /// Each loop's rate, Hz.
    pub rates_hz: BTreeMap<String, f64>,
    /// The controllers' parameters by PX4 name, as the autopilot flew them.
    pub parameters: BTreeMap<String, f64>,
    /// Each parameter's unit, as PX4 writes it (empty when unitless).
    pub parameter_units: BTreeMap<String, String>,
    /// The allocation's fixed data: its normalized effectiveness, mix and full scale.
    pub allocation: AllocationInfo,
    /// The tables, with their files and columns.
    pub tables: Vec<TableInfo>,
}

/// The allocation's fixed data, from the airframe (see `autopilot::control::Effectiveness`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AllocationInfo {
    /// Rotors M1..Mn.
    pub rotor_count: usize,
    /// Each rotor's HIL channel, M1..Mn.
    pub channels: Vec<usize>,
    /// Normalized wrench (roll, pitch, yaw, collective) per unit rotor thrust fraction: 4
    /// rows of `rotor_count`.
    pub effectiveness: Vec<Vec<f64>>,
    /// Rotor thrust fractions per unit normalized wrench: `rotor_count` rows of 4.
    pub mix: Vec<Vec<f64>>,
    /// What normalized 1 stands for: roll, pitch, yaw N·m, collective N.
    pub full_scale: [f64; 4],
    /// The armed idle and top rotor speeds, rad/s (u = 0 and u = 1).
    pub omega_min_radps: f64,
    /// See `omega_min_radps`.
    pub omega_max_radps: f64,
}

/// One table as the header lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableInfo {
    /// The loop.
    pub name: String,
    /// Its CSV file, beside the header.
    pub file: String,
    /// Its rate, Hz.
    pub rate_hz: f64,
    /// Its number of rows (steps).
    pub rows: usize,
    /// Its columns, in file order.
    pub columns: Vec<Column>,
}

impl TableInfo {
    /// The header's entry for `table`.
    pub fn of(table: &Table) -> TableInfo {
        TableInfo {
            name: table.name.clone(),
            file: table.file_name(),
            rate_hz: table.rate_hz,
            rows: table.rows.len(),
            columns: table.columns.clone(),
        }
    }
}
