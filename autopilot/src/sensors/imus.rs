//! The IMUs of one frame voted into the one sample the estimator flies on: the gyros and the
//! accelerometers each by their own vote (PX4 votes them apart, so IMU 1's gyro and IMU 2's
//! accelerometer may be flown together).

use airframe::MAX_IMUS;
use nalgebra::Vector3;

use super::voter::{GroupVoter, VoteContext, VoteEvent};
use super::watch::{ACCEL_LIMITS, GYRO_LIMITS};
use super::{ImuSample, SensorInput};

/// Which triad of an IMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImuKind {
    Gyro,
    Accel,
}

impl ImuKind {
    /// Its name in notices ("Gyro 2", "Accel 1"), as PX4 says it.
    pub fn name(self) -> &'static str {
        match self {
            ImuKind::Gyro => "Gyro",
            ImuKind::Accel => "Accel",
        }
    }
}

/// A vote's decision, with the kind it was about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImuEvent {
    pub kind: ImuKind,
    pub event: VoteEvent,
}

/// A change of the commanded torque (normalized, any axis) this large moves a healthy gyro's
/// reading: for quad-x 6.6e-3 N·m, 1 rad/s² of roll, 4e-3 rad/s in one 4 ms frame against a
/// 1e-3 rad/s resolution.
const TORQUE_MOVES_GYRO: f64 = 0.0025;
/// A change of the commanded collective this large (fraction of full thrust) moves a healthy
/// accelerometer's: for quad-x 0.03 N, 0.05 m/s² against a 5e-3 m/s² resolution.
const THRUST_MOVES_ACCEL: f64 = 0.001;

/// What the rotors were commanded on the frame before, as the normalized torque and
/// collective they make (after the allocator's saturation).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Commanded {
    pub torque_norm: Vector3<f64>,
    pub thrust_norm: f64,
}

/// The range a command has spanned since a reading last changed.
#[derive(Debug, Clone, Copy, Default)]
struct Span {
    lo: Vector3<f64>,
    hi: Vector3<f64>,
}

impl Span {
    /// Start over at `v` (`restart`), or take `v` in; the widest axis's spread.
    fn update(&mut self, v: Vector3<f64>, restart: bool) -> f64 {
        if restart {
            (self.lo, self.hi) = (v, v);
        } else {
            self.lo = self.lo.inf(&v);
            self.hi = self.hi.sup(&v);
        }
        (self.hi - self.lo).amax()
    }
}

/// The gyro vote and the accelerometer vote.
#[derive(Debug, Clone)]
pub struct ImuVoter {
    gyro: GroupVoter,
    accel: GroupVoter,
    /// The torque since the gyro flown on last changed, the collective since the
    /// accelerometer did.
    torque: Span,
    thrust: Span,
}

impl Default for ImuVoter {
    fn default() -> Self {
        Self {
            gyro: GroupVoter::new(GYRO_LIMITS),
            accel: GroupVoter::new(ACCEL_LIMITS),
            torque: Span::default(),
            thrust: Span::default(),
        }
    }
}

impl ImuVoter {
    /// The sample to fly on from this frame's IMUs; `airborne`: in the air and clear of the
    /// ground; `commanded`: what the flight core asked on the frame before. A kind none of
    /// whose instances can be trusted on this frame is `None`.
    pub fn vote(
        &mut self,
        input: &SensorInput,
        airborne: bool,
        commanded: &Commanded,
    ) -> ImuSample {
        let now = input.imu.time_us;
        let mut gyros = [None; MAX_IMUS];
        let mut accels = [None; MAX_IMUS];
        let all =
            std::iter::once(Some(&input.imu)).chain(input.more_imus.iter().map(Option::as_ref));
        for ((g, a), imu) in gyros.iter_mut().zip(&mut accels).zip(all) {
            *g = imu.map(|s| s.gyro_radps);
            *a = imu.map(|s| s.accel_mps2);
        }
        self.gyro.observe(now, &gyros);
        self.accel.observe(now, &accels);
        let torque = self
            .torque
            .update(commanded.torque_norm, self.gyro.changed());
        let thrust = self
            .thrust
            .update(Vector3::repeat(commanded.thrust_norm), self.accel.changed());
        let context = |expects_change| VoteContext {
            airborne,
            expects_change,
        };
        ImuSample {
            time_us: now,
            gyro_radps: self.gyro.vote(now, context(torque > TORQUE_MOVES_GYRO)),
            accel_mps2: self.accel.vote(now, context(thrust > THRUST_MOVES_ACCEL)),
        }
    }

    /// The gyros' vote.
    pub fn gyro(&self) -> &GroupVoter {
        &self.gyro
    }

    /// The accelerometers' vote.
    pub fn accel(&self) -> &GroupVoter {
        &self.accel
    }

    /// Both votes' decisions since the last call, the gyros' first.
    pub fn take_events(&mut self, out: &mut Vec<ImuEvent>) {
        let tag = |kind| move |event| ImuEvent { kind, event };
        out.extend(self.gyro.take_events().map(tag(ImuKind::Gyro)));
        out.extend(self.accel.take_events().map(tag(ImuKind::Accel)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gyros_and_accelerometers_are_voted_apart() {
        let mut voter = ImuVoter::default();
        let mut events = Vec::new();
        for k in 0..100u64 {
            let t = k * 4000;
            let s = k as f64 * 0.004;
            let healthy = |i: usize| ImuSample {
                time_us: t,
                gyro_radps: Some(Vector3::new(0.3 * s.sin(), 0.01 * i as f64, 0.0)),
                accel_mps2: Some(Vector3::new(0.0, 0.1 * s, -9.8 - 0.01 * i as f64)),
            };
            let mut input = SensorInput::at_rest(t);
            input.imu = healthy(0);
            input.more_imus[0] = Some(healthy(1));
            input.more_imus[1] = Some(healthy(2));
            if k >= 20 {
                // IMU 1's gyro and IMU 3's accelerometer go wild.
                input.imu.gyro_radps = Some(Vector3::new(30.0, -(k as f64), 9.0));
                input.more_imus[1].as_mut().unwrap().accel_mps2 =
                    Some(Vector3::new(100.0 - k as f64, 0.0, 0.0));
            }
            let flown = voter.vote(&input, true, &Commanded::default());
            assert!(flown.gyro_radps.unwrap().amax() < 1.0, "frame {k}");
            assert!(flown.accel_mps2.unwrap().x.abs() < 1e-9, "frame {k}");
            voter.take_events(&mut events);
        }
        assert_eq!(voter.gyro().selected(), 1);
        assert_eq!(voter.accel().selected(), 0);
        let kinds: Vec<_> = events.iter().map(|e| e.kind).collect();
        assert_eq!(kinds, [ImuKind::Gyro, ImuKind::Accel]);
    }
}
