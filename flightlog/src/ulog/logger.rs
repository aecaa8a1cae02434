//! A ULog writer on its own thread behind a bounded queue, for the flight loop.
//!
//! The producer never blocks and never allocates per record: records are fixed-size and
//! gather in a batch, which goes through `try_send` on a `sync_channel` when full; the
//! thread hands each emptied batch back for reuse, so after the first few no batch is
//! allocated either. One hand-over per [`BATCH_RECORDS`] records keeps the thread's wake-ups
//! (a futex each) off the flight loop's cost. A batch that finds the queue full is dropped
//! and counted; the next record that gets through carries the gap, and the thread writes a
//! dropout ('O') for it before that record, so every drop shows in the file.

use std::io::Write;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender, SyncSender, TrySendError, channel, sync_channel};
use std::thread::JoinHandle;

use super::{Error, Level, MsgId, ParamValue, Row, Writer};

/// Longest logged string or parameter name a record carries; longer text is cut.
/// PX4 caps its logged strings at 128 bytes too.
pub const TEXT_BYTES: usize = 128;

/// Records per hand-over to the thread.
pub const BATCH_RECORDS: usize = 64;

/// Records written and dropped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Records (data rows, logged strings, parameters) the thread wrote.
    pub written: u64,
    /// Records dropped because the queue was full (or the thread had stopped).
    pub dropped: u64,
    /// Dropout messages written for them.
    pub dropouts: u64,
}

#[derive(Clone, Copy)]
struct Text {
    len: u8,
    buf: [u8; TEXT_BYTES],
}

impl Text {
    fn new(s: &str) -> Text {
        let mut n = s.len().min(TEXT_BYTES);
        while !s.is_char_boundary(n) {
            n -= 1;
        }
        let mut buf = [0; TEXT_BYTES];
        buf[..n].copy_from_slice(&s.as_bytes()[..n]);
        Text { len: n as u8, buf }
    }

    fn as_str(&self) -> &str {
        // Cut at a char boundary in `new`, so always valid.
        std::str::from_utf8(&self.buf[..usize::from(self.len)]).unwrap_or("")
    }
}

// Every record is as big as a row on purpose: fixed-size slots are what keeps the
// producer free of allocation, and boxing the row would allocate per record.
#[allow(clippy::large_enum_variant)]
enum Record {
    Data(MsgId, Row),
    Log(Level, u64, Text),
    Param(Text, ParamValue),
    Subscribe(MsgId, u8, Text),
    /// Last record: the gap still pending when the logger closed.
    Close,
}

/// Records dropped in a row: how many and the span of their timestamps.
#[derive(Clone, Copy)]
struct Gap {
    count: u64,
    first_us: u64,
    last_us: u64,
}

impl Gap {
    /// Two gaps as one (a dropped record may carry the gap before it).
    fn merge(a: Option<Gap>, b: Option<Gap>) -> Option<Gap> {
        match (a, b) {
            (Some(a), Some(b)) => Some(Gap {
                count: a.count + b.count,
                first_us: a.first_us.min(b.first_us),
                last_us: a.last_us.max(b.last_us),
            }),
            (a, b) => a.or(b),
        }
    }

    fn add(gap: Option<Gap>, time_us: u64) -> Gap {
        match gap {
            None => Gap {
                count: 1,
                first_us: time_us,
                last_us: time_us,
            },
            Some(g) => Gap {
                count: g.count + 1,
                first_us: g.first_us.min(time_us),
                last_us: g.last_us.max(time_us),
            },
        }
    }

    /// Rounded up, at least 1 ms, so even one dropped record is a visible gap.
    fn duration_ms(&self) -> u32 {
        let ms = (self.last_us - self.first_us).div_ceil(1000).max(1);
        u32::try_from(ms).unwrap_or(u32::MAX)
    }
}

struct Envelope {
    gap: Option<Gap>,
    record: Record,
    /// The record's time (a row's timestamp), to date it should it be dropped.
    time_us: u64,
}

/// Records handed over together.
type Batch = Vec<Envelope>;

/// The producer's handle on a logger thread.
pub struct Logger {
    tx: Option<SyncSender<Batch>>,
    /// Emptied batches the thread hands back.
    spare: Receiver<Batch>,
    batch: Batch,
    thread: Option<JoinHandle<Result<(), Error>>>,
    written: Arc<AtomicU64>,
    dropouts: Arc<AtomicU64>,
    /// Row size per message id, checked here so a bad row fails at its caller.
    row_sizes: Vec<usize>,
    /// Topic names and row sizes of the formats written, for later subscriptions.
    formats: Vec<(String, usize)>,
    gap: Option<Gap>,
    dropped: u64,
}

impl Logger {
    /// Moves `writer` (definitions and any subscriptions written) to a thread behind a queue
    /// of about `queue_len` records (at least one batch).
    pub fn spawn<W: Write + Send + 'static>(
        writer: Writer<W>,
        queue_len: usize,
    ) -> Result<Logger, Error> {
        let (tx, rx) = sync_channel(queue_len.div_ceil(BATCH_RECORDS).max(1));
        let (give_back, spare) = channel();
        let written = Arc::new(AtomicU64::new(0));
        let dropouts = Arc::new(AtomicU64::new(0));
        let row_sizes = (0..writer.next_msg_id().0)
            .filter_map(|id| writer.row_size(MsgId(id)))
            .collect();
        let formats = writer
            .formats()
            .iter()
            .map(|f| (f.name().to_owned(), f.size_bytes()))
            .collect();
        let (w, d) = (written.clone(), dropouts.clone());
        let thread = std::thread::Builder::new()
            .name("ulog".into())
            .spawn(move || run(writer, rx, &give_back, &w, &d))?;
        Ok(Logger {
            tx: Some(tx),
            spare,
            batch: Vec::with_capacity(BATCH_RECORDS),
            thread: Some(thread),
            written,
            dropouts,
            row_sizes,
            formats,
            gap: None,
            dropped: 0,
        })
    }

    fn send(&mut self, time_us: u64, record: Record) {
        if self.tx.is_none() {
            return;
        }
        self.batch.push(Envelope {
            gap: self.gap.take(),
            record,
            time_us,
        });
        if self.batch.len() >= BATCH_RECORDS {
            self.hand_over();
        }
    }

    /// Sends the batch without waiting; a full queue drops it, its records counted into the
    /// gap the next record carries.
    fn hand_over(&mut self) {
        let Some(tx) = &self.tx else { return };
        if self.batch.is_empty() {
            return;
        }
        let next = self
            .spare
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BATCH_RECORDS));
        let batch = std::mem::replace(&mut self.batch, next);
        if let Err(TrySendError::Full(mut lost) | TrySendError::Disconnected(mut lost)) =
            tx.try_send(batch)
        {
            for e in lost.drain(..) {
                let gap = Gap::merge(self.gap.take(), e.gap);
                self.gap = Some(Gap::add(gap, e.time_us));
                self.dropped += 1;
            }
            // Reused rather than dropped: the batch now gathering is the spare it took.
            let _ = std::mem::replace(&mut self.batch, lost);
            self.batch.clear();
        }
    }

    /// Hands the records gathered so far to the thread now (they are otherwise handed over
    /// a batch at a time), waiting for queue space: not for the flight loop's hot path.
    pub fn flush(&mut self) -> Result<(), Error> {
        let Some(tx) = &self.tx else {
            return Err(Error::LoggerStopped);
        };
        if !self.batch.is_empty() {
            let batch = std::mem::take(&mut self.batch);
            tx.send(batch).map_err(|_| Error::LoggerStopped)?;
        }
        Ok(())
    }

    /// Queues a data row; a row whose size is not its format's is refused here.
    pub fn data(&mut self, id: MsgId, row: &Row) -> Result<(), Error> {
        let want = *self
            .row_sizes
            .get(usize::from(id.0))
            .ok_or(Error::UnknownMsgId(id.0))?;
        if !row.fits(want) {
            return Err(Error::RowSize {
                topic: format!("message id {}", id.0),
                got: row.len(),
                want,
            });
        }
        self.send(row.timestamp_us(), Record::Data(id, *row));
        Ok(())
    }

    /// Queues a logged string (cut to [`TEXT_BYTES`]).
    pub fn log(&mut self, level: Level, timestamp_us: u64, text: &str) {
        self.send(
            timestamp_us,
            Record::Log(level, timestamp_us, Text::new(text)),
        );
    }

    /// Queues a changed parameter; `time_us` only dates a drop.
    pub fn param(&mut self, time_us: u64, name: &str, value: ParamValue) {
        self.send(time_us, Record::Param(Text::new(name), value));
    }

    /// Subscribes a topic whose format the writer had; waits for queue space, since rows
    /// for it would be unreadable without it. Not for the flight loop's hot path.
    pub fn subscribe(&mut self, topic: &str, multi_id: u8) -> Result<MsgId, Error> {
        let size = self
            .formats
            .iter()
            .find(|(name, _)| name == topic)
            .map(|&(_, size)| size)
            .ok_or_else(|| Error::UnknownTopic(topic.to_owned()))?;
        let id = u16::try_from(self.row_sizes.len()).map_err(|_| Error::TooManySubscriptions)?;
        let id = MsgId(id);
        self.flush()?;
        let tx = self.tx.as_ref().ok_or(Error::LoggerStopped)?;
        let envelope = Envelope {
            gap: self.gap.take(),
            record: Record::Subscribe(id, multi_id, Text::new(topic)),
            time_us: 0,
        };
        tx.send(vec![envelope]).map_err(|_| Error::LoggerStopped)?;
        self.row_sizes.push(size);
        Ok(id)
    }

    /// Counts so far.
    pub fn stats(&self) -> Stats {
        Stats {
            written: self.written.load(Ordering::Relaxed),
            dropped: self.dropped,
            dropouts: self.dropouts.load(Ordering::Relaxed),
        }
    }

    /// Writes the pending gap, joins the thread, flushes; returns the counts or the first
    /// I/O error the thread met.
    pub fn close(mut self) -> Result<Stats, Error> {
        self.shutdown()
    }

    fn shutdown(&mut self) -> Result<Stats, Error> {
        let _ = self.flush();
        if let Some(tx) = self.tx.take() {
            // Blocking: closing may wait for the queue, the gap must reach the file.
            let _ = tx.send(vec![Envelope {
                gap: self.gap.take(),
                record: Record::Close,
                time_us: 0,
            }]);
        }
        let result = match self.thread.take() {
            Some(t) => t.join().unwrap_or(Err(Error::LoggerStopped)),
            None => Ok(()),
        };
        result.map(|()| self.stats())
    }
}

impl Drop for Logger {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}

fn run<W: Write>(
    mut writer: Writer<W>,
    rx: Receiver<Batch>,
    give_back: &Sender<Batch>,
    written: &AtomicU64,
    dropouts: &AtomicU64,
) -> Result<(), Error> {
    for mut batch in rx {
        for Envelope { gap, record, .. } in batch.drain(..) {
            if let Some(gap) = gap {
                writer.dropout(gap.duration_ms())?;
                dropouts.fetch_add(1, Ordering::Relaxed);
            }
            match record {
                Record::Data(id, row) => writer.data(id, &row)?,
                Record::Log(level, t, text) => writer.log(level, t, text.as_str())?,
                Record::Param(name, value) => writer.param(name.as_str(), value)?,
                Record::Subscribe(id, multi_id, topic) => {
                    writer.subscribe_as(id, topic.as_str(), multi_id)?;
                }
                Record::Close => return writer.flush(),
            }
            if !matches!(record, Record::Subscribe(..)) {
                written.fetch_add(1, Ordering::Relaxed);
            }
        }
        let _ = give_back.send(batch);
    }
    writer.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_last_at_least_a_millisecond_rounded_up() {
        let one = Gap::add(None, 5_000);
        assert_eq!((one.count, one.duration_ms()), (1, 1));
        let three = Gap::add(Some(Gap::add(Some(one), 7_500)), 4_000);
        assert_eq!(
            (three.count, three.first_us, three.last_us),
            (3, 4_000, 7_500)
        );
        assert_eq!(three.duration_ms(), 4);
    }

    #[test]
    fn long_text_is_cut_at_a_char_boundary() {
        let s = "é".repeat(TEXT_BYTES);
        let t = Text::new(&s);
        assert_eq!(t.as_str().len(), TEXT_BYTES);
        let t = Text::new(&format!("x{s}"));
        assert_eq!(t.as_str().len(), TEXT_BYTES - 1);
        assert!(t.as_str().starts_with("xé"));
    }
}
