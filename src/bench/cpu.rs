//! CPU time used so far: another process's from `/proc`, this process's from getrusage(2).
//! Both count user and system time.

/// CPU seconds process `pid` has used so far, user and system: the scheduler's run time of
/// its threads (`/proc/<pid>/task/*/schedstat`, ns), or where the kernel keeps no schedstat,
/// utime + stime of `/proc/<pid>/stat` — the same time in clock ticks (usually 10 ms, too
/// coarse for a short flight). Threads that already ended count only in the latter; the
/// plant and the autopilot keep theirs.
pub fn process_cpu_s(pid: u32) -> Result<f64, String> {
    match threads_run_time_s(pid) {
        Some(s) => Ok(s),
        None => stat_cpu_s(pid),
    }
}

/// The summed first field (time on a CPU, ns) of every thread's schedstat; `None` when no
/// thread has one. A thread that ends between the listing and the read is skipped: its time
/// is gone from schedstat either way.
fn threads_run_time_s(pid: u32) -> Option<f64> {
    let (mut ns, mut read) = (0u64, 0usize);
    for thread in std::fs::read_dir(format!("/proc/{pid}/task"))
        .ok()?
        .flatten()
    {
        let Ok(stat) = std::fs::read_to_string(thread.path().join("schedstat")) else {
            continue;
        };
        ns += stat.split_whitespace().next()?.parse::<u64>().ok()?;
        read += 1;
    }
    (read > 0).then_some(ns as f64 * 1e-9)
}

/// utime + stime (`/proc/<pid>/stat` fields 14 and 15, clock ticks of sysconf(_SC_CLK_TCK)).
fn stat_cpu_s(pid: u32) -> Result<f64, String> {
    let path = format!("/proc/{pid}/stat");
    let stat = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
    let ticks = parse_stat_ticks(&stat).ok_or_else(|| format!("{path}: unexpected format"))?;
    Ok(ticks as f64 / clock_ticks_per_s())
}

/// utime + stime of a `/proc/<pid>/stat` line. The command name (field 2) is in parentheses
/// and may itself hold spaces and parentheses, so fields are counted from the last `)`.
fn parse_stat_ticks(stat: &str) -> Option<u64> {
    let (_, rest) = stat.rsplit_once(')')?;
    // After the name: state is field 3, so utime (14) and stime (15) are the 12th and 13th.
    let mut fields = rest.split_whitespace().skip(11);
    let utime: u64 = fields.next()?.parse().ok()?;
    let stime: u64 = fields.next()?.parse().ok()?;
    Some(utime + stime)
}

fn clock_ticks_per_s() -> f64 {
    // SAFETY: sysconf only reads a system constant.
    let ticks = unsafe { libc::sysconf(libc::_SC_CLK_TCK) };
    if ticks > 0 { ticks as f64 } else { 100.0 }
}

/// User + system CPU seconds this process has used so far (getrusage(RUSAGE_SELF), µs
/// resolution).
pub fn self_cpu_s() -> f64 {
    // SAFETY: a zeroed rusage is a valid value for getrusage to fill in.
    let usage = unsafe {
        let mut usage: libc::rusage = std::mem::zeroed();
        if libc::getrusage(libc::RUSAGE_SELF, &mut usage) != 0 {
            return 0.0;
        }
        usage
    };
    let s = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    s(usage.ru_utime) + s(usage.ru_stime)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_counted_after_the_command_name() {
        let line = "4242 (a (weird) name) S 1 4242 4242 0 -1 4194560 120 0 0 0 \
                    37 5 0 0 20 0 1 0 12345 1000 200";
        assert_eq!(parse_stat_ticks(line), Some(42));
        assert_eq!(parse_stat_ticks("4242 (x) S 1 2"), None);
    }

    #[test]
    fn this_process_is_readable_both_ways() {
        // Busy for longer than a clock tick, so even utime + stime has counted some.
        let start = self_cpu_s();
        let mut busy = 0u64;
        while self_cpu_s() - start < 0.03 {
            busy += (0..100_000u64).map(|k| k % 7).sum::<u64>();
        }
        assert!(busy > 0);
        let pid = std::process::id();
        assert!(process_cpu_s(pid).is_ok_and(|s| s > 0.0));
        assert!(stat_cpu_s(pid).is_ok());
        assert!(self_cpu_s() > 0.0);
    }
}
