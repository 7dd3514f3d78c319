//! Analysis estimators on real MD data that went through the wire format: the elastic
//! gas at n = 0.05, N = 16000, against theory.md §3, §5, §6, §8.

use crate::util::theory;
use gran_node::analysis::collisions::IntervalSums;
use gran_node::analysis::fields::snapshot_stats;
use gran_node::engine::Control;
use gran_node::engine::md::{Md, MdKnobs, MdParams};
use gran_node::protocol::stream::{RunStream, Sink};
use gran_node::protocol::{self, Body, Kind, RunStart};

struct Messages(Vec<Vec<u8>>);

impl Sink for &mut Messages {
    fn send(&mut self, _: Kind, m: Vec<u8>) -> Control {
        self.0.push(m);
        Control::Continue
    }
}

#[test]
fn the_elastic_gas_at_n_005_matches_theory() {
    let l = 80.0 / (2.0 * 2f64.sqrt() * 0.05);
    let p = MdParams {
        particles: 16000,
        box_side: l,
        restitution: 1.0,
        warmup_tau: 3.0,
        tau_max: 60.0,
        snapshot_every: 1.0,
        seed: 17,
        knobs: MdKnobs::default(),
    };
    let start = RunStart {
        dimension: 2,
        scene: "el".into(),
        engine: "md".into(),
        run: 0,
        seed: 17,
        particles: 16000,
        box_side: l,
        restitution: 1.0,
        snapshot_every: 1.0,
        collision_window: 5.0,
        record_probability: 1.0,
        software: "test".into(),
        meta_json: "{}".into(),
    };
    let mut msgs = Messages(vec![]);
    let mut stream = RunStream::new(&mut msgs, &start, 1).expect("stream");
    Md::new(p).expect("md").run(&mut stream);
    drop(stream);
    let (mut times, mut fields, mut windows) = (vec![], vec![], vec![]);
    let mut window = IntervalSums::default();
    for m in &msgs.0 {
        match protocol::decode(m).expect("decodes") {
            (h, Body::Snapshot(s)) => {
                times.push((s.index, s.time));
                if h.tau >= 0.0 {
                    let (pos, vel) = s.points::<glam::DVec2>().expect("2D");
                    fields.push(snapshot_stats(&pos, &vel, l, s.velocity_scale));
                }
            }
            (_, Body::CollisionBatch(c)) if c.interval >= 0 => {
                // Interval k runs from snapshot k to k + 1; windows of 5 are aligned to 0.
                c.records::<glam::DVec2>()
                    .expect("2D")
                    .for_each(|r| window.add(&r, c.probability));
                if (c.interval + 1) % 5 == 0 {
                    windows.push((std::mem::take(&mut window), c.interval + 1));
                }
            }
            _ => {}
        }
    }
    let time_of = |k: i64| times.iter().find(|(j, _)| *j == k).expect("snapshot").1;
    let mut g = vec![];
    let mut phi = vec![];
    for (sums, end) in &windows {
        let dt = time_of(*end) - time_of(end - 5);
        let s = sums.finish(16000.0, 16000.0 / (l * l), dt);
        g.push(s.g_contact);
        phi.push(s.phi_mean_over_pi);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let g0 = theory("g0_n0.05");
    // 12 windows of 80000 collisions: per-window relative SE 0.78 % (theory.md §3), so the
    // mean has about 0.23 %; the target is 1.5 %.
    let gm = mean(&g);
    assert!(
        (gm / g0 - 1.0).abs() < 0.015,
        "g(sigma+) = {gm} vs g0 = {g0}"
    );
    // <phi>_el: about 0.0001 pi per window of 80000; target 0.002 pi.
    let pm = mean(&phi);
    assert!((pm - 0.5952).abs() < 0.002, "<phi>/pi = {pm}");
    // Fields, averaged over the 61 snapshots tau = 0..60 (per-snapshot sd: delta 0.0051,
    // n_M/n_H 0.093, delta_u 1.5e-3; theory.md §8b): targets 0.219 +- 0.004,
    // 1.77 +- 0.05, 0.0560 +- 0.0015.
    let d = mean(&fields.iter().map(|f| f.delta).collect::<Vec<_>>());
    let nm = mean(&fields.iter().map(|f| f.n_max).collect::<Vec<_>>());
    let du = mean(&fields.iter().map(|f| f.delta_u).collect::<Vec<_>>());
    eprintln!(
        "elastic n = 0.05: g = {gm:.4}, phi = {pm:.4} pi, delta = {d:.4}, n_M = {nm:.3}, delta_u = {du:.5}"
    );
    assert!((d - 0.219).abs() < 0.004, "delta_el/n_H = {d}");
    assert!((nm - 1.77).abs() < 0.05, "n_M/n_H = {nm}");
    assert!((du - 0.0560).abs() < 0.0015, "delta_u = {du}");
}

/// The messages of run 0 of the small stable box, full dumps every `full_every`
/// snapshots (reduced snapshots at every one when above 1).
fn small_hcs_run(full_every: u32) -> Vec<Vec<u8>> {
    crate::bodies::md_run("nodes/small-hcs.toml", 1, full_every)
}

#[test]
fn reduced_snapshots_give_the_same_fields_as_full_ones() {
    use gran_node::analysis::Analyzer;
    let key = |m: &[u8]| {
        let h = protocol::decode_header(m).expect("header");
        format!("gran/data/small-hcs/md/0/{}", h.kind.as_str())
    };
    let analyze = |msgs: &[Vec<u8>]| {
        let mut an = Analyzer::default();
        for m in msgs {
            an.add(&key(m), m);
        }
        an
    };
    let (full, reduced) = (small_hcs_run(1), small_hcs_run(5));
    let (a, b) = (analyze(&full), analyze(&reduced));
    let (ra, rb) = (
        a.runs().next().expect("run").1,
        b.runs().next().expect("run").1,
    );
    rb.audit.verdict().expect("the reduced run is complete");
    // Every snapshot has its row, with bit-identical fields (both paths sum per cell).
    assert_eq!(ra.rows.len(), 56);
    assert_eq!(ra.rows, rb.rows);
    assert_eq!(ra.windows(), rb.windows());
    // Full dumps only every 5 tau: 12 of the 56 snapshots (tau = -5, 0, 5, ..., 50).
    let dumps = |msgs: &[Vec<u8>], kind: Kind| {
        msgs.iter()
            .filter(|m| protocol::decode_header(m).expect("header").kind == kind)
            .count()
    };
    assert_eq!(dumps(&reduced, Kind::Snapshot), 12);
    assert_eq!(dumps(&reduced, Kind::Cells), 56);
    assert_eq!(dumps(&full, Kind::Cells), 0);
    // (With N = 1000 a 36 KB reduced snapshot outweighs a 32 KB dump; with the DSMC
    // paper scene's 2.048e6 particles a dump is 65 MB.)
    let bytes = |msgs: &[Vec<u8>]| msgs.iter().map(Vec::len).sum::<usize>();
    eprintln!(
        "small-hcs run 0: {} bytes with full dumps, {} with reduced snapshots",
        bytes(&full),
        bytes(&reduced)
    );
}
