//! The logger thread: everything queued reaches the file, and every drop under a tiny
//! queue shows as a dropout with the counts matching.

use std::io::{self, Write};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use flightlog::ulog::{
    BATCH_BYTES, Error, Format, Level, Log, Logger, ParamValue, Row, Type, WRITER_SLEEP, Writer,
};

/// A sink the test can read after the logger owns it; `delay` slows each write down so a
/// small queue fills.
#[derive(Clone, Default)]
struct Shared {
    bytes: Arc<Mutex<Vec<u8>>>,
    delay: Duration,
}

impl Write for Shared {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        std::thread::sleep(self.delay);
        self.bytes.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

fn rate() -> Format {
    Format::new("vehicle_angular_velocity").array(Type::F32, 3, "xyz")
}

fn writer(sink: Shared) -> (Writer<Shared>, flightlog::ulog::MsgId) {
    let mut w = Writer::new(sink, 0).unwrap();
    w.format(&rate()).unwrap();
    w.format(&Format::new("battery_status").field(Type::F32, "voltage_v"))
        .unwrap();
    w.param_f32("IMU_GYRO_CUTOFF", 40.0).unwrap();
    let id = w.subscribe("vehicle_angular_velocity", 0).unwrap();
    (w, id)
}

fn row(t_us: u64) -> Row {
    let mut row = Row::new(t_us);
    row.push_f32s(&[t_us as f32, 0.0, -1.0]);
    row
}

#[test]
fn roomy_queue_writes_everything_in_order() {
    let sink = Shared::default();
    let (w, id) = writer(sink.clone());
    let mut logger = Logger::spawn(w, 4096).unwrap();
    for i in 0..1000 {
        logger.data(id, &row(i * 1000)).unwrap();
    }
    logger.log(Level::Info, 500_000, "takeoff");
    logger.param(600_000, "IMU_GYRO_CUTOFF", ParamValue::F32(30.0));
    let battery = logger.subscribe("battery_status", 0).unwrap();
    let mut b = Row::new(700_000);
    b.push_f32(15.9);
    logger.data(battery, &b).unwrap();
    let stats = logger.close().unwrap();
    assert_eq!((stats.written, stats.dropped, stats.dropouts), (1003, 0, 0));

    let log = Log::parse(&sink.bytes.lock().unwrap()).unwrap();
    let set = log.dataset("vehicle_angular_velocity", 0).unwrap();
    assert_eq!(set.len(), 1000);
    assert_eq!(set.column("xyz[0]").unwrap()[999], 999_000.0);
    assert_eq!(log.logged[0].text, "takeoff");
    assert_eq!(log.changed_params[0].value, ParamValue::F32(30.0));
    assert_eq!(
        log.dataset("battery_status", 0)
            .unwrap()
            .column("voltage_v")
            .unwrap(),
        [15.9f32 as f64]
    );
    assert!(log.dropouts.is_empty());
}

#[test]
fn a_batch_handed_over_reaches_the_file_within_the_writers_sleep_unwoken() {
    let sink = Shared::default();
    let (w, id) = writer(sink.clone());
    let mut logger = Logger::spawn(w, 4096).unwrap();
    // The thread has found the queue empty and sleeps.
    std::thread::sleep(Duration::from_millis(100));
    let before = sink.bytes.lock().unwrap().len();
    // One batch's worth of rows (25 bytes each as messages) and a little: one hand-over, far
    // from the half queue that wakes the thread, and no flush.
    for i in 0..(BATCH_BYTES / 25 + 10) as u64 {
        logger.data(id, &row(i * 1000)).unwrap();
    }
    let start = std::time::Instant::now();
    while sink.bytes.lock().unwrap().len() == before {
        assert!(
            start.elapsed() < WRITER_SLEEP + Duration::from_millis(500),
            "nothing written after {:?}",
            start.elapsed()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(sink.bytes.lock().unwrap().len() >= before + BATCH_BYTES);
    // Not woken for it: the batch waited for the thread's own look.
    assert!(
        start.elapsed() > WRITER_SLEEP / 4,
        "written after {:?}",
        start.elapsed()
    );
    let stats = logger.close().unwrap();
    assert_eq!(stats.dropped, 0);
}

#[test]
fn tiny_queue_drops_and_every_drop_is_a_dropout() {
    // A disk that takes 20 ms a write, and rows ten times faster than it can take them:
    // the queue (two batches) fills at once, and most batches are dropped.
    let sink = Shared {
        delay: Duration::from_millis(20),
        ..Shared::default()
    };
    let (w, id) = writer(sink.clone());
    let mut logger = Logger::spawn(w, 2).unwrap();
    let sent = 20_000u64;
    for i in 0..sent {
        // 1 ms apart, as a 1 kHz loop would log.
        logger.data(id, &row(i * 1000)).unwrap();
    }
    let stats = logger.close().unwrap();
    assert!(stats.dropped > 0, "{stats:?}");
    assert_eq!(stats.written + stats.dropped, sent);
    assert!(stats.dropouts > 0);

    let log = Log::parse(&sink.bytes.lock().unwrap()).unwrap();
    let set = log.dataset("vehicle_angular_velocity", 0).unwrap();
    assert_eq!(set.len() as u64, stats.written);
    // One 'O' per run of drops (none here spans 65 s, so one message each).
    assert_eq!(log.dropouts.len() as u64, stats.dropouts);
    // Rows are 1 ms apart: a run of n drops spans n-1 ms, written as at least 1 ms, so
    // the total lies between runs and drops; and it is the time missing between rows.
    let total_ms = log.dropout_total_ms();
    assert!(
        total_ms >= stats.dropouts && total_ms <= stats.dropped,
        "{total_ms} ms {stats:?}"
    );
    let t = set.timestamps_us();
    let missing_ms: u64 = t.windows(2).map(|w| (w[1] - w[0]) / 1000 - 1).sum::<u64>()
        + t[0] / 1000
        + (sent - 1 - t[t.len() - 1] / 1000);
    assert_eq!(missing_ms, stats.dropped);
}

#[test]
fn bad_rows_fail_at_the_caller_and_drop_closes() {
    let sink = Shared::default();
    let (w, id) = writer(sink.clone());
    let mut logger = Logger::spawn(w, 8).unwrap();
    assert!(matches!(
        logger.data(id, &Row::new(0)),
        Err(Error::RowSize {
            got: 8,
            want: 20,
            ..
        })
    ));
    assert!(matches!(
        logger.subscribe("nope", 0),
        Err(Error::UnknownTopic(_))
    ));
    logger.data(id, &row(5)).unwrap();
    drop(logger);
    let log = Log::parse(&sink.bytes.lock().unwrap()).unwrap();
    assert_eq!(log.dataset("vehicle_angular_velocity", 0).unwrap().len(), 1);
}

/// A sink that fails after a few writes (the definitions take four).
struct Failing(usize);

impl Write for Failing {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.0 == 0 {
            return Err(io::Error::other("disk full"));
        }
        self.0 -= 1;
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[test]
fn io_error_comes_back_from_close() {
    // The definitions' four writes succeed; the rows' first (one batch) fails.
    let mut w = Writer::new(Failing(4), 0).unwrap();
    w.format(&rate()).unwrap();
    let id = w.subscribe("vehicle_angular_velocity", 0).unwrap();
    let mut logger = Logger::spawn(w, 4).unwrap();
    for i in 0..100 {
        logger.data(id, &row(i)).unwrap();
    }
    let result = logger.close();
    assert!(matches!(result, Err(Error::Io(_))), "{result:?}");
}
