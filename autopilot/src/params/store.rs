//! The parameter store: the typed structs, read and written by name or index through the
//! table.

use airframe::Airframe;

use super::def::ParamDef;
use super::{ParamError, ParamInfo, ParamType, VehicleParams};
use super::{commander, control, ekf, manual, navigator, system};

/// The table, in the order a ground station lists it (indices are positions here).
static GROUPS: [&[ParamDef]; 6] = [
    system::DEFS,
    ekf::DEFS,
    control::DEFS,
    commander::DEFS,
    navigator::DEFS,
    manual::DEFS,
];

/// Every row, in index order.
pub(super) fn defs() -> impl Iterator<Item = &'static ParamDef> {
    GROUPS.iter().flat_map(|g| g.iter())
}

fn def(index: usize) -> Option<&'static ParamDef> {
    let mut i = index;
    for g in GROUPS {
        if i < g.len() {
            return Some(&g[i]);
        }
        i -= g.len();
    }
    None
}

/// The parameters the airframe's model sets: the horizontal drag deceleration near hover at
/// sea level, (linear drag + rotor drag at the hover speeds) / mass, 1/s, both where the
/// estimator's drag fusion reads the airspeed from the accelerometer (EKF2_MCOEF) and where
/// the velocity loop holds a speed against drag (MPC_XY_VEL_FF). Taken from the structs'
/// quad-x value instead, an airframe with 25 % more drag has its velocity and position
/// estimated ahead of the truth in every manoeuvre (0.3 m/s and 0.37 m in a 10 m step, with
/// ideal sensors), and stops short.
fn model_defaults(airframe: &Airframe) -> [(&'static str, f64); 2] {
    let k = airframe.hover_horizontal_drag_n_per_mps(1.0) / airframe.mass_kg;
    [("EKF2_MCOEF", k), ("MPC_XY_VEL_FF", k)]
}

/// The vehicle's parameters, with every write checked against the table.
#[derive(Debug, Clone)]
pub struct ParamStore {
    params: VehicleParams,
    /// Each row's default value (the structs', or the airframe's), by index.
    defaults: Vec<f64>,
    /// For a parameter set only for this run ([`ParamStore::set_for_run`]), the value it
    /// replaced: the one to persist.
    run_only: Vec<Option<f64>>,
}

impl Default for ParamStore {
    fn default() -> Self {
        Self::new(VehicleParams::default())
    }
}

impl ParamStore {
    /// A store holding `params` (not checked: they are the caller's starting point).
    pub fn new(params: VehicleParams) -> Self {
        Self::with_defaults(VehicleParams::default(), params)
    }

    /// A store at `airframe`'s defaults: the structs', then what the airframe's model
    /// implies (`model_defaults`: its drag), then the airframe file's `[params]` over them,
    /// each checked against the table (PX4's `param set-default`: the parameter file then
    /// keeps only what differs from the airframe's own defaults).
    pub fn for_airframe(airframe: &Airframe) -> Result<Self, ParamError> {
        let mut store = Self::default();
        for (name, value) in model_defaults(airframe) {
            store.set(name, value)?;
        }
        for (name, value) in &airframe.param_defaults {
            store.set(name, *value)?;
        }
        let defaults = store.params.clone();
        Ok(Self::with_defaults(defaults.clone(), defaults))
    }

    fn with_defaults(defaults: VehicleParams, params: VehicleParams) -> Self {
        let defaults: Vec<f64> = defs().map(|def| (def.get)(&defaults)).collect();
        Self {
            params,
            run_only: vec![None; defaults.len()],
            defaults,
        }
    }

    /// The typed parameters, as the cores take them.
    pub fn params(&self) -> &VehicleParams {
        &self.params
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.defaults.len()
    }

    /// Never true: there is always a table.
    pub fn is_empty(&self) -> bool {
        self.defaults.is_empty()
    }

    /// Name, type, unit, range and meaning of parameter `index`.
    pub fn info(&self, index: usize) -> Option<&'static ParamInfo> {
        def(index).map(|d| &d.info)
    }

    /// The index of the parameter called `name` (exact, case-sensitive, as PX4).
    pub fn index_of(&self, name: &str) -> Option<usize> {
        defs().position(|d| d.info.name == name)
    }

    /// The current value of parameter `index`.
    pub fn get(&self, index: usize) -> Option<f64> {
        def(index).map(|d| (d.get)(&self.params))
    }

    /// The default value of parameter `index`.
    pub fn default_value(&self, index: usize) -> Option<f64> {
        self.defaults.get(index).copied()
    }

    /// Sets parameter `name` and returns the value now stored. A value that is not finite,
    /// out of range, (for an integer parameter) not whole or (for an enum with gaps) not one of
    /// its values is refused, the old value kept.
    pub fn set(&mut self, name: &str, value: f64) -> Result<f64, ParamError> {
        let index = self
            .index_of(name)
            .ok_or_else(|| ParamError::Unknown(name.to_string()))?;
        self.set_index(index, value)
    }

    /// [`Self::set`] by index.
    pub fn set_index(&mut self, index: usize, value: f64) -> Result<f64, ParamError> {
        let stored = self.write(index, value)?;
        self.run_only[index] = None;
        Ok(stored)
    }

    /// Like [`Self::set`], for this run only (`--param NAME=VALUE`, a value derived from the
    /// simulation's setup): [`Self::changed_from_default`], what the parameter file saves,
    /// keeps the value this one replaced, until an ordinary [`Self::set`] of the parameter.
    pub fn set_for_run(&mut self, name: &str, value: f64) -> Result<f64, ParamError> {
        let index = self
            .index_of(name)
            .ok_or_else(|| ParamError::Unknown(name.to_string()))?;
        let persisted = self.persisted(index);
        let stored = self.write(index, value)?;
        self.run_only[index] = persisted;
        Ok(stored)
    }

    /// The value of `index` to persist: the current one unless it is set for this run only.
    fn persisted(&self, index: usize) -> Option<f64> {
        self.run_only
            .get(index)
            .copied()
            .flatten()
            .or_else(|| self.get(index))
    }

    /// Checks `value` against row `index` and writes it.
    fn write(&mut self, index: usize, value: f64) -> Result<f64, ParamError> {
        let d = def(index).ok_or_else(|| ParamError::Unknown(format!("#{index}")))?;
        let i = &d.info;
        if !value.is_finite() {
            return Err(ParamError::NotFinite { name: i.name });
        }
        if i.ty == ParamType::Int32 && value.fract() != 0.0 {
            return Err(ParamError::NotInteger {
                name: i.name,
                value,
            });
        }
        if !(i.min..=i.max).contains(&value) {
            return Err(ParamError::OutOfRange {
                name: i.name,
                value,
                min: i.min,
                max: i.max,
            });
        }
        if !i.values.is_empty() && !i.values.contains(&value) {
            return Err(ParamError::NotAValue {
                name: i.name,
                value,
                values: i.values,
            });
        }
        (d.set)(&mut self.params, value);
        Ok((d.get)(&self.params))
    }

    /// Every parameter whose value differs from its default, in index order, with its value:
    /// what the parameter file saves (a value set for this run only counts as the value it
    /// replaced). Floats count as changed only where a 32-bit float (what MAVLink carries)
    /// tells them apart, so a value read by a ground station and written back stays default.
    pub fn changed_from_default(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        defs().enumerate().filter_map(|(i, d)| {
            let default = self.defaults[i];
            let v = self.persisted(i)?;
            let same = match d.info.ty {
                ParamType::Int32 => v == default,
                ParamType::Float => v as f32 == default as f32,
            };
            (!same).then_some((d.info.name, v))
        })
    }
}
