//! Scene files: every shipped file in `nodes/` loads, every fixture in
//! `tests/config/bad/` fails with its one-line message, run seeds are distinct and
//! suites resolve their entries relative to their own folder.

use std::collections::HashSet;
use std::fs;
use std::path::{Path, PathBuf};

use gran_node::config::{self, EngineKind, Loaded, Scene};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The `.toml` files of `dir`, sorted.
fn toml_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

fn load_one(path: &Path) -> Scene {
    match config::load(path) {
        Ok(Loaded::Scene(scene)) => *scene,
        Ok(Loaded::Suite(_)) => panic!("{}: is a suite", path.display()),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn every_node_file_loads() {
    let files = toml_files(&root().join("nodes"));
    assert!(files.len() >= 7, "nodes/ holds {} files", files.len());
    for path in &files {
        let scenes = config::load_scenes(path).unwrap_or_else(|e| panic!("{e}"));
        assert!(!scenes.is_empty(), "{}", path.display());
        for scene in &scenes {
            let expected = scene.path.file_stem().unwrap().to_str().unwrap();
            assert_eq!(scene.name, expected, "name of {}", scene.path.display());
            let engine = if expected.contains("dsmc") {
                EngineKind::Dsmc
            } else {
                EngineKind::Md
            };
            assert_eq!(scene.engine, engine, "engine of {}", scene.path.display());
        }
    }
}

#[test]
fn paper_scenes_have_the_paper_particle_counts() {
    let nodes = root().join("nodes");
    for (file, density, particles) in [
        ("paper-md-n0.05.toml", 0.05, 16000),
        ("paper-md-n0.0125.toml", 0.0125, 64000),
    ] {
        let scene = load_one(&nodes.join(file));
        assert_eq!(scene.particles, particles, "{file}");
        assert_eq!(scene.density, density);
        assert_eq!(scene.box_mfp, 80.0);
        let lambda = 1.0 / (2.0 * 2f64.sqrt() * density);
        assert!((scene.box_side - 80.0 * lambda).abs() < 1e-9 * scene.box_side);
        assert_eq!((scene.restitution, scene.runs, scene.seed), (0.9, 10, 1));
        assert_eq!((scene.warmup_tau, scene.tau_max), (10.0, 200.0));
        assert_eq!((scene.snapshot_every, scene.collision_window), (1.0, 5.0));
        assert_eq!(scene.md.tc, Some(1e-5));
        let params = scene.md_params(0);
        assert_eq!(params.particles, particles);
        assert!((params.density() - density).abs() < 1e-12);
    }
    let suite = config::load_scenes(nodes.join("paper.toml")).unwrap();
    let counts: Vec<usize> = suite.iter().map(|s| s.particles).collect();
    assert_eq!(counts, [16000, 64000, 16000]);
    // The DSMC scene: the paper's 2.048e6 simulated particles, 3 runs.
    assert_eq!(suite[2].engine, EngineKind::Dsmc);
    assert_eq!((suite[2].dsmc.particles, suite[2].runs), (2_048_000, 3));
    assert_eq!(suite[0].path, nodes.join("paper-md-n0.05.toml"));
}

#[test]
fn small_and_collapse_scenes() {
    let nodes = root().join("nodes");
    assert_eq!(load_one(&nodes.join("small-hcs.toml")).particles, 1000);
    let elastic = load_one(&nodes.join("small-elastic.toml"));
    assert_eq!((elastic.restitution, elastic.particles), (1.0, 1000));
    let collapse = load_one(&nodes.join("collapse.toml"));
    let with_tc = load_one(&nodes.join("collapse-tc.toml"));
    assert_eq!(collapse.md.tc, None);
    assert_eq!(with_tc.md.tc, Some(1e-3));
    assert_eq!((collapse.restitution, collapse.particles), (0.3, 2000));
    assert_eq!(collapse.md_params(0), {
        let mut p = with_tc.md_params(0);
        p.knobs.tc = None;
        p
    });
}

/// The fragment after `# expect: ` on the first line of a fixture.
fn expected_fragment(path: &Path) -> String {
    let text = fs::read_to_string(path).unwrap();
    let first = text.lines().next().unwrap_or("");
    first
        .strip_prefix("# expect: ")
        .unwrap_or_else(|| panic!("{}: first line must be `# expect: ...`", path.display()))
        .to_owned()
}

#[test]
fn every_bad_fixture_fails_with_its_message() {
    let files = toml_files(&root().join("tests/config/bad"));
    assert!(files.len() >= 13, "only {} fixtures", files.len());
    let failures: Vec<String> = files.iter().filter_map(|p| fixture_failure(p)).collect();
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// Why the fixture at `path` does not fail as its first line says, if it does not.
fn fixture_failure(path: &Path) -> Option<String> {
    let fragment = expected_fragment(path);
    let message = match config::load(path) {
        Ok(_) => return Some(format!("{}: accepted", path.display())),
        Err(e) => e.to_string(),
    };
    let prefix = format!("{}: ", path.display());
    if message.contains('\n') || !message.starts_with(&prefix) || !message.contains(&fragment) {
        Some(format!("got:    {message}\nwanted: {fragment}"))
    } else {
        None
    }
}

#[test]
fn missing_file_names_the_file() {
    let path = root().join("tests/config/no-such-file.toml");
    let message = config::load(&path).unwrap_err().to_string();
    assert!(message.starts_with(&format!("{}: cannot read: ", path.display())));
}

#[test]
fn run_seeds_are_deterministic_and_distinct() {
    let nodes = root().join("nodes");
    let scene = load_one(&nodes.join("paper-md-n0.05.toml"));
    let again = load_one(&nodes.join("paper-md-n0.05.toml"));
    let seeds: Vec<u64> = (0..1000).map(|k| scene.run_seed(k)).collect();
    let repeat: Vec<u64> = (0..1000).map(|k| again.run_seed(k)).collect();
    assert_eq!(seeds, repeat);
    let distinct: HashSet<u64> = seeds.iter().copied().collect();
    assert_eq!(distinct.len(), seeds.len());
    assert!(!distinct.contains(&scene.seed));
    assert_eq!(scene.md_params(7).seed, seeds[7]);
    for seed in 0..10_000 {
        let scene = Scene {
            seed,
            ..scene.clone()
        };
        assert_ne!(scene.run_seed(0), seed);
    }
}

#[test]
fn suite_resolves_paths_relative_to_its_folder() {
    let dir = root().join("tests/config/suite");
    let scenes = config::load_scenes(dir.join("suite.toml")).unwrap();
    let names: Vec<&str> = scenes.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["suite-a", "suite-b"]);
    assert_eq!(scenes[1].path, dir.join("sub/b.toml"));
    assert_eq!(scenes[1].engine, EngineKind::Dsmc);
    let up = config::load_scenes(dir.join("sub/up.toml")).unwrap();
    let names: Vec<&str> = up.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["suite-b", "suite-a"]);
    assert_eq!(up[1].path, dir.join("sub/../a.toml"));
}

#[test]
fn suite_in_a_temporary_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = fs::read_to_string(root().join("nodes/small-elastic.toml")).unwrap();
    fs::create_dir(tmp.path().join("scenes")).unwrap();
    fs::write(tmp.path().join("scenes/one.toml"), scene).unwrap();
    let suite = tmp.path().join("suite.toml");
    fs::write(&suite, "[suite]\nscenes = [\"scenes/one.toml\"]\n").unwrap();
    match config::load(&suite).unwrap() {
        Loaded::Suite(s) => {
            assert_eq!(s.path, suite);
            assert_eq!(s.scenes.len(), 1);
            assert_eq!(s.scenes[0].path, tmp.path().join("scenes/one.toml"));
        }
        Loaded::Scene(_) => panic!("a suite loaded as a scene"),
    }
}

#[test]
fn engine_override() {
    let nodes = root().join("nodes");
    let loaded = config::load(nodes.join("paper.toml")).unwrap();
    let scenes = loaded.with_engine(EngineKind::Dsmc).into_scenes();
    assert!(scenes.iter().all(|s| s.engine == EngineKind::Dsmc));
    let scene = load_one(&nodes.join("small-hcs.toml")).with_engine(EngineKind::Md);
    assert_eq!(scene.engine, EngineKind::Md);
}
