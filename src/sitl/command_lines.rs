//! The two child command lines `quadsitl sitl` runs, rebuilt from its own parsed options.
//!
//! Every value goes out as `--flag=value`, so a negative number (`--home=-35.36,149.16,584`)
//! is never read as a flag, and in a form its parser reads back to the same value (f64's
//! `Display` is the shortest text that round-trips).

use std::ffi::OsString;

use sim_plant::environment::Gusts;
use sim_plant::sensors::{MagField, SensorConfig, SensorPreset, SensorSuite};

use crate::cli::{Effect, PlantArgs, SitlArgs, Speed, Triple};
use crate::ports;

/// The arguments after the executable of `quadsitl plant …` for this SITL.
pub fn plant(args: &SitlArgs) -> Vec<OsString> {
    let p = &args.plant;
    let mut out = vec![OsString::from("plant")];
    let mut flag = |name: &str, value: String| out.push(format!("--{name}={value}").into());
    flag("instance", p.instance.to_string());
    flag("speed", speed(p.speed));
    flag("home", {
        let h = p.home.0;
        triple(&Triple([h.lat_deg, h.lon_deg, h.alt_amsl_m]))
    });
    flag("seed", p.seed.to_string());
    flag(
        "airframe",
        args.plant_airframe.as_ref().unwrap_or(&p.airframe).clone(),
    );
    flag("sensors", sensors(p.sensors).to_string());
    flag("wind", triple(&p.wind));
    flag("gusts", gusts(p.gusts).to_string());
    flag("rate", p.rate.to_string());
    if !p.init.is_empty() {
        let init: Vec<String> = p.init.0.iter().map(|(k, v)| format!("{k}={v}")).collect();
        flag("init", init.join(","));
    }
    if !p.disable.is_empty() {
        let names: Vec<&str> = p.disable.iter().map(|e| effect(*e)).collect();
        flag("disable", names.join(","));
    }
    flag("mag-field", triple(&p.mag_field));
    flag("battery-min", p.battery_min.to_string());
    for f in &p.faults {
        flag("fault", f.clone());
    }
    flag("esc-delay-frames", p.esc_delay_frames.to_string());
    if p.dshot {
        out.push("--dshot".into());
    }
    if p.tcp {
        out.push("--tcp".into());
    }
    out
}

/// The arguments after the executable of `quadsitl autopilot …` for this SITL.
pub fn autopilot(args: &SitlArgs) -> Vec<OsString> {
    let (p, l) = (&args.plant, &args.links);
    let mut out = vec![OsString::from("autopilot")];
    let mut flag = |name: &str, value: String| out.push(format!("--{name}={value}").into());
    flag("instance", p.instance.to_string());
    if p.tcp {
        flag(
            "hil",
            format!("tcp:127.0.0.1:{}", ports::hil_port(p.instance)),
        );
    }
    flag("airframe", p.airframe.clone());
    if let Some(key) = &l.signing_key {
        flag("signing-key", key.clone());
    }
    flag("bind", l.bind.to_string());
    flag("gcs", l.gcs.to_string());
    flag("stream-budget", l.stream_budget.to_string());
    if let Some(budget) = l.gcs_stream_budget {
        flag("gcs-stream-budget", budget.to_string());
    }
    if let Some(link) = args.view_link {
        flag("view-link", link.to_string());
    }
    // The latency first, the user's own parameters after it: the autopilot applies `--param`
    // in order, so a user's EKF2_GPS_DELAY wins.
    flag("param", format!("EKF2_GPS_DELAY={}", gps_delay_ms(p)));
    for o in &l.param_overrides {
        flag("param", format!("{}={}", o.name, o.value));
    }
    out.extend(l.controller.command_line());
    out.extend(l.excite.to_args().into_iter().map(OsString::from));
    // A path need not be UTF-8, so these are built as OsStrings.
    for (flag, path) in [("--params=", &l.params), ("--log=", &l.log)] {
        if let Some(path) = path {
            let mut arg = OsString::from(flag);
            arg.push(path);
            out.push(arg);
        }
    }
    out
}

/// The GPS latency the plant runs with, ms: what the autopilot's EKF2_GPS_DELAY must say.
/// Asked of the plant's own sensor model, so any limit it puts on the preset's figure counts.
pub fn gps_delay_ms(p: &PlantArgs) -> f64 {
    let suite = SensorSuite::new(
        SensorConfig::preset(p.sensors),
        1,
        p.home.0,
        MagField::default(),
        p.seed,
    );
    suite.gps_latency_us() as f64 / 1000.0
}

fn speed(s: Speed) -> String {
    match s {
        Speed::Factor(k) => k.to_string(),
        Speed::Max => "max".into(),
    }
}

fn triple(t: &Triple) -> String {
    let [a, b, c] = t.0;
    format!("{a},{b},{c}")
}

fn sensors(s: SensorPreset) -> &'static str {
    match s {
        SensorPreset::Ideal => "ideal",
        SensorPreset::Default => "default",
        SensorPreset::Noisy => "noisy",
    }
}

fn gusts(g: Gusts) -> &'static str {
    match g {
        Gusts::None => "none",
        Gusts::Light => "light",
        Gusts::Moderate => "moderate",
        Gusts::Severe => "severe",
    }
}

fn effect(e: Effect) -> &'static str {
    match e {
        Effect::Battery => "battery",
        Effect::GroundEffect => "ground-effect",
        Effect::RotorDrag => "rotor-drag",
        Effect::Density => "density",
        Effect::GroundContact => "ground-contact",
        Effect::RotationalDrag => "rotational-drag",
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;
    use crate::cli::{AutopilotArgs, Cli, Command, HilTarget};

    fn sitl(extra: &[&str]) -> SitlArgs {
        let argv = ["quadsitl", "sitl"].iter().chain(extra);
        match Cli::try_parse_from(argv)
            .expect("sitl options parse")
            .command
        {
            Some(Command::Sitl(a)) => a,
            other => panic!("not sitl: {other:?}"),
        }
    }

    fn reparse(args: Vec<OsString>) -> Command {
        let argv = std::iter::once(OsString::from("quadsitl")).chain(args);
        Cli::try_parse_from(argv)
            .expect("a child command line parses")
            .command
            .expect("a subcommand")
    }

    fn reparse_plant(a: &SitlArgs) -> PlantArgs {
        match reparse(plant(a)) {
            Command::Plant(p) if p.action.is_none() => p.serve,
            other => panic!("not plant: {other:?}"),
        }
    }

    fn reparse_autopilot(a: &SitlArgs) -> AutopilotArgs {
        match reparse(autopilot(a)) {
            Command::Autopilot(ap) => ap,
            other => panic!("not autopilot: {other:?}"),
        }
    }

    const EVERYTHING: &[&str] = &[
        "--instance=7",
        "--speed=2.5",
        "--home=-35.363261,149.16523,584.25",
        "--seed=18446744073709551615",
        "--airframe=hexa-x",
        "--sensors=noisy",
        "--wind=-3.5,0.1,-0.25",
        "--gusts=moderate",
        "--rate=1000",
        "--init=pd=-20,phi=-0.1,w3=700",
        "--disable=battery,ground-effect,rotor-drag,density,ground-contact",
        "--mag-field=-12.5,-63.3,0.55",
        "--fault=motor1-off@20",
        "--fault",
        "wind-gust:0,-8,0@10..14",
        "--esc-delay-frames=2",
        "--dshot",
        "--tcp",
        "--params=/tmp/some dir/p.txt",
        "--param=MPC_XY_VEL_MAX=5",
        "--param=EKF2_GPS_DELAY=-0",
        "--param=MC_ROLLRATE_P=0.15000000000000002",
        "--signing-key=00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff",
        "--bind=0.0.0.0",
        "--gcs=[::1]:14999",
        "--gcs-stream-budget=45.5",
    ];

    #[test]
    fn the_plant_reads_back_every_plant_option_unchanged() {
        for extra in [&[][..], EVERYTHING, &["--speed", "max", "--home=0,0,-400"]] {
            let a = sitl(extra);
            assert_eq!(
                format!("{:?}", reparse_plant(&a)),
                format!("{:?}", a.plant),
                "{extra:?}"
            );
        }
    }

    #[test]
    fn negative_values_go_out_attached_to_their_flag() {
        let a = sitl(&["--home", "-35.36,149.16,584", "--wind", "-1,-2,-3"]);
        let line = plant(&a);
        assert!(
            line.contains(&"--home=-35.36,149.16,584".into()),
            "{line:?}"
        );
        assert!(line.contains(&"--wind=-1,-2,-3".into()), "{line:?}");
    }

    #[test]
    fn the_autopilot_reads_back_its_options_with_the_gps_delay_first() {
        let a = sitl(EVERYTHING);
        let ap = reparse_autopilot(&a);
        assert_eq!(ap.instance, 7);
        assert_eq!(ap.hil, HilTarget::Tcp("127.0.0.1:4567".parse().unwrap()));
        assert_eq!(ap.airframe, "hexa-x");
        let (mut expected, got) = (a.links.clone(), ap.links);
        let delay = crate::cli::ParamOverride {
            name: "EKF2_GPS_DELAY".into(),
            value: 100.0,
        };
        expected.param_overrides.insert(0, delay);
        assert_eq!(format!("{got:?}"), format!("{expected:?}"));
        // The user's own EKF2_GPS_DELAY comes after the launcher's, so it is the one in force.
        let last = got
            .param_overrides
            .iter()
            .rfind(|o| o.name == "EKF2_GPS_DELAY");
        assert_eq!(last.map(|o| o.value), Some(0.0));
    }

    #[test]
    fn udp_is_the_autopilots_default_hil_link() {
        let ap = reparse_autopilot(&sitl(&["--instance", "12"]));
        assert_eq!(ap.instance, 12);
        assert_eq!(ap.hil, HilTarget::Udp(None));
        assert_eq!(ap.links.params, None);
        assert_eq!(ap.links.signing_key, None);
    }

    #[test]
    fn ekf2_gps_delay_is_the_plants_latency() {
        let delay = |preset: &str| gps_delay_ms(&sitl(&["--sensors", preset]).plant);
        assert_eq!(delay("ideal"), 0.0);
        assert_eq!(delay("default"), 100.0);
        assert_eq!(delay("noisy"), 100.0);
        let line = autopilot(&sitl(&["--sensors", "ideal"]));
        assert!(
            line.contains(&"--param=EKF2_GPS_DELAY=0".into()),
            "{line:?}"
        );
    }

    #[test]
    fn the_excitation_goes_to_the_autopilot_and_the_plant_airframe_to_the_plant() {
        let a = sitl(&[
            "--plant-airframe=dispersed.toml",
            "--excite=doublet",
            "--axis=yaw,thrust",
            "--excite-after=40",
            "--excite-for=12.5",
        ]);
        assert_eq!(reparse_plant(&a).airframe, "dispersed.toml");
        let ap = reparse_autopilot(&a);
        assert_eq!(ap.airframe, "quad-x");
        assert_eq!(ap.links.excite.excitation(), a.links.excite.excitation());
        let e = ap.links.excite.excitation().expect("an excitation");
        assert_eq!(e.axes.len(), 2);
        assert_eq!((e.start_us, e.axis_duration_s), (40_000_000, 12.5));
        assert_eq!(
            reparse_autopilot(&sitl(&[])).links.excite.excitation(),
            None
        );
    }
}
