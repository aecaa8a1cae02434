//! One 'D' payload built in place: a fixed inline buffer, so a row costs no heap allocation.

/// Largest row a [`Row`] holds; PX4's biggest common topics are about 200 bytes, the
/// largest here (`esc_status`, eight nested reports) 170.
pub const ROW_BYTES: usize = 256;

/// A data row packed in its format's field order, timestamp first.
///
/// Pushing past [`ROW_BYTES`] marks the row overflowed instead of panicking; the writer then
/// refuses it, as it refuses a row whose size differs from its format's.
#[derive(Clone, Copy)]
pub struct Row {
    len: usize,
    overflowed: bool,
    buf: [u8; ROW_BYTES],
}

// Every method is `#[inline]`: the rows are filled in other crates, field by field, where a
// call per field (and a copy of a length it cannot see) cost more than the field itself.
impl Row {
    /// A row starting with its `uint64_t timestamp` field.
    #[inline]
    pub fn new(timestamp_us: u64) -> Row {
        let mut row = Row {
            len: 0,
            overflowed: false,
            buf: [0; ROW_BYTES],
        };
        row.push_u64(timestamp_us);
        row
    }

    #[inline]
    fn push_bytes(&mut self, bytes: &[u8]) -> &mut Row {
        match self.buf.get_mut(self.len..self.len + bytes.len()) {
            Some(dst) => {
                dst.copy_from_slice(bytes);
                self.len += bytes.len();
            }
            None => self.overflowed = true,
        }
        self
    }

    /// Appends a `uint8_t`.
    #[inline]
    pub fn push_u8(&mut self, v: u8) -> &mut Row {
        self.push_bytes(&[v])
    }
    /// Appends an `int8_t`.
    #[inline]
    pub fn push_i8(&mut self, v: i8) -> &mut Row {
        self.push_bytes(&v.to_le_bytes())
    }
    /// Appends a `uint16_t`.
    #[inline]
    pub fn push_u16(&mut self, v: u16) -> &mut Row {
        self.push_bytes(&v.to_le_bytes())
    }
    /// Appends an `int16_t`.
    #[inline]
    pub fn push_i16(&mut self, v: i16) -> &mut Row {
        self.push_bytes(&v.to_le_bytes())
    }
    /// Appends a `uint32_t`.
    #[inline]
    pub fn push_u32(&mut self, v: u32) -> &mut Row {
        self.push_bytes(&v.to_le_bytes())
    }
    /// Appends an `int32_t`.
    #[inline]
    pub fn push_i32(&mut self, v: i32) -> &mut Row {
        self.push_bytes(&v.to_le_bytes())
    }
    /// Appends a `uint64_t`.
    #[inline]
    pub fn push_u64(&mut self, v: u64) -> &mut Row {
        self.push_bytes(&v.to_le_bytes())
    }
    /// Appends an `int64_t`.
    #[inline]
    pub fn push_i64(&mut self, v: i64) -> &mut Row {
        self.push_bytes(&v.to_le_bytes())
    }
    /// Appends a `float`.
    #[inline]
    pub fn push_f32(&mut self, v: f32) -> &mut Row {
        self.push_bytes(&v.to_le_bytes())
    }
    /// Appends a `double`.
    #[inline]
    pub fn push_f64(&mut self, v: f64) -> &mut Row {
        self.push_bytes(&v.to_le_bytes())
    }
    /// Appends a `bool` (one byte, 0 or 1).
    #[inline]
    pub fn push_bool(&mut self, v: bool) -> &mut Row {
        self.push_u8(u8::from(v))
    }
    /// Appends a `float[n]` array.
    #[inline]
    pub fn push_f32s(&mut self, vs: &[f32]) -> &mut Row {
        for &v in vs {
            self.push_f32(v);
        }
        self
    }
    /// Appends a `char[n]` field: `text` cut or zero-padded to `n` bytes.
    #[inline]
    pub fn push_chars(&mut self, text: &str, n: usize) -> &mut Row {
        for i in 0..n {
            self.push_u8(text.as_bytes().get(i).copied().unwrap_or(0));
        }
        self
    }

    /// The packed bytes so far.
    #[inline]
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf[..self.len]
    }

    /// Bytes pushed so far.
    #[inline]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing was pushed (never true: a row starts with its timestamp).
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether a push did not fit.
    #[inline]
    pub fn overflowed(&self) -> bool {
        self.overflowed
    }

    /// Whether the row is exactly a `row_bytes` format's row (and nothing overflowed).
    #[inline]
    pub fn fits(&self, row_bytes: usize) -> bool {
        !self.overflowed && self.len == row_bytes
    }

    /// The timestamp the row was made with.
    #[inline]
    pub fn timestamp_us(&self) -> u64 {
        let mut b = [0; 8];
        b.copy_from_slice(&self.buf[..8]);
        u64::from_le_bytes(b)
    }
}

impl std::fmt::Debug for Row {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Row")
            .field("bytes", &self.as_bytes())
            .field("overflowed", &self.overflowed)
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packs_little_endian_in_push_order() {
        let mut row = Row::new(0x0102);
        row.push_f32(1.0).push_bool(true).push_i16(-2);
        assert_eq!(
            row.as_bytes(),
            [2, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0x80, 0x3f, 1, 0xfe, 0xff]
        );
        assert_eq!(row.timestamp_us(), 0x0102);
    }

    #[test]
    fn overflow_is_flagged_not_a_panic() {
        let mut row = Row::new(0);
        row.push_f32s(&[0.0; ROW_BYTES / 4]);
        assert!(row.overflowed());
        assert!(row.len() <= ROW_BYTES);
    }
}
