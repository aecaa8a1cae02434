//! Drag fusion: the multirotor's airspeed sensor (PX4's EKF2_DRAG_CTRL, ArduPilot's
//! EK3_DRAG_BCOEF). In flight the thrust acts along −z_B only, so the accelerometer's
//! horizontal body specific force is the drag on the air-relative velocity:
//!
//! f_b,xy = −k·(R̂ᵀ(v − w))_xy,  k = EKF2_MCOEF (1/s), w = (w_N, w_E, 0).
//!
//! Linearized about the nominal state (R = (I + [δθ]×)·R̂, so Rᵀ ≈ R̂ᵀ(I − [δθ]×)), with
//! v_r = v̂ − ŵ and the bias-corrected measurement z = f_meas − b̂_a = f_true + δb_a:
//!
//! δz_k = −k·(R̂ᵀ)_k·(δv − δw) − k·(R̂ᵀ[v_r]×)_k·δθ + δb_a,k.
//!
//! With GPS the pair (v, w) is observed and the wind is learnt; without it the velocity
//! relative to that wind stays observed, so the hold does not run away with the INS drift.

use nalgebra::{Matrix3, Vector2, Vector3};

use super::covariance::{BA, ErrState, Row, TH, VEL, WIND};
use super::ekf::Ekf;
use super::fusion::Obs;

/// The drag pair's innovation gate, σ (PX4's).
const DRAG_GATE: f64 = 5.0;

impl Ekf {
    /// Fuse the mean horizontal body specific force `f_body` (bias-corrected) of one
    /// prediction step, at body → NED rotation `rot`.
    pub(super) fn fuse_drag(&mut self, f_body: &Vector3<f64>, rot: &Matrix3<f64>) {
        let pr = &self.params;
        let k = pr.mcoef;
        if k.is_nan() || k <= 0.0 || !f_body.iter().all(|x| x.is_finite()) {
            return;
        }
        let wind = Vector3::new(self.nom.wind_ne.x, self.nom.wind_ne.y, 0.0);
        let v_rel = self.nom.vel - wind;
        let rt = rot.transpose();
        let rt_vx = rt * v_rel.cross_matrix();
        let r = pr.drag_noise * pr.drag_noise;
        let axis_obs = |axis: usize| {
            let predicted = -k * rt.row(axis).dot(&v_rel.transpose());
            let mut entries = [(0, 0.0); 9];
            for j in 0..3 {
                entries[j] = (VEL + j, -k * rt[(axis, j)]);
                entries[3 + j] = (TH + j, -k * rt_vx[(axis, j)]);
            }
            entries[6] = (WIND, k * rt[(axis, 0)]);
            entries[7] = (WIND + 1, k * rt[(axis, 1)]);
            entries[8] = (BA + axis, 1.0);
            Obs {
                row: Row::new(&entries),
                innov: f_body[axis] - predicted,
                r,
            }
        };
        // Built in place: `array::map` moves each observation through a temporary.
        let obs = [axis_obs(0), axis_obs(1)];
        let mut dx = ErrState::zeros();
        if self.fuse_group(&mut dx, &obs, DRAG_GATE) {
            self.apply(&dx);
        }
    }

    /// The wind the drag says now: the velocity minus the airspeed the horizontal specific
    /// force `f_body` measures (its vertical part from the estimate), NED north and east.
    pub(super) fn air_data_wind(
        &self,
        f_body: &Vector3<f64>,
        rot: &Matrix3<f64>,
    ) -> Option<Vector2<f64>> {
        let k = self.params.mcoef;
        if k.is_nan() || k <= 0.0 {
            return None;
        }
        let wind = Vector3::new(self.nom.wind_ne.x, self.nom.wind_ne.y, 0.0);
        let v_rel_z = rot.column(2).dot(&(self.nom.vel - wind));
        let v_rel_body = Vector3::new(-f_body.x / k, -f_body.y / k, v_rel_z);
        let w = self.nom.vel - rot * v_rel_body;
        Some(w.xy())
    }
}
