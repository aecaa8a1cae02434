//! ULog writer: header and flag bits on creation, then definitions, then the data section.

use std::io::Write;

use super::{
    Error, Format, HEADER_BYTES, Level, MAGIC, MSG_HEADER_BYTES, MsgId, ParamValue, Row, VERSION,
    msg,
};

/// Writes one ULog file to `W` (wrap files in a `BufWriter`: each message is one `write_all`).
pub struct Writer<W: Write> {
    out: W,
    /// Formats written, by topic name.
    formats: Vec<Format>,
    /// Per message id: index into `formats`.
    subscriptions: Vec<usize>,
    /// Set by the first subscription: formats and info are refused from then on.
    in_data: bool,
    /// Reused message buffer, so steady-state writing allocates nothing.
    scratch: Vec<u8>,
}

impl<W: Write> Writer<W> {
    /// Writes the header (version 1, `start_us` the log's start in µs) and all-zero flag bits.
    pub fn new(mut out: W, start_us: u64) -> Result<Writer<W>, Error> {
        let mut header = [0u8; HEADER_BYTES];
        header[..7].copy_from_slice(&MAGIC);
        header[7] = VERSION;
        header[8..].copy_from_slice(&start_us.to_le_bytes());
        out.write_all(&header)?;
        let mut w = Writer {
            out,
            formats: Vec::new(),
            subscriptions: Vec::new(),
            in_data: false,
            scratch: Vec::with_capacity(1024),
        };
        // Flag bits must directly follow the header: 8 compat, 8 incompat, 3 u64 offsets.
        w.message(msg::FLAG_BITS, [&[0u8; 40][..]])?;
        Ok(w)
    }

    fn message<const N: usize>(&mut self, ty: u8, parts: [&[u8]; N]) -> Result<(), Error> {
        self.scratch.clear();
        encode_message(&mut self.scratch, ty, parts)?;
        self.out.write_all(&self.scratch)?;
        Ok(())
    }

    /// Writes messages already encoded (the logger's batches, in the data section).
    pub(crate) fn raw(&mut self, bytes: &[u8]) -> Result<(), Error> {
        self.in_data = true;
        self.out.write_all(bytes)?;
        Ok(())
    }

    /// A key-value message ('I' or 'P'): `u8 key_len`, `type name` key, value bytes.
    fn key_value(&mut self, ty: u8, key: &str, value: &[u8]) -> Result<(), Error> {
        let key_len = u8::try_from(key.len()).map_err(|_| Error::TooLong(key.len()))?;
        self.message(ty, [&[key_len], key.as_bytes(), value])
    }

    fn definition(&self, what: &'static str, name: &str) -> Result<(), Error> {
        if self.in_data {
            return Err(Error::LateDefinition(what, name.to_owned()));
        }
        Ok(())
    }

    /// Writes a topic's format; all formats come before the first subscription.
    pub fn format(&mut self, format: &Format) -> Result<(), Error> {
        self.definition("format", format.name())?;
        self.message(msg::FORMAT, [format.to_ulog_string().as_bytes()])?;
        self.formats.retain(|f| f.name() != format.name());
        self.formats.push(format.clone());
        Ok(())
    }

    /// Writes a string info, e.g. `sys_name`, as `char[len] key`.
    pub fn info_str(&mut self, key: &str, value: &str) -> Result<(), Error> {
        self.definition("info", key)?;
        self.key_value(
            msg::INFO,
            &format!("char[{}] {key}", value.len()),
            value.as_bytes(),
        )
    }

    /// Writes a `uint32_t` info, e.g. `ver_sw_release`.
    pub fn info_u32(&mut self, key: &str, value: u32) -> Result<(), Error> {
        self.definition("info", key)?;
        self.key_value(msg::INFO, &format!("uint32_t {key}"), &value.to_le_bytes())
    }

    /// Writes an `int32_t` info, e.g. `time_ref_utc`.
    pub fn info_i32(&mut self, key: &str, value: i32) -> Result<(), Error> {
        self.definition("info", key)?;
        self.key_value(msg::INFO, &format!("int32_t {key}"), &value.to_le_bytes())
    }

    /// Writes a parameter: its initial value before data, a change after (PX4 does both).
    pub fn param(&mut self, name: &str, value: ParamValue) -> Result<(), Error> {
        let (key, bytes) = param_key(name, value);
        self.key_value(msg::PARAM, &key, &bytes)
    }

    /// Writes a `float` parameter.
    pub fn param_f32(&mut self, name: &str, value: f32) -> Result<(), Error> {
        self.param(name, ParamValue::F32(value))
    }

    /// Writes an `int32_t` parameter.
    pub fn param_i32(&mut self, name: &str, value: i32) -> Result<(), Error> {
        self.param(name, ParamValue::I32(value))
    }

    /// Subscribes instance `multi_id` of a topic whose format was written; starts the data
    /// section. Ids count up from 0.
    pub fn subscribe(&mut self, topic: &str, multi_id: u8) -> Result<MsgId, Error> {
        let id = self.next_msg_id();
        self.subscribe_as(id, topic, multi_id)?;
        Ok(id)
    }

    /// The id the next subscription gets.
    pub(crate) fn next_msg_id(&self) -> MsgId {
        // Saturates: `subscribe_as` refuses a 65,537th subscription, as u16 ids must.
        MsgId(u16::try_from(self.subscriptions.len()).unwrap_or(u16::MAX))
    }

    pub(crate) fn subscribe_as(
        &mut self,
        id: MsgId,
        topic: &str,
        multi_id: u8,
    ) -> Result<(), Error> {
        let index = self
            .formats
            .iter()
            .position(|f| f.name() == topic)
            .ok_or_else(|| Error::UnknownTopic(topic.to_owned()))?;
        if id.0 == u16::MAX {
            return Err(Error::TooManySubscriptions);
        }
        if usize::from(id.0) != self.subscriptions.len() {
            return Err(Error::UnknownMsgId(id.0));
        }
        self.in_data = true;
        self.message(
            msg::SUBSCRIBE,
            [&[multi_id], &id.0.to_le_bytes(), topic.as_bytes()],
        )?;
        self.subscriptions.push(index);
        Ok(())
    }

    /// Row size a subscription's format needs, `None` for an unknown id.
    pub(crate) fn row_size(&self, id: MsgId) -> Option<usize> {
        let index = *self.subscriptions.get(usize::from(id.0))?;
        Some(self.formats[index].size_bytes())
    }

    /// Formats written so far.
    pub fn formats(&self) -> &[Format] {
        &self.formats
    }

    /// Writes one data row for a subscription; its size must be its format's.
    pub fn data(&mut self, id: MsgId, row: &Row) -> Result<(), Error> {
        let index = *self
            .subscriptions
            .get(usize::from(id.0))
            .ok_or(Error::UnknownMsgId(id.0))?;
        let want = self.formats[index].size_bytes();
        if !row.fits(want) {
            return Err(Error::RowSize {
                topic: self.formats[index].name().to_owned(),
                got: row.len(),
                want,
            });
        }
        self.message(msg::DATA, [&id.0.to_le_bytes(), row.as_bytes()])
    }

    /// Writes a logged string ('L').
    pub fn log(&mut self, level: Level, timestamp_us: u64, text: &str) -> Result<(), Error> {
        self.message(
            msg::LOGGING,
            [
                &[level.to_byte()],
                &timestamp_us.to_le_bytes(),
                text.as_bytes(),
            ],
        )
    }

    /// Writes a dropout ('O'): `duration_ms` of data lost (0 is written as 1, so the gap
    /// shows); gaps over 65.535 s take several messages.
    pub fn dropout(&mut self, duration_ms: u32) -> Result<(), Error> {
        self.scratch.clear();
        dropout_message(&mut self.scratch, duration_ms);
        self.out.write_all(&self.scratch)?;
        Ok(())
    }

    /// Flushes the sink.
    pub fn flush(&mut self) -> Result<(), Error> {
        self.out.flush()?;
        Ok(())
    }

    /// Flushes and returns the sink.
    pub fn into_inner(mut self) -> Result<W, Error> {
        self.flush()?;
        Ok(self.out)
    }
}

/// Appends one message (`u16 size`, `u8 type`, the parts) to `buf`.
///
/// The parts come as an array, so the compiler knows how many there are and how long the
/// fixed ones are: a data row's message id is two stores, not a call to copy two bytes.
#[inline]
pub(crate) fn encode_message<const N: usize>(
    buf: &mut Vec<u8>,
    ty: u8,
    parts: [&[u8]; N],
) -> Result<(), Error> {
    let size: usize = parts.iter().map(|p| p.len()).sum();
    let size16 = u16::try_from(size).map_err(|_| Error::TooLong(size))?;
    buf.reserve(MSG_HEADER_BYTES + size);
    let start = buf.len();
    buf.extend_from_slice(&size16.to_le_bytes());
    buf.push(ty);
    for p in parts {
        buf.extend_from_slice(p);
    }
    debug_assert_eq!(buf.len() - start, MSG_HEADER_BYTES + size);
    Ok(())
}

/// Appends the dropout messages ('O') for `duration_ms` of lost data (0 is written as 1, so
/// the gap shows; gaps over 65.535 s take several); returns how many.
pub(crate) fn dropout_message(buf: &mut Vec<u8>, duration_ms: u32) -> u64 {
    let (mut left, mut n) = (duration_ms.max(1), 0);
    while left > 0 {
        let part = left.min(u32::from(u16::MAX));
        // Two bytes of body always fit a message.
        let _ = encode_message(buf, msg::DROPOUT, [&(part as u16).to_le_bytes()]);
        left -= part;
        n += 1;
    }
    n
}

/// A parameter's key (`int32_t NAME` or `float NAME`) and value bytes.
pub(crate) fn param_key(name: &str, value: ParamValue) -> (String, [u8; 4]) {
    match value {
        ParamValue::I32(v) => (format!("int32_t {name}"), v.to_le_bytes()),
        ParamValue::F32(v) => (format!("float {name}"), v.to_le_bytes()),
    }
}
