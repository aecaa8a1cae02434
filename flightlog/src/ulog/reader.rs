//! ULog reader: a whole file in memory to formats, info, parameters, datasets and messages.
//!
//! Never panics on input. Unknown message types are skipped, as the spec asks. A message
//! that cannot be decoded is skipped and remembered as [`Damage`]; a truncated message ends
//! the read there. [`Log::parse`] makes any damage an error, [`Log::parse_lossy`] returns
//! what was read.

use std::collections::{BTreeMap, HashMap};

use super::dataset::{Dataset, Layout};
use super::format::{FormatField, parse_format, parse_key};
use super::{Error, HEADER_BYTES, Level, MAGIC, MSG_HEADER_BYTES, ParamValue, Type, msg};

/// Where and what the first problem in a file was.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Damage {
    /// Byte offset of the offending message's header.
    pub offset: usize,
    /// What was wrong.
    pub what: &'static str,
}

/// An info value, typed as its key declares.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `char[n]`
    Str(String),
    /// Signed integers.
    Int(i64),
    /// Unsigned integers.
    UInt(u64),
    /// `float`, `double`.
    Float(f64),
    /// `bool`
    Bool(bool),
    /// Arrays of other types, undecoded.
    Raw(Vec<u8>),
}

/// A parameter set after logging started.
#[derive(Debug, Clone, PartialEq)]
pub struct ChangedParam {
    /// Timestamp of the last data row before the change (pyulog's convention).
    pub timestamp_us: u64,
    /// Parameter name.
    pub name: String,
    /// New value.
    pub value: ParamValue,
}

/// A logged string ('L', or 'C' with a tag).
#[derive(Debug, Clone, PartialEq)]
pub struct Logged {
    /// Severity; `None` for a byte outside '0'..'7'.
    pub level: Option<Level>,
    /// Tag of a tagged message.
    pub tag: Option<u16>,
    /// When it was logged.
    pub timestamp_us: u64,
    /// The text.
    pub text: String,
}

/// A gap in the data ('O').
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dropout {
    /// Timestamp of the last data row before the gap.
    pub after_us: u64,
    /// Length of the gap.
    pub duration_ms: u16,
}

/// A parsed ULog file.
#[derive(Debug, Clone, Default)]
pub struct Log {
    /// File version from the header.
    pub version: u8,
    /// Start of logging, µs.
    pub start_us: u64,
    /// Formats by topic name.
    pub formats: BTreeMap<String, Vec<FormatField>>,
    /// Info by key name (the type prefix stripped).
    pub info: BTreeMap<String, Value>,
    /// Parameters from the definitions section.
    pub params: BTreeMap<String, ParamValue>,
    /// Parameters set in the data section, in file order.
    pub changed_params: Vec<ChangedParam>,
    /// One per subscription, in subscription order.
    pub datasets: Vec<Dataset>,
    /// Logged strings in file order.
    pub logged: Vec<Logged>,
    /// Dropouts in file order.
    pub dropouts: Vec<Dropout>,
    /// Messages of types this reader does not know, skipped.
    pub unknown_messages: usize,
    /// The first problem found, if any.
    pub damage: Option<Damage>,
}

impl Log {
    /// Parses a whole file; any damage is an error naming its byte offset.
    pub fn parse(bytes: &[u8]) -> Result<Log, Error> {
        let log = Log::parse_lossy(bytes)?;
        match log.damage.clone() {
            Some(d) => Err(Error::Corrupt(d)),
            None => Ok(log),
        }
    }

    /// Parses what can be read: fails only on a bad header or refused flag bits, and
    /// otherwise records the first damage in [`Log::damage`].
    pub fn parse_lossy(bytes: &[u8]) -> Result<Log, Error> {
        if bytes.len() < HEADER_BYTES || bytes[..7] != MAGIC {
            return Err(Error::NotUlog);
        }
        let mut p = Parser {
            log: Log {
                version: bytes[7],
                start_us: le_u64(&bytes[8..16]),
                ..Log::default()
            },
            by_msg_id: HashMap::new(),
            in_data: false,
            last_timestamp_us: 0,
        };
        p.last_timestamp_us = p.log.start_us;
        let mut at = HEADER_BYTES;
        while at < bytes.len() {
            let Some(head) = bytes.get(at..at + MSG_HEADER_BYTES) else {
                p.damage(at, "file ends inside a message header");
                break;
            };
            let size = usize::from(u16::from_le_bytes([head[0], head[1]]));
            let start = at + MSG_HEADER_BYTES;
            let Some(body) = bytes.get(start..start + size) else {
                p.damage(at, "file ends inside a message");
                break;
            };
            if let Err(what) = p.message(head[2], body) {
                if what == INCOMPATIBLE {
                    return Err(Error::Incompatible(body[8] & !1));
                }
                p.damage(at, what);
            }
            at = start + size;
        }
        Ok(p.log)
    }

    /// The dataset of a topic instance.
    pub fn dataset(&self, name: &str, multi_id: u8) -> Option<&Dataset> {
        self.datasets
            .iter()
            .find(|d| d.name() == name && d.multi_id() == multi_id)
    }

    /// Sum of all dropouts.
    pub fn dropout_total_ms(&self) -> u64 {
        self.dropouts.iter().map(|d| u64::from(d.duration_ms)).sum()
    }
}

const INCOMPATIBLE: &str = "incompatible flag bits";

struct Parser {
    log: Log,
    by_msg_id: HashMap<u16, usize>,
    in_data: bool,
    last_timestamp_us: u64,
}

impl Parser {
    fn damage(&mut self, offset: usize, what: &'static str) {
        self.log.damage.get_or_insert(Damage { offset, what });
    }

    fn message(&mut self, ty: u8, body: &[u8]) -> Result<(), &'static str> {
        match ty {
            msg::FLAG_BITS => {
                let incompat = body.get(8).ok_or("flag bits too short")?;
                // Bit 0 (data appended) is readable in sequence; others must be refused.
                if incompat & !1 != 0 || body[9..16.min(body.len())].iter().any(|&b| b != 0) {
                    return Err(INCOMPATIBLE);
                }
            }
            msg::FORMAT => {
                let text = std::str::from_utf8(body).map_err(|_| "format not UTF-8")?;
                let (name, fields) = parse_format(text).ok_or("malformed format")?;
                self.log.formats.insert(name, fields);
            }
            msg::INFO => {
                let (key, value) = key_value(body)?;
                self.log.info.insert(key, value);
            }
            msg::PARAM => {
                let (key, value) = key_value(body)?;
                let value = match value {
                    Value::Int(v) => ParamValue::I32(v as i32),
                    Value::Float(v) => ParamValue::F32(v as f32),
                    _ => return Err("parameter neither int32_t nor float"),
                };
                if self.in_data {
                    self.log.changed_params.push(ChangedParam {
                        timestamp_us: self.last_timestamp_us,
                        name: key,
                        value,
                    });
                } else {
                    self.log.params.insert(key, value);
                }
            }
            msg::SUBSCRIBE => {
                self.in_data = true;
                if body.len() < 4 {
                    return Err("subscription too short");
                }
                let multi_id = body[0];
                let id = u16::from_le_bytes([body[1], body[2]]);
                let name = String::from_utf8_lossy(&body[3..]).into_owned();
                let layout = Layout::new(&self.log.formats, &name)?;
                self.by_msg_id.insert(id, self.log.datasets.len());
                self.log.datasets.push(Dataset::new(name, multi_id, layout));
            }
            msg::DATA => {
                let id = body.get(..2).ok_or("data message too short")?;
                let id = u16::from_le_bytes([id[0], id[1]]);
                let index = *self
                    .by_msg_id
                    .get(&id)
                    .ok_or("data for an unsubscribed id")?;
                let set = &mut self.log.datasets[index];
                if !set.push(&body[2..]) {
                    return Err("data row size differs from its format");
                }
                if let Some(&t) = set.timestamps_us().last() {
                    self.last_timestamp_us = t;
                }
            }
            msg::LOGGING => {
                if body.len() < 9 {
                    return Err("logged string too short");
                }
                self.logged(body[0], None, &body[1..]);
            }
            msg::LOGGING_TAGGED => {
                if body.len() < 11 {
                    return Err("tagged logged string too short");
                }
                let tag = u16::from_le_bytes([body[1], body[2]]);
                self.logged(body[0], Some(tag), &body[3..]);
            }
            msg::DROPOUT => {
                let d = body.get(..2).ok_or("dropout too short")?;
                self.log.dropouts.push(Dropout {
                    after_us: self.last_timestamp_us,
                    duration_ms: u16::from_le_bytes([d[0], d[1]]),
                });
            }
            msg::INFO_MULTI | msg::PARAM_DEFAULT | msg::UNSUBSCRIBE | msg::SYNC => {}
            _ => self.log.unknown_messages += 1,
        }
        Ok(())
    }

    /// `rest` is the u64 timestamp then the text.
    fn logged(&mut self, level: u8, tag: Option<u16>, rest: &[u8]) {
        self.log.logged.push(Logged {
            level: Level::from_byte(level),
            tag,
            timestamp_us: le_u64(&rest[..8]),
            text: String::from_utf8_lossy(&rest[8..]).into_owned(),
        });
    }
}

/// Decodes an 'I'/'P' body: `u8 key_len`, key `type name`, value.
fn key_value(body: &[u8]) -> Result<(String, Value), &'static str> {
    let key_len = usize::from(*body.first().ok_or("empty key-value message")?);
    let key = body
        .get(1..1 + key_len)
        .ok_or("key longer than its message")?;
    let key = std::str::from_utf8(key).map_err(|_| "key not UTF-8")?;
    let value = &body[1 + key_len..];
    let (ty, len, name) = parse_key(key).ok_or("malformed key")?;
    let value = match (ty, len) {
        (Type::Char, Some(_)) => Value::Str(String::from_utf8_lossy(value).into_owned()),
        (_, Some(_)) => Value::Raw(value.to_vec()),
        (ty, None) => {
            let b = value
                .get(..ty.size_bytes())
                .ok_or("value shorter than its type")?;
            match ty {
                Type::U8 | Type::U16 | Type::U32 | Type::U64 => {
                    Value::UInt(ty.decode_f64(b) as u64).exact_u64(b)
                }
                Type::I8 | Type::I16 | Type::I32 | Type::I64 | Type::Char => {
                    Value::Int(ty.decode_f64(b) as i64).exact_i64(b)
                }
                Type::F32 | Type::F64 => Value::Float(ty.decode_f64(b)),
                Type::Bool => Value::Bool(b[0] != 0),
            }
        }
    };
    Ok((name.to_owned(), value))
}

impl Value {
    /// 64-bit integers do not survive the f64 decode; take them from the bytes.
    fn exact_u64(self, b: &[u8]) -> Value {
        if b.len() == 8 {
            Value::UInt(le_u64(b))
        } else {
            self
        }
    }
    fn exact_i64(self, b: &[u8]) -> Value {
        if b.len() == 8 {
            Value::Int(le_u64(b) as i64)
        } else {
            self
        }
    }
}

fn le_u64(b: &[u8]) -> u64 {
    let mut a = [0; 8];
    a.copy_from_slice(&b[..8]);
    u64::from_le_bytes(a)
}
