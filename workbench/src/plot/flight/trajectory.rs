//! `trajectory_3d.png`: the path flown in 3-D (north, east, up), estimate and truth, with
//! the mission's waypoints and home marked. Waypoints are logged geodetic
//! (`navigator_mission_item`, one row per item) and are put in the local frame through its
//! origin (`vehicle_local_position.ref_lat/ref_lon/ref_alt`).

use super::figure::{Figure, Marks, Path3d, Role, Track};
use super::frames::local_ned;
use super::series::Series;
use super::topics::{Topics, fields, last_finite};

const ESTIMATE: &str = "vehicle_local_position";

/// North, east and up (−down) series under `names`, from the rows where all three are
/// finite, so the three stay point for point.
fn rows(t_s: Vec<f64>, [n, e, d]: [Vec<f64>; 3], names: [String; 3]) -> [Series; 3] {
    let keep: Vec<usize> = (0..t_s.len())
        .filter(|&i| n[i].is_finite() && e[i].is_finite() && d[i].is_finite())
        .collect();
    let pick = |v: &[f64], sign: f64| keep.iter().map(|&i| sign * v[i]).collect::<Vec<_>>();
    let t: Vec<f64> = pick(&t_s, 1.0);
    let [n_name, e_name, u_name] = names;
    [
        Series::derived(n_name, t.clone(), pick(&n, 1.0)),
        Series::derived(e_name, t.clone(), pick(&e, 1.0)),
        Series::derived(u_name, t, pick(&d, -1.0)),
    ]
}

/// A local-position topic's x, y and −z: x and y keep their raw names, up is `<up_name>`.
fn local(src: &dyn Topics, topic: &str, up_name: &str) -> Option<[Series; 3]> {
    let (t_s, ned) = fields(src, topic, ["x", "y", "z"])?;
    let names = [
        format!("{topic}.x"),
        format!("{topic}.y"),
        up_name.to_string(),
    ];
    Some(rows(t_s, ned, names)).filter(|s| !s[0].is_empty())
}

/// The mission items in the local frame, as `waypoint_north_m`, `waypoint_east_m`,
/// `waypoint_up_m` on the items' log times.
fn waypoints(src: &dyn Topics) -> Option<[Series; 3]> {
    let origin = ["ref_lat", "ref_lon", "ref_alt"].map(|f| last_finite(src, ESTIMATE, f));
    let [Some(lat0), Some(lon0), Some(alt0)] = origin else {
        return None;
    };
    let (t_s, [lat, lon, alt]) = fields(
        src,
        "navigator_mission_item",
        ["latitude", "longitude", "altitude"],
    )?;
    let ned: Vec<[f64; 3]> = (0..t_s.len())
        .map(|i| local_ned([lat0, lon0, alt0], [lat[i], lon[i], alt[i]]))
        .collect();
    let axis = |k: usize| ned.iter().map(|p| p[k]).collect::<Vec<_>>();
    let names = ["north", "east", "up"].map(|a| format!("waypoint_{a}_m"));
    Some(rows(t_s, [axis(0), axis(1), axis(2)], names)).filter(|s| !s[0].is_empty())
}

/// The 3-D path, or why it cannot be drawn.
pub fn figure(src: &dyn Topics) -> Result<Figure, String> {
    let mut tracks = Vec::new();
    if let Some(ned_up) = local(src, ESTIMATE, "altitude_m") {
        tracks.push(Track {
            ned_up,
            legend: "estimate".into(),
            role: Role::Estimate,
        });
    }
    let truth = "vehicle_local_position_groundtruth";
    if let Some(ned_up) = local(src, truth, "altitude_truth_m") {
        tracks.push(Track {
            ned_up,
            legend: "truth".into(),
            role: Role::Truth,
        });
    }
    if tracks.is_empty() {
        return Err(format!("no {ESTIMATE} or {truth} x, y, z samples"));
    }
    let mut marks = Vec::new();
    if let Some(ned_up) = waypoints(src) {
        marks.push(Marks {
            ned_up,
            legend: "waypoints".into(),
            numbered: true,
        });
    }
    if let Some(ned_up) = local(src, "home_position", "home_up_m") {
        marks.push(Marks {
            ned_up,
            legend: "home".into(),
            numbered: false,
        });
    }
    Ok(Figure::Path3d(Path3d {
        title: "Trajectory (north, east, up)".into(),
        tracks,
        marks,
    }))
}
