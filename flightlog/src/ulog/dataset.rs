//! One subscription's rows, decoded into f64 columns named like pyulog's (`q[0]`,
//! `esc[1].rpm`), with padding fields left out.

use std::collections::BTreeMap;

use super::Type;
use super::format::FormatField;

/// A field flattened to one scalar at a byte offset in the row.
#[derive(Debug, Clone)]
struct Column {
    ty: Type,
    offset: usize,
}

/// The flattened layout of a topic, computed once at its subscription.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    names: Vec<String>,
    columns: Vec<Column>,
    timestamp_offset: Option<usize>,
    /// Row bytes without trailing padding, which PX4 does not write.
    min_bytes: usize,
    /// Row bytes with it.
    full_bytes: usize,
}

/// Deeper nesting than this is taken for a cycle in the formats.
const MAX_NESTING: usize = 8;
/// A 'D' body is at most 65535 bytes, so no valid row is longer.
const MAX_ROW_BYTES: usize = u16::MAX as usize;

impl Layout {
    /// Flattens `topic` through `formats`; the error says what is wrong with them.
    pub(crate) fn new(
        formats: &BTreeMap<String, Vec<FormatField>>,
        topic: &str,
    ) -> Result<Layout, &'static str> {
        let mut layout = Layout {
            names: Vec::new(),
            columns: Vec::new(),
            timestamp_offset: None,
            min_bytes: 0,
            full_bytes: 0,
        };
        layout.flatten(formats, topic, "", 0)?;
        Ok(layout)
    }

    fn flatten(
        &mut self,
        formats: &BTreeMap<String, Vec<FormatField>>,
        topic: &str,
        prefix: &str,
        depth: usize,
    ) -> Result<(), &'static str> {
        if depth > MAX_NESTING {
            return Err("formats nest too deep (a cycle?)");
        }
        let fields = formats
            .get(topic)
            .ok_or("subscription to a topic with no format")?;
        for f in fields {
            let count = f.array_len.unwrap_or(1);
            let padding = f.name.starts_with("_padding");
            match Type::from_c_name(&f.type_name) {
                Some(ty) => {
                    let bytes = ty.size_bytes().saturating_mul(count);
                    if self.full_bytes.saturating_add(bytes) > MAX_ROW_BYTES {
                        return Err("format longer than a ULog message");
                    }
                    if !padding {
                        for i in 0..count {
                            self.names.push(match f.array_len {
                                Some(_) => format!("{prefix}{}[{i}]", f.name),
                                None => format!("{prefix}{}", f.name),
                            });
                            self.columns.push(Column {
                                ty,
                                offset: self.full_bytes + i * ty.size_bytes(),
                            });
                        }
                        if depth == 0 && f.name == "timestamp" && ty == Type::U64 {
                            self.timestamp_offset = Some(self.full_bytes);
                        }
                    }
                    self.full_bytes += bytes;
                    if !padding {
                        self.min_bytes = self.full_bytes;
                    }
                }
                None => {
                    if count > MAX_ROW_BYTES {
                        return Err("format longer than a ULog message");
                    }
                    for i in 0..count {
                        let inner = match f.array_len {
                            Some(_) => format!("{prefix}{}[{i}].", f.name),
                            None => format!("{prefix}{}.", f.name),
                        };
                        self.flatten(formats, &f.type_name, &inner, depth + 1)?;
                    }
                    // Padding inside a nested type is written, so only trailing top-level
                    // padding may be missing.
                    self.min_bytes = self.full_bytes;
                }
            }
        }
        Ok(())
    }
}

/// The rows of one (topic, instance) subscription.
#[derive(Debug, Clone)]
pub struct Dataset {
    name: String,
    multi_id: u8,
    layout: Layout,
    columns: Vec<Vec<f64>>,
    timestamps_us: Vec<u64>,
}

impl Dataset {
    pub(crate) fn new(name: String, multi_id: u8, layout: Layout) -> Dataset {
        Dataset {
            name,
            multi_id,
            columns: vec![Vec::new(); layout.columns.len()],
            layout,
            timestamps_us: Vec::new(),
        }
    }

    /// Appends a 'D' payload (after the msg id); false if its size fits no row of the layout.
    pub(crate) fn push(&mut self, payload: &[u8]) -> bool {
        if payload.len() < self.layout.min_bytes || payload.len() > self.layout.full_bytes {
            return false;
        }
        for (column, values) in self.layout.columns.iter().zip(&mut self.columns) {
            let b = &payload[column.offset..column.offset + column.ty.size_bytes()];
            values.push(column.ty.decode_f64(b));
        }
        let t = self.layout.timestamp_offset.map_or(0, |o| {
            let mut b = [0; 8];
            b.copy_from_slice(&payload[o..o + 8]);
            u64::from_le_bytes(b)
        });
        self.timestamps_us.push(t);
        true
    }

    /// Topic name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Instance of the topic.
    pub fn multi_id(&self) -> u8 {
        self.multi_id
    }

    /// Column names in row order, arrays as `name[i]`, nested as `name.inner`.
    pub fn field_names(&self) -> &[String] {
        &self.layout.names
    }

    /// A column's values, one per row.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = self.layout.names.iter().position(|n| n == name)?;
        Some(&self.columns[i])
    }

    /// Each row's `timestamp` field in µs, exact (the f64 column rounds above 2^53).
    pub fn timestamps_us(&self) -> &[u64] {
        &self.timestamps_us
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.timestamps_us.len()
    }

    /// Whether no rows were logged.
    pub fn is_empty(&self) -> bool {
        self.timestamps_us.is_empty()
    }
}
