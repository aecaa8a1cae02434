//! The bench's tables and verdicts on stdout: a row per flight as it completes, medians over
//! the runs, and the medians against the targets.

use super::{in_process, two_process};

/// Real-time factor the two-process SITL should reach at `--speed max` (or more).
pub const RTF_TARGET: f64 = 100.0;
/// CPU per simulated second both processes together should stay within, ms.
pub const CPU_TARGET_MS: f64 = 5.0;

/// The median (the mean of the middle two for an even count); NaN for none.
pub fn median(values: impl IntoIterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.into_iter().collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let mid = v.len() / 2;
    if v.len() % 2 == 1 {
        v[mid]
    } else {
        (v[mid - 1] + v[mid]) / 2.0
    }
}

/// CPU ms per simulated second.
fn per_sim_s_ms(cpu_s: f64, sim_s: f64) -> f64 {
    cpu_s * 1e3 / sim_s
}

/// The two-process table's columns after the run's label.
const TWO_PROCESS_COLUMNS: [&str; 8] = [
    "sim s",
    "wall s",
    "RTF",
    "plant ms",
    "autop. ms",
    "CPU ms/s",
    "API msg/s",
    "GCS msg/s",
];

/// A two-process row's figures (CPU in ms over the window; rates per simulated second).
fn two_process_columns(r: &two_process::Run) -> [f64; 8] {
    [
        r.sim_s,
        r.wall_s,
        r.sim_s / r.wall_s,
        r.plant_cpu_s * 1e3,
        r.autopilot_cpu_s * 1e3,
        per_sim_s_ms(r.cpu_s(), r.sim_s),
        r.messages[0] as f64 / r.sim_s,
        r.messages[1] as f64 / r.sim_s,
    ]
}

fn two_process_line(label: &str, c: &[f64; 8]) {
    println!(
        "{label:>6} {:>7.2} {:>7.3} {:>7.1} {:>9.0} {:>9.0} {:>10.2} {:>10.0} {:>10.0}",
        c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    );
}

/// The two-process table's header.
pub fn two_process_header() {
    let [a, b, c, d, e, f, g, h] = TWO_PROCESS_COLUMNS;
    println!(
        "{:>6} {a:>7} {b:>7} {c:>7} {d:>9} {e:>9} {f:>10} {g:>10} {h:>10}",
        "run"
    );
}

/// One two-process row.
pub fn two_process_row(label: &str, r: &two_process::Run) {
    two_process_line(label, &two_process_columns(r));
}

/// The two-process medians, each column on its own.
pub fn two_process_medians(runs: &[two_process::Run]) -> Medians {
    let m = column_medians(runs.iter().map(two_process_columns));
    two_process_line("median", &m);
    Medians {
        rtf: m[2],
        cpu_ms: m[5],
    }
}

/// The in-process table's columns after the run's label.
const IN_PROCESS_COLUMNS: [&str; 5] = ["sim s", "wall s", "RTF", "CPU ms", "CPU ms/s"];

fn in_process_columns(r: &in_process::Run) -> [f64; 5] {
    [
        r.sim_s,
        r.wall_s,
        r.sim_s / r.wall_s,
        r.cpu_s * 1e3,
        per_sim_s_ms(r.cpu_s, r.sim_s),
    ]
}

fn in_process_line(label: &str, c: &[f64; 5]) {
    println!(
        "{label:>6} {:>7.2} {:>7.3} {:>7.0} {:>9.1} {:>10.3}",
        c[0], c[1], c[2], c[3], c[4]
    );
}

/// The in-process table's header.
pub fn in_process_header() {
    let [a, b, c, d, e] = IN_PROCESS_COLUMNS;
    println!("{:>6} {a:>7} {b:>7} {c:>7} {d:>9} {e:>10}", "run");
}

/// One in-process row.
pub fn in_process_row(label: &str, r: &in_process::Run) {
    in_process_line(label, &in_process_columns(r));
}

/// The in-process medians.
pub fn in_process_medians(runs: &[in_process::Run]) -> Medians {
    let m = column_medians(runs.iter().map(in_process_columns));
    in_process_line("median", &m);
    Medians {
        rtf: m[2],
        cpu_ms: m[4],
    }
}

/// The median of each column over the rows.
fn column_medians<const N: usize>(rows: impl Iterator<Item = [f64; N]>) -> [f64; N] {
    let rows: Vec<[f64; N]> = rows.collect();
    std::array::from_fn(|i| median(rows.iter().map(|r| r[i])))
}

/// The two headline figures of one kind of flight.
#[derive(Debug, Clone, Copy)]
pub struct Medians {
    pub rtf: f64,
    /// CPU ms per simulated second.
    pub cpu_ms: f64,
}

/// The verdict lines: the medians against the targets, and the in-process comparison.
pub fn summary(runs: u32, two: &Medians, one: &Medians) {
    let verdict = |met: bool| if met { "met" } else { "missed" };
    println!();
    println!(
        "real-time factor, two processes (median of {runs}): {:.1} — target ≥ {RTF_TARGET:.0}: \
         {}, {:.2}× the target",
        two.rtf,
        verdict(two.rtf >= RTF_TARGET),
        two.rtf / RTF_TARGET
    );
    println!(
        "CPU per simulated second, both processes (median of {runs}): {:.2} ms — target ≤ \
         {CPU_TARGET_MS:.0} ms: {}, {:.2}× the target",
        two.cpu_ms,
        verdict(two.cpu_ms <= CPU_TARGET_MS),
        two.cpu_ms / CPU_TARGET_MS
    );
    println!(
        "in process, the same flight (median of {runs}): real-time factor {:.0}, CPU {:.3} ms \
         per simulated second ({:.1}× less than two processes)",
        one.rtf,
        one.cpu_ms,
        two.cpu_ms / one.cpu_ms
    );
}

#[cfg(test)]
mod tests {
    use super::median;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median([3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median([4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median([]).is_nan());
    }
}
