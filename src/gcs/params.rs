//! The MAVLink parameter protocol (PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET →
//! PARAM_VALUE) over the [`ParamStore`], as PX4 serves it: integers travel bytewise in the
//! float field (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE), a refused PARAM_SET gets a
//! STATUSTEXT saying why and the unchanged PARAM_VALUE, so the client stops waiting.
//! Pure: messages in, messages out.

use autopilot::params::{ParamError, ParamStore, ParamType};
use mavlink_io::Message;
use mavlink_io::mavlink::dialects::common::{
    MavParamError, MavParamType, MavSeverity, PARAM_ERROR_DATA, PARAM_SET_DATA, PARAM_VALUE_DATA,
};

use super::service::statustext;

/// An accepted PARAM_SET that changed a value. The caller re-applies the parameters to the
/// cores, persists them, and sends [`param_value`] for `index` to its other links (MAVLink
/// asks for the new value to be broadcast, so every ground station stays current).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParamChange {
    pub index: usize,
}

/// The parameter service of one component.
#[derive(Debug, Clone)]
pub struct ParamProtocol {
    system_id: u8,
    component_id: u8,
}

impl ParamProtocol {
    /// The service of component `component_id` of system `system_id`.
    pub fn new(system_id: u8, component_id: u8) -> Self {
        Self {
            system_id,
            component_id,
        }
    }

    /// Handles PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET addressed to us
    /// (target_system ours or 0 for broadcast, target_component ours or 0) from `from`
    /// (system, component); pushes what to send back to the sender onto `out`. Returns the
    /// parameter an accepted SET changed (none when the value was already that). Anything
    /// else is ignored.
    pub fn handle(
        &mut self,
        from: (u8, u8),
        msg: &Message,
        store: &mut ParamStore,
        out: &mut Vec<Message>,
    ) -> Option<ParamChange> {
        match msg {
            Message::PARAM_REQUEST_LIST(m) if self.is_for(m.target_system, m.target_component) => {
                out.extend((0..store.len()).filter_map(|i| param_value(store, i)));
                None
            }
            Message::PARAM_REQUEST_READ(m) if self.is_for(m.target_system, m.target_component) => {
                // MAVLink: a non-negative index wins, the name is then ignored.
                let index = if m.param_index >= 0 {
                    Some(m.param_index as usize).filter(|&i| i < store.len())
                } else {
                    param_name(&m.param_id).and_then(|n| store.index_of(n))
                };
                match index.and_then(|i| param_value(store, i)) {
                    Some(v) => out.push(v),
                    None if m.param_index >= 0 => out.push(statustext(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        &format!("unknown parameter index {}", m.param_index),
                    )),
                    None => out.push(statustext(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        &ParamError::Unknown(printable(&m.param_id)).to_string(),
                    )),
                }
                None
            }
            Message::PARAM_SET(m) if self.is_for(m.target_system, m.target_component) => {
                set(from, m, store, out)
            }
            _ => None,
        }
    }

    fn is_for(&self, target_system: u8, target_component: u8) -> bool {
        (target_system == self.system_id || target_system == 0)
            && (target_component == self.component_id || target_component == 0)
    }
}

/// A PARAM_SET: the value stored and its PARAM_VALUE sent; refused, PARAM_ERROR (the
/// protocol's answer, which QGC reads), a STATUSTEXT with the reason and the unchanged
/// PARAM_VALUE (what MAVSDK waits for), on every resend alike.
fn set(
    from: (u8, u8),
    m: &PARAM_SET_DATA,
    store: &mut ParamStore,
    out: &mut Vec<Message>,
) -> Option<ParamChange> {
    let error = |index: i16, error| {
        Message::PARAM_ERROR(PARAM_ERROR_DATA {
            target_system: from.0,
            target_component: from.1,
            param_id: m.param_id,
            param_index: index,
            error,
        })
    };
    let Some(index) = param_name(&m.param_id).and_then(|n| store.index_of(n)) else {
        out.push(error(-1, MavParamError::MAV_PARAM_ERROR_DOES_NOT_EXIST));
        out.push(refusal(
            &ParamError::Unknown(printable(&m.param_id)).to_string(),
        ));
        return None;
    };
    let (Some(info), Some(old)) = (store.info(index), store.get(index)) else {
        return None;
    };
    let result = match decode(m.param_type, m.param_value, info.min, info.max) {
        Err(wire) => Err((
            MavParamError::MAV_PARAM_ERROR_TYPE_UNSUPPORTED,
            format!("{}: type {wire} not supported", info.name),
        )),
        Ok(v) => store.set_index(index, v).map_err(|e| {
            let code = match e {
                ParamError::Unknown(_) => MavParamError::MAV_PARAM_ERROR_DOES_NOT_EXIST,
                ParamError::NotInteger { .. } => MavParamError::MAV_PARAM_ERROR_TYPE_MISMATCH,
                ParamError::NotFinite { .. }
                | ParamError::OutOfRange { .. }
                | ParamError::NotAValue { .. } => MavParamError::MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE,
            };
            (code, e.to_string())
        }),
    };
    let changed = match result {
        Ok(stored) => stored != old,
        Err((code, reason)) => {
            out.push(error(i16::try_from(index).unwrap_or(-1), code));
            out.push(refusal(&reason));
            false
        }
    };
    out.extend(param_value(store, index));
    changed.then_some(ParamChange { index })
}

/// The value a PARAM_SET carries, read by the type the sender gives. INT32 is bytewise, as
/// PX4 (and so QGC and MAVSDK talking to it) encode it; when that reading is out of range but
/// the float reading is an in-range whole number, the sender cast instead (ArduPilot's
/// convention, pymavlink with an explicit INT32 type) and the cast is taken. REAL32 is read
/// as the decimal the sender typed (0.1f32 is 0.1, not 0.10000000149), so an integer
/// parameter sent as REAL32 takes an exact whole number, as some clients send it.
fn decode(ty: MavParamType, raw: f32, min: f64, max: f64) -> Result<f64, &'static str> {
    match ty {
        MavParamType::MAV_PARAM_TYPE_REAL32 => Ok(f32_as_typed(raw)),
        MavParamType::MAV_PARAM_TYPE_INT32 => {
            let bytewise = f64::from(raw.to_bits() as i32);
            let cast = f64::from(raw);
            let in_range = |v: f64| (min..=max).contains(&v);
            if !in_range(bytewise) && cast.fract() == 0.0 && in_range(cast) {
                Ok(cast)
            } else {
                Ok(bytewise)
            }
        }
        other => Err(wire_type_name(other)),
    }
}

fn wire_type_name(ty: MavParamType) -> &'static str {
    match ty {
        MavParamType::MAV_PARAM_TYPE_UINT8 => "UINT8",
        MavParamType::MAV_PARAM_TYPE_INT8 => "INT8",
        MavParamType::MAV_PARAM_TYPE_UINT16 => "UINT16",
        MavParamType::MAV_PARAM_TYPE_INT16 => "INT16",
        MavParamType::MAV_PARAM_TYPE_UINT32 => "UINT32",
        MavParamType::MAV_PARAM_TYPE_INT32 => "INT32",
        MavParamType::MAV_PARAM_TYPE_UINT64 => "UINT64",
        MavParamType::MAV_PARAM_TYPE_INT64 => "INT64",
        MavParamType::MAV_PARAM_TYPE_REAL32 => "REAL32",
        MavParamType::MAV_PARAM_TYPE_REAL64 => "REAL64",
    }
}

/// An f32 as the shortest decimal that reads back as it: what the person typed.
fn f32_as_typed(v: f32) -> f64 {
    if v.is_finite() {
        v.to_string().parse().unwrap_or(f64::from(v))
    } else {
        f64::from(v)
    }
}

/// PARAM_VALUE for parameter `index`, in the parameter's own type: INT32 with the integer's
/// four bytes in the float field (PX4's PARAM_ENCODE_BYTEWISE), or REAL32.
pub fn param_value(store: &ParamStore, index: usize) -> Option<Message> {
    let info = store.info(index)?;
    let v = store.get(index)?;
    let (param_value, param_type) = match info.ty {
        ParamType::Int32 => (
            f32::from_bits(v.round() as i32 as u32),
            MavParamType::MAV_PARAM_TYPE_INT32,
        ),
        ParamType::Float => (v as f32, MavParamType::MAV_PARAM_TYPE_REAL32),
    };
    Some(Message::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value,
        param_count: u16::try_from(store.len()).unwrap_or(u16::MAX),
        param_index: u16::try_from(index).ok()?,
        // 16 bytes, NUL-padded; a 16-character name fills them without a NUL.
        param_id: info.name.into(),
        param_type,
    }))
}

/// A param_id as a name: up to the first NUL or all 16 bytes; `None` if not UTF-8.
fn param_name(id: &[u8; 16]) -> Option<&str> {
    let len = id.iter().position(|&b| b == 0).unwrap_or(id.len());
    std::str::from_utf8(&id[..len]).ok()
}

/// A param_id fit to show a pilot, whatever bytes arrived.
fn printable(id: &[u8; 16]) -> String {
    id.iter()
        .take_while(|&&b| b != 0)
        .map(|&b| {
            if b.is_ascii_graphic() {
                char::from(b)
            } else {
                '?'
            }
        })
        .collect()
}

fn refusal(text: &str) -> Message {
    statustext(MavSeverity::MAV_SEVERITY_ERROR, text)
}

#[cfg(test)]
mod tests;
