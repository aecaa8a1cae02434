//! The bench's tables and verdicts on stdout: a row per flight as it completes, medians over
//! the runs, and the medians against the targets.
//!
//! Medians of parts do not add up to the median of their sum, so the two-process CPU is split
//! as the median flight split it: the flight whose total is the median (for an even count,
//! the mean of the middle two), its plant and autopilot per simulated second.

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

/// One column of a table: its heading, width and decimals.
#[derive(Debug, Clone, Copy)]
pub struct Column {
    heading: &'static str,
    width: usize,
    decimals: usize,
}

const fn column(heading: &'static str, width: usize, decimals: usize) -> Column {
    Column {
        heading,
        width,
        decimals,
    }
}

/// A kind of flight the bench tabulates: its columns after the run's label, and its figures.
pub trait Flight {
    /// The table's columns.
    const COLUMNS: &'static [Column];
    /// Where the real-time factor and the CPU ms per simulated second stand in `figures`.
    const RTF: usize;
    const CPU_MS: usize;
    /// The processes the CPU ms per simulated second is the sum of, and where each one's
    /// stands in `figures` (none for one process).
    const CPU_PARTS: &'static [(&'static str, usize)];
    /// Where the CPU ms per simulated second of the bench's own process stands, when the
    /// flight ran in others (it is not in the total).
    const BENCH_MS: Option<usize>;
    /// One figure per column.
    fn figures(&self) -> Vec<f64>;
}

/// Rows of figures: CPU in ms over the window, rates per simulated second.
impl Flight for two_process::Run {
    const COLUMNS: &'static [Column] = &[
        column("sim s", 7, 2),
        column("wall s", 7, 3),
        column("RTF", 7, 1),
        column("plant ms", 9, 0),
        column("autop. ms", 9, 0),
        column("plant ms/s", 11, 2),
        column("autop. ms/s", 12, 2),
        column("CPU ms/s", 10, 2),
        column("API msg/s", 10, 0),
        column("GCS msg/s", 10, 0),
        column("bench ms/s", 11, 2),
    ];
    const RTF: usize = 2;
    const CPU_MS: usize = 7;
    const CPU_PARTS: &'static [(&'static str, usize)] = &[("plant", 5), ("autopilot", 6)];
    const BENCH_MS: Option<usize> = Some(10);

    fn figures(&self) -> Vec<f64> {
        vec![
            self.sim_s,
            self.wall_s,
            self.sim_s / self.wall_s,
            self.plant_cpu_s * 1e3,
            self.autopilot_cpu_s * 1e3,
            per_sim_s_ms(self.plant_cpu_s, self.sim_s),
            per_sim_s_ms(self.autopilot_cpu_s, self.sim_s),
            per_sim_s_ms(self.cpu_s(), self.sim_s),
            self.messages[0] as f64 / self.sim_s,
            self.messages[1] as f64 / self.sim_s,
            per_sim_s_ms(self.bench_cpu_s, self.sim_s),
        ]
    }
}

impl Flight for in_process::Run {
    const COLUMNS: &'static [Column] = &[
        column("sim s", 7, 2),
        column("wall s", 7, 3),
        column("RTF", 7, 0),
        column("CPU ms", 9, 1),
        column("CPU ms/s", 10, 3),
    ];
    const RTF: usize = 2;
    const CPU_MS: usize = 4;
    const CPU_PARTS: &'static [(&'static str, usize)] = &[];
    const BENCH_MS: Option<usize> = None;

    fn figures(&self) -> Vec<f64> {
        vec![
            self.sim_s,
            self.wall_s,
            self.sim_s / self.wall_s,
            self.cpu_s * 1e3,
            per_sim_s_ms(self.cpu_s, self.sim_s),
        ]
    }
}

/// The header of `F`'s table.
fn header_line<F: Flight>() -> String {
    let mut line = format!("{:>6}", "run");
    for c in F::COLUMNS {
        line += &format!(" {:>w$}", c.heading, w = c.width);
    }
    line
}

/// A row of `F`'s table.
fn line<F: Flight>(label: &str, figures: &[f64]) -> String {
    let mut line = format!("{label:>6}");
    for (c, v) in F::COLUMNS.iter().zip(figures) {
        line += &format!(" {v:>w$.d$}", w = c.width, d = c.decimals);
    }
    line
}

/// Prints the header of `F`'s table.
pub fn header<F: Flight>() {
    println!("{}", header_line::<F>());
}

/// Prints one run's row.
pub fn row<F: Flight>(label: &str, run: &F) {
    println!("{}", line::<F>(label, &run.figures()));
}

/// Prints the medians of `runs`, each column on its own; returns the headline two and the
/// median flight's figures.
pub fn medians<F: Flight>(runs: &[F]) -> Medians {
    let rows: Vec<Vec<f64>> = runs.iter().map(F::figures).collect();
    let m: Vec<f64> = (0..F::COLUMNS.len())
        .map(|i| median(rows.iter().map(|r| r[i])))
        .collect();
    println!("{}", line::<F>("median", &m));
    let flight = median_flight(rows, F::CPU_MS);
    let of_flight = |i: usize| flight.get(i).copied().unwrap_or(f64::NAN);
    Medians {
        rtf: m[F::RTF],
        cpu_ms: m[F::CPU_MS],
        cpu_parts_ms: F::CPU_PARTS
            .iter()
            .map(|&(n, i)| (n, of_flight(i)))
            .collect(),
        bench_ms: F::BENCH_MS.map(of_flight),
    }
}

/// The figures of the flight whose `by` is the median: the middle row ordered by it, or the
/// mean of the middle two, so its `by` is [`median`]'s and its parts add up to it.
fn median_flight(mut rows: Vec<Vec<f64>>, by: usize) -> Vec<f64> {
    rows.sort_by(|a, b| a[by].total_cmp(&b[by]));
    let mid = rows.len() / 2;
    match rows.len() {
        0 => Vec::new(),
        n if n % 2 == 1 => rows.swap_remove(mid),
        _ => rows[mid - 1]
            .iter()
            .zip(&rows[mid])
            .map(|(a, b)| (a + b) / 2.0)
            .collect(),
    }
}

/// The headline figures of one kind of flight.
#[derive(Debug, Clone)]
pub struct Medians {
    pub rtf: f64,
    /// CPU ms per simulated second.
    pub cpu_ms: f64,
    /// The median flight's CPU ms per simulated second by process: they add up to `cpu_ms`.
    pub cpu_parts_ms: Vec<(&'static str, f64)>,
    /// The median flight's CPU ms per simulated second of the bench's own process (not in
    /// `cpu_ms`), where the flight ran in other processes.
    pub bench_ms: Option<f64>,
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
    if let Some(split) = split_line(two) {
        println!("{split}");
    }
    println!(
        "in process, the same flight (median of {runs}): real-time factor {:.0}, CPU {:.3} ms \
         per simulated second ({:.1}× less than two processes)",
        one.rtf,
        one.cpu_ms,
        two.cpu_ms / one.cpu_ms
    );
}

/// What `--log` or `--view` costs: the two-process CPU with it against without, and the
/// target; and the bench's own process (where a view is served) beside it.
pub fn extra_cost(runs: u32, label: &str, plain: &Medians, other: &Medians) {
    let extra = other.cpu_ms / plain.cpu_ms - 1.0;
    println!(
        "CPU per simulated second with {label} (median of {runs}): {:.2} ms against {:.2} ms \
         without, {:+.1} % — target ≤ +{:.0} %: {}",
        other.cpu_ms,
        plain.cpu_ms,
        extra * 100.0,
        EXTRA_COST_TARGET * 100.0,
        if extra <= EXTRA_COST_TARGET {
            "met"
        } else {
            "missed"
        }
    );
    if let Some(split) = split_line(other) {
        println!("  with {label}: {}", split.trim_start());
    }
}

/// What logging or a view may add to the two-process CPU per simulated second.
const EXTRA_COST_TARGET: f64 = 0.05;

/// "  split of the median flight (per simulated second): plant P ms + autopilot A ms = T ms;
/// …", or nothing for a flight in one process.
fn split_line(m: &Medians) -> Option<String> {
    if m.cpu_parts_ms.is_empty() {
        return None;
    }
    let parts: Vec<String> = m
        .cpu_parts_ms
        .iter()
        .map(|(name, ms)| format!("{name} {ms:.2} ms"))
        .collect();
    // The parts add up to the median total (to the last bit or so): it is printed as the
    // headline is, so the two read the same.
    let mut line = format!(
        "  split of the median flight (per simulated second): {} = {:.2} ms",
        parts.join(" + "),
        m.cpu_ms
    );
    if let Some(bench) = m.bench_ms {
        line += &format!(
            "; not counted: the bench's own process (its client, the children's launcher) \
             {bench:.2} ms"
        );
    }
    Some(line)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median([3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median([4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median([]).is_nan());
    }

    #[test]
    fn the_median_flights_parts_add_up_to_the_median_total() {
        // Columns: part one, part two, their sum. The parts' own medians (2 and 2) would
        // make 4, not the total's median 5.
        let rows = |r: &[[f64; 2]]| -> Vec<Vec<f64>> {
            r.iter().map(|&[a, b]| vec![a, b, a + b]).collect()
        };
        let odd = rows(&[[1.0, 4.0], [3.0, 2.0], [2.0, 1.0]]);
        let totals = odd.iter().map(|r| r[2]);
        let flight = median_flight(odd.clone(), 2);
        assert_eq!(flight, vec![1.0, 4.0, 5.0]);
        assert_eq!(flight[2], median(totals));
        let even = rows(&[[1.0, 4.0], [3.0, 2.0], [2.0, 1.0], [4.0, 4.0]]);
        let totals = even.iter().map(|r| r[2]).collect::<Vec<_>>();
        let flight = median_flight(even, 2);
        assert_eq!(flight, vec![2.0, 3.0, 5.0]);
        assert_eq!(flight[2], median(totals));
        assert!(median_flight(Vec::new(), 0).is_empty());
    }

    #[test]
    fn the_split_line_adds_up_and_names_what_is_not_counted() {
        let two = Medians {
            rtf: 200.0,
            cpu_ms: 4.74,
            cpu_parts_ms: vec![("plant", 2.404), ("autopilot", 2.336)],
            bench_ms: Some(1.5),
        };
        let line = split_line(&two).expect("two processes are split");
        assert!(
            line.contains("(per simulated second): plant 2.40 ms + autopilot 2.34 ms = 4.74 ms;"),
            "{line}"
        );
        assert!(
            line.contains("not counted: the bench's own process"),
            "{line}"
        );
        let one = Medians {
            cpu_parts_ms: Vec::new(),
            bench_ms: None,
            ..two
        };
        assert_eq!(split_line(&one), None);
    }
}
