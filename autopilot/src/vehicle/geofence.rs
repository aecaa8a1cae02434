//! The vehicle's geofence and rally points: what an upload is checked against before it is
//! accepted, the watch on the estimated position each frame, and the checks a command or a
//! mode must pass inside the fence.

use airframe::frames::Geodetic;
use missions::{Fence, FenceError, GlobalPosition, LatLon, Mission};

use super::Vehicle;
use crate::commander::{Breach, FailsafeAction, FenceLimits, GeofenceChange, Mode, Severity};
use crate::estimator::Estimate;
use crate::navigator::{FenceContext, Infeasible, check_mission};

/// Why a fence is refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FenceRefusal {
    /// A region's own shape or numbers.
    #[error(transparent)]
    Region(#[from] FenceError),
    /// Region `region` leaves home outside (PX4: "Geofence invalid, doesn't contain Home
    /// position").
    #[error("fence region {region} leaves home outside the geofence")]
    Home { region: usize },
    /// The vehicle flies and would be outside at once (PX4: "Geofence invalid, doesn't
    /// contain current vehicle position").
    #[error("fence region {region} leaves the vehicle outside the geofence")]
    Vehicle { region: usize },
}

impl FenceRefusal {
    /// The region refused.
    pub fn region(&self) -> usize {
        match *self {
            FenceRefusal::Region(e) => e.region,
            FenceRefusal::Home { region } | FenceRefusal::Vehicle { region } => region,
        }
    }
}

/// The region of `fence` that leaves `p` outside: the first exclusion holding it, or the
/// first inclusion when it lies in none.
fn region_excluding(fence: &Fence, p: &LatLon) -> Option<usize> {
    if fence.allows(p) {
        return None;
    }
    let excluding = fence
        .regions
        .iter()
        .position(|r| !r.inclusion && r.encloses(p));
    excluding.or_else(|| fence.regions.iter().position(|r| r.inclusion))
}

fn lat_lon(g: &Geodetic) -> LatLon {
    LatLon {
        lat_deg: g.lat_deg,
        lon_deg: g.lon_deg,
    }
}

impl Vehicle {
    /// The geofence on board.
    pub fn fence(&self) -> &Fence {
        &self.fence
    }

    /// The rally points on board.
    pub fn rally(&self) -> &[GlobalPosition] {
        self.navigator.rally()
    }

    /// The breach the geofence watch finds now, if any.
    pub fn geofence_breach(&self) -> Option<Breach> {
        self.geofence.breach()
    }

    /// Whether `fence` may replace the one on board: its regions valid, home inside, and
    /// (flying, with GF_ACTION set) the vehicle inside, as PX4 checks a fence it loads.
    pub fn check_fence(&self, fence: &Fence) -> Result<(), FenceRefusal> {
        fence.validate()?;
        if let Some(region) = self
            .home
            .and_then(|h| region_excluding(fence, &lat_lon(&h.position)))
        {
            return Err(FenceRefusal::Home { region });
        }
        let watched = FailsafeAction::from_gf_action(self.params.commander.gf_action).is_some();
        if watched
            && self.armed
            && !self.land.landed()
            && let Some(here) = self.position()
            && let Some(region) = region_excluding(fence, &lat_lon(&here))
        {
            return Err(FenceRefusal::Vehicle { region });
        }
        Ok(())
    }

    /// Replaces the geofence (checked with [`Vehicle::check_fence`] first). A mission being
    /// flown that no longer fits inside is stopped: the vehicle holds.
    pub fn set_fence(&mut self, fence: Fence) {
        self.fence = fence;
        self.recheck_mission_flown();
    }

    /// Replaces the rally points; a mission being flown whose return no longer fits inside
    /// the fence is stopped, as for a new fence.
    pub fn set_rally(&mut self, rally: Vec<GlobalPosition>) {
        self.navigator.set_rally(rally);
        self.recheck_mission_flown();
    }

    fn recheck_mission_flown(&mut self) {
        if self.mode != Mode::Mission || !self.armed {
            return;
        }
        if let Err(e) = self.check_mission(self.navigator.mission()) {
            self.notice(
                Severity::Critical,
                format!("Mission item {}: {e}: holding", e.seq),
            );
            self.enter_mode(Mode::Loiter);
        }
    }

    /// Whether `mission` can be flown inside the fence on board (PX4's feasibility check,
    /// legs included): the first item that cannot.
    pub fn check_mission(&self, mission: &Mission) -> Result<(), Infeasible> {
        let home = self.home.map(|h| h.position);
        // On the ground the mission starts here; in the air, wherever it is started from.
        let start = self.position().filter(|_| self.land.landed());
        let cx = FenceContext {
            fence: &self.fence,
            limits: FenceLimits::of(&self.params.commander),
            home: home.as_ref(),
            start: start.as_ref(),
            rtl_type: self.params.navigator.rtl_type,
            rally: self.navigator.rally(),
        };
        check_mission(mission, &cx)
    }

    /// What a target breaches, when GF_ACTION would act on it (PX4 refuses a reposition
    /// outside the fence unless GF_ACTION is none or warning).
    pub(super) fn target_breach(&self, target: &Geodetic) -> Option<Breach> {
        let acts = FailsafeAction::from_gf_action(self.params.commander.gf_action)
            .is_some_and(|a| a > FailsafeAction::None);
        let home = self.home.map(|h| h.position);
        let limits = FenceLimits::of(&self.params.commander);
        acts.then(|| crate::commander::breach_at(target, home.as_ref(), &self.fence, limits))
            .flatten()
    }

    /// One frame of the geofence watch, with its notices; the failsafe policy reads the
    /// verdict.
    pub(super) fn watch_geofence(&mut self) {
        let home = self.home.map(|h| h.position);
        let core = &self.core;
        let change = self.geofence.update(
            self.time_us,
            || fence_position(core.estimate()),
            home.as_ref(),
            &self.fence,
            &self.params.commander,
        );
        match change {
            Some(GeofenceChange::Breached(b)) => {
                self.notice(Severity::Critical, format!("Geofence breached: {b}"));
            }
            Some(GeofenceChange::Cleared) => {
                self.notice(Severity::Info, "Geofence: back inside");
            }
            None => {}
        }
    }
}

/// The estimated position as the geofence watch judges it: none without a valid horizontal
/// position; the altitude NaN (not judged) without a valid one.
fn fence_position(est: &Estimate) -> Option<Geodetic> {
    let mut p = est
        .global_position()
        .filter(|_| est.flags.horiz_pos_valid)?;
    if !est.flags.alt_valid {
        p.alt_amsl_m = f64::NAN;
    }
    Some(p)
}
