//! Failsafe policy as data: one pure function from the vehicle's flags to the most severe
//! action any of them calls for (PX4's ordering: none < hold < return < land).
//!
//! A motor loss a vehicle flies on from (a hexa, re-allocated) is first held for
//! COM_FAIL_ACT_T, as PX4 delays its failsafes, so the re-allocated vehicle settles where it
//! was before it lands or comes home; a quad on three rotors cannot hold and lands at once.

use super::mode::Mode;
use super::params::{CommanderParams, FailsafeAction};

/// How much battery is left, by the BAT_*_THR thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum BatteryLevel {
    Ok,
    Low,
    Critical,
    Emergency,
}

impl BatteryLevel {
    /// The level of `remaining` (0..1) under `p`'s thresholds.
    pub fn of(remaining: f64, p: &CommanderParams) -> BatteryLevel {
        if !remaining.is_finite() {
            BatteryLevel::Ok
        } else if remaining <= p.bat_emergen_thr {
            BatteryLevel::Emergency
        } else if remaining <= p.bat_crit_thr {
            BatteryLevel::Critical
        } else if remaining <= p.bat_low_thr {
            BatteryLevel::Low
        } else {
            BatteryLevel::Ok
        }
    }
}

/// Why a failsafe acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailsafeReason {
    DataLinkLost,
    OffboardLost,
    BatteryCritical,
    BatteryEmergency,
    PositionLost,
    MotorLost,
    /// No gyro or no accelerometer left: flying on the airframe's model of it.
    ImuLost,
    /// Outside the geofence, or beyond GF_MAX_HOR_DIST or GF_MAX_VER_DIST.
    GeofenceBreached,
}

impl FailsafeReason {
    /// What a pilot reads.
    pub fn text(self) -> &'static str {
        match self {
            FailsafeReason::DataLinkLost => "data link lost",
            FailsafeReason::OffboardLost => "offboard setpoints lost",
            FailsafeReason::BatteryCritical => "battery critical",
            FailsafeReason::BatteryEmergency => "battery emergency",
            FailsafeReason::PositionLost => "position estimate lost",
            FailsafeReason::MotorLost => "motor lost",
            FailsafeReason::ImuLost => "no IMU left",
            FailsafeReason::GeofenceBreached => "geofence breached",
        }
    }
}

/// What the failsafe policy looks at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailsafeFlags {
    pub armed: bool,
    pub landed: bool,
    pub mode: Mode,
    pub data_link_lost: bool,
    pub offboard_lost: bool,
    pub battery: BatteryLevel,
    /// Position invalid for longer than COM_POS_FS_DELAY.
    pub position_lost: bool,
    /// A home position to return to.
    pub has_home: bool,
    /// How long ago a motor was found lost, s (`None`: none is); `can_hold` whether the
    /// vehicle still holds position on the others (a hexa) or only descends on them (a
    /// quad, spinning).
    pub motor_lost_s: Option<f64>,
    pub can_hold: bool,
    /// No gyro or no accelerometer left (the flight core flies on its model of it).
    pub imu_lost: bool,
    /// The geofence watch finds the vehicle outside (GF_ACTION says what that does).
    pub geofence_breached: bool,
}

/// The most severe action the flags call for, with its reason (`None` when nothing acts).
pub fn failsafe_action(
    f: &FailsafeFlags,
    p: &CommanderParams,
) -> Option<(FailsafeAction, FailsafeReason)> {
    if !f.armed || f.landed {
        return None;
    }
    let mut worst: Option<(FailsafeAction, FailsafeReason)> = None;
    let mut consider = |action: FailsafeAction, reason: FailsafeReason| {
        if action > FailsafeAction::None && worst.is_none_or(|(a, _)| action > a) {
            worst = Some((action, reason));
        }
    };
    if f.data_link_lost {
        consider(
            FailsafeAction::from_nav_dll_act(p.nav_dll_act),
            FailsafeReason::DataLinkLost,
        );
    }
    if f.offboard_lost && f.mode == Mode::Offboard {
        let action = match p.com_obl_rc_act {
            3 => FailsafeAction::Return,
            4 => FailsafeAction::Land,
            // Position, altitude and stabilized are PX4's manual modes; where one cannot run
            // PX4 falls back through the others to hold, and this vehicle hands none of them
            // to a pilot's sticks: all three hold, as 5 does.
            _ => FailsafeAction::Hold,
        };
        consider(action, FailsafeReason::OffboardLost);
    }
    match (f.battery, p.com_low_bat_act) {
        (BatteryLevel::Critical, 2) => {
            consider(FailsafeAction::Land, FailsafeReason::BatteryCritical)
        }
        (BatteryLevel::Critical, 3) => {
            consider(FailsafeAction::Return, FailsafeReason::BatteryCritical)
        }
        (BatteryLevel::Emergency, 2 | 3) => {
            consider(FailsafeAction::Land, FailsafeReason::BatteryEmergency)
        }
        _ => {}
    }
    if f.position_lost && f.mode.requires_position() {
        consider(FailsafeAction::Land, FailsafeReason::PositionLost);
    }
    if let Some(lost_s) = f.motor_lost_s {
        let asked = FailsafeAction::from_com_act_fail_act(p.com_act_fail_act);
        let action = match asked {
            FailsafeAction::Terminate => asked,
            _ if !f.can_hold => FailsafeAction::Land,
            FailsafeAction::Return | FailsafeAction::Land if lost_s < p.com_fail_act_t => {
                FailsafeAction::Hold
            }
            _ => asked,
        };
        consider(action, FailsafeReason::MotorLost);
    }
    if f.imu_lost {
        // A model stands in for the sensor: down gently, here, whatever else is asked.
        consider(FailsafeAction::Land, FailsafeReason::ImuLost);
    }
    // GF_ACTION 1 (warn) is the breach's own notice and nothing more.
    if f.geofence_breached
        && let Some(action) = FailsafeAction::from_gf_action(p.gf_action)
    {
        consider(action, FailsafeReason::GeofenceBreached);
    }
    // Returning needs somewhere to return to and a position to get there.
    worst.map(|(action, reason)| {
        let needs_position = matches!(action, FailsafeAction::Return | FailsafeAction::Hold);
        if (action == FailsafeAction::Return && !f.has_home) || (needs_position && f.position_lost)
        {
            (FailsafeAction::Land, reason)
        } else {
            (action, reason)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flying(mode: Mode) -> FailsafeFlags {
        FailsafeFlags {
            armed: true,
            landed: false,
            mode,
            data_link_lost: false,
            offboard_lost: false,
            battery: BatteryLevel::Ok,
            position_lost: false,
            has_home: true,
            motor_lost_s: None,
            can_hold: true,
            imu_lost: false,
            geofence_breached: false,
        }
    }

    #[test]
    fn table_of_cases() {
        let p = CommanderParams {
            nav_dll_act: 2,
            com_low_bat_act: 3,
            ..CommanderParams::default()
        };
        use FailsafeAction::{Hold, Land, Return};
        use FailsafeReason::*;
        let cases: Vec<(FailsafeFlags, Option<(FailsafeAction, FailsafeReason)>)> = vec![
            (flying(Mode::Loiter), None),
            (
                FailsafeFlags {
                    data_link_lost: true,
                    ..flying(Mode::Mission)
                },
                Some((Return, DataLinkLost)),
            ),
            (
                FailsafeFlags {
                    data_link_lost: true,
                    has_home: false,
                    ..flying(Mode::Mission)
                },
                Some((Land, DataLinkLost)),
            ),
            (
                FailsafeFlags {
                    offboard_lost: true,
                    ..flying(Mode::Offboard)
                },
                Some((Hold, OffboardLost)),
            ),
            // Offboard loss outside offboard mode means nothing.
            (
                FailsafeFlags {
                    offboard_lost: true,
                    ..flying(Mode::PosCtl)
                },
                None,
            ),
            (
                FailsafeFlags {
                    battery: BatteryLevel::Low,
                    ..flying(Mode::Loiter)
                },
                None,
            ),
            (
                FailsafeFlags {
                    battery: BatteryLevel::Critical,
                    ..flying(Mode::Loiter)
                },
                Some((Return, BatteryCritical)),
            ),
            // The most severe wins: emergency battery lands even with the link lost.
            (
                FailsafeFlags {
                    battery: BatteryLevel::Emergency,
                    data_link_lost: true,
                    ..flying(Mode::Loiter)
                },
                Some((Land, BatteryEmergency)),
            ),
            (
                FailsafeFlags {
                    position_lost: true,
                    ..flying(Mode::PosCtl)
                },
                Some((Land, PositionLost)),
            ),
            (
                FailsafeFlags {
                    position_lost: true,
                    ..flying(Mode::AltCtl)
                },
                None,
            ),
            // No IMU left: land, over a return the data link's loss asks for.
            (
                FailsafeFlags {
                    imu_lost: true,
                    data_link_lost: true,
                    ..flying(Mode::Mission)
                },
                Some((Land, ImuLost)),
            ),
            // On the ground or disarmed nothing acts.
            (
                FailsafeFlags {
                    landed: true,
                    data_link_lost: true,
                    ..flying(Mode::Loiter)
                },
                None,
            ),
        ];
        for (i, (flags, want)) in cases.iter().enumerate() {
            assert_eq!(failsafe_action(flags, &p), *want, "case {i}: {flags:?}");
        }
    }

    #[test]
    fn a_motor_loss_is_held_first_where_the_vehicle_can_hold() {
        use FailsafeAction::{Hold, Land, Return, Terminate};
        let lost = |s: f64, can_hold: bool| FailsafeFlags {
            motor_lost_s: Some(s),
            can_hold,
            ..flying(Mode::Loiter)
        };
        let act = |v: i32| CommanderParams {
            com_act_fail_act: v,
            ..CommanderParams::default()
        };
        let motor = |a| Some((a, FailsafeReason::MotorLost));
        // COM_ACT_FAIL_ACT, COM_FAIL_ACT_T's default 5 s, can hold: before and after the
        // delay.
        let cases = [
            (0, true, None, None),
            (1, true, motor(Hold), motor(Hold)),
            (2, true, motor(Hold), motor(Land)),
            (3, true, motor(Hold), motor(Return)),
            (4, true, motor(Terminate), motor(Terminate)),
            // A quad lands at once, whatever the parameter says, unless it says terminate.
            (0, false, motor(Land), motor(Land)),
            (1, false, motor(Land), motor(Land)),
            (3, false, motor(Land), motor(Land)),
            (4, false, motor(Terminate), motor(Terminate)),
        ];
        for (v, can_hold, before, after) in cases {
            let p = act(v);
            assert_eq!(
                failsafe_action(&lost(0.1, can_hold), &p),
                before,
                "{v} {can_hold}"
            );
            assert_eq!(
                failsafe_action(&lost(5.0, can_hold), &p),
                after,
                "{v} {can_hold}"
            );
        }
        // No delay when COM_FAIL_ACT_T is 0.
        let p = CommanderParams {
            com_fail_act_t: 0.0,
            ..act(3)
        };
        assert_eq!(failsafe_action(&lost(0.0, true), &p), motor(Return));
    }

    /// Every value the parameter table takes for NAV_DLL_ACT, COM_OBL_RC_ACT and
    /// COM_LOW_BAT_ACT, and what each asks for.
    #[test]
    fn each_value_of_each_action_parameter() {
        use FailsafeAction::{Hold, Land, Return};
        use FailsafeReason::*;
        let link = FailsafeFlags {
            data_link_lost: true,
            ..flying(Mode::Mission)
        };
        for (v, want) in [
            (0, None),
            (1, Some(Hold)),
            (2, Some(Return)),
            (3, Some(Land)),
        ] {
            let p = CommanderParams {
                nav_dll_act: v,
                ..CommanderParams::default()
            };
            let got = failsafe_action(&link, &p);
            assert_eq!(got, want.map(|a| (a, DataLinkLost)), "NAV_DLL_ACT {v}");
        }
        let offboard = FailsafeFlags {
            offboard_lost: true,
            ..flying(Mode::Offboard)
        };
        for (v, want) in [
            (0, Hold),
            (1, Hold),
            (2, Hold),
            (3, Return),
            (4, Land),
            (5, Hold),
        ] {
            let p = CommanderParams {
                com_obl_rc_act: v,
                ..CommanderParams::default()
            };
            let got = failsafe_action(&offboard, &p);
            assert_eq!(got, Some((want, OffboardLost)), "COM_OBL_RC_ACT {v}");
        }
        // COM_LOW_BAT_ACT: what low, critical and emergency ask for.
        let low_bat = |v: i32, battery: BatteryLevel| {
            let p = CommanderParams {
                com_low_bat_act: v,
                ..CommanderParams::default()
            };
            let f = FailsafeFlags {
                battery,
                ..flying(Mode::Loiter)
            };
            failsafe_action(&f, &p)
        };
        use BatteryLevel::{Critical, Emergency, Low};
        let cases = [
            (0, None, None),
            (
                2,
                Some((Land, BatteryCritical)),
                Some((Land, BatteryEmergency)),
            ),
            (
                3,
                Some((Return, BatteryCritical)),
                Some((Land, BatteryEmergency)),
            ),
        ];
        for (v, critical, emergency) in cases {
            assert_eq!(low_bat(v, Low), None, "COM_LOW_BAT_ACT {v}, low");
            assert_eq!(
                low_bat(v, Critical),
                critical,
                "COM_LOW_BAT_ACT {v}, critical"
            );
            assert_eq!(
                low_bat(v, Emergency),
                emergency,
                "COM_LOW_BAT_ACT {v}, emergency"
            );
        }
    }

    #[test]
    fn a_geofence_breach_does_what_gf_action_says() {
        use FailsafeAction::{Hold, Land, Return, Terminate};
        let breached = |mode| FailsafeFlags {
            geofence_breached: true,
            ..flying(mode)
        };
        let gf = |gf_action| CommanderParams {
            gf_action,
            ..CommanderParams::default()
        };
        let fence = |a| Some((a, FailsafeReason::GeofenceBreached));
        // PX4's GF_ACTION: 0 none, 1 warning, 2 hold, 3 return, 4 terminate, 5 land.
        let cases = [
            (0, None),
            (1, None),
            (2, fence(Hold)),
            (3, fence(Return)),
            (4, fence(Terminate)),
            (5, fence(Land)),
        ];
        for (v, want) in cases {
            for mode in [Mode::PosCtl, Mode::Offboard, Mode::Mission, Mode::Loiter] {
                assert_eq!(
                    failsafe_action(&breached(mode), &gf(v)),
                    want,
                    "{v} {mode:?}"
                );
            }
        }
        // No home to return to: land instead; no position: land instead of holding.
        let no_home = FailsafeFlags {
            has_home: false,
            ..breached(Mode::PosCtl)
        };
        assert_eq!(failsafe_action(&no_home, &gf(3)), fence(Land));
        let lost = FailsafeFlags {
            position_lost: true,
            ..breached(Mode::AltCtl)
        };
        assert_eq!(failsafe_action(&lost, &gf(2)), fence(Land));
        // The worst wins: a return for the link over the fence's hold.
        let both = FailsafeFlags {
            data_link_lost: true,
            ..breached(Mode::Mission)
        };
        let p = CommanderParams {
            nav_dll_act: 2,
            ..gf(2)
        };
        assert_eq!(
            failsafe_action(&both, &p),
            Some((Return, FailsafeReason::DataLinkLost))
        );
        // On the ground a breach does nothing (arming is refused instead).
        let landed = FailsafeFlags {
            landed: true,
            ..breached(Mode::Loiter)
        };
        assert_eq!(failsafe_action(&landed, &gf(4)), None);
    }

    #[test]
    fn link_loss_does_nothing_when_disabled() {
        let p = CommanderParams::default();
        let f = FailsafeFlags {
            data_link_lost: true,
            ..flying(Mode::Mission)
        };
        assert_eq!(failsafe_action(&f, &p), None);
    }

    #[test]
    fn battery_levels() {
        let p = CommanderParams::default();
        assert_eq!(BatteryLevel::of(0.5, &p), BatteryLevel::Ok);
        assert_eq!(BatteryLevel::of(0.15, &p), BatteryLevel::Low);
        assert_eq!(BatteryLevel::of(0.06, &p), BatteryLevel::Critical);
        assert_eq!(BatteryLevel::of(0.01, &p), BatteryLevel::Emergency);
        assert_eq!(BatteryLevel::of(f64::NAN, &p), BatteryLevel::Ok);
    }
}
