//! One row of the parameter table and the macros the group files declare rows with.

use super::{ParamInfo, VehicleParams};
use crate::estimator::HeightRef;

/// One parameter: what it is, and how it reads and writes [`VehicleParams`]. `set` is only
/// called with a value [`super::ParamStore::set`] has checked against `info`.
pub(super) struct ParamDef {
    pub info: ParamInfo,
    pub get: fn(&VehicleParams) -> f64,
    pub set: fn(&mut VehicleParams, f64),
}

/// A struct field's value as a parameter value and back.
pub(super) trait Field: Copy {
    fn to_param(self) -> f64;
    /// `v` is finite, in range and, for an integer parameter, whole.
    fn from_param(v: f64) -> Self;
}

impl Field for f64 {
    fn to_param(self) -> f64 {
        self
    }
    fn from_param(v: f64) -> Self {
        v
    }
}

impl Field for i32 {
    fn to_param(self) -> f64 {
        f64::from(self)
    }
    fn from_param(v: f64) -> Self {
        v as i32
    }
}

impl Field for u8 {
    fn to_param(self) -> f64 {
        f64::from(self)
    }
    fn from_param(v: f64) -> Self {
        v as u8
    }
}

/// A switch, 0 off and 1 on (PX4's boolean parameters are integers).
impl Field for bool {
    fn to_param(self) -> f64 {
        f64::from(u8::from(self))
    }
    fn from_param(v: f64) -> Self {
        v == 1.0
    }
}

/// EKF2_HGT_REF, numbered as PX4 numbers it (0 baro, 1 GPS; its 2 range and 3 vision do not
/// exist here and are out of the table's range).
impl Field for HeightRef {
    fn to_param(self) -> f64 {
        match self {
            HeightRef::Baro => 0.0,
            HeightRef::Gps => 1.0,
        }
    }
    fn from_param(v: f64) -> Self {
        if v == 1.0 {
            HeightRef::Gps
        } else {
            HeightRef::Baro
        }
    }
}

/// A row: `param!(Type, "NAME", "unit", min, max, path.to.field, "description")`, the field
/// read and written as it is; an enum with gaps in its numbering names the values it takes,
/// `param!(Type, "NAME", "unit", min, max, only [a, b, …], path.to.field, "description")`; or,
/// where the parameter's unit is not the field's,
/// `param!(Type, "NAME", "unit", min, max, get |p| …, set |p, v| …, "description")`.
macro_rules! param {
    ($ty:ident, $name:literal, $unit:literal, $min:expr, $max:expr, only [$($value:expr),*], $($field:ident).+, $desc:literal) => {
        param!(
            @row $ty, $name, $unit, $min, $max, &[$($value),*],
            get |p| $crate::params::def::Field::to_param(p.$($field).+),
            set |p, v| p.$($field).+ = $crate::params::def::Field::from_param(v),
            $desc
        )
    };
    ($ty:ident, $name:literal, $unit:literal, $min:expr, $max:expr, $($field:ident).+, $desc:literal) => {
        param!($ty, $name, $unit, $min, $max, only [], $($field).+, $desc)
    };
    ($ty:ident, $name:literal, $unit:literal, $min:expr, $max:expr, get $get:expr, set $set:expr, $desc:literal) => {
        param!(@row $ty, $name, $unit, $min, $max, &[], get $get, set $set, $desc)
    };
    (@row $ty:ident, $name:literal, $unit:literal, $min:expr, $max:expr, $values:expr, get $get:expr, set $set:expr, $desc:literal) => {
        $crate::params::def::ParamDef {
            info: $crate::params::ParamInfo {
                name: $name,
                ty: $crate::params::ParamType::$ty,
                unit: $unit,
                min: $min,
                max: $max,
                values: $values,
                description: $desc,
            },
            get: $get,
            set: $set,
        }
    };
}
pub(super) use param;
