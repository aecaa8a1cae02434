use std::collections::HashSet;

use super::store::defs;
use super::*;

fn store() -> ParamStore {
    ParamStore::default()
}

/// A value in range, different from `v`, whole for an integer parameter, one of its values
/// for an enum with gaps.
fn other_value(info: &ParamInfo, v: f64) -> f64 {
    if let Some(&other) = info.values.iter().find(|&&x| x != v) {
        return other;
    }
    let step = match info.ty {
        ParamType::Int32 => 1.0,
        ParamType::Float => ((info.max - info.min) * 0.25).min(1.0),
    };
    if v + step <= info.max {
        v + step
    } else {
        v - step
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn names_are_px4_shaped_unique_and_at_most_16_chars() {
    let mut seen = HashSet::new();
    for d in defs() {
        let n = d.info.name;
        assert!(!n.is_empty() && n.len() <= 16, "{n}: {} chars", n.len());
        assert!(
            n.bytes()
                .all(|b| b.is_ascii_uppercase() || b.is_ascii_digit() || b == b'_'),
            "{n}"
        );
        assert!(seen.insert(n), "{n} declared twice");
        assert!(!d.info.description.is_empty() && !d.info.description.contains('\n'));
    }
    assert_eq!(seen.len(), store().len());
}

#[test]
fn defaults_come_from_the_structs_and_lie_in_range() {
    let s = store();
    let p = VehicleParams::default();
    for (i, d) in defs().enumerate() {
        let info = &d.info;
        let v = s.get(i).unwrap();
        assert_eq!(v, (d.get)(&p), "{}", info.name);
        assert_eq!(s.default_value(i), Some(v), "{}", info.name);
        assert!(info.min < info.max, "{}", info.name);
        assert!(
            (info.min..=info.max).contains(&v),
            "{} default {v} outside {}..{}",
            info.name,
            info.min,
            info.max
        );
        if !info.values.is_empty() {
            let n = info.name;
            assert!(
                info.values.contains(&v),
                "{n} default {v} is not one of its values"
            );
            assert!(info.values.is_sorted() && info.values.len() > 1, "{n}");
            assert_eq!(info.values.first(), Some(&info.min), "{n}");
            assert_eq!(info.values.last(), Some(&info.max), "{n}");
        }
        if info.ty == ParamType::Int32 {
            assert_eq!(v.fract(), 0.0, "{} default {v} is not whole", info.name);
            assert!(info.min >= f64::from(i32::MIN) && info.max <= f64::from(i32::MAX));
        }
    }
    assert_eq!(s.changed_from_default().count(), 0);
}

#[test]
fn each_parameter_writes_what_it_reads_and_nothing_else() {
    for (i, d) in defs().enumerate() {
        let mut s = store();
        let before: Vec<f64> = (0..s.len()).map(|k| s.get(k).unwrap()).collect();
        let v = other_value(&d.info, before[i]);
        let stored = s.set(d.info.name, v).unwrap();
        assert!(
            close(stored, v),
            "{}: set {v}, stored {stored}",
            d.info.name
        );
        for (k, &b) in before.iter().enumerate() {
            let now = s.get(k).unwrap();
            assert_eq!(now == b, k != i, "setting {} moved #{k}", d.info.name);
        }
        let changed: Vec<_> = s.changed_from_default().collect();
        assert_eq!(changed.len(), 1);
        assert_eq!(changed[0].0, d.info.name);
    }
}

/// `Name { a: 1.0, b: Baro }` → [("a", "1.0"), ("b", "Baro")]: the struct's fields, so the
/// next test sees a field added without a parameter.
fn fields(debug: &str) -> Vec<(String, String)> {
    let inner = &debug[debug.find('{').unwrap() + 1..debug.rfind('}').unwrap()];
    inner
        .split(", ")
        .map(|kv| {
            let (k, v) = kv.split_once(": ").unwrap();
            (k.trim().to_string(), v.trim().to_string())
        })
        .collect()
}

fn leaf_fields(p: &VehicleParams) -> Vec<(String, String)> {
    [
        format!("{:?}", p.flight.ekf),
        format!("{:?}", p.flight.control),
        format!("{:?}", p.commander),
        format!("{:?}", p.navigator),
        format!("{:?}", p.system),
    ]
    .iter()
    .enumerate()
    .flat_map(|(g, s)| {
        fields(s)
            .into_iter()
            .map(move |(k, v)| (format!("{g}.{k}"), v))
    })
    .collect()
}

#[test]
fn every_struct_field_is_a_parameter() {
    let mut s = store();
    for (i, d) in defs().enumerate() {
        let v = other_value(&d.info, s.get(i).unwrap());
        s.set(d.info.name, v).unwrap();
    }
    let before = leaf_fields(&VehicleParams::default());
    let after = leaf_fields(s.params());
    assert_eq!(before.len(), after.len());
    for ((k, b), (_, a)) in before.iter().zip(&after) {
        assert_ne!(a, b, "field {k} is not reachable through any parameter");
    }
    assert_eq!(s.changed_from_default().count(), s.len());
}

#[test]
fn refusals_keep_the_old_value() {
    let mut s = store();
    let i = s.index_of("MPC_XY_VEL_MAX").unwrap();
    let old = s.get(i).unwrap();
    assert_eq!(
        s.set("NO_SUCH_PARAM", 1.0),
        Err(ParamError::Unknown("NO_SUCH_PARAM".into()))
    );
    assert!(matches!(
        s.set("MPC_XY_VEL_MAX", f64::NAN),
        Err(ParamError::NotFinite { .. })
    ));
    assert!(matches!(
        s.set("MPC_XY_VEL_MAX", f64::INFINITY),
        Err(ParamError::NotFinite { .. })
    ));
    let e = s.set("MPC_XY_VEL_MAX", 25.0).unwrap_err();
    assert_eq!(e.to_string(), "MPC_XY_VEL_MAX: 25 outside 0..20");
    assert_eq!(s.get(i), Some(old));
    let e = s.set("NAV_DLL_ACT", 1.5).unwrap_err();
    assert_eq!(e.to_string(), "NAV_DLL_ACT: 1.5 is not a whole number");
    assert_eq!(s.params().commander.nav_dll_act, 0);
    // PX4 retired COM_LOW_BAT_ACT 1 (return mode); the values either side are taken.
    let e = s.set("COM_LOW_BAT_ACT", 1.0).unwrap_err();
    assert_eq!(e.to_string(), "COM_LOW_BAT_ACT: 1 is not one of 0, 2, 3");
    assert_eq!(s.params().commander.com_low_bat_act, 3);
    for v in [0.0, 2.0, 3.0] {
        assert_eq!(s.set("COM_LOW_BAT_ACT", v), Ok(v));
    }
}

#[test]
fn typed_fields_follow_their_parameters() {
    let mut s = store();
    assert_eq!(s.set("EKF2_HGT_REF", 1.0), Ok(1.0));
    assert_eq!(
        s.params().flight.ekf.hgt_ref,
        crate::estimator::HeightRef::Gps
    );
    assert_eq!(s.set("EKF2_REQ_NSATS", 9.0), Ok(9.0));
    assert_eq!(s.params().flight.ekf.req_nsats, 9);
    assert_eq!(s.set("EKF2_NOAID_TOUT", 2_500_000.0), Ok(2_500_000.0));
    assert_eq!(s.params().flight.ekf.noaid_tout_s, 2.5);
    s.set("EKF2_GRAV_NOISE", 0.5).unwrap();
    assert!(close(s.params().flight.ekf.grav_noise, 0.5 * 9.80665));
    assert_eq!(s.set("MPC_XY_VEL_MAX", 8.0), Ok(8.0));
    assert_eq!(s.params().flight.control.mpc_xy_vel_max, 8.0);
    assert_eq!(s.params().navigator.mpc_xy_vel_max, 8.0);
    // Angles stay in degrees, as PX4 declares them.
    assert_eq!(s.set("MPC_TILTMAX_AIR", 30.0), Ok(30.0));
    assert_eq!(s.params().flight.control.mpc_tiltmax_air, 30.0);
    assert_eq!(
        s.changed_from_default().map(|(n, _)| n).collect::<Vec<_>>(),
        [
            "EKF2_HGT_REF",
            "EKF2_GRAV_NOISE",
            "EKF2_REQ_NSATS",
            "EKF2_NOAID_TOUT",
            "MPC_XY_VEL_MAX",
            "MPC_TILTMAX_AIR"
        ]
    );
}

#[test]
fn a_float_written_back_through_f32_stays_default() {
    let mut s = store();
    let i = s.index_of("EKF2_GRAV_NOISE").unwrap();
    let wire = s.get(i).unwrap() as f32;
    s.set_index(i, f64::from(wire)).unwrap();
    assert_eq!(s.changed_from_default().count(), 0);
}

#[test]
fn index_and_name_agree() {
    let s = store();
    for i in 0..s.len() {
        assert_eq!(s.index_of(s.info(i).unwrap().name), Some(i));
    }
    assert_eq!(s.info(s.len()), None);
    assert_eq!(s.get(s.len()), None);
    assert_eq!(s.index_of("mpc_xy_vel_max"), None);
}

#[test]
fn a_value_for_this_run_is_not_what_is_persisted() {
    let mut s = store();
    s.set("MPC_XY_VEL_MAX", 8.0).unwrap();
    s.set_for_run("MPC_XY_VEL_MAX", 10.0).unwrap();
    s.set_for_run("MPC_XY_VEL_MAX", 11.0).unwrap();
    s.set_for_run("EKF2_GPS_DELAY", 0.0).unwrap();
    assert_eq!(s.params().flight.control.mpc_xy_vel_max, 11.0);
    assert_eq!(s.params().flight.ekf.gps_delay_ms, 0.0);
    let persisted: Vec<_> = s.changed_from_default().collect();
    assert_eq!(persisted, [("MPC_XY_VEL_MAX", 8.0)]);
    // A refused value for this run changes nothing.
    assert!(s.set_for_run("MPC_XY_VEL_MAX", 99.0).is_err());
    assert_eq!(s.changed_from_default().collect::<Vec<_>>(), persisted);
    // An ordinary set (a ground station's) is persisted again.
    s.set("MPC_XY_VEL_MAX", 9.0).unwrap();
    assert_eq!(
        s.changed_from_default().collect::<Vec<_>>(),
        [("MPC_XY_VEL_MAX", 9.0)]
    );
}

#[test]
fn an_airframe_file_sets_its_own_defaults() {
    let hexa = airframe::resolve("hexa-x").unwrap().airframe;
    let s = ParamStore::for_airframe(&hexa).unwrap();
    let p = s.index_of("MC_ROLLRATE_P").unwrap();
    assert_eq!((s.get(p), s.default_value(p)), (Some(0.25), Some(0.25)));
    assert_eq!(s.params().flight.control.mc_pitchrate_d, 0.006);
    // What the file does not name keeps the structs' default; nothing differs from default.
    assert_eq!(s.params().flight.control.mc_yawrate_p, 0.2);
    assert_eq!(s.changed_from_default().count(), 0);
    // quad-x names none; its model sets the drag terms, within 1 % of the structs' values
    // (which are quad-x's, rounded), and nothing else.
    let quad = VehicleParams::for_airframe(&airframe::quad_x()).unwrap();
    let k = quad.flight.ekf.mcoef;
    assert!(
        (k / 0.45 - 1.0).abs() < 0.01,
        "quad-x's drag deceleration {k}"
    );
    let mut control = VehicleParams::default().flight.control;
    control.mpc_xy_vel_ff = k;
    assert_eq!(quad.flight.control, control);
    // hexa-x's, from its file: (linear drag + rotor drag at hover) / mass.
    let af = &hexa;
    let expect = af.hover_horizontal_drag_n_per_mps(1.0) / af.mass_kg;
    assert_eq!(s.params().flight.ekf.mcoef, expect);
    assert_eq!(s.params().flight.control.mpc_xy_vel_ff, expect);
    // A name the table lacks or a value out of its range is refused.
    let mut bad = hexa.clone();
    bad.param_defaults.push(("MC_NO_SUCH".into(), 1.0));
    assert!(matches!(
        ParamStore::for_airframe(&bad),
        Err(ParamError::Unknown(_))
    ));
    bad.param_defaults = vec![("MC_ROLLRATE_P".into(), 9.0)];
    assert!(matches!(
        ParamStore::for_airframe(&bad),
        Err(ParamError::OutOfRange { .. })
    ));
}
