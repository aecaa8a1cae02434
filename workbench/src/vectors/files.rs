//! Writing a vector set into a directory and reading it back.
//!
//! Numbers are written with Rust's `{:?}` for f64: the shortest decimal that parses back to
//! the same bits (exponent form for very large and very small magnitudes; `NaN`, `inf`), which
//! C's `strtod` reads as well.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::error::VectorError;
use super::table::{Header, Table, TableInfo};

/// The header's file name inside the directory.
pub const HEADER_FILE: &str = "vectors.json";

/// Writes `tables` and `header` (its table list filled from `tables`) into `dir`, creating
/// it if needed.
pub fn write(dir: &Path, header: &Header, tables: &[Table]) -> Result<(), VectorError> {
    std::fs::create_dir_all(dir).map_err(|source| VectorError::Io {
        path: dir.to_owned(),
        source,
    })?;
    for table in tables {
        write_file(&dir.join(table.file_name()), &csv(table))?;
    }
    let mut header = header.clone();
    header.tables = tables.iter().map(TableInfo::of).collect();
    let json = serde_json::to_string_pretty(&header).map_err(|e| VectorError::Format {
        path: dir.join(HEADER_FILE),
        reason: e.to_string(),
    })?;
    write_file(&dir.join(HEADER_FILE), &(json + "\n"))
}

/// Reads the header and every table it lists from `dir`, checking each file against it: the
/// CSV's first line names the header's columns in order, every row has one number per
/// column, and the row count is the header's.
pub fn read(dir: &Path) -> Result<(Header, Vec<Table>), VectorError> {
    let path = dir.join(HEADER_FILE);
    let text = read_file(&path)?;
    let header: Header = serde_json::from_str(&text).map_err(|e| VectorError::Format {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    if header.format != super::FORMAT {
        return Err(VectorError::Format {
            path,
            reason: format!(
                "format {:?}, this build reads {:?}",
                header.format,
                super::FORMAT
            ),
        });
    }
    let tables = header
        .tables
        .iter()
        .map(|info| read_table(&dir.join(&info.file), info))
        .collect::<Result<_, _>>()?;
    Ok((header, tables))
}

fn csv(table: &Table) -> String {
    let mut out = String::new();
    let names: Vec<&str> = table.columns.iter().map(|c| c.name.as_str()).collect();
    out.push_str(&names.join(","));
    out.push('\n');
    for row in &table.rows {
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            // Writing to a String cannot fail.
            let _ = write!(out, "{v:?}");
        }
        out.push('\n');
    }
    out
}

fn read_table(path: &Path, info: &TableInfo) -> Result<Table, VectorError> {
    let bad = |reason: String| VectorError::Format {
        path: path.to_owned(),
        reason,
    };
    let text = read_file(path)?;
    let mut lines = text.lines();
    let names: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let expected: Vec<&str> = info.columns.iter().map(|c| c.name.as_str()).collect();
    if names != expected {
        return Err(bad(format!(
            "line 1 names columns {names:?}, the header {expected:?}"
        )));
    }
    let mut rows = Vec::with_capacity(info.rows);
    for (k, line) in lines.enumerate() {
        let row = line
            .split(',')
            .map(|cell| cell.parse::<f64>())
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| bad(format!("line {}: {e}", k + 2)))?;
        if row.len() != expected.len() {
            return Err(bad(format!(
                "line {}: {} values, {} columns",
                k + 2,
                row.len(),
                expected.len()
            )));
        }
        rows.push(row);
    }
    if rows.len() != info.rows {
        return Err(bad(format!(
            "{} rows, the header says {}",
            rows.len(),
            info.rows
        )));
    }
    Ok(Table {
        name: info.name.clone(),
        rate_hz: info.rate_hz,
        columns: info.columns.clone(),
        rows,
    })
}

fn write_file(path: &Path, text: &str) -> Result<(), VectorError> {
    std::fs::write(path, text).map_err(|source| io(path, source))
}

fn read_file(path: &Path) -> Result<String, VectorError> {
    std::fs::read_to_string(path).map_err(|source| io(path, source))
}

fn io(path: &Path, source: std::io::Error) -> VectorError {
    VectorError::Io {
        path: PathBuf::from(path),
        source,
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::super::table::{AllocationInfo, Column, Role};
    use super::*;

    fn header() -> Header {
        Header {
            format: super::super::FORMAT.to_owned(),
            airframe: "quad-x".to_owned(),
            seed: 1,
            sensors: "default".to_owned(),
            flight: "a test".to_owned(),
            rates_hz: BTreeMap::from([("rate".to_owned(), 250.0)]),
            parameters: BTreeMap::from([("MC_ROLLRATE_P".to_owned(), 0.15)]),
            parameter_units: BTreeMap::from([("MC_ROLLRATE_P".to_owned(), String::new())]),
            allocation: AllocationInfo {
                rotor_count: 0,
                channels: vec![],
                effectiveness: vec![],
                mix: vec![],
                full_scale: [1.0; 4],
                omega_min_radps: 0.0,
                omega_max_radps: 1.0,
            },
            tables: vec![],
        }
    }

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("workbench-vectors-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn every_value_reads_back_to_the_same_bits() {
        let mut t = Table::new(
            "rate",
            250.0,
            vec![
                Column::new("a", "1", Role::Input, "a"),
                Column::new("b", "1", Role::Output, "b"),
            ],
        );
        let awkward = [
            0.1,
            -0.0,
            1.0 / 3.0,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -1.234_567_890_123_456_7e-200,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for pair in awkward.chunks(2) {
            t.rows.push(pair.to_vec());
        }
        let dir = scratch("roundtrip");
        write(&dir, &header(), std::slice::from_ref(&t)).unwrap();
        let (h, tables) = read(&dir).unwrap();
        assert_eq!(h.tables[0].rows, 5);
        // A NaN's payload is not kept, only that it is a NaN.
        for (g, w) in tables[0].rows.iter().flatten().zip(t.rows.iter().flatten()) {
            assert!(
                g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan()),
                "{g} vs {w}"
            );
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_file_unlike_its_header_is_refused_naming_it() {
        let mut t = Table::new("rate", 250.0, vec![Column::new("a", "1", Role::Input, "a")]);
        t.rows.push(vec![1.0]);
        let dir = scratch("refused");
        write(&dir, &header(), std::slice::from_ref(&t)).unwrap();
        std::fs::write(dir.join("rate.csv"), "a\n1.0\nx\n").unwrap();
        let e = read(&dir).unwrap_err().to_string();
        assert!(e.contains("rate.csv") && e.contains("line 3"), "{e}");
        std::fs::write(dir.join("rate.csv"), "b\n1.0\n").unwrap();
        let e = read(&dir).unwrap_err().to_string();
        assert!(e.contains("line 1 names columns"), "{e}");
        std::fs::write(dir.join("rate.csv"), "a\n1.0\n2.0\n").unwrap();
        let e = read(&dir).unwrap_err().to_string();
        assert!(e.contains("2 rows, the header says 1"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
