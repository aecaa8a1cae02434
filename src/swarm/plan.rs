//! A swarm's vehicles, each a `sitl`'s options, decided before anything starts: which
//! instances, each one's home, seed, faults and share of the GCS port. Every refusal is one
//! line naming the option and the reason.

use crate::cli::{InstanceRange, SitlArgs, SwarmArgs};
use crate::ports;

/// Messages a second the one GCS port (14550) may carry from the whole swarm: what one
/// QGroundControl keeps up with.
pub const GCS_PORT_MSGS_PER_S: f64 = 10_000.0;
/// Of each vehicle's share, what is kept for the messages no budget thins (HEARTBEAT at
/// 1 Hz and on each mode change, STATUSTEXT, acknowledgements), per second.
const UNTHINNED_MSGS_PER_S: f64 = 5.0;

/// The swarm: its instances and each vehicle's options.
#[derive(Debug)]
pub struct Plan {
    pub instances: InstanceRange,
    pub vehicles: Vec<SitlArgs>,
}

/// The instances N and `--instances` ask for: given both, they must agree.
pub fn instances(
    count: Option<u16>,
    range: Option<InstanceRange>,
) -> Result<InstanceRange, String> {
    match (count, range) {
        (None, None) => Err("swarm: give N, the vehicles, or --instances A..=B".into()),
        (Some(n), None) if n > ports::MAX_INSTANCE + 1 || n == 0 => Err(format!(
            "swarm: N = {n}: 1..={} vehicles",
            ports::MAX_INSTANCE + 1
        )),
        (Some(n), None) => Ok(InstanceRange {
            first: 0,
            last: n - 1,
        }),
        (None, Some(r)) => Ok(r),
        (Some(n), Some(r)) if n == r.len() => Ok(r),
        (Some(n), Some(r)) => Err(format!(
            "swarm: N = {n} but --instances {r} holds {} instances",
            r.len()
        )),
    }
}

/// A `--fault` entry: for every vehicle, or (`K:SPEC`) for instance K alone.
fn split_fault(entry: &str) -> Result<(Option<u16>, &str), String> {
    let Some((head, spec)) = entry.split_once(':') else {
        return Ok((None, entry));
    };
    if head.is_empty() || !head.bytes().all(|b| b.is_ascii_digit()) {
        // A fault's own argument (`gps-jump:50,0@12`): no instance prefix.
        return Ok((None, entry));
    }
    let instance = head
        .parse::<u16>()
        .map_err(|_| format!("--fault {entry:?}: {head} is not an instance"))?;
    Ok((Some(instance), spec))
}

/// Each vehicle's seed: derived from the swarm's seed and the instance alone, as a Monte
/// Carlo trial's is from its index, so vehicle I flies the same noise in any swarm.
pub fn vehicle_seed(seed: u64, instance: u16) -> u64 {
    workbench::campaign::trial_seed(seed, u64::from(instance))
}

/// The GCS stream budget of each of `count` vehicles: their shares of the port's.
pub fn gcs_share(count: u16) -> f64 {
    (GCS_PORT_MSGS_PER_S / f64::from(count) - UNTHINNED_MSGS_PER_S).max(1.0)
}

/// Every vehicle's options, or the refusal.
pub fn plan(args: &SwarmArgs) -> Result<Plan, String> {
    let base = &args.sitl;
    if base.plant.instance != 0 {
        return Err("swarm: --instance is one vehicle's; give --instances A..=B".into());
    }
    if let Some(path) = &base.links.params {
        return Err(format!(
            "swarm: --params {}: each vehicle keeps its own quadsitl-params-I.toml",
            path.display()
        ));
    }
    let instances = instances(args.count, args.instances)?;
    let homes = args
        .layout
        .homes(base.plant.home.0, instances.len() as usize)?;
    let mut faults: Vec<(Option<u16>, String)> = Vec::with_capacity(base.plant.faults.len());
    for entry in &base.plant.faults {
        let (only, spec) = split_fault(entry)?;
        if let Some(k) = only.filter(|k| !instances.iter().contains(k)) {
            return Err(format!(
                "--fault {entry:?}: instance {k} is not in the swarm ({instances})"
            ));
        }
        faults.push((only, spec.to_string()));
    }
    let share = gcs_share(instances.len());
    let gcs_budget = match base
        .links
        .gcs_stream_budget
        .unwrap_or(base.links.stream_budget)
    {
        0.0 => share,
        own => own.min(share),
    };
    let vehicles = instances
        .iter()
        .zip(homes)
        .map(|(instance, home)| {
            let mut v = base.clone();
            v.plant.instance = instance;
            v.plant.home = crate::cli::Home(home);
            v.plant.seed = vehicle_seed(base.plant.seed, instance);
            v.plant.faults = faults
                .iter()
                .filter(|(only, _)| only.is_none_or(|k| k == instance))
                .map(|(_, spec)| spec.clone())
                .collect();
            v.links.gcs_stream_budget = Some(gcs_budget);
            v
        })
        .collect();
    Ok(Plan {
        instances,
        vehicles,
    })
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;
    use crate::cli::{Cli, Command};

    fn swarm(argv: &[&str]) -> SwarmArgs {
        let argv = ["quadsitl", "swarm"].iter().chain(argv);
        match Cli::try_parse_from(argv).expect("parses").command {
            Some(Command::Swarm(a)) => a,
            other => panic!("not swarm: {other:?}"),
        }
    }

    #[test]
    fn n_or_a_range_or_both_agreeing() {
        let r = |a, b| InstanceRange { first: a, last: b };
        assert_eq!(instances(Some(20), None), Ok(r(0, 19)));
        assert_eq!(instances(None, Some(r(170, 189))), Ok(r(170, 189)));
        assert_eq!(instances(Some(20), Some(r(170, 189))), Ok(r(170, 189)));
        assert!(instances(Some(19), Some(r(170, 189))).is_err());
        assert!(instances(None, None).is_err());
    }

    #[test]
    fn each_vehicle_has_its_instance_seed_home_and_faults() {
        let p = plan(&swarm(&[
            "--instances=10..=13",
            "--seed=7",
            "--fault=motor1-off@20",
            "--fault=12:gps-jump:50,0@12..17",
        ]))
        .unwrap();
        assert_eq!(p.vehicles.len(), 4);
        let seeds: std::collections::HashSet<u64> =
            p.vehicles.iter().map(|v| v.plant.seed).collect();
        assert_eq!(seeds.len(), 4);
        for (v, instance) in p.vehicles.iter().zip(10..) {
            assert_eq!(v.plant.instance, instance);
            assert_eq!(v.plant.seed, vehicle_seed(7, instance));
            let mut expected = vec!["motor1-off@20".to_string()];
            if instance == 12 {
                expected.push("gps-jump:50,0@12..17".into());
            }
            assert_eq!(v.plant.faults, expected);
            assert_eq!(v.links.gcs_stream_budget, Some(gcs_share(4).min(2600.0)));
        }
        // The grid's second vehicle is 10 m east of the first.
        let d = p.vehicles[0]
            .plant
            .home
            .0
            .ned_to(&p.vehicles[1].plant.home.0);
        assert!((d.y - 10.0).abs() < 1e-6, "{d}");
    }

    #[test]
    fn the_gcs_port_carries_at_most_its_budget() {
        for n in [1u16, 20, 38, 100, 200] {
            let all = f64::from(n) * (gcs_share(n) + UNTHINNED_MSGS_PER_S);
            assert!(all <= GCS_PORT_MSGS_PER_S + 1e-9, "{n}: {all}");
        }
        // 200 vehicles: 45 stream messages a second each.
        assert_eq!(gcs_share(200), 45.0);
    }

    #[test]
    fn refusals_name_the_option() {
        let refused = |argv: &[&str]| plan(&swarm(argv)).unwrap_err();
        assert!(refused(&["3", "--fault=5:motor1-off@2"]).contains("instance 5"));
        assert!(refused(&["3", "--instance=4"]).contains("--instances"));
        assert!(refused(&["3", "--params=p.toml"]).contains("--params"));
        assert!(refused(&["3", "--instances=0..=3"]).contains("holds 4"));
    }
}
