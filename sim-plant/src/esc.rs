//! What the link from the flight controller to the ESCs does to a command on its way (seed
//! §10, §23): a delay of whole frames, and DShot's throttle resolution.
//!
//! DShot carries 2000 throttle steps, values 48–2047 (0 is "stop"; 1–47 are commands): a
//! normalized command u ∈ [0, 1] arrives as 48 + round(1999·u), i.e. u rounded to 1/1999.

use std::collections::VecDeque;

use crate::plant::RotorCommand;

/// The lowest DShot throttle value.
pub const DSHOT_MIN: u16 = 48;
/// The highest.
pub const DSHOT_MAX: u16 = 2047;

/// The ESC link's effects; the default passes commands through untouched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EscLinkConfig {
    /// Frames a command waits before the motors see it.
    pub delay_frames: u32,
    /// Quantize commands to DShot's throttle steps.
    pub dshot: bool,
}

/// The link's state: the commands still on their way.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EscLink {
    config: EscLinkConfig,
    queue: VecDeque<RotorCommand>,
}

impl EscLink {
    /// An empty link.
    pub fn new(config: EscLinkConfig) -> EscLink {
        EscLink {
            config,
            queue: VecDeque::with_capacity(config.delay_frames as usize + 1),
        }
    }

    /// Takes the frame's command; returns the one the motors get now, if one has arrived
    /// (none while the first `delay_frames` commands are still on their way).
    pub fn pass(&mut self, command: RotorCommand) -> Option<RotorCommand> {
        let command = if self.config.dshot {
            dshot(command)
        } else {
            command
        };
        if self.config.delay_frames == 0 {
            return Some(command);
        }
        self.queue.push_back(command);
        (self.queue.len() > self.config.delay_frames as usize)
            .then(|| self.queue.pop_front())
            .flatten()
    }
}

/// The DShot value a normalized command travels as.
pub fn dshot_value(u: f64) -> u16 {
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    DSHOT_MIN + (u * f64::from(DSHOT_MAX - DSHOT_MIN)).round() as u16
}

/// A command as the ESC decodes it.
fn dshot(command: RotorCommand) -> RotorCommand {
    match command {
        RotorCommand::Normalized { armed, controls } => RotorCommand::Normalized {
            armed,
            controls: controls
                .map(|u| f64::from(dshot_value(u) - DSHOT_MIN) / f64::from(DSHOT_MAX - DSHOT_MIN)),
        },
        // Speeds are not a wire format: replay commands them exactly.
        speed @ RotorCommand::Speed(_) => speed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use airframe::MAX_CHANNELS;

    fn normalized(u: f64) -> RotorCommand {
        let mut controls = [0.0; MAX_CHANNELS];
        controls[0] = u;
        RotorCommand::Normalized {
            armed: true,
            controls,
        }
    }

    fn first(c: Option<RotorCommand>) -> f64 {
        match c {
            Some(RotorCommand::Normalized { controls, .. }) => controls[0],
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn dshot_has_2000_steps_from_48_to_2047() {
        assert_eq!(dshot_value(0.0), 48);
        assert_eq!(dshot_value(1.0), 2047);
        assert_eq!(dshot_value(2.0), 2047);
        assert_eq!(dshot_value(f64::NAN), 48);
        let mut link = EscLink::new(EscLinkConfig {
            delay_frames: 0,
            dshot: true,
        });
        let u = 0.4321;
        let q = first(link.pass(normalized(u)));
        assert!((q - u).abs() <= 0.5 / 1999.0 + 1e-15, "{q}");
        assert_eq!((q * 1999.0).fract(), 0.0);
    }

    #[test]
    fn a_delayed_command_arrives_frames_later_in_order() {
        let mut link = EscLink::new(EscLinkConfig {
            delay_frames: 2,
            dshot: false,
        });
        assert_eq!(link.pass(normalized(0.1)), None);
        assert_eq!(link.pass(normalized(0.2)), None);
        assert_eq!(first(link.pass(normalized(0.3))), 0.1);
        assert_eq!(first(link.pass(normalized(0.4))), 0.2);
        let mut none = EscLink::new(EscLinkConfig::default());
        assert_eq!(first(none.pass(normalized(0.7))), 0.7);
    }
}
