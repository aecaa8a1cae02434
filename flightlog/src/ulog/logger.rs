//! A ULog writer on its own thread behind a bounded queue, for the flight loop.
//!
//! The producer never blocks and, once warm, never allocates: each record is encoded at once
//! as the ULog message it will be, into a batch of bytes; a full batch goes through
//! `try_send` on a `sync_channel`, and the thread writes it out whole and hands the emptied
//! buffer back for reuse. Rows take only their own bytes (no fixed-size slots, so the flight
//! loop's caches are not flooded). The thread is not woken per batch: it sleeps
//! [`WRITER_SLEEP`] at a time and is woken early only once half the queue waits, so a flight
//! at `--speed max` pays a wake-up (tens of µs of CPU on a virtual machine) per half queue,
//! not per batch, and one at real time one a second (the price: up to half the queue's
//! buffers, 512 KB, are out at once before they come back). A batch that finds the queue
//! full is dropped and counted; a dropout ('O') for the gap goes ahead of the next batch that
//! gets through, so every drop shows in the file.

use std::io::Write;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{
    Receiver, Sender, SyncSender, TryRecvError, TrySendError, channel, sync_channel,
};
use std::thread::JoinHandle;
use std::time::Duration;

use super::writer::{dropout_message, encode_message, param_key};
use super::{Error, Level, MsgId, ParamValue, Row, Writer, msg};

/// Longest logged string or parameter name a record carries; longer text is cut.
/// PX4 caps its logged strings at 128 bytes too.
pub const TEXT_BYTES: usize = 128;

/// Bytes gathered before a hand-over to the thread (some hundreds of rows).
pub const BATCH_BYTES: usize = 16 * 1024;

/// How long the writer thread sleeps between looks at the queue, unless woken (wall clock):
/// how far the file may lag the flight once the batch being gathered is handed over.
pub const WRITER_SLEEP: Duration = Duration::from_secs(1);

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

/// `s` cut to at most [`TEXT_BYTES`] at a character boundary.
fn cut(s: &str) -> &str {
    let mut n = s.len().min(TEXT_BYTES);
    while !s.is_char_boundary(n) {
        n -= 1;
    }
    &s[..n]
}

/// Records dropped in a row: how many and the span of their timestamps.
#[derive(Clone, Copy)]
struct Gap {
    count: u64,
    first_us: u64,
    last_us: u64,
}

impl Gap {
    /// The gap `gap` grown by `count` records dated `first_us..=last_us`.
    fn add(gap: Option<Gap>, count: u64, first_us: u64, last_us: u64) -> Gap {
        match gap {
            None => Gap {
                count,
                first_us,
                last_us,
            },
            Some(g) => Gap {
                count: g.count + count,
                first_us: g.first_us.min(first_us),
                last_us: g.last_us.max(last_us),
            },
        }
    }

    /// Rounded up, at least 1 ms, so even one dropped record is a visible gap.
    fn duration_ms(&self) -> u32 {
        let ms = (self.last_us - self.first_us).div_ceil(1000).max(1);
        u32::try_from(ms).unwrap_or(u32::MAX)
    }
}

/// Encoded messages handed over together.
struct Batch {
    bytes: Vec<u8>,
    /// Records in `bytes` (a dropout or a subscription is not one).
    records: u64,
    /// Dropout messages in `bytes`.
    dropouts: u64,
    /// The span of the records' times, to date the batch should it be dropped.
    first_us: u64,
    last_us: u64,
    /// The last batch: the thread flushes and ends.
    close: bool,
}

impl Batch {
    fn with_capacity(bytes: usize) -> Batch {
        Batch {
            bytes: Vec::with_capacity(bytes),
            records: 0,
            dropouts: 0,
            first_us: u64::MAX,
            last_us: 0,
            close: false,
        }
    }

    fn clear(&mut self) {
        self.bytes.clear();
        self.records = 0;
        self.dropouts = 0;
        self.first_us = u64::MAX;
        self.last_us = 0;
    }

    fn dated(&mut self, time_us: u64) {
        self.records += 1;
        self.first_us = self.first_us.min(time_us);
        self.last_us = self.last_us.max(time_us);
    }
}

/// The producer's handle on a logger thread.
pub struct Logger {
    tx: Option<SyncSender<Batch>>,
    /// Emptied batches the thread hands back.
    spare: Receiver<Batch>,
    batch: Batch,
    thread: Option<JoinHandle<Result<(), Error>>>,
    /// Batches handed over since the thread was last woken, and how many wake it.
    unwoken: usize,
    wake_at: usize,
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
    /// of about `queue_len` records (at least two batches).
    pub fn spawn<W: Write + Send + 'static>(
        writer: Writer<W>,
        queue_len: usize,
    ) -> Result<Logger, Error> {
        // A row is some 50 to 100 bytes: `queue_len` records in batches of BATCH_BYTES.
        let batches = (queue_len * 64).div_ceil(BATCH_BYTES).max(2);
        let (tx, rx) = sync_channel(batches);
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
            batch: Batch::with_capacity(BATCH_BYTES + 1024),
            thread: Some(thread),
            unwoken: 0,
            wake_at: batches.div_ceil(2),
            written,
            dropouts,
            row_sizes,
            formats,
            gap: None,
            dropped: 0,
        })
    }

    /// Encodes one message into the batch; hands the batch over once it is full.
    #[inline]
    fn push<const N: usize>(
        &mut self,
        time_us: u64,
        ty: u8,
        parts: [&[u8]; N],
    ) -> Result<(), Error> {
        if self.tx.is_none() {
            return Err(Error::LoggerStopped);
        }
        encode_message(&mut self.batch.bytes, ty, parts)?;
        self.batch.dated(time_us);
        if self.batch.bytes.len() >= BATCH_BYTES {
            self.hand_over();
        }
        Ok(())
    }

    /// Sends the batch without waiting. A full queue drops it, its records counted into the
    /// gap; the gap's dropout goes ahead of the next batch that gets through.
    fn hand_over(&mut self) {
        let Some(tx) = &self.tx else { return };
        if self.batch.records == 0 && self.batch.bytes.is_empty() {
            return;
        }
        let mut next = self
            .spare
            .try_recv()
            .unwrap_or_else(|_| Batch::with_capacity(BATCH_BYTES + 1024));
        next.clear();
        if let Some(gap) = self.gap.take() {
            // Ahead of this batch's rows, as its own message: moving the rows is not needed.
            let mut lead = Batch::with_capacity(16);
            lead.dropouts = dropout_message(&mut lead.bytes, gap.duration_ms());
            if tx.try_send(lead).is_err() {
                self.lose_batch(Some(gap));
                self.batch = next;
                return;
            }
        }
        let batch = std::mem::replace(&mut self.batch, next);
        match tx.try_send(batch) {
            Ok(()) => {
                self.unwoken += 1;
                if self.unwoken >= self.wake_at {
                    self.wake_writer();
                }
            }
            Err(TrySendError::Full(lost) | TrySendError::Disconnected(lost)) => {
                self.gap = Some(Gap::add(None, lost.records, lost.first_us, lost.last_us));
                self.dropped += lost.records;
                self.wake_writer();
            }
        }
    }

    /// Wakes the writer thread to drain the queue now (it drains it whole each time).
    fn wake_writer(&mut self) {
        if let Some(t) = &self.thread {
            t.thread().unpark();
        }
        self.unwoken = 0;
    }

    /// The batch gathering now is lost, and the gap before it still pending.
    fn lose_batch(&mut self, gap: Option<Gap>) {
        let b = &self.batch;
        self.dropped += b.records;
        let (first, last) = (b.first_us.min(b.last_us), b.last_us);
        self.gap = Some(match gap {
            Some(g) => Gap::add(Some(g), b.records, first, last),
            None => Gap::add(None, b.records, first, last),
        });
    }

    /// Hands the records gathered so far to the thread now (they are otherwise handed over
    /// a batch at a time), waiting for queue space: not for the flight loop's hot path.
    pub fn flush(&mut self) -> Result<(), Error> {
        if self.tx.is_none() {
            return Err(Error::LoggerStopped);
        }
        if let Some(gap) = self.gap.take() {
            let mut lead = Batch::with_capacity(16);
            lead.dropouts = dropout_message(&mut lead.bytes, gap.duration_ms());
            self.send_waiting(lead)?;
        }
        if !self.batch.bytes.is_empty() {
            let batch = std::mem::replace(&mut self.batch, Batch::with_capacity(BATCH_BYTES));
            self.send_waiting(batch)?;
        }
        Ok(())
    }

    /// Sends `batch`, waiting for queue space: the thread is woken before (a full queue
    /// empties only while it is awake) and after (the batch is for the file now).
    fn send_waiting(&mut self, batch: Batch) -> Result<(), Error> {
        self.wake_writer();
        let tx = self.tx.as_ref().ok_or(Error::LoggerStopped)?;
        let sent = tx.send(batch).map_err(|_| Error::LoggerStopped);
        self.wake_writer();
        sent
    }

    /// Queues a data row; a row whose size is not its format's is refused here.
    #[inline]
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
        self.push(
            row.timestamp_us(),
            msg::DATA,
            [&id.0.to_le_bytes(), row.as_bytes()],
        )
    }

    /// Queues a logged string (cut to [`TEXT_BYTES`]).
    pub fn log(&mut self, level: Level, timestamp_us: u64, text: &str) {
        let _ = self.push(
            timestamp_us,
            msg::LOGGING,
            [
                &[level.to_byte()],
                &timestamp_us.to_le_bytes(),
                cut(text).as_bytes(),
            ],
        );
    }

    /// Queues a changed parameter; `time_us` only dates a drop.
    pub fn param(&mut self, time_us: u64, name: &str, value: ParamValue) {
        let (key, bytes) = param_key(cut(name), value);
        let Ok(key_len) = u8::try_from(key.len()) else {
            return;
        };
        let _ = self.push(time_us, msg::PARAM, [&[key_len], key.as_bytes(), &bytes]);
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
        if id == u16::MAX {
            return Err(Error::TooManySubscriptions);
        }
        self.flush()?;
        let mut b = Batch::with_capacity(64);
        encode_message(
            &mut b.bytes,
            msg::SUBSCRIBE,
            [&[multi_id], &id.to_le_bytes(), cut(topic).as_bytes()],
        )?;
        self.send_waiting(b)?;
        self.row_sizes.push(size);
        Ok(MsgId(id))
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
        if self.tx.is_some() {
            // Blocking: closing may wait for the queue, the gap must reach the file.
            let mut last = Batch::with_capacity(0);
            last.close = true;
            let _ = self.send_waiting(last);
            self.tx = None;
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
    loop {
        match rx.try_recv() {
            Ok(batch) => {
                writer.raw(&batch.bytes)?;
                written.fetch_add(batch.records, Ordering::Relaxed);
                dropouts.fetch_add(batch.dropouts, Ordering::Relaxed);
                if batch.close {
                    break;
                }
                let _ = give_back.send(batch);
            }
            // Drained: sleep until woken (see `Logger::wake_writer`) or the time is up.
            Err(TryRecvError::Empty) => std::thread::park_timeout(WRITER_SLEEP),
            Err(TryRecvError::Disconnected) => break,
        }
    }
    writer.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_last_at_least_a_millisecond_rounded_up() {
        let one = Gap::add(None, 1, 5_000, 5_000);
        assert_eq!((one.count, one.duration_ms()), (1, 1));
        let three = Gap::add(Some(one), 2, 4_000, 7_500);
        assert_eq!(
            (three.count, three.first_us, three.last_us),
            (3, 4_000, 7_500)
        );
        assert_eq!(three.duration_ms(), 4);
    }

    #[test]
    fn long_text_is_cut_at_a_char_boundary() {
        let s = "é".repeat(TEXT_BYTES);
        assert_eq!(cut(&s).len(), TEXT_BYTES);
        let x = format!("x{s}");
        assert_eq!(cut(&x).len(), TEXT_BYTES - 1);
        assert!(cut(&x).starts_with("xé"));
    }
}
