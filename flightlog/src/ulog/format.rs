//! ULog message formats: the `name:type field;...` strings of 'F' messages.
//!
//! The writer builds them from typed fields; the reader parses them back, including nested
//! types, which only PX4 itself writes.

/// A ULog scalar type, named as in the format strings (`uint8_t` … `char`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Type {
    /// `uint8_t`
    U8,
    /// `int8_t`
    I8,
    /// `uint16_t`
    U16,
    /// `int16_t`
    I16,
    /// `uint32_t`
    U32,
    /// `int32_t`
    I32,
    /// `uint64_t`
    U64,
    /// `int64_t`
    I64,
    /// `float`
    F32,
    /// `double`
    F64,
    /// `bool`, one byte
    Bool,
    /// `char`, one byte
    Char,
}

impl Type {
    /// Size on the wire in bytes.
    pub const fn size_bytes(self) -> usize {
        match self {
            Type::U8 | Type::I8 | Type::Bool | Type::Char => 1,
            Type::U16 | Type::I16 => 2,
            Type::U32 | Type::I32 | Type::F32 => 4,
            Type::U64 | Type::I64 | Type::F64 => 8,
        }
    }

    /// The C name used in format strings.
    pub const fn c_name(self) -> &'static str {
        match self {
            Type::U8 => "uint8_t",
            Type::I8 => "int8_t",
            Type::U16 => "uint16_t",
            Type::I16 => "int16_t",
            Type::U32 => "uint32_t",
            Type::I32 => "int32_t",
            Type::U64 => "uint64_t",
            Type::I64 => "int64_t",
            Type::F32 => "float",
            Type::F64 => "double",
            Type::Bool => "bool",
            Type::Char => "char",
        }
    }

    /// The type a C name stands for, `None` for nested (message) type names.
    pub fn from_c_name(name: &str) -> Option<Type> {
        const ALL: [Type; 12] = [
            Type::U8,
            Type::I8,
            Type::U16,
            Type::I16,
            Type::U32,
            Type::I32,
            Type::U64,
            Type::I64,
            Type::F32,
            Type::F64,
            Type::Bool,
            Type::Char,
        ];
        ALL.into_iter().find(|t| t.c_name() == name)
    }

    /// Decodes one little-endian value from exactly `size_bytes()` bytes, as f64 like pyulog.
    pub(crate) fn decode_f64(self, b: &[u8]) -> f64 {
        let a = |n: usize| -> [u8; 8] {
            let mut out = [0; 8];
            out[..n].copy_from_slice(&b[..n]);
            out
        };
        match self {
            Type::U8 | Type::Bool => f64::from(b[0]),
            Type::I8 | Type::Char => f64::from(b[0] as i8),
            Type::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            Type::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            Type::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Type::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Type::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Type::U64 => u64::from_le_bytes(a(8)) as f64,
            Type::I64 => i64::from_le_bytes(a(8)) as f64,
            Type::F64 => f64::from_le_bytes(a(8)),
        }
    }
}

/// What a written field's elements are: a scalar, or another format nested in this one
/// (PX4's `esc_report[8] esc` in `esc_status`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FieldType {
    /// A scalar type.
    Scalar(Type),
    /// Another format's rows.
    Nested {
        /// The nested format's name.
        format: String,
        /// Bytes of one element.
        size_bytes: usize,
    },
}

impl FieldType {
    fn size_bytes(&self) -> usize {
        match self {
            FieldType::Scalar(t) => t.size_bytes(),
            FieldType::Nested { size_bytes, .. } => *size_bytes,
        }
    }

    fn name(&self) -> &str {
        match self {
            FieldType::Scalar(t) => t.c_name(),
            FieldType::Nested { format, .. } => format,
        }
    }
}

/// One field of a format: a scalar or a fixed-length array of one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// Element type.
    pub ty: FieldType,
    /// Array length, `None` for a scalar.
    pub array_len: Option<usize>,
    /// Field name.
    pub name: String,
}

impl Field {
    /// Size on the wire in bytes.
    pub fn size_bytes(&self) -> usize {
        self.ty.size_bytes() * self.array_len.unwrap_or(1)
    }
}

/// A topic's layout, written as an 'F' message; rows of it are 'D' messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Format {
    name: String,
    fields: Vec<Field>,
}

impl Format {
    /// A format whose first field is PX4's `uint64_t timestamp` (µs), as every topic's is.
    pub fn new(name: &str) -> Format {
        Format {
            name: name.to_owned(),
            fields: Vec::new(),
        }
        .field(Type::U64, "timestamp")
    }

    /// Appends a scalar field.
    pub fn field(mut self, ty: Type, name: &str) -> Format {
        self.fields.push(Field {
            ty: FieldType::Scalar(ty),
            array_len: None,
            name: name.to_owned(),
        });
        self
    }

    /// Appends an array field, e.g. `float[4] q`.
    pub fn array(mut self, ty: Type, len: usize, name: &str) -> Format {
        self.fields.push(Field {
            ty: FieldType::Scalar(ty),
            array_len: Some(len),
            name: name.to_owned(),
        });
        self
    }

    /// Appends `len` elements of the format `inner` (whose own format must be written too),
    /// e.g. `esc_report[8] esc`; readers flatten them as `esc[0].esc_rpm`.
    pub fn nested(mut self, inner: &Format, len: usize, name: &str) -> Format {
        self.fields.push(Field {
            ty: FieldType::Nested {
                format: inner.name.clone(),
                size_bytes: inner.size_bytes(),
            },
            array_len: Some(len),
            name: name.to_owned(),
        });
        self
    }

    /// Topic name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Fields in wire order, the timestamp first.
    pub fn fields(&self) -> &[Field] {
        &self.fields
    }

    /// Size of one row in bytes; fields are packed with no padding.
    pub fn size_bytes(&self) -> usize {
        self.fields.iter().map(Field::size_bytes).sum()
    }

    /// The 'F' message body: `name:type field;type[n] field;`.
    pub fn to_ulog_string(&self) -> String {
        let mut s = format!("{}:", self.name);
        for f in &self.fields {
            s.push_str(f.ty.name());
            if let Some(n) = f.array_len {
                s.push_str(&format!("[{n}]"));
            }
            s.push(' ');
            s.push_str(&f.name);
            s.push(';');
        }
        s
    }
}

/// A field as a read format string names it; its type may be another format (nested).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FormatField {
    /// C type name (`float`) or the name of a nested format.
    pub type_name: String,
    /// Array length, `None` for a scalar.
    pub array_len: Option<usize>,
    /// Field name.
    pub name: String,
}

/// Parses an 'F' body into the topic name and its fields; `None` if it is malformed.
pub(crate) fn parse_format(body: &str) -> Option<(String, Vec<FormatField>)> {
    let (name, rest) = body.split_once(':')?;
    if name.is_empty() {
        return None;
    }
    let mut fields = Vec::new();
    for item in rest.split(';').filter(|s| !s.trim().is_empty()) {
        let (ty, field_name) = item.trim().split_once(' ')?;
        let (type_name, array_len) = match ty.split_once('[') {
            Some((t, n)) => (t, Some(n.strip_suffix(']')?.parse::<usize>().ok()?)),
            None => (ty, None),
        };
        fields.push(FormatField {
            type_name: type_name.to_owned(),
            array_len,
            name: field_name.trim().to_owned(),
        });
    }
    Some((name.to_owned(), fields))
}

/// Parses an 'I'/'P' key such as `char[9] sys_name` into its type, array length and name.
pub(crate) fn parse_key(key: &str) -> Option<(Type, Option<usize>, &str)> {
    let (ty, name) = key.split_once(' ')?;
    let (type_name, len) = match ty.split_once('[') {
        Some((t, n)) => (t, Some(n.strip_suffix(']')?.parse::<usize>().ok()?)),
        None => (ty, None),
    };
    Some((Type::from_c_name(type_name)?, len, name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_string_matches_px4_spelling() {
        let f = Format::new("vehicle_attitude")
            .array(Type::F32, 4, "q")
            .field(Type::U8, "quat_reset_counter");
        assert_eq!(
            f.to_ulog_string(),
            "vehicle_attitude:uint64_t timestamp;float[4] q;uint8_t quat_reset_counter;"
        );
        assert_eq!(f.size_bytes(), 8 + 16 + 1);
        let (name, fields) = parse_format(&f.to_ulog_string()).unwrap();
        assert_eq!(name, "vehicle_attitude");
        assert_eq!(fields[1].array_len, Some(4));
        assert_eq!(fields[2].type_name, "uint8_t");
    }

    #[test]
    fn malformed_formats_are_rejected() {
        for bad in [
            "",
            "x",
            ":float a;",
            "t:float[ a;",
            "t:float[x] a;",
            "t:floata;",
        ] {
            assert!(parse_format(bad).is_none(), "{bad:?}");
        }
    }
}
