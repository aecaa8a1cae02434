//! A campaign end to end with a toy runner: sharding, output, merge and replay.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::*;

/// A deterministic stand-in for a flight: heavier vehicles tilt more, and a few seeds
/// (and the heaviest draws) fail.
fn toy(trial: &Trial) -> TrialOutcome {
    let jitter = (trial.seed % 1000) as f64 / 1000.0;
    let peak_tilt_deg = 8.0 * trial.draw.mass_factor / trial.draw.kt_factor + jitter;
    let mut metrics = BTreeMap::from([
        ("peak_tilt_deg".to_string(), peak_tilt_deg),
        ("tracking_rms_m".to_string(), 0.1 + 0.05 * jitter),
    ]);
    let reason = if peak_tilt_deg > 12.0 {
        Some(format!("peak tilt {peak_tilt_deg:.1}° over 12°"))
    } else if trial.seed.is_multiple_of(11) {
        Some("an unlucky seed".to_string())
    } else {
        metrics.insert("settling_time_s".to_string(), 1.5 + trial.draw.ixx_factor);
        None
    };
    TrialOutcome {
        passed: reason.is_none(),
        reason,
        metrics,
    }
}

fn campaign() -> Campaign {
    Campaign {
        scenario: "hover".to_string(),
        seed: 42,
        trials: 203,
        duration_s: Some(20.0),
        dispersion: Dispersion::default(),
        options: BTreeMap::from([("fault".to_string(), "motor1-off@10".to_string())]),
    }
}

fn quiet(_: Progress) {}

/// A fresh directory under the system's temporary one, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("workbench-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }

    fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

/// Runs `campaign` in `count` shards into `root/shard-i`, returning the directories.
fn run_sharded(root: &Scratch, campaign: &Campaign, count: u64) -> Vec<PathBuf> {
    (0..count)
        .map(|index| {
            let shard = Shard { index, count };
            let dir = root.join(&format!("shard-{index}"));
            let records = campaign.run(shard, &toy, &quiet);
            write_shard(&dir, campaign, shard, &records).unwrap();
            dir
        })
        .collect()
}

fn bytes(dir: &Path, file: &str) -> Vec<u8> {
    fs::read(dir.join(file)).unwrap()
}

fn merge_error(dirs: &[PathBuf]) -> String {
    merge(dirs).unwrap_err().to_string()
}

#[test]
fn trials_do_not_depend_on_the_split() {
    let c = campaign();
    let whole = c.run(Shard::WHOLE, &toy, &quiet);
    assert_eq!(whole.len(), 203);
    assert!(whole.iter().enumerate().all(|(k, r)| r.index == k as u64));
    for count in [2, 3, 7] {
        let mut sharded: Vec<TrialRecord> = (0..count)
            .flat_map(|index| c.run(Shard { index, count }, &toy, &quiet))
            .collect();
        sharded.sort_by_key(|r| r.index);
        assert_eq!(sharded, whole, "{count} shards");
    }
    let failures = whole.iter().filter(|r| !r.passed).count();
    assert!(
        (10..100).contains(&failures),
        "{failures} failures: the toy should fail some"
    );
}

#[test]
fn four_merged_shards_write_what_the_whole_run_writes() {
    let root = Scratch::new("merge4");
    let c = campaign();
    let whole_dir = root.join("whole");
    let records = c.run(Shard::WHOLE, &toy, &quiet);
    let summary = write_shard(&whole_dir, &c, Shard::WHOLE, &records).unwrap();
    let dirs = run_sharded(&root, &c, 4);
    let merged = merge(&dirs).unwrap();
    assert_eq!(merged.summary, summary);
    let merged_dir = root.join("merged");
    merged.write(&merged_dir).unwrap();
    for file in [
        "summary.json",
        "trials.jsonl",
        "shard.json",
        "hist_peak_tilt_deg.png",
    ] {
        assert_eq!(bytes(&merged_dir, file), bytes(&whole_dir, file), "{file}");
    }
    // A shard's own summary covers its trials only.
    let shard_summary: Summary = serde_json::from_slice(&bytes(&dirs[1], "summary.json")).unwrap();
    assert_eq!(shard_summary.trials_run, 51);
    assert_eq!(summary.trials_run, 203);
    assert_eq!(summary.failing.len() as u64, summary.failures);
}

#[test]
fn the_summary_is_what_the_records_say() {
    let c = campaign();
    let records = c.run(Shard::WHOLE, &toy, &quiet);
    let summary = Summary::of(&c, &records);
    let failed: Vec<u64> = records
        .iter()
        .filter(|r| !r.passed)
        .map(|r| r.index)
        .collect();
    assert_eq!(
        summary.failing.iter().map(|f| f.index).collect::<Vec<_>>(),
        failed
    );
    assert!((summary.failure_rate - failed.len() as f64 / 203.0).abs() < 1e-15);
    let tilt = summary.metrics["peak_tilt_deg"];
    assert_eq!(tilt.count, 203);
    assert!(tilt.min <= tilt.p5 && tilt.p5 <= tilt.p50 && tilt.p50 <= tilt.p95);
    assert!(tilt.p95 <= tilt.max && tilt.max > 12.0);
    // Settling time is absent from failed trials, so it counts only the passed.
    let passed = 203 - failed.len() as u64;
    assert_eq!(summary.metrics["settling_time_s"].count, passed);
}

#[test]
fn output_holds_a_histogram_per_metric() {
    let root = Scratch::new("hist");
    let c = campaign();
    write_shard(
        &root.0,
        &c,
        Shard::WHOLE,
        &c.run(Shard::WHOLE, &toy, &quiet),
    )
    .unwrap();
    for metric in ["peak_tilt_deg", "tracking_rms_m", "settling_time_s"] {
        let png = bytes(&root.0, &format!("hist_{metric}.png"));
        assert!(
            png.len() > 5_000 && &png[1..4] == b"PNG",
            "{metric}: {} bytes",
            png.len()
        );
    }
    let lines = fs::read_to_string(root.join("trials.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 203);
    assert_eq!(read_campaign(&root.0).unwrap(), c);
}

#[test]
fn merge_refuses_missing_and_duplicated_shards() {
    let root = Scratch::new("refuse-shards");
    let dirs = run_sharded(&root, &campaign(), 4);
    let missing = merge_error(&[dirs[0].clone(), dirs[2].clone()]);
    assert!(missing.contains("shards missing: 1/4, 3/4"), "{missing}");
    let mut twice = dirs.clone();
    twice.push(dirs[2].clone());
    let duplicate = merge_error(&twice);
    assert!(duplicate.contains("shard 2/4 is in both"), "{duplicate}");
    assert!(merge_error(&Vec::<PathBuf>::new()).contains("no shard directories"));
    let absent = merge_error(&[root.join("nowhere")]);
    assert!(
        absent.contains("nowhere") && absent.contains("shard.json"),
        "{absent}"
    );
}

#[test]
fn merge_refuses_shards_of_other_campaigns_or_splits() {
    let root = Scratch::new("refuse-campaign");
    let c = campaign();
    let dirs = run_sharded(&root, &c, 2);
    let other = |name: &str, change: &dyn Fn(&mut Campaign)| {
        let mut changed = c.clone();
        change(&mut changed);
        let dir = root.join(name);
        let shard = Shard { index: 1, count: 2 };
        write_shard(&dir, &changed, shard, &changed.run(shard, &toy, &quiet)).unwrap();
        merge_error(&[dirs[0].clone(), dir])
    };
    assert!(other("seed", &|c| c.seed = 43).contains("seed 43, not 42"));
    assert!(other("scenario", &|c| c.scenario = "wind".into()).contains("scenario wind"));
    assert!(other("trials", &|c| c.trials = 200).contains("trials 200, not 203"));
    assert!(
        other("duration", &|c| c.duration_s = None)
            .contains("duration the scenario's own, not 20 s")
    );
    let dispersion = other("dispersion", &|c| c.dispersion = Dispersion::none());
    assert!(dispersion.contains("dispersion {}"), "{dispersion}");
    assert!(other("options", &|c| c.options.clear()).contains("options {}"));
    let split = root.join("split");
    let shard = Shard { index: 1, count: 3 };
    write_shard(&split, &c, shard, &c.run(shard, &toy, &quiet)).unwrap();
    let split = merge_error(&[dirs[0].clone(), split]);
    assert!(split.contains("split into 3 shards, not 2"), "{split}");
}

#[test]
fn merge_refuses_a_shard_whose_trials_are_not_its_own() {
    let root = Scratch::new("refuse-trials");
    let dirs = run_sharded(&root, &campaign(), 2);
    let trials = dirs[1].join("trials.jsonl");
    let original = fs::read_to_string(&trials).unwrap();
    let lines: Vec<&str> = original.lines().collect();
    let with = |edited: Vec<&str>| {
        fs::write(&trials, edited.join("\n") + "\n").unwrap();
        merge_error(&dirs)
    };
    let dropped = with(
        lines
            .iter()
            .copied()
            .filter(|l| !l.starts_with(r#"{"index":5,"#))
            .collect(),
    );
    assert!(dropped.contains("shard-1: trials missing: 5"), "{dropped}");
    let twice = with([&lines[..], &lines[2..3]].concat());
    assert!(twice.contains("trial 5 appears twice"), "{twice}");
    let first_shard = fs::read_to_string(dirs[0].join("trials.jsonl")).unwrap();
    let foreign = with([&lines[..], &first_shard.lines().take(1).collect::<Vec<_>>()].concat());
    assert!(
        foreign.contains("trial 0 belongs to shard 0/2, not 1/2"),
        "{foreign}"
    );
    let reseeded = lines[0].replacen(r#""seed":"#, r#""seed":1"#, 1);
    let edited = with([&[reseeded.as_str()], &lines[1..]].concat());
    assert!(edited.contains("trial 1's seed or draw"), "{edited}");
    let garbled = with(vec!["{not json"]);
    assert!(garbled.contains("trials.jsonl line 1"), "{garbled}");
}

#[test]
fn a_trial_replays_from_the_campaign_alone() {
    let c = campaign();
    let records = c.run(Shard::WHOLE, &toy, &quiet);
    for k in [0, 17, 202] {
        let trial = c.trial(k).unwrap();
        let record = &records[k as usize];
        assert_eq!((trial.seed, trial.draw), (record.seed, record.draw));
        let again = toy(&trial);
        assert_eq!(
            (again.passed, &again.metrics),
            (record.passed, &record.metrics)
        );
    }
    let out = c.trial(203).unwrap_err().to_string();
    assert!(
        out.contains("trial 203 is outside the campaign's 0..203"),
        "{out}"
    );
}

#[test]
fn progress_counts_every_trial_and_failure() {
    let c = campaign();
    let seen = Mutex::new(Vec::new());
    let records = c.run(Shard { index: 0, count: 2 }, &toy, &|p| {
        seen.lock().unwrap().push(p)
    });
    let seen = seen.into_inner().unwrap();
    assert_eq!(seen.len(), 102);
    assert!(seen.windows(2).all(|w| w[1].done == w[0].done + 1));
    let last = seen.last().unwrap();
    let failures = records.iter().filter(|r| !r.passed).count() as u64;
    assert_eq!((last.done, last.total, last.failures), (102, 102, failures));
}

#[test]
fn a_panicking_trial_is_a_failure_not_a_crash() {
    let mut c = campaign();
    c.trials = 20;
    let runner = |t: &Trial| {
        assert!(t.index != 7, "diverged at trial {}", t.index);
        toy(t)
    };
    let records = c.run(Shard::WHOLE, &runner, &quiet);
    assert_eq!(records.len(), 20);
    let reason = records[7].reason.as_deref().unwrap();
    assert!(
        !records[7].passed && reason.contains("panicked: diverged at trial 7"),
        "{reason}"
    );
}

#[test]
fn non_finite_metrics_are_left_out() {
    let mut c = campaign();
    c.trials = 3;
    let runner = |_: &Trial| TrialOutcome {
        passed: true,
        reason: None,
        metrics: BTreeMap::from([("a_m".to_string(), f64::NAN), ("b_m".to_string(), 1.0)]),
    };
    let records = c.run(Shard::WHOLE, &runner, &quiet);
    assert!(records.iter().all(|r| r.metrics.keys().eq(["b_m"])));
}
