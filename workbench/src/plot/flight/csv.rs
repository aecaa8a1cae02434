//! The CSV beside each PNG: every series the plot drew, in long format
//! `series,t_s,value`, one row per sample, series in drawing order. Raw series are named
//! `topic.field` and hold the logged samples unchanged (finite ones only); derived series are
//! named without a dot (see `series.rs`). Numbers are written with Rust's shortest
//! round-trip formatting, so a value read back is the value drawn.

use std::collections::BTreeSet;
use std::io::{self, Write};

use super::series::Series;

/// Writes `series` to `out` in long format; a series drawn twice is written once.
pub fn write(out: &mut impl Write, series: &[&Series]) -> io::Result<()> {
    writeln!(out, "series,t_s,value")?;
    let mut written = BTreeSet::new();
    for s in series {
        if !written.insert(s.name.as_str()) {
            continue;
        }
        for (t, v) in s.t_s.iter().zip(&s.values) {
            writeln!(out, "{},{t},{v}", s.name)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_format_round_trips_values() {
        let a = Series::derived("altitude_m", vec![0.0, 0.1], vec![1.0 / 3.0, 2.5]);
        let b = Series::derived("vehicle_local_position.x", vec![0.05], vec![-7.0]);
        let mut out = Vec::new();
        write(&mut out, &[&a, &b, &a]).unwrap();
        let text = String::from_utf8(out).unwrap();
        let rows: Vec<&str> = text.lines().collect();
        assert_eq!(rows[0], "series,t_s,value");
        assert_eq!(rows.len(), 4, "{text}");
        let third: f64 = rows[1].split(',').nth(2).unwrap().parse().unwrap();
        assert_eq!(third, 1.0 / 3.0);
        assert_eq!(rows[3], "vehicle_local_position.x,0.05,-7");
    }
}
