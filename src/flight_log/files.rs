//! Where `--log DIR` writes: one name per run, carrying the date, the time (UTC) and the
//! instance, e.g. `2026-12-21_01-52-07_i0.ulg` beside `2026-12-21_01-52-07_i0_gcs.tlog`.

use std::path::{Path, PathBuf};

/// The files of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct LogFiles {
    pub ulog: PathBuf,
    /// The `.tlog` of each ground-station link, by its name (`gcs`, `api`).
    pub tlogs: Vec<(&'static str, PathBuf)>,
}

impl LogFiles {
    /// The names for a run of `instance` started at Unix time `unix_s`, in `dir` (created
    /// if missing).
    pub fn create_in(dir: &Path, instance: u16, unix_s: u64) -> Result<LogFiles, String> {
        std::fs::create_dir_all(dir).map_err(|e| format!("--log {}: {e}", dir.display()))?;
        let stem = stem(instance, unix_s);
        Ok(LogFiles {
            ulog: dir.join(format!("{stem}.ulg")),
            tlogs: ["gcs", "api"]
                .into_iter()
                .map(|link| (link, dir.join(format!("{stem}_{link}.tlog"))))
                .collect(),
        })
    }
}

/// `YYYY-MM-DD_HH-MM-SS_iI` for Unix time `unix_s` (UTC).
pub fn stem(instance: u16, unix_s: u64) -> String {
    let (y, m, d) = civil_from_days((unix_s / 86_400) as i64);
    let s = unix_s % 86_400;
    format!(
        "{y:04}-{m:02}-{d:02}_{:02}-{:02}-{:02}_i{instance}",
        s / 3600,
        s / 60 % 60,
        s % 60
    )
}

/// The Gregorian date of a day count from 1970-01-01 (Howard Hinnant's algorithm).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// Unix time now, s.
pub fn unix_now_s() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_carry_date_time_and_instance() {
        // 2026-12-21 01:52:07 UTC.
        assert_eq!(stem(3, 1_797_817_927), "2026-12-21_01-52-07_i3");
        assert_eq!(stem(0, 0), "1970-01-01_00-00-00_i0");
        // A leap day.
        assert_eq!(stem(0, 951_782_400), "2000-02-29_00-00-00_i0");
    }
}
