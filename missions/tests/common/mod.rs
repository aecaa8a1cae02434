//! What the file tests share: the golden files and plans compared as written.

#![allow(dead_code)]

use missions::{LatLon, Plan, Warning, read_text};

pub const HOME: LatLon = LatLon {
    lat_deg: 47.397742,
    lon_deg: 8.545594,
};

/// A file under `tests/data/` (or, with a `../examples/` prefix, an example).
pub fn data(name: &str) -> String {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The examples, by file name.
pub fn examples() -> Vec<(String, String)> {
    let dir = format!("{}/examples", env!("CARGO_MANIFEST_DIR"));
    let mut out: Vec<(String, String)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{dir}: {e}"))
        .map(|entry| {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&path).unwrap())
        })
        .collect();
    out.sort();
    out
}

/// The plan in a file that must be valid.
pub fn read_ok(text: &str, name: &str) -> (Plan, Vec<Warning>) {
    read_text(text, name).unwrap_or_else(|e| panic!("{e}"))
}

/// Plans are equal when every number is (NaN in a payload parameter equal to NaN): compared
/// as Rust prints them.
pub fn assert_same(a: &Plan, b: &Plan, what: &str) {
    assert_eq!(format!("{a:?}"), format!("{b:?}"), "{what}");
}

/// North and east of home, m.
pub fn ne(lat_deg: f64, lon_deg: f64) -> (f64, f64) {
    LatLon { lat_deg, lon_deg }.ne_from(&HOME)
}
