//! Where a swarm's vehicles start: homes on a grid or a ring around the first vehicle's, or
//! read from a file. Offsets are metres north and east on the local tangent plane
//! ([`Geodetic::offset_ned`]); every home keeps the first one's altitude unless the file says.

use std::path::PathBuf;
use std::str::FromStr;

use airframe::frames::Geodetic;
use nalgebra::Vector3;

use crate::cli::Home;

/// The largest spacing accepted, m: a swarm spread wider leaves the tangent plane's accuracy.
const MAX_SPACING_M: f64 = 1000.0;

/// How the homes are laid out.
#[derive(Debug, Clone, PartialEq)]
pub enum Layout {
    /// Rows north, columns east, `spacing_m` apart; as many columns as the square root of
    /// the count, rounded up.
    Grid { spacing_m: f64 },
    /// On a circle, the first vehicle north of its centre, neighbours `spacing_m` apart.
    Ring { spacing_m: f64 },
    /// One `LAT,LON,ALT` a line, in instance order.
    File(PathBuf),
}

impl FromStr for Layout {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (kind, arg) = s
            .split_once(':')
            .ok_or_else(|| format!("{s:?}: expected grid:SPACINGm, ring:SPACINGm or file:PATH"))?;
        let spacing = || {
            let metres = arg.trim().strip_suffix('m').unwrap_or(arg.trim());
            metres
                .parse::<f64>()
                .ok()
                .filter(|m| m.is_finite() && *m > 0.0 && *m <= MAX_SPACING_M)
                .ok_or_else(|| {
                    format!("{s:?}: the spacing is metres, 0 < m ≤ {MAX_SPACING_M} (e.g. 10m)")
                })
        };
        match kind {
            "grid" => Ok(Layout::Grid {
                spacing_m: spacing()?,
            }),
            "ring" => Ok(Layout::Ring {
                spacing_m: spacing()?,
            }),
            "file" if !arg.is_empty() => Ok(Layout::File(PathBuf::from(arg))),
            _ => Err(format!(
                "{s:?}: expected grid:SPACINGm, ring:SPACINGm or file:PATH"
            )),
        }
    }
}

impl Layout {
    /// The `count` homes, the first at `first` for a grid or ring; a file's must hold exactly
    /// `count`. The error names the file and line.
    pub fn homes(&self, first: Geodetic, count: usize) -> Result<Vec<Geodetic>, String> {
        let at = |north_m: f64, east_m: f64| first.offset_ned(&Vector3::new(north_m, east_m, 0.0));
        match self {
            Layout::Grid { spacing_m } => {
                let columns = (count as f64).sqrt().ceil().max(1.0) as usize;
                Ok((0..count)
                    .map(|k| {
                        let (row, column) = (k / columns, k % columns);
                        at(row as f64 * spacing_m, column as f64 * spacing_m)
                    })
                    .collect())
            }
            Layout::Ring { spacing_m } => {
                // Neighbours on a regular polygon of side `spacing_m`, the first at `first`.
                let n = count.max(1) as f64;
                let radius_m = if count < 2 {
                    0.0
                } else {
                    spacing_m / (2.0 * (std::f64::consts::PI / n).sin())
                };
                Ok((0..count)
                    .map(|k| {
                        let angle = 2.0 * std::f64::consts::PI * k as f64 / n;
                        at(radius_m * (angle.cos() - 1.0), radius_m * angle.sin())
                    })
                    .collect())
            }
            Layout::File(path) => read_homes(path, count),
        }
    }
}

fn read_homes(path: &std::path::Path, count: usize) -> Result<Vec<Geodetic>, String> {
    let name = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("--layout {name}: {e}"))?;
    let mut homes = Vec::with_capacity(count);
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let Home(home) = line
            .parse()
            .map_err(|e| format!("--layout {name}:{}: {e}", n + 1))?;
        homes.push(home);
    }
    if homes.len() != count {
        return Err(format!(
            "--layout {name}: {} homes for {count} vehicles (one LAT,LON,ALT line each)",
            homes.len()
        ));
    }
    Ok(homes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use airframe::frames::DEFAULT_HOME;

    fn distance_m(a: &Geodetic, b: &Geodetic) -> f64 {
        a.ned_to(b).norm()
    }

    #[test]
    fn a_grid_has_square_rows_spacing_apart() {
        let homes = Layout::Grid { spacing_m: 10.0 }
            .homes(DEFAULT_HOME, 10)
            .unwrap();
        assert_eq!(homes.len(), 10);
        assert_eq!(homes[0], DEFAULT_HOME);
        // Four columns for ten vehicles: the fifth starts the second row, 10 m north.
        let fifth = DEFAULT_HOME.ned_to(&homes[4]);
        assert!(
            (fifth.x - 10.0).abs() < 1e-6 && fifth.y.abs() < 1e-6,
            "{fifth}"
        );
        let second = DEFAULT_HOME.ned_to(&homes[1]);
        assert!(
            second.x.abs() < 1e-6 && (second.y - 10.0).abs() < 1e-6,
            "{second}"
        );
    }

    #[test]
    fn ring_neighbours_are_spacing_apart() {
        for count in [2, 3, 20, 200] {
            let homes = Layout::Ring { spacing_m: 7.5 }
                .homes(DEFAULT_HOME, count)
                .unwrap();
            assert_eq!(homes[0], DEFAULT_HOME);
            for k in 0..count {
                let d = distance_m(&homes[k], &homes[(k + 1) % count]);
                assert!((d - 7.5).abs() < 1e-3, "{count}: {k}: {d}");
            }
        }
    }

    #[test]
    fn a_file_gives_one_home_a_line_and_names_a_bad_line() {
        let path = std::env::temp_dir().join(format!("quadsitl-layout-{}.txt", std::process::id()));
        std::fs::write(
            &path,
            "# two\n47.1,8.5,400\n\n-35.36,149.16,584 # Canberra\n",
        )
        .unwrap();
        let layout = Layout::File(path.clone());
        let homes = layout.homes(DEFAULT_HOME, 2).unwrap();
        assert_eq!(homes[1].lat_deg, -35.36);
        let e = layout.homes(DEFAULT_HOME, 3).unwrap_err();
        assert!(e.contains("2 homes for 3 vehicles"), "{e}");
        std::fs::write(&path, "47.1,8.5,400\n91,8.5,400\n").unwrap();
        let e = layout.homes(DEFAULT_HOME, 2).unwrap_err();
        assert!(e.contains(":2:") && e.contains("latitude 91"), "{e}");
        let _ = std::fs::remove_file(&path);
    }

    #[test]
    fn a_layout_names_its_kind_and_spacing() {
        assert_eq!(
            "grid:10m".parse::<Layout>(),
            Ok(Layout::Grid { spacing_m: 10.0 })
        );
        assert_eq!(
            "ring:2.5".parse::<Layout>(),
            Ok(Layout::Ring { spacing_m: 2.5 })
        );
        for bad in [
            "grid",
            "grid:0m",
            "grid:-3m",
            "ring:NaNm",
            "star:10m",
            "file:",
        ] {
            assert!(bad.parse::<Layout>().is_err(), "{bad}");
        }
    }
}
