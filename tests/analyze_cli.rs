//! `gran-node analyze` on a real recording: the 20 runs of the stable box, recorded
//! through the wire format into MCAP, analyzed by the binary, checked against theory.

use crate::util::{repo, theory};
use gran_node::engine::Control;
use gran_node::engine::md::Md;
use gran_node::protocol::Kind;
use gran_node::protocol::keys::{Id, RunKey};
use gran_node::protocol::stream::{RunStream, Sink};
use gran_node::record::Recorder;
use std::collections::BTreeMap;

struct ToFile<'a> {
    rec: &'a mut Recorder<std::io::BufWriter<std::fs::File>>,
    run: RunKey,
}

impl Sink for ToFile<'_> {
    fn send(&mut self, kind: Kind, m: Vec<u8>) -> Control {
        self.rec
            .write(&self.run.data(kind), &m, 0, 0)
            .expect("write");
        Control::Continue
    }
}

#[test]
fn the_stable_box_summary_matches_theory() {
    let scene = gran_node::config::load_scenes(repo("nodes/small-hcs.toml"))
        .expect("scene")
        .remove(0);
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("hcs.mcap");
    let f = std::io::BufWriter::new(std::fs::File::create(&file).expect("create"));
    let mut rec = Recorder::new(f, &BTreeMap::new()).expect("recorder");
    for k in 0..scene.runs {
        let run = RunKey {
            scene: Id::new("scene", &scene.name).expect("id"),
            engine: Id::new("engine", "md").expect("id"),
            run: k,
        };
        let start =
            gran_node::bus::publish::run_start(&scene, gran_node::config::EngineKind::Md, k);
        let mut stream = RunStream::new(ToFile { rec: &mut rec, run }, &start, 1).expect("stream");
        let r = Md::new(scene.md_params(k)).expect("md").run(&mut stream);
        stream
            .finish(0, r.events.collisions, 0.0, "")
            .expect("finish");
    }
    rec.finish().expect("finish");
    let out = dir.path().join("out");
    crate::procs::analyze_file(&file, &out);
    let s = crate::procs::summary_of(&out, "small-hcs/md");
    eprintln!("small-hcs summary: {s}");
    assert_eq!(s["complete"], true, "{s}");
    assert_eq!(s["runs"], 20);
    // Stable box: the plateau never ends, so there is no tau_st, tau* or s_n.
    assert!(
        s["tau_st"].is_null() && s["tau_star"].is_null() && s["s_n"].is_null(),
        "{s}"
    );
    let num = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{k} missing: {s}"));
    // The same bands as the engine's own HCS test (md_physics): zeta 1 %, a2 +- 0.006.
    let zeta_eff = theory("zeta_eff_per_actual_collision_vNE");
    assert!(
        (num("zeta_star_measured") / zeta_eff - 1.0).abs() < 0.01,
        "{s}"
    );
    assert!(num("zeta_star_measured_err") < 0.002 * zeta_eff);
    assert!(
        (num("a2_hcs") + 0.030).abs() < 0.006 && num("a2_hcs_err") <= 0.002,
        "{s}"
    );
    // g_HCS = (1+alpha)/(2 alpha) g0 = 1.0720 at n = 0.0125, within 2 % (the band;
    // about 8 windows x 20 runs of 5000 collisions, SE ~ 0.2 %).
    let g_hcs = theory("gHCS_n0.0125");
    assert!((num("g_contact_hcs") / g_hcs - 1.0).abs() < 0.02, "{s}");
    // The warm-up of 5 tau is one elastic window: <phi>_el and Enskog's rate.
    assert!(
        (num("phi_mean_elastic_over_pi") - 0.5952).abs() < 0.002,
        "{s}"
    );
    assert!(
        (num("collision_rate_elastic_over_theory") - 1.0).abs() < 0.01,
        "{s}"
    );
    // P(|b|) stays uniform (density 2 per sigma) in every window: 20 runs x ~5000
    // collisions a window give about 5000 per bin, SE 1.4 % of 2; 6 SE.
    let pb = std::fs::read_to_string(out.join("small-hcs/md/p_b.csv")).expect("p_b.csv");
    for line in pb.lines().skip(1) {
        for v in line.split(',').skip(1) {
            let v: f64 = v.parse().expect("number");
            assert!((v - 2.0).abs() < 6.0 * 0.028, "P(b) bin {v} in {line}");
        }
    }
    crate::util::assert_figures(&out.join("small-hcs/md"));
    let ts = std::fs::read_to_string(out.join("small-hcs/md/timeseries.csv")).expect("csv");
    assert_eq!(
        ts.lines().count(),
        1 + 56,
        "header and one row per snapshot tau -5..50"
    );
}
