//! The SITL's two children, launched one way for `quadsitl sitl` and the bench: the plant,
//! then the autopilot once the plant's HIL port is open, both this executable with the
//! command lines [`command_lines`] rebuilds from the `sitl` options, both on one CPU at
//! `--speed max` ([`child::lockstep_cpu`]), and stopped together. Supervising them — when to
//! start the autopilot, what to say when one dies — is the caller's.

use std::path::{Path, PathBuf};

use super::child::{self, Child};
use super::command_lines;
use super::ready::{self, Transport};
use crate::cli::{SitlArgs, Speed};
use crate::ports;

/// The plant and, once started, the autopilot of one SITL.
pub struct Pair {
    exe: PathBuf,
    /// The CPU both children run on, if pinned.
    cpu: Option<usize>,
    hil_port: u16,
    hil_transport: Transport,
    /// What follows "plant" and "autopilot" in their messages: "" alone, " I" in a swarm.
    suffix: String,
    plant: Child,
    autopilot: Option<Child>,
}

impl Pair {
    /// Starts `exe` as the plant `args` describe; the error says which executable could not
    /// be started and why.
    pub fn start_plant(exe: &Path, args: &SitlArgs) -> Result<Pair, String> {
        // With a view, never on the first CPU: a view exists to be watched in a browser on
        // this machine, and a pair spinning there starves it (see
        // `lockstep_cpu_beside_the_first`).
        let cpu = match args.plant.speed {
            Speed::Max if args.view_link.is_none() => child::lockstep_cpu(args.plant.instance),
            Speed::Max => child::lockstep_cpu_beside_the_first(args.plant.instance),
            Speed::Factor(_) => None,
        };
        Pair::start(exe, args, String::new(), cpu)
    }

    /// As [`Pair::start_plant`], for one vehicle of a swarm: its children's messages name
    /// its instance ("[plant 3] …"), and they share one CPU at any speed: frames at `--speed
    /// N` go in bursts (see [`crate::pacing`]), each a run of lockstep hand-overs as at
    /// `max`, and with many vehicles on few cores every CPU is busy anyway.
    pub fn start_plant_in_swarm(exe: &Path, args: &SitlArgs) -> Result<Pair, String> {
        let cpu = match args.view_link {
            None => child::lockstep_cpu(args.plant.instance),
            // A browser shows the swarm's page: as `start_plant` does.
            Some(_) => child::lockstep_cpu_beside_the_first(args.plant.instance),
        };
        Pair::start(exe, args, format!(" {}", args.plant.instance), cpu)
    }

    fn start(
        exe: &Path,
        args: &SitlArgs,
        suffix: String,
        cpu: Option<usize>,
    ) -> Result<Pair, String> {
        let instance = args.plant.instance;
        let name = format!("plant{suffix}");
        let plant = Child::spawn(name, exe, &command_lines::plant(args), cpu)
            .map_err(|e| format!("cannot start the plant ({}): {e}", exe.display()))?;
        Ok(Pair {
            exe: exe.to_path_buf(),
            cpu,
            hil_port: ports::hil_port(instance),
            hil_transport: if args.plant.tcp {
                Transport::Tcp
            } else {
                Transport::Udp
            },
            suffix,
            plant,
            autopilot: None,
        })
    }

    /// The plant's HIL port and its transport.
    pub fn hil_port(&self) -> (u16, Transport) {
        (self.hil_port, self.hil_transport)
    }

    /// Whether the plant has opened its HIL port; `None` when nobody can tell (see
    /// [`ready::port_is_open`]).
    pub fn plant_ready(&self) -> Option<bool> {
        ready::port_is_open(self.hil_port, self.hil_transport)
    }

    /// An error naming the child that has exited, with its status and last words.
    pub fn check_alive(&mut self) -> Result<(), String> {
        for c in self.children() {
            if let Some(status) = c.exited() {
                let mut report = format!("the {} exited ({status})", c.name);
                let words = c.last_words();
                if !words.is_empty() {
                    report.push_str("; its last words: ");
                    report.push_str(&words.join(" | "));
                }
                return Err(report);
            }
        }
        Ok(())
    }

    /// Waits up to `timeout` for the plant to open its HIL port (then goes on without seeing
    /// it, as `quadsitl sitl` does); an error naming the plant if it dies meanwhile.
    pub fn wait_plant_ready(&mut self, timeout: std::time::Duration) -> Result<(), String> {
        let since = std::time::Instant::now();
        while since.elapsed() < timeout {
            self.check_alive()?;
            match self.plant_ready() {
                Some(true) | None => return Ok(()),
                Some(false) => std::thread::sleep(std::time::Duration::from_millis(5)),
            }
        }
        Ok(())
    }

    /// Starts the autopilot `args` describe, on the plant's CPU.
    pub fn start_autopilot(&mut self, args: &SitlArgs) -> Result<(), String> {
        let exe = &self.exe;
        let name = format!("autopilot{}", self.suffix);
        let autopilot = Child::spawn(name, exe, &command_lines::autopilot(args), self.cpu)
            .map_err(|e| format!("cannot start the autopilot ({}): {e}", exe.display()))?;
        self.autopilot = Some(autopilot);
        Ok(())
    }

    /// The plant.
    pub fn plant(&self) -> &Child {
        &self.plant
    }

    /// The autopilot, once started.
    pub fn autopilot(&self) -> Option<&Child> {
        self.autopilot.as_ref()
    }

    /// The children started so far, the plant first.
    pub fn children(&mut self) -> Vec<&mut Child> {
        std::iter::once(&mut self.plant)
            .chain(self.autopilot.as_mut())
            .collect()
    }

    /// SIGTERM to both, up to [`child::STOP_GRACE`] to go, then SIGKILL.
    pub fn stop(&mut self) {
        child::stop_all(&mut self.children());
    }

    /// SIGKILL to both now, and reap them.
    pub fn kill(&mut self) {
        for c in self.children() {
            c.kill();
        }
    }
}
