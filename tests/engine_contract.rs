//! The MD engine's exactness contract, against runs of the engine of commit bd59ce1 (the
//! last one before the event core was replaced), recorded then and kept as test data:
//!
//! 1. **The same trajectory while roundoff is below chaos.** `tests/data/engine/traj-*`
//!    are elastic runs (N = 1000 and 16000, n = 0.05 and 0.0125) recorded by bd59ce1's
//!    own router, recorder and engine, full snapshots at tau = 0, 0.25, 0.5, 0.75, 1. This
//!    engine, from the same random start and on bd59ce1's grid, must give the same
//!    positions and velocities within 1e-9 (relative, positions by minimum image) at
//!    tau = 0.25, 0.5 and 1. On this engine's default grid the roundoff of the disks'
//!    advances differs from the first crossing, chaos grows it by about lambda/sigma a
//!    collision, and the trajectories part; the tests print the largest deviation at
//!    every snapshot.
//! 2. **The same statistics.** `small-hcs` (20 runs) and an elastic n = 0.2 scene run
//!    through the engine, the wire format and the analysis in process; zeta, a2, g(sigma+),
//!    <phi> and the collision rate must equal bd59ce1's (measured once by the ignored test
//!    below, kept in `tests/data/engine/bd59ce1-stats.json` with their standard errors)
//!    within 3 combined standard errors.

use crate::util::repo;
use gran_node::engine::{Control, Observer, Snapshot};
use gran_node::protocol::{self, Body};
use std::collections::BTreeMap;

/// Positions and real velocities of one snapshot, in particle-id order.
type State = (Vec<[f64; 2]>, Vec<[f64; 2]>);

/// The full snapshots of a recording, by tau.
fn recorded(name: &str) -> BTreeMap<i64, State> {
    let file = repo(&format!("tests/data/engine/{name}.mcap"));
    let mut out: BTreeMap<i64, State> = BTreeMap::new();
    for m in crate::procs::read_all(&file) {
        let Ok((_, Body::Snapshot(s))) = protocol::decode(&m.data) else {
            continue;
        };
        let (pos, vel) = s.points::<glam::DVec2>().expect("2D");
        let e = out.entry(s.index).or_insert_with(|| {
            let n = s.particles as usize;
            (vec![[0.0; 2]; n], vec![[0.0; 2]; n])
        });
        for (k, (p, v)) in pos.iter().zip(&vel).enumerate() {
            let at = s.first as usize + k;
            e.0[at] = [p.x, p.y];
            e.1[at] = [v.x * s.velocity_scale, v.y * s.velocity_scale];
        }
    }
    out
}

/// Keeps every snapshot of a run, by index.
#[derive(Default)]
struct Keep(BTreeMap<i64, State>);

impl Observer for Keep {
    fn on_snapshot(&mut self, s: &Snapshot<'_>) -> Control {
        let pos = s.pos.iter().map(|p| [p.x, p.y]).collect();
        let k = s.velocity_scale;
        let vel = s.vel.iter().map(|v| [v.x * k, v.y * k]).collect();
        self.0.insert(s.index, (pos, vel));
        Control::Continue
    }
    fn wants_collisions(&self) -> bool {
        false
    }
}

/// Largest relative deviation between two states: positions by minimum image in a box
/// of side `l`, relative to max(|x|, 1); velocities relative to max(|v|, 1).
fn deviation(a: &State, b: &State, l: f64) -> f64 {
    let rel = |d: f64, x: f64| d.abs() / x.abs().max(1.0);
    let mut worst: f64 = 0.0;
    for (p, q) in a.0.iter().zip(&b.0) {
        for c in 0..2 {
            let d = (p[c] - q[c] + 0.5 * l).rem_euclid(l) - 0.5 * l;
            worst = worst.max(rel(d, p[c]));
        }
    }
    for (v, w) in a.1.iter().zip(&b.1) {
        for c in 0..2 {
            worst = worst.max(rel(v[c] - w[c], v[c]));
        }
    }
    worst
}

/// The largest deviation from bd59ce1's run `name` at each snapshot (by index), this
/// engine run with neighbour cells of side `cell` (None: the default).
fn deviations(name: &str, cell: Option<f64>) -> Vec<(i64, f64)> {
    let mut scene = gran_node::config::load_scenes(repo(&format!("tests/data/engine/{name}.toml")))
        .expect("scene")
        .remove(0);
    scene.md.cell_size = cell;
    let old = recorded(name);
    assert_eq!(old.len(), 5, "{name}: snapshots at tau 0, 0.25, ..., 1");
    let mut keep = Keep::default();
    gran_node::engine::md::Md::new(scene.md_params(0))
        .expect("start")
        .run(&mut keep);
    let line = |k: &i64, state: &State| {
        let new = keep.0.get(k).expect("the same snapshot");
        (*k, deviation(state, new, scene.box_side))
    };
    old.iter().map(|(k, s)| line(k, s)).collect()
}

const TRAJECTORIES: [(&str, f64); 4] = [
    ("traj-n0.05-N1000", 0.05),
    ("traj-n0.05-N16000", 0.05),
    ("traj-n0.0125-N1000", 0.0125),
    ("traj-n0.0125-N16000", 0.0125),
];

fn show(name: &str, what: &str, d: &[(i64, f64)]) {
    let line: String = d
        .iter()
        .map(|(k, d)| format!(" tau {:.2} {d:.1e};", *k as f64 * 0.25))
        .collect();
    eprintln!("{name}, {what}: largest relative deviation from bd59ce1,{line}");
}

/// With bd59ce1's grid (cells of side sqrt(0.3 / n), its default) the crossings, and so
/// the roundoff of each disk's advances, fall as they did: the same collision sequence
/// gives the same states within 1e-9 at tau = 0.25, 0.5 and 1 (indices 1, 2, 4).
#[test]
fn the_trajectory_is_bd59ce1s_while_roundoff_is_below_chaos() {
    for (name, n) in TRAJECTORIES {
        let d = deviations(name, Some((0.3f64 / n).sqrt()));
        show(name, "bd59ce1's cells", &d);
        for (k, d) in d.into_iter().filter(|(k, _)| matches!(k, 1 | 2 | 4)) {
            assert!(
                d < 1e-9,
                "{name}: at tau {} deviation {d:e}",
                k as f64 * 0.25
            );
        }
    }
}

/// With this engine's default (larger) cells a disk is advanced at other crossings, so
/// its position differs from bd59ce1's by roundoff (1e-16) from the first crossing on,
/// and chaos multiplies that by about lambda/sigma a collision (7 at n = 0.05, 28 at
/// n = 0.0125). The test prints where the trajectories part; it asserts that at
/// tau = 0.25 they are still the same trajectory (deviation below 1e-6: a wrong contact,
/// a missed collision or a different order would be of order 1 there).
#[test]
fn with_the_default_cells_trajectories_part_by_chaos_alone() {
    for (name, _) in TRAJECTORIES {
        let d = deviations(name, None);
        show(name, "default cells", &d);
        let quarter = d.iter().find(|(k, _)| *k == 1).expect("tau 0.25").1;
        assert!(quarter < 1e-6, "{name}: at tau 0.25 deviation {quarter:e}");
    }
}

/// The numbers compared, from a sweep point's summary (value, SE).
const STATS: [&str; 5] = [
    "zeta_star_measured",
    "a2_hcs",
    "g_contact_hcs",
    "phi_mean_elastic_over_pi",
    "collision_rate_elastic_over_theory",
];
/// The dense elastic scene's numbers.
const DENSE: [&str; 3] = [
    "g_contact_elastic",
    "phi_mean_elastic_over_pi",
    "collision_rate_elastic_over_theory",
];

/// This engine's statistics of both scenes: `{scene: {key: [value, se]}}`.
fn statistics() -> serde_json::Value {
    let mut out = serde_json::Map::new();
    for (file, keys) in [
        ("nodes/small-hcs.toml", &STATS[..]),
        ("tests/data/engine/elastic-n0.2.toml", &DENSE[..]),
    ] {
        let scene = gran_node::config::load_scenes(repo(file))
            .expect("scene")
            .remove(0);
        let point = gran_node::node::sweep::run_with_collisions(gran_node::node::sweep::Variant {
            group: "contract".into(),
            label: scene.name.clone(),
            x: 0.0,
            y: 0.0,
            scene: scene.clone(),
        })
        .expect("runs");
        let json: serde_json::Value =
            serde_json::from_str(&point.summary.to_json()).expect("summary json");
        let mut m = serde_json::Map::new();
        for k in keys {
            let (v, e) = (&json[*k], &json[format!("{k}_err")]);
            m.insert(k.to_string(), serde_json::json!([v, e]));
        }
        let r = point.hcs_rate;
        if r.value.is_finite() {
            m.insert("hcs_rate".into(), serde_json::json!([r.value, r.err]));
        }
        out.insert(scene.name, serde_json::Value::Object(m));
    }
    serde_json::Value::Object(out)
}

/// Measures the statistics with this build (run once on bd59ce1 to make the data file:
/// `cargo test --test integration engine_contract::print_statistics -- --ignored`).
#[test]
#[ignore]
fn print_statistics() {
    println!(
        "{}",
        serde_json::to_string_pretty(&statistics()).expect("json")
    );
}

#[test]
fn the_statistics_are_bd59ce1s_within_three_standard_errors() {
    let text = std::fs::read_to_string(repo("tests/data/engine/bd59ce1-stats.json"))
        .expect("bd59ce1's statistics");
    let old: serde_json::Value = serde_json::from_str(&text).expect("json");
    let new = statistics();
    let mut compared = 0;
    for (scene, keys) in old.as_object().expect("scenes") {
        for (k, then) in keys.as_object().expect("numbers") {
            let pair = |v: &serde_json::Value| -> (f64, f64) {
                let f = |i: usize| v[i].as_f64().unwrap_or_else(|| panic!("{scene}.{k}: {v}"));
                (f(0), f(1))
            };
            let ((a, sa), (b, sb)) = (pair(then), pair(&new[scene][k]));
            let se = (sa * sa + sb * sb).sqrt();
            eprintln!("{scene}.{k}: bd59ce1 {a:.5} +- {sa:.5}, now {b:.5} +- {sb:.5}");
            assert!(se > 0.0, "{scene}.{k}: no standard error");
            assert!(
                (a - b).abs() <= 3.0 * se,
                "{scene}.{k}: {b} differs from bd59ce1's {a} by more than 3 SE ({se})"
            );
            compared += 1;
        }
    }
    assert_eq!(
        compared,
        STATS.len() + DENSE.len() + 1,
        "every number compared"
    );
}
