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

/// The rows of a CSV file: its header's column names and each line's fields.
fn csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).expect("csv");
    let mut lines = text.lines();
    let head = lines.next().expect("header");
    let cols = head.split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (cols, rows)
}

/// The float in column `name` of `row`.
fn field(cols: &[String], row: &[String], name: &str) -> f64 {
    let k = cols.iter().position(|c| c == name).expect("column");
    row[k].parse().expect("a number")
}

#[test]
fn a_real_3d_run_is_analysed_to_theory_and_its_recording_to_the_same_files() {
    // Two runs each of 4556 spheres at n = 0.05, alpha = 0.9, L = 10 lambda_H (a stable
    // HCS), MD and DSMC, tau to 10, through `gran-node run` (live analysis) and then
    // `gran-node analyze --input recording.mcap` (replay).
    let dir = tempfile::tempdir().expect("tempdir");
    let [md, dsmc] = crate::md3d::small_hcs_pair(dir.path(), "a3", 10.0, 2);
    let out = dir.path().join("bus");
    let run = crate::procs::bin()
        .arg("run")
        .args([&md, &dsmc])
        .arg("--out")
        .arg(&out)
        .output()
        .expect("run");
    let said =
        String::from_utf8_lossy(&run.stderr).into_owned() + &String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success() && said.contains("4 completed"),
        "{said}"
    );
    let replay = dir.path().join("replay");
    let o = crate::procs::bin()
        .args(["analyze", "--input"])
        .arg(out.join("recording.mcap"))
        .arg("--out")
        .arg(&replay)
        .output()
        .expect("analyze");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dim = gran_node::theory::Dim::Three;
    let alpha = 0.9;
    let zeta = dim.zeta_eff(alpha, dim.a2_vne(alpha));
    assert!((zeta - 0.063103).abs() < 1e-6, "{zeta}");
    // The report: the 3D theory beside the numbers, the nine figures (3 to 5 from the
    // cubic field grid), and for each group the slice and projection strips and their
    // animations.
    let report = std::fs::read_to_string(out.join("index.html")).expect("report");
    let g_hcs = format!("g_HCS = {:.4}", dim.g_hcs(0.05, alpha));
    for want in ["L_c = 25.30 λ_H", "ζ_eff = 0.0631", &g_hcs] {
        assert!(report.contains(want), "report lacks {want:?}");
    }
    assert!(
        !report.contains("L_c = 23.36"),
        "a 2D theory value in a 3D report"
    );
    for group in ["a3-md/md", "a3-dsmc/dsmc"] {
        let g = out.join("analysis").join(group);
        for stem in ["fig3_delta", "fig4_n_max", "fig5_delta_u"] {
            let svg = std::fs::read_to_string(g.join(format!("{stem}.svg"))).expect("figure");
            assert!(
                svg.contains("polyline") || svg.contains("circle"),
                "{group}/{stem} empty"
            );
        }
        for view in ["slice", "projection"] {
            for f in ["density", "vorticity"] {
                let stem = format!("maps/run-0-{view}-{f}");
                let png = std::fs::read(g.join(format!("{stem}.png"))).expect("strip");
                let gif = std::fs::read(g.join(format!("{stem}.gif"))).expect("animation");
                assert!(
                    png.starts_with(b"\x89PNG") && gif.starts_with(b"GIF8"),
                    "{stem}"
                );
                let src = format!("analysis/{group}/{stem}.png");
                assert!(report.contains(&src), "report lacks {src}");
            }
        }
    }
    for group in ["a3-md/md", "a3-dsmc/dsmc"] {
        let live = out.join("analysis").join(group);
        // live = replay, byte for byte: every file of the group (tables, summary, figures,
        // and the map strips and animations).
        let mut files = 0;
        let maps = live.join("maps");
        let entries = std::fs::read_dir(&live)
            .expect("live group")
            .chain(std::fs::read_dir(&maps).expect("live maps"));
        for e in entries {
            let path = e.expect("entry").path();
            if path.is_file() {
                let rel = path.strip_prefix(&live).expect("under the group");
                let name = rel.as_os_str();
                let replayed = std::fs::read(replay.join(group).join(rel)).expect("replayed");
                assert!(
                    std::fs::read(&path).expect("live") == replayed,
                    "{group}/{name:?} differs between live and recorded analysis"
                );
                files += 1;
            }
        }
        assert!(files >= 26, "{group}: {files} files");
        let (cols, rows) = csv(&live.join("timeseries.csv"));
        // T on Haff's line with the first Sonine zeta per collision: one snapshot of 2
        // runs of 4556 spheres has an sd of T about 1.2 % / sqrt(2) (tests/md3d.rs);
        // 4 % at every tau in [1, 10] (the relaxation of a2 from 0 shifts ln T by
        // 2 (zeta_eff - zeta0) tau, 0.1 % at tau 10).
        for r in rows.iter().filter(|r| field(&cols, r, "tau") >= 1.0) {
            let tau = field(&cols, r, "tau");
            let haff = (-2.0 * zeta * tau).exp();
            let t = field(&cols, r, "temperature");
            assert!(
                (t / haff - 1.0).abs() < 0.04,
                "{group} tau {tau}: T {t}, Haff {haff}"
            );
        }
        // The fields on the 6^3 grid of a stable box (grid_side_3d(4556): 21 spheres a
        // cell) stay at their warm-up noise level. Measured over the 10 runs of this scene
        // to tau 30 (300 snapshot-runs): delta/delta_el 1.006, sd 0.050 a run and
        // snapshot; delta_u/delta_u^el 1.033 (the HCS's slow rise below L_c), sd 0.063;
        // n_M/n_H 1.594, sd 0.098 (the largest of 216 Poisson(21) cells: skewed). So the
        // mean of 2 runs at each snapshot is within 4 SE (0.14, 0.18 + 0.03) of 1, and the
        // mean n_M/n_H over tau in [1, 10] (20 snapshot-runs, SE 0.022) within 0.09.
        let mut n_max = Vec::new();
        for r in rows.iter().filter(|r| field(&cols, r, "tau") >= 1.0) {
            let tau = field(&cols, r, "tau");
            let d = field(&cols, r, "delta_over_el");
            let du = field(&cols, r, "delta_u_over_el");
            assert!(
                (d - 1.0).abs() < 0.14,
                "{group} tau {tau}: delta/delta_el {d}"
            );
            assert!(
                (du - 1.0).abs() < 0.21,
                "{group} tau {tau}: delta_u/el {du}"
            );
            n_max.push(field(&cols, r, "n_max"));
        }
        let m = n_max.iter().sum::<f64>() / n_max.len() as f64;
        assert!((m - 1.594).abs() < 0.09, "{group}: mean n_M/n_H {m}");
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(live.join("summary.json")).expect("summary"),
        )
        .expect("json");
        // a2 over the plateau [5, 10]: a2_vne = -0.01456; per snapshot and run the sd of a2
        // is about 0.014 (the runs' scatter in timeseries.csv), 12 snapshot-runs: SE 0.004;
        // 4 SE.
        let a2 = s["a2_hcs"].as_f64().expect("a2_hcs");
        assert!((a2 - dim.a2_vne(alpha)).abs() < 0.016, "{group}: a2 {a2}");
        // The measured cooling rate over [5, 10]: zeta_eff within 3 %. One run's slope over
        // [5, 10] scatters by 1.0 % (MD) and 0.8 % (DSMC) of zeta (sd over 10 runs of this
        // scene, measured), so the mean of 2 runs has SE 0.7 %: 3 % is 4 SE.
        let z = s["zeta_star_measured"].as_f64().expect("zeta");
        assert!((z / zeta - 1.0).abs() < 0.03, "{group}: zeta {z}");
        // The collision rate against Enskog's 4 n g0 sqrt(pi T) (Boltzmann's for DSMC),
        // over the warm-up: 2 x 5 x 4556 / 2 = 46 000 collisions, SE 0.45 % (tests/md3d.rs
        // measured 0.3 % for 1e5), and Carnahan-Starling's g0 off by < 0.3 %: 2 % is 4 SE
        // plus that.
        let rate = s["collision_rate_elastic_over_theory"]
            .as_f64()
            .expect("rate");
        assert!((rate - 1.0).abs() < 0.02, "{group}: rate {rate}");
        assert_eq!(s["box_mfp"].as_f64(), Some(10.0), "{group}");
        // A stable box: its density contrast never leaves the noise, so no onset.
        assert_eq!(s["absent"]["tau_star"], "no_clustering", "{group}");
        // <phi>/pi per window near the HCS value 0.560871 (elastic 0.560660): a window
        // holds 2 x 5 x 4556 collisions, per-collision sd 0.2 (units of pi), SE 0.00094; 4 SE.
        let want = dim.phi_mean_over_pi(dim.a2_vne(alpha));
        let (cols, rows) = csv(&live.join("collisional.csv"));
        assert!(rows.len() >= 3, "{group}: {} windows", rows.len());
        for r in &rows {
            let phi = field(&cols, r, "phi_mean_over_pi");
            assert!(
                (phi - want).abs() < 0.004,
                "{group}: <phi>/pi {phi}, want {want}"
            );
            // P(b) proportional to b: the chi-square (19 dof) of the two runs' mean.
            let chi2 = field(&cols, r, "b_chi2");
            assert!(chi2 < 43.8, "{group}: b chi2 {chi2}");
        }
    }
}
