//! ULog, PX4's log format (<https://docs.px4.io/main/en/dev_log/ulog_file_format.html>).
//!
//! A file is a 16-byte header, then messages of `u16 size` (body bytes, excluding this
//! 3-byte header), `u8 type`, body; little-endian throughout. The definitions section
//! (flag bits, formats, info, parameters) comes first; the data section starts with the
//! first subscription and holds data rows, logged strings, dropouts and changed parameters.

mod dataset;
mod format;
mod logger;
mod reader;
mod row;
mod writer;

pub use dataset::Dataset;
pub use format::{Field, FieldType, Format, FormatField, Type};
pub use logger::{BATCH_BYTES, Logger, Stats, WRITER_SLEEP};
pub use reader::{ChangedParam, Damage, Dropout, Log, Logged, Value};
pub use row::{ROW_BYTES, Row};
pub use writer::Writer;

/// File magic: `ULog` then 0x01 0x12 0x35.
pub(crate) const MAGIC: [u8; 7] = *b"ULog\x01\x12\x35";
/// The file version this crate writes.
pub(crate) const VERSION: u8 = 1;
/// Header bytes: magic, version, u64 start timestamp.
pub(crate) const HEADER_BYTES: usize = 16;
/// Bytes before a message body: u16 size, u8 type.
pub(crate) const MSG_HEADER_BYTES: usize = 3;

/// Message type bytes, as the spec names them.
pub(crate) mod msg {
    pub const FLAG_BITS: u8 = b'B';
    pub const FORMAT: u8 = b'F';
    pub const INFO: u8 = b'I';
    pub const INFO_MULTI: u8 = b'M';
    pub const PARAM: u8 = b'P';
    pub const PARAM_DEFAULT: u8 = b'Q';
    pub const SUBSCRIBE: u8 = b'A';
    pub const UNSUBSCRIBE: u8 = b'R';
    pub const DATA: u8 = b'D';
    pub const LOGGING: u8 = b'L';
    pub const LOGGING_TAGGED: u8 = b'C';
    pub const SYNC: u8 = b'S';
    pub const DROPOUT: u8 = b'O';
}

/// A subscription's message id, the key of its 'D' rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MsgId(pub u16);

/// Severity of a logged string, PX4's (syslog's) order, written as ASCII '0'..'7'.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// '0'
    Emergency,
    /// '1'
    Alert,
    /// '2'
    Critical,
    /// '3'
    Error,
    /// '4'
    Warning,
    /// '5'
    Notice,
    /// '6'
    Info,
    /// '7'
    Debug,
}

impl Level {
    const ALL: [Level; 8] = [
        Level::Emergency,
        Level::Alert,
        Level::Critical,
        Level::Error,
        Level::Warning,
        Level::Notice,
        Level::Info,
        Level::Debug,
    ];

    /// The byte PX4 writes: ASCII '0' (emergency) to '7' (debug).
    pub fn to_byte(self) -> u8 {
        b'0' + self as u8
    }

    /// The level a byte stands for; older logs wrote raw 0..7, which are accepted too.
    pub fn from_byte(b: u8) -> Option<Level> {
        let i = if b >= b'0' { b - b'0' } else { b };
        Level::ALL.get(usize::from(i)).copied()
    }
}

/// A parameter value; ULog parameters are `int32_t` or `float`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    /// `int32_t`
    I32(i32),
    /// `float`
    F32(f32),
}

/// What can go wrong writing or reading a ULog file.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The sink failed.
    #[error("ulog I/O: {0}")]
    Io(#[from] std::io::Error),
    /// A subscription names a topic with no format written.
    #[error("ulog: no format for topic {0:?}")]
    UnknownTopic(String),
    /// Data for a message id that was never subscribed.
    #[error("ulog: message id {0} is not subscribed")]
    UnknownMsgId(u16),
    /// More subscriptions than u16 message ids.
    #[error("ulog: more than 65535 subscriptions")]
    TooManySubscriptions,
    /// A format or info after the data section began, where readers no longer look.
    #[error("ulog: {0} {1:?} must come before the first subscription")]
    LateDefinition(&'static str, String),
    /// A row whose size is not its format's.
    #[error("ulog: row for {topic:?} is {got} bytes, its format needs {want}")]
    RowSize {
        /// Topic name.
        topic: String,
        /// Row bytes.
        got: usize,
        /// Format bytes.
        want: usize,
    },
    /// A message body longer than ULog's u16 size field.
    #[error("ulog: message body of {0} bytes exceeds 65535")]
    TooLong(usize),
    /// The logger thread is gone (it hit an I/O error, reported by `close`).
    #[error("ulog: logger thread stopped")]
    LoggerStopped,
    /// Not a ULog file.
    #[error("ulog: bad magic or truncated header")]
    NotUlog,
    /// Flag bits the spec says a reader must refuse.
    #[error("ulog: unknown incompatible flag bits {0:#04x}")]
    Incompatible(u8),
    /// Damage found at a byte offset (see [`Log::parse_lossy`] for what was read before it).
    #[error("ulog: at byte {}: {}", .0.offset, .0.what)]
    Corrupt(Damage),
}
