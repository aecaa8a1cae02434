//! A ULog as the plots read it: each topic's columns as they are, times from the log's start.

use flightlog::ulog::Log;
use workbench::plot::flight::{Column, Topics};

pub struct UlogTopics {
    log: Log,
}

impl UlogTopics {
    /// The log in `bytes`; a log damaged part-way is plotted up to the damage (said on
    /// stderr), one damaged from the start is refused.
    pub fn parse(bytes: &[u8]) -> Result<UlogTopics, String> {
        let log = Log::parse_lossy(bytes).map_err(|e| e.to_string())?;
        if let Some(d) = &log.damage {
            eprintln!(
                "quadsitl plot: warning: the log is damaged at byte {} ({}); plotting what \
                 comes before",
                d.offset, d.what
            );
        }
        Ok(UlogTopics { log })
    }

    /// The parsed log (its info and logged strings, which are not topics).
    pub fn log(&self) -> &Log {
        &self.log
    }
}

impl Topics for UlogTopics {
    fn column(&self, topic: &str, field: &str) -> Option<Column> {
        let d = self.log.dataset(topic, 0)?;
        let values = d.column(field)?.to_vec();
        let start = self.log.start_us;
        let t_s = d
            .timestamps_us()
            .iter()
            .map(|&t| t.saturating_sub(start) as f64 * 1e-6)
            .collect();
        Some(Column { t_s, values })
    }
}
