//! `quadsitl mission validate` and the argument checks of the vehicle subcommands, run as a
//! user runs them: the example plans are valid, a bad file is exit 2 with the line that says
//! where and what, and a bad URL is refused before any socket is opened.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn quadsitl(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadsitl"))
        .args(args)
        .output()
        .expect("run quadsitl")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A fresh directory for this test's files.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "quadsitl-mission-cli-{}-{name}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("missions/examples")
        .join(name)
}

#[test]
fn every_example_plan_is_valid_and_counted() {
    let counts = [
        ("delivery.plan", 3, 0, 0),
        ("fenced.plan", 7, 2, 1),
        ("figure_eight.plan", 12, 0, 0),
        ("identify.plan", 3, 0, 0),
        ("square.plan", 6, 0, 0),
        ("survey.plan", 10, 0, 0),
    ];
    for (name, items, regions, rally) in counts {
        let path = example(name);
        let o = quadsitl(&["mission", "validate", path.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", stderr(&o));
        let want =
            format!("{items} mission items, {regions} fence regions, {rally} rally points: valid");
        assert!(stdout(&o).contains(&want), "{name}: {:?}", stdout(&o));
        assert!(stderr(&o).is_empty(), "{name} warned: {}", stderr(&o));
    }
}

/// Runs `validate` on `text` written as `file`: exit 2 and one line on stderr.
fn refused(file: &str, text: &str) -> String {
    let dir = scratch(file);
    let path = dir.join(file);
    std::fs::write(&path, text).unwrap();
    let o = quadsitl(&["mission", "validate", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{file}: {}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{file}: {err}");
    assert!(
        err.contains(path.to_str().unwrap()),
        "{file} not named: {err}"
    );
    let _ = std::fs::remove_dir_all(dir);
    err
}

#[test]
fn malformed_json_is_exit_2_at_its_line() {
    let square = std::fs::read_to_string(example("square.plan")).unwrap();
    // Cut inside the mission, at the end of line 20 (in its first item).
    let cut: String = square.lines().take(20).collect::<Vec<_>>().join("\n");
    let err = refused("cut.plan", &cut);
    assert!(err.contains("cut.plan:20:"), "{err}");
    assert!(err.contains("malformed JSON"), "{err}");
}

#[test]
fn a_latitude_out_of_range_is_exit_2_naming_the_item() {
    let square = std::fs::read_to_string(example("square.plan")).unwrap();
    assert!(square.contains("47.39810175"));
    let err = refused(
        "far.plan",
        &square.replacen("47.39810175", "97.39810175", 1),
    );
    assert!(err.contains("mission item 1 (NAV_WAYPOINT)"), "{err}");
    assert!(err.contains("latitude 97.39810175"), "{err}");
}

#[test]
fn every_error_of_a_plan_is_listed_where_it_is_then_counted() {
    let square = std::fs::read_to_string(example("square.plan")).unwrap();
    let lon = "8.545594";
    let at = square.rfind(lon).expect("a longitude");
    let mut bad = square.replacen("47.39810175", "97.39810175", 1);
    // And the planned home's longitude, the file's last (the edit before moved nothing).
    let at = at + bad.len() - square.len();
    bad.replace_range(at..at + lon.len(), "208.5459");
    let dir = scratch("two.plan");
    let path = dir.join("two.plan");
    std::fs::write(&path, bad).unwrap();
    let o = quadsitl(&["mission", "validate", path.to_str().unwrap()]);
    let err = stderr(&o);
    println!("{err}");
    assert_eq!(o.status.code(), Some(2), "{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 3, "two errors and the count: {err}");
    let said = |what: &str| lines[..2].iter().any(|l| l.contains(what));
    assert!(
        said("mission item 1 (NAV_WAYPOINT): latitude 97.39810175"),
        "{err}"
    );
    assert!(
        said("planned home at mission.plannedHomePosition: longitude 208.5459"),
        "{err}"
    );
    assert!(lines[2].ends_with("two.plan: 2 errors"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_truncated_wpl_line_is_exit_2_at_its_line() {
    let text = "QGC WPL 110\n\
        0\t1\t0\t16\t0\t0\t0\t0\t47.397742\t8.545594\t488\t1\n\
        1\t0\t3\t22\t0\t0\t0\t0\t47.397742\t8.545594\t10\t1\n\
        2\t0\t3\t16\t0\t0\t0\t0\t47.398742\t8.545594\n";
    let err = refused("cut.waypoints", text);
    assert!(
        err.contains("cut.waypoints:4: truncated line: 10 fields, expected 12"),
        "{err}"
    );
}

#[test]
fn a_whole_wpl_file_is_valid() {
    let dir = scratch("ok");
    let path = dir.join("ok.waypoints");
    std::fs::write(
        &path,
        "QGC WPL 110\n\
         0\t1\t0\t16\t0\t0\t0\t0\t47.397742\t8.545594\t488\t1\n\
         1\t0\t3\t22\t0\t0\t0\t0\t47.397742\t8.545594\t10\t1\n\
         2\t0\t3\t16\t0\t0\t0\t0\t47.398742\t8.545594\t10\t1\n",
    )
    .unwrap();
    let o = quadsitl(&["mission", "validate", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("2 mission items, 0 fence regions, 0 rally points: valid"));
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_missing_file_is_exit_2_naming_it() {
    let o = quadsitl(&["mission", "validate", "/nonexistent/quadsitl.plan"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("/nonexistent/quadsitl.plan: cannot be read"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bad_links_and_timeouts_are_exit_2() {
    for (args, says) in [
        (
            vec!["mission", "clear", "--connect", "serial:/dev/ttyS0"],
            "unknown link",
        ),
        (
            vec!["mission", "clear", "--connect", "udpin:localhost"],
            "is not HOST:PORT",
        ),
        (
            vec!["mission", "clear", "--connect", "tcp:127.0.0.1"],
            "is not HOST:PORT",
        ),
        (vec!["mission", "clear", "--timeout", "0"], "0 < s <= 3600"),
        (
            vec!["mission", "clear", "--timeout", "nan"],
            "0 < s <= 3600",
        ),
        (
            vec!["mission", "clear", "--target-system", "0"],
            "--target-system",
        ),
    ] {
        let o = quadsitl(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
}
