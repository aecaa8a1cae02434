//! `--init pn=…,pd=…,phi=…` — overrides of the initial state, shared by `plant` and `replay`.
//! Keys are the replay CSV's columns: pn pe pd (m, NED), u v w (m/s, body), phi theta psi
//! (rad, ZYX), p q r (rad/s, body), w1..wn (rad/s, rotor speeds in physical order).

use airframe::MAX_ROTORS;
use airframe::frames::Euler;
use sim_plant::dynamics::State;

/// Parsed overrides, applied in order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InitOverrides(pub Vec<(String, f64)>);

impl std::str::FromStr for InitOverrides {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let mut out = Vec::new();
        for part in s.split(',').filter(|p| !p.trim().is_empty()) {
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| format!("{part:?} is not KEY=VALUE"))?;
            let key = k.trim().to_string();
            if !is_known_key(&key) {
                return Err(format!(
                    "unknown state {key:?} (pn pe pd u v w phi theta psi p q r w1..w{MAX_ROTORS})"
                ));
            }
            let value: f64 = v
                .trim()
                .parse()
                .map_err(|_| format!("{key}: {:?} is not a number", v.trim()))?;
            if !value.is_finite() {
                return Err(format!("{key}: must be finite"));
            }
            out.push((key, value));
        }
        Ok(InitOverrides(out))
    }
}

fn is_known_key(k: &str) -> bool {
    matches!(
        k,
        "pn" | "pe" | "pd" | "u" | "v" | "w" | "phi" | "theta" | "psi" | "p" | "q" | "r"
    ) || rotor_index(k).is_some()
}

fn rotor_index(k: &str) -> Option<usize> {
    let n: usize = k.strip_prefix('w')?.parse().ok()?;
    (1..=MAX_ROTORS).contains(&n).then(|| n - 1)
}

impl InitOverrides {
    /// True when any override was given.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The value given for `key`, if any.
    pub fn get(&self, key: &str) -> Option<f64> {
        self.0.iter().rev().find(|(k, _)| k == key).map(|(_, v)| *v)
    }

    /// Apply to a state of a vehicle with `rotor_count` rotors.
    pub fn apply(&self, x: &mut State, rotor_count: usize) -> Result<(), String> {
        let mut e = Euler::from_quaternion(&x.attitude());
        for (k, v) in &self.0 {
            match k.as_str() {
                "pn" => x.pos_ned_m.x = *v,
                "pe" => x.pos_ned_m.y = *v,
                "pd" => x.pos_ned_m.z = *v,
                "u" => x.vel_body_mps.x = *v,
                "v" => x.vel_body_mps.y = *v,
                "w" => x.vel_body_mps.z = *v,
                "phi" => e.roll_rad = *v,
                "theta" => e.pitch_rad = *v,
                "psi" => e.yaw_rad = *v,
                "p" => x.rate_body_radps.x = *v,
                "q" => x.rate_body_radps.y = *v,
                "r" => x.rate_body_radps.z = *v,
                other => {
                    let i = rotor_index(other).ok_or_else(|| format!("unknown state {other:?}"))?;
                    if i >= rotor_count {
                        return Err(format!("{other}: this airframe has {rotor_count} rotors"));
                    }
                    if *v < 0.0 {
                        return Err(format!("{other}: rotor speed must not be negative"));
                    }
                    x.rotor_radps[i] = *v;
                }
            }
        }
        x.att = *e.to_quaternion().quaternion();
        Ok(())
    }
}
