//! Replays a vector set through the autopilot's own controller code, from each loop's initial
//! state, and checks every output and every state value bit for bit.

use autopilot::control::{
    Allocator, AttitudeController, ControlParams, PositionController, RateController, Saturation,
    TrajectorySetpoint,
};
use autopilot::params::ParamStore;
use nalgebra::{Quaternion, UnitQuaternion, Vector2, Vector3};
use workbench::vectors::{Header, Table};

/// The controllers' parameters as the header gives them, over the airframe's defaults.
pub fn control_params(header: &Header, airframe: &airframe::Airframe) -> ControlParams {
    let mut store = ParamStore::for_airframe(airframe).expect("the airframe's parameters");
    for (name, value) in &header.parameters {
        let stored = store
            .set(name, *value)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(stored.to_bits(), value.to_bits(), "{name} stored as given");
    }
    store.params().flight.control
}

/// One row of a table, read by column name.
pub struct Row<'a> {
    pub table: &'a Table,
    pub k: usize,
}

impl Row<'_> {
    pub fn get(&self, name: &str) -> f64 {
        self.table.value(self.k, name)
    }

    pub fn flag(&self, name: &str) -> bool {
        self.get(name) != 0.0
    }

    /// `{prefix}_{x,y,z}{suffix}` (or n, e, d).
    pub fn vec3(&self, prefix: &str, axes: [&str; 3], suffix: &str) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.get(&format!("{prefix}_{}{suffix}", axes[i])))
    }

    pub fn body(&self, prefix: &str, suffix: &str) -> Vector3<f64> {
        self.vec3(prefix, ["x", "y", "z"], suffix)
    }

    pub fn ned(&self, prefix: &str, suffix: &str) -> Vector3<f64> {
        self.vec3(prefix, ["n", "e", "d"], suffix)
    }

    /// A recorded unit quaternion, taken exactly as written (no renormalization).
    pub fn quaternion(&self, prefix: &str) -> UnitQuaternion<f64> {
        let c = |a: &str| self.get(&format!("{prefix}_{a}"));
        UnitQuaternion::new_unchecked(Quaternion::new(c("w"), c("x"), c("y"), c("z")))
    }

    pub fn flags(&self, prefix: &str) -> [bool; 3] {
        ["x", "y", "z"].map(|a| self.flag(&format!("{prefix}_{a}")))
    }
}

/// Counts the values checked and fails on the first that differs in any bit (NaN matches
/// NaN: the format keeps only that a value is not a number).
#[derive(Default)]
pub struct Bits {
    pub checked: usize,
}

impl Bits {
    pub fn same(&mut self, got: &[f64], want: &[f64], table: &str, k: usize, what: &str) {
        assert_eq!(got.len(), want.len());
        for (i, (g, w)) in got.iter().zip(want).enumerate() {
            assert!(
                g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan()),
                "{table} row {k}, {what}[{i}]: replayed {g:e}, recorded {w:e}"
            );
            self.checked += 1;
        }
    }
}

fn quat(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// The rate loop: gyro, setpoint, dt and the previous allocation's report in; torque,
/// integrator and filtered derivative out.
pub fn rate(t: &Table, params: &ControlParams, bits: &mut Bits) {
    let mut c = RateController::new(params);
    for k in 0..t.rows.len() {
        let r = Row { table: t, k };
        let saturation = Saturation {
            torque_positive: r.flags("sat_pos"),
            torque_negative: r.flags("sat_neg"),
            unallocated_torque_norm: r.body("unallocated", "_norm"),
            ..Saturation::default()
        };
        let torque = c.update(
            r.body("gyro", "_radps"),
            r.body("rate_sp", "_radps"),
            r.get("dt_s"),
            &saturation,
            false,
        );
        bits.same(
            torque.as_slice(),
            r.body("torque", "_norm").as_slice(),
            "rate",
            k,
            "torque",
        );
        let integral = r.body("integral", "_norm");
        bits.same(
            c.integral().as_slice(),
            integral.as_slice(),
            "rate",
            k,
            "integral",
        );
        let rate_dot = r.body("rate_dot", "_radps2");
        bits.same(
            c.rate_dot_radps2().as_slice(),
            rate_dot.as_slice(),
            "rate",
            k,
            "rate_dot",
        );
    }
}

/// The attitude loop (stateless): attitude, setpoint and feed-forward in, rate setpoint out.
pub fn attitude(t: &Table, params: &ControlParams, bits: &mut Bits) {
    let c = AttitudeController::new(params);
    for k in 0..t.rows.len() {
        let r = Row { table: t, k };
        let rate_sp = c.update(
            &r.quaternion("q"),
            &r.quaternion("q_sp"),
            r.get("yaw_rate_ff_radps"),
        );
        let want = r.body("rate_sp", "_radps");
        bits.same(
            rate_sp.as_slice(),
            want.as_slice(),
            "attitude",
            k,
            "rate_sp",
        );
    }
}

/// The position/velocity loop: estimate, wind and trajectory setpoint in; attitude setpoint,
/// integrator, reference model and filtered derivative out.
pub fn velocity(t: &Table, params: &ControlParams, bits: &mut Bits) {
    let mut c = PositionController::new(params);
    for k in 0..t.rows.len() {
        let r = Row { table: t, k };
        let wind = r
            .flag("wind_known")
            .then(|| Vector2::new(r.get("wind_n_mps"), r.get("wind_e_mps")));
        let sp = TrajectorySetpoint {
            pos_ned_m: r.ned("sp_pos", "_m"),
            vel_ned_mps: r.ned("sp_vel", "_mps"),
            acc_ned_mps2: r.ned("sp_acc", "_mps2"),
            yaw_rad: r.get("sp_yaw_rad"),
            yaw_rate_radps: r.get("sp_yaw_rate_radps"),
        };
        let out = c.update_in_wind(
            r.ned("pos", "_m"),
            r.ned("vel", "_mps"),
            r.get("yaw_rad"),
            wind.as_ref(),
            &sp,
            r.get("dt_s"),
        );
        bits.same(
            &quat(&out.q_sp),
            &quat(&r.quaternion("q_sp")),
            "velocity",
            k,
            "q_sp",
        );
        let got = [out.thrust_norm, out.yaw_rate_ff_radps];
        let want = [r.get("thrust_norm"), r.get("yaw_rate_ff_radps")];
        bits.same(&got, &want, "velocity", k, "thrust, yaw_rate_ff");
        let state = [
            (c.integral(), r.ned("vel_int", "_mps2"), "vel_int"),
            (c.reference_velocity(), r.ned("vel_ref", "_mps"), "vel_ref"),
            (c.velocity_dot_mps2(), r.ned("vel_dot", "_mps2"), "vel_dot"),
        ];
        for (got, want, what) in state {
            bits.same(got.as_slice(), want.as_slice(), "velocity", k, what);
        }
    }
}

/// The allocation (stateless): torque and thrust in; motor commands, rotor thrusts, what
/// they make and the saturation report out.
pub fn allocation(t: &Table, header: &Header, airframe: &airframe::Airframe, bits: &mut Bits) {
    let a = Allocator::new(airframe);
    let channels = &header.allocation.channels;
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    for k in 0..t.rows.len() {
        let r = Row { table: t, k };
        let out = a.allocate(r.body("torque", "_norm"), r.get("thrust_norm"));
        for (i, &ch) in channels.iter().enumerate() {
            let m = i + 1;
            let got = [out.controls[ch], out.rotor_thrust_norm[i]];
            let want = [
                r.get(&format!("u_m{m}_ch{ch}")),
                r.get(&format!("t_m{m}_norm")),
            ];
            bits.same(&got, &want, "allocation", k, &format!("M{m} u, t"));
        }
        let made = r.body("made", "_norm");
        let want = [made.x, made.y, made.z, r.get("made_thrust_norm")];
        bits.same(out.made_norm.as_slice(), &want, "allocation", k, "made");
        let s = out.saturation;
        let mut got: Vec<f64> = s.torque_positive.map(flag).to_vec();
        got.extend(s.torque_negative.map(flag));
        got.extend([flag(s.thrust_positive), flag(s.thrust_negative)]);
        got.extend(s.unallocated_torque_norm.iter());
        got.push(s.unallocated_thrust_norm);
        let mut want: Vec<f64> = r.flags("sat_pos").map(flag).to_vec();
        want.extend(r.flags("sat_neg").map(flag));
        want.extend([r.get("thrust_sat_pos"), r.get("thrust_sat_neg")]);
        want.extend(r.body("unallocated", "_norm").iter());
        want.push(r.get("unallocated_thrust_norm"));
        bits.same(&got, &want, "allocation", k, "saturation");
    }
}
