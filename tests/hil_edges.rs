//! The two HIL edges agree: what the plant edge puts in HIL_SENSOR / HIL_GPS is what the
//! autopilot edge takes out, in SI units, group by group.

use nalgebra::Vector3;
use quadsitl::{autopilot_edge, plant_edge};
use sim_plant::sensors::{SensorConfig, SensorPreset};
use sim_plant::{Plant, PlantConfig};

#[test]
fn sensor_frames_cross_the_hil_link_unchanged() {
    let mut c = PlantConfig::new(airframe::quad_x());
    c.sensors = SensorConfig::preset(SensorPreset::Default);
    let x = Plant::hovering_state(&c, Vector3::new(3.0, -2.0, -15.0));
    let mut p = Plant::new(c, x);
    let (mut baro, mut mag, mut gps) = (0, 0, 0);
    for frame in 0..500u64 {
        p.advance_to(frame * 4000);
        let s = p.sample_sensors();
        let gps_msg = s.gps.as_ref().map(|f| plant_edge::hil_gps(f, s.time_us));
        let input = autopilot_edge::sensor_input(&plant_edge::hil_sensor(&s), gps_msg.as_ref());
        assert_eq!(input.imu.time_us, s.time_us);
        let close =
            |a: Vector3<f64>, b: Vector3<f64>, tol: f64| (a - b).norm() <= tol * (1.0 + b.norm());
        assert!(close(
            input.imu.accel_mps2.unwrap(),
            s.accel_mps2.unwrap(),
            1e-6
        ));
        assert!(close(
            input.imu.gyro_radps.unwrap(),
            s.gyro_radps.unwrap(),
            1e-6
        ));
        assert_eq!(input.mag.is_some(), s.mag_gauss.is_some());
        if let (Some(a), Some(b)) = (input.mag, s.mag_gauss) {
            assert!(close(a.field_gauss, b, 1e-6));
            mag += 1;
        }
        assert_eq!(input.baro.is_some(), s.baro.is_some());
        if let (Some(a), Some(b)) = (input.baro, s.baro) {
            assert!((a.pressure_pa - b.abs_pressure_hpa * 100.0).abs() < 0.01);
            assert!((a.pressure_alt_m - b.pressure_alt_m).abs() < 1e-3);
            baro += 1;
        }
        assert_eq!(input.gps.is_some(), s.gps.is_some());
        if let (Some(a), Some(b)) = (input.gps, s.gps) {
            // 1e-7° is 1.1 cm; altitude in mm, velocity in cm/s.
            assert!((a.lat_deg - b.lat_deg).abs() < 1e-7 && (a.lon_deg - b.lon_deg).abs() < 1e-7);
            assert!((a.alt_amsl_m - b.alt_amsl_m).abs() < 1e-3);
            assert!((a.vel_ned_mps - b.vel_ned_mps).norm() < 0.01);
            assert!((a.eph_m - b.eph_m).abs() < 0.01 && a.fix_type == 3);
            gps += 1;
        }
    }
    // Two simulated seconds at 250 Hz: baro and mag at 50 Hz, GPS at 10 Hz after its latency.
    println!("baro {baro}, mag {mag}, gps {gps} samples in 2 s");
    assert_eq!((baro, mag), (100, 100));
    assert!((19..=20).contains(&gps));
}
