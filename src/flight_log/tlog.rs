//! The `.tlog` of a ground-station link, both directions, as QGroundControl and MAVProxy
//! record theirs: each frame on the wire after its Unix time in µs. A [`Tap`] on the link's
//! socket hands over every datagram; a datagram of several frames becomes one record each,
//! bytes that are no frame (garbage a peer sent) none.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use mavlink_io::{Direction, Tap};

/// Records one link into a `.tlog` file.
pub struct TlogTap {
    out: flightlog::tlog::Writer<BufWriter<File>>,
    /// The first write error, said once; the flight goes on without the file.
    failed: bool,
    path: String,
}

impl TlogTap {
    /// Creates `file`.
    pub fn create(file: &Path) -> Result<TlogTap, String> {
        let f = File::create(file).map_err(|e| format!("{}: {e}", file.display()))?;
        Ok(TlogTap {
            out: flightlog::tlog::Writer::new(BufWriter::with_capacity(1 << 16, f)),
            failed: false,
            path: file.display().to_string(),
        })
    }

    fn record(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        let unix_us = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_micros() as u64);
        for frame in flightlog::tlog::split_frames(bytes) {
            self.out.write(unix_us, frame)?;
        }
        Ok(())
    }
}

impl Tap for TlogTap {
    fn datagram(&mut self, _direction: Direction, bytes: &[u8]) {
        if self.failed {
            return;
        }
        if let Err(e) = self.record(bytes) {
            tracing::warn!(target: "autopilot::log", "{}: {e}; the link is no longer recorded", self.path);
            self.failed = true;
        }
    }
}

impl Drop for TlogTap {
    fn drop(&mut self) {
        let _ = self.out.flush();
    }
}
