//! Unit tests of scene-file parsing and validation.

use std::f64::consts::SQRT_2;

use super::geometry::mean_free_path;
use super::*;

const BASE: &str = r#"
[scene]
name = "t"
engine = "md"
density = 0.05
box_mfp = 80.0
restitution = 0.9
warmup_tau = 10.0
tau_max = 200.0
snapshot_every = 1.0
collision_window = 5.0
runs = 10
seed = 1
"#;

fn parse(text: &str) -> Result<Scene, ConfigError> {
    parse_scene("x.toml", text)
}

fn error(text: &str) -> String {
    match parse(text) {
        Ok(scene) => panic!("accepted: {scene:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn config_paper_geometry() {
    let scene = parse(BASE).unwrap();
    assert_eq!(scene.particles, 16000);
    assert!((scene.box_side - 80.0 / (2.0 * SQRT_2 * 0.05)).abs() < 1e-12);
    assert_eq!(scene.box_mfp, 80.0);
    assert_eq!(scene.md, MdKnobs::default());
    let dilute = BASE.replace("0.05", "0.0125");
    assert_eq!(parse(&dilute).unwrap().particles, 64000);
}

#[test]
fn config_particles_give_box_side() {
    let text = BASE.replace("box_mfp = 80.0", "particles = 1000");
    let scene = parse(&text).unwrap();
    assert!((scene.box_side - (1000.0f64 / 0.05).sqrt()).abs() < 1e-12);
    assert!((scene.box_mfp * mean_free_path(0.05) - scene.box_side).abs() < 1e-9);
    let md = scene.md_params(3);
    assert_eq!(md.particles, 1000);
    assert!((md.density() - 0.05).abs() < 1e-12);
    assert_eq!(md.seed, scene.run_seed(3));
}

#[test]
fn config_3d_geometry_uses_the_sphere_mean_free_path() {
    let text = BASE
        .replace("density = 0.05", "dimension = 3\ndensity = 0.2")
        .replace("box_mfp = 80.0", "box_mfp = 10.0");
    let scene = parse(&text).unwrap();
    assert_eq!(scene.dimension, Dimension::Three);
    let lambda = 1.0 / (SQRT_2 * std::f64::consts::PI * 0.2);
    assert!((scene.box_side - 10.0 * lambda).abs() < 1e-12);
    // N = n L^3 = 0.2 * 11.254^3 = 285.1.
    assert_eq!(scene.particles, 285);
    let by_count = text.replace("box_mfp = 10.0", "particles = 1000");
    let scene = parse(&by_count).unwrap();
    assert!((scene.box_side - (1000.0f64 / 0.2).cbrt()).abs() < 1e-12);
    assert!((scene.md_params(0).density_in(3) - 0.2).abs() < 1e-12);
    assert_eq!(parse(BASE).unwrap().dimension, Dimension::Two);
}

#[test]
fn config_md_knobs() {
    let text = format!("{BASE}[md]\ncell_size = 2.5\ntc = 1e-5\ncollapse_collisions = 50\n");
    let knobs = parse(&text).unwrap().md;
    assert_eq!(knobs.cell_size, Some(2.5));
    assert_eq!(knobs.tc, Some(1e-5));
    assert_eq!(knobs.collapse_collisions, 50);
    assert_eq!(knobs.rescale_below, MdKnobs::default().rescale_below);
}

#[test]
fn config_splitmix_reference_values() {
    assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
    let scene = parse(BASE).unwrap();
    assert_eq!(scene.run_seed(0), 16_860_738_450_190_168_606);
    assert_eq!(scene.run_seed(1), 16_171_810_823_986_729_605);
}

#[test]
fn config_messages_are_one_line() {
    let e = error(&BASE.replace("0.9", "1.3"));
    assert_eq!(e, "x.toml: scene.restitution = 1.3, must be in (0, 1]");
    let e = error(&BASE.replace("density = 0.05", "density = \"0.05\""));
    assert!(
        e.starts_with("x.toml: line 5, column 11 in [scene], `density"),
        "{e}"
    );
    assert!(!e.contains('\n'), "{e}");
    let e = error(&BASE.replace("seed = 1", "seed = "));
    assert!(!e.contains('\n'), "{e}");
}

#[test]
fn config_non_finite_rejected() {
    let e = error(&BASE.replace("tau_max = 200.0", "tau_max = inf"));
    assert!(
        e.contains("scene.tau_max = inf, must be a finite number"),
        "{e}"
    );
    let e = error(&BASE.replace("box_mfp = 80.0", "box_mfp = nan"));
    assert!(e.contains("scene.box_mfp = NaN"), "{e}");
}

#[test]
fn config_window_multiple_tolerance() {
    let ok = BASE.replace("collision_window = 5.0", "collision_window = 0.3");
    let ok = ok.replace("snapshot_every = 1.0", "snapshot_every = 0.1");
    assert_eq!(parse(&ok).unwrap().collision_window, 0.3);
    let bad = BASE.replace("collision_window = 5.0", "collision_window = 0.5");
    assert!(error(&bad).contains("whole multiple"));
}

#[test]
fn config_engine_override_and_parse() {
    let scene = parse(BASE).unwrap().with_engine(EngineKind::Dsmc);
    assert_eq!(scene.engine, EngineKind::Dsmc);
    assert_eq!("md".parse::<EngineKind>(), Ok(EngineKind::Md));
    assert!("mc".parse::<EngineKind>().is_err());
    assert_eq!(EngineKind::Dsmc.to_string(), "dsmc");
}
