//! `quadsitl montecarlo` as a user runs it: the real executable, its files, its exit codes.
//! Campaigns are a few short trials, so the file runs in seconds: every figure asserted
//! is one a broken campaign would get wrong (a count, a byte-for-byte summary, a replayed
//! metric, an exit code and the line naming the bad input).

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::TempPath;
use serde_json::Value;

fn quadsitl_in(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_quadsitl"));
    cmd.args(args).current_dir(dir);
    // The scheduler's variables of the machine running the tests must not pick a shard.
    for var in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_STEP",
        "JOB_COMPLETION_INDEX",
    ] {
        cmd.env_remove(var);
    }
    cmd.envs(env.iter().copied());
    cmd.output().expect("quadsitl runs")
}

/// A scratch directory of the test's own.
fn scratch(what: &str) -> TempPath {
    let dir = TempPath::new(what);
    std::fs::create_dir_all(dir.path()).expect("scratch dir");
    dir
}

fn code(out: &Output) -> i32 {
    out.status.code().expect("exited, not killed")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("JSON")
}

fn trials(dir: &Path) -> Vec<Value> {
    std::fs::read_to_string(dir.join("trials.jsonl"))
        .expect("trials.jsonl")
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect()
}

/// Four 8 s hovers from 10 m on dispersed plants (the default dispersion and sensors).
const HOVER: [&str; 8] = [
    "--trials",
    "4",
    "--scenario",
    "hover",
    "--duration",
    "8",
    "--seed",
    "7",
];

#[test]
fn a_small_campaign_writes_its_files_and_replays_a_trial_bit_for_bit() {
    let dir = scratch("mc-small");
    let mut args = vec!["montecarlo"];
    args.extend(HOVER);
    args.extend(["--out", "run"]);
    let out = quadsitl_in(dir.path(), &args, &[]);
    assert_eq!(code(&out), 0, "{}{}", stdout(&out), stderr(&out));
    assert!(
        stdout(&out).contains("4 trials, 0 failed"),
        "{}",
        stdout(&out)
    );
    let run = dir.path().join("run");
    let records = trials(&run);
    assert_eq!(records.len(), 4);
    for (k, r) in records.iter().enumerate() {
        assert_eq!(r["index"], k as u64);
        assert_eq!(r["passed"], true, "{r}");
        let hold = r["metrics"]["hold_error_max_m"]
            .as_f64()
            .expect("hold error");
        assert!(hold > 0.0 && hold < 1.0, "trial {k}: {hold} m");
        // The default dispersion: mass ±15 % (1σ, truncated at 2σ).
        let mass = r["draw"]["mass_factor"].as_f64().unwrap();
        assert!((0.7..=1.3).contains(&mass) && mass != 1.0, "mass ×{mass}");
    }
    let summary = json(&run.join("summary.json"));
    assert_eq!(summary["trials_run"], 4);
    assert_eq!(summary["failures"], 0);
    assert_eq!(summary["campaign"]["scenario"], "hover");
    assert_eq!(summary["campaign"]["options"]["sensors"], "default");
    let hold = &summary["metrics"]["hold_error_max_m"];
    assert_eq!(hold["count"], 4);
    assert!(hold["max"].as_f64().unwrap() < 1.0);
    assert_eq!(json(&run.join("shard.json"))["shard"]["count"], 1);
    for metric in ["hold_error_max_m", "tracking_rms_m", "peak_tilt_deg"] {
        let png = std::fs::read(run.join(format!("hist_{metric}.png"))).expect("a histogram");
        assert_eq!(&png[..4], b"\x89PNG", "{metric}");
    }

    // Trial 2 again, with its log: the same record, to the last bit of every metric.
    let out = quadsitl_in(
        dir.path(),
        &[
            "montecarlo",
            "--replay",
            "2",
            "--out",
            "run",
            "--log",
            "logs",
        ],
        &[],
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let replayed: Value = serde_json::from_str(stdout(&out).trim()).expect("one JSON line");
    assert_eq!(replayed, records[2]);
    let logs: Vec<_> = std::fs::read_dir(dir.path().join("logs"))
        .expect("the log dir")
        .map(|e| e.unwrap().path())
        .collect();
    assert!(
        logs.iter()
            .any(|p| p.extension().is_some_and(|e| e == "ulg")
                && std::fs::metadata(p).unwrap().len() > 100_000),
        "a ULog of the trial: {logs:?}"
    );
}

/// A hover that loses a motor 2 s after it is let go cannot hold: it lands. Every trial
/// fails, exit 1, each listed with its reason.
#[test]
fn a_campaign_that_cannot_pass_exits_1_and_lists_its_failing_trials() {
    let dir = scratch("mc-failing");
    let out = quadsitl_in(
        dir.path(),
        &[
            "montecarlo",
            "--trials",
            "3",
            "--scenario",
            "hover",
            "--duration",
            "8",
            "--fault",
            "motor1-off@7",
            "--out",
            "run",
        ],
        &[],
    );
    assert_eq!(code(&out), 1, "{}{}", stdout(&out), stderr(&out));
    let text = stdout(&out);
    assert!(text.contains("3 trials, 3 failed"), "{text}");
    for k in 0..3 {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("failed: trial {k} ")))
            .unwrap_or_else(|| panic!("trial {k} listed: {text}"));
        assert!(line.contains("left the hold"), "{line}");
    }
    let summary = json(&dir.path().join("run/summary.json"));
    assert_eq!(summary["failures"], 3);
    assert_eq!(summary["failing"].as_array().unwrap().len(), 3);
    assert_eq!(summary["campaign"]["options"]["faults"], "motor1-off@7");
}

/// Bad input: exit 2 and one line naming what is wrong, before any trial flies.
#[test]
fn bad_input_is_refused_in_one_line_naming_it() {
    let dir = scratch("mc-refusals");
    let cases: [(&[&str], &str); 6] = [
        (&["--disperse", "thrust=0.1"], "unknown parameter 'thrust'"),
        (
            &["--disperse", "mass=-0.1"],
            "--disperse mass=-0.1: σ is negative",
        ),
        (
            &["--shard", "4/4"],
            "--shard '4/4': index 4 is not below the count 4",
        ),
        (&["--scenario", "orbit"], "--scenario 'orbit': unknown"),
        (&["--scenario", "mission:nowhere.plan"], "nowhere.plan"),
        (&["--fault", "motor9-off@3"], "motor9-off@3"),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["montecarlo", "--trials", "2"];
        if !extra.contains(&"--scenario") {
            args.extend(["--scenario", "hover"]);
        }
        args.extend(extra);
        args.extend(["--out", "run"]);
        let out = quadsitl_in(dir.path(), &args, &[]);
        let err = stderr(&out);
        assert_eq!(code(&out), 2, "{extra:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{extra:?}: one line: {err}");
        assert!(err.contains(expected), "{extra:?}: {err}");
        assert!(!dir.path().join("run").exists(), "{extra:?}: nothing flown");
    }
}

/// Shards picked by the flag, by a Slurm array's and by a Kubernetes Indexed Job's
/// environment merge into exactly the unsharded run's summary; merge refuses a shard missing
/// and a shard given twice, naming it.
#[test]
fn shards_merge_into_the_unsharded_summary_and_merge_refuses_what_is_not_one_campaign() {
    let dir = scratch("mc-merge");
    let run = |out: &str, extra: &[&str], env: &[(&str, &str)]| {
        let mut args = vec!["montecarlo"];
        args.extend(HOVER);
        args.extend(extra);
        args.extend(["--out", out]);
        let o = quadsitl_in(dir.path(), &args, env);
        assert_eq!(code(&o), 0, "{out}: {}", stderr(&o));
    };
    run("whole", &[], &[]);
    run("s0", &["--shard", "0/3"], &[]);
    run(
        "s1",
        &[],
        &[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ],
    );
    run("s2", &["--shards", "3"], &[("JOB_COMPLETION_INDEX", "2")]);
    for (shard, index) in [("s1", 1), ("s2", 2)] {
        assert_eq!(
            json(&dir.path().join(shard).join("shard.json"))["shard"]["index"],
            index
        );
    }
    let merge = |args: &[&str]| {
        let mut all = vec!["montecarlo", "merge"];
        all.extend(args);
        quadsitl_in(dir.path(), &all, &[])
    };
    let out = merge(&["s2", "s0", "s1", "--out", "merged"]);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let whole = std::fs::read(dir.path().join("whole/summary.json")).unwrap();
    let merged = std::fs::read(dir.path().join("merged/summary.json")).unwrap();
    assert_eq!(
        String::from_utf8(merged).unwrap(),
        String::from_utf8(whole).unwrap()
    );

    let out = merge(&["s0", "s1", "--out", "nope"]);
    assert_eq!(code(&out), 2);
    assert!(
        stderr(&out).contains("shards missing: 2/3"),
        "{}",
        stderr(&out)
    );
    let out = merge(&["s0", "s1", "s1", "--out", "nope"]);
    assert_eq!(code(&out), 2);
    assert!(
        stderr(&out).contains("shard 1/3 is in both s1 and s1"),
        "{}",
        stderr(&out)
    );
    assert_eq!(stderr(&out).lines().count(), 1);
}

/// Four shards run by GNU parallel, merged: exactly the unsharded summary.
#[test]
fn four_shards_run_by_gnu_parallel_merge_into_the_unsharded_summary() {
    let found = Command::new("parallel").arg("--version").output();
    assert!(
        found.is_ok_and(|o| o.status.success()),
        "GNU parallel is not installed: apt-get install -y parallel"
    );
    let dir = scratch("mc-parallel");
    let exe = env!("CARGO_BIN_EXE_quadsitl");
    // HOVER's campaign with eight trials, two to a shard.
    let campaign = "--trials 8 --scenario hover --duration 8 --seed 7";
    let whole = quadsitl_in(
        dir.path(),
        &[
            &["montecarlo"][..],
            &campaign.split(' ').collect::<Vec<_>>(),
            &["--out", "whole"],
        ]
        .concat(),
        &[],
    );
    assert_eq!(code(&whole), 0, "{}", stderr(&whole));
    let out = Command::new("parallel")
        .current_dir(dir.path())
        .args(["--will-cite", "--halt", "now,fail=1"])
        .arg(format!(
            "{exe} montecarlo {campaign} --shard {{}}/4 --out shard-{{}}"
        ))
        .args([":::", "0", "1", "2", "3"])
        .output()
        .expect("parallel runs");
    assert!(out.status.success(), "{}", stderr(&out));
    let merged = quadsitl_in(
        dir.path(),
        &[
            "montecarlo",
            "merge",
            "shard-0",
            "shard-1",
            "shard-2",
            "shard-3",
            "--out",
            "merged",
        ],
        &[],
    );
    assert_eq!(code(&merged), 0, "{}", stderr(&merged));
    let read = |d: &str| std::fs::read_to_string(dir.path().join(d).join("summary.json")).unwrap();
    assert_eq!(read("merged"), read("whole"));
    assert_eq!(
        json(&dir.path().join("merged/summary.json"))["trials_run"],
        8
    );
}

/// One nominal (undispersed) trial of each scenario passes its criteria.
#[test]
fn one_nominal_trial_of_each_scenario_passes() {
    let dir = scratch("mc-nominal");
    let plan = format!(
        "mission:{}/missions/examples/delivery.plan",
        env!("CARGO_MANIFEST_DIR")
    );
    for scenario in [
        "hover",
        "step",
        "attitude-recovery",
        plan.as_str(),
        "motor-failure",
        "gps-loss",
        "wind",
    ] {
        let out = quadsitl_in(
            dir.path(),
            &[
                "montecarlo",
                "--trials",
                "1",
                "--scenario",
                scenario,
                "--disperse",
                "none",
                "--out",
                "run",
            ],
            &[],
        );
        assert_eq!(
            code(&out),
            0,
            "{scenario}: {}{}",
            stdout(&out),
            stderr(&out)
        );
        let r = &trials(&dir.path().join("run"))[0];
        println!("{scenario}: {}", r["metrics"]);
        assert_eq!(r["passed"], true, "{scenario}: {r}");
        assert!(
            !r["metrics"].as_object().unwrap().is_empty(),
            "{scenario}: figures"
        );
    }
}

/// The command lines of the README's "Monte Carlo campaigns" and "On a cluster" sections,
/// exactly as written there (their `sh` blocks), in order.
fn readme_commands() -> Vec<String> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("README.md");
    let section = readme
        .split("## Monte Carlo campaigns")
        .nth(1)
        .expect("a Monte Carlo section")
        .split("\n## ")
        .next()
        .unwrap_or_default();
    let mut lines = Vec::new();
    for block in section.split("```sh\n").skip(1) {
        let body = block.split("```").next().unwrap_or_default();
        lines.extend(
            body.lines()
                .filter(|l| !l.trim().is_empty())
                .map(str::to_owned),
        );
    }
    lines
}

/// The README's commands run as written (by bash, `quadsitl` on the PATH), each exiting 0;
/// every merge gives exactly the unsharded summary.
#[test]
fn the_readme_commands_run_as_written() {
    let dir = scratch("mc-readme");
    let bin = Path::new(env!("CARGO_BIN_EXE_quadsitl")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let commands = readme_commands();
    assert_eq!(commands.len(), 11, "{commands:?}");
    for line in &commands {
        let out = Command::new("bash")
            .args(["-c", line])
            .current_dir(dir.path())
            .env("PATH", &path)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("SLURM_ARRAY_TASK_COUNT")
            .env_remove("JOB_COMPLETION_INDEX")
            .output()
            .expect("bash runs");
        assert_eq!(code(&out), 0, "{line}: {}{}", stdout(&out), stderr(&out));
    }
    let summary = |d: &str| std::fs::read_to_string(dir.path().join(d).join("summary.json"));
    let whole = summary("mc-hover").unwrap();
    for merged in ["mc-hover-merged", "mc-hover-parallel", "mc-cluster"] {
        assert_eq!(summary(merged).unwrap(), whole, "{merged}");
    }
    assert!(dir.path().join("mc-logs").read_dir().unwrap().count() > 0);
}
