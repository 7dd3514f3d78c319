//! `gran-node bench --sweep ... --quick` as a child process: real runs of every sweep's
//! corner, their CSV, charts and reading, and the physics each corner must show.

use crate::procs::bin;

type Row = std::collections::BTreeMap<String, String>;

/// The rows of a CSV file as (header -> value) maps, each line split into its values by
/// `split`.
fn csv_rows(path: &std::path::Path, split: fn(&str) -> Vec<String>) -> Vec<Row> {
    let text = std::fs::read_to_string(path).expect("csv file");
    let mut lines = text.lines();
    let head: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    lines
        .map(|l| {
            let v = split(l);
            assert_eq!(v.len(), head.len(), "{l}");
            head.iter().cloned().zip(v).collect()
        })
        .collect()
}

/// The rows of a points.csv as (header -> value) maps.
fn rows(path: &std::path::Path) -> Vec<Row> {
    csv_rows(path, |l| {
        // The last column (warnings) is quoted and may hold commas.
        let (plain, quoted) = l.split_once(",\"").expect("warnings column");
        let mut v: Vec<String> = plain.split(',').map(String::from).collect();
        v.push(quoted.trim_end_matches('"').into());
        v
    })
}

fn num(r: &Row, k: &str) -> f64 {
    r[k].parse()
        .unwrap_or_else(|_| panic!("{k} = {:?} in {r:?}", r[k]))
}

#[test]
fn the_quick_sweeps_chart_speed_against_accuracy_and_map_failures() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("bench");
    let o = bin()
        .args([
            "bench",
            "--sweep",
            "hcs",
            "--sweep",
            "unstable",
            "--sweep",
            "stability",
            "--quick",
        ])
        .args(["--out", out.to_str().expect("utf-8")])
        .output()
        .expect("bench");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("[1/"), "progress lines: {err}");
    for (sweep, stems) in [
        (
            "hcs",
            &[
                "zeta_vs_wall",
                "a2_vs_wall",
                "rate_vs_wall",
                "dsmc_error_vs_dt",
            ][..],
        ),
        (
            "unstable",
            &["onset_vs_wall", "clustering", "md_onset_vs_density"][..],
        ),
        ("stability", &["md_map", "md_tau_reached", "dsmc_map"][..]),
    ] {
        for s in stems {
            for ext in ["svg", "png"] {
                let f = out.join(sweep).join(format!("{s}.{ext}"));
                assert!(
                    f.metadata().map(|m| m.len() > 1000).unwrap_or(false),
                    "{}",
                    f.display()
                );
            }
        }
        let html = std::fs::read_to_string(out.join(sweep).join("index.html")).expect("html");
        assert!(
            html.contains("<h2>Reading</h2>") && html.contains("points.csv"),
            "{html}"
        );
    }
    let index = std::fs::read_to_string(out.join("index.html")).expect("index");
    assert!(index.contains("Without the TC model"), "{index}");

    // HCS: the reference (3e4 particles, 2 runs; SE of zeta ~1.3e-4, of a2 ~2e-4)
    // meets the DSMC targets: zeta within 1 % of 0.0943, a2 within 0.0015 of
    // -0.0305.
    let hcs = rows(&out.join("hcs/points.csv"));
    let r = &hcs[0];
    assert_eq!(r["group"], "reference");
    assert!((num(r, "zeta") / 0.0943 - 1.0).abs() < 0.01, "{r:?}");
    assert!((num(r, "a2") + 0.0305).abs() < 0.0015, "{r:?}");
    // DSMC collides at the Boltzmann-Sonine rate per unit real time at every step
    // size (the Sonine factor 1 - a2/16 is good to O(a2^2) ~ 1e-3; rate SEs ~1e-4).
    for r in hcs.iter().filter(|r| r["engine"] == "dsmc") {
        assert!((num(r, "hcs_rate") - 1.0).abs() < 0.003, "{r:?}");
    }
    // MD at n = 0.2 runs at Enskog's rate, g0 = 1.31 times Boltzmann's: the test tells
    // the two apart (31 % apart) and allows 4 % for what Enskog leaves out at N = 100
    // (finite-N and velocity-correlation corrections, not known in closed form; the
    // full sweep measured -0.7 %). The statistical SE over 2 runs is ~0.5 %.
    let md = hcs
        .iter()
        .find(|r| r["group"] == "MD n = 0.2")
        .expect("md n = 0.2");
    let g0 = gran_node::theory::g0_henderson(0.2);
    let ratio = num(md, "hcs_rate") / g0;
    assert!(
        (ratio - 1.0).abs() < 0.04,
        "MD rate / Enskog at n = 0.2: {ratio}"
    );
    for r in &hcs {
        assert!(num(r, "wall_s") > 0.0, "{r:?}");
    }

    // Stability: alpha = 0.3 at n = 0.5 collapses without TC and completes with it;
    // alpha = 0.9 completes either way.
    let st = rows(&out.join("stability/points.csv"));
    let md = |a: &str, tc: bool| {
        st.iter()
            .find(|r| r["engine"] == "md" && r["restitution"] == a && (r["tc"].is_empty() != tc))
            .unwrap_or_else(|| panic!("alpha {a} tc {tc}"))
    };
    assert_eq!(num(md("0.3", false), "collapsed"), 1.0);
    assert_eq!(num(md("0.3", true), "completed"), 1.0);
    assert_eq!(num(md("0.9", false), "completed"), 1.0);
    assert!(num(md("0.3", false), "tau_reached_min") < 30.0);
    // DSMC: a 2-mean-free-time step on 4 lambda_H cells trips both guards; 0.15
    // only the cell-size guard.
    let ds = |dt: &str| {
        st.iter()
            .find(|r| r["engine"] == "dsmc" && r["dt"] == dt)
            .expect(dt)
    };
    let (w_fine, w_coarse) = (&ds("0.15")["warnings"], &ds("2")["warnings"]);
    assert!(
        w_coarse.contains("time step") && w_coarse.contains("cell"),
        "{w_coarse}"
    );
    assert!(
        !w_fine.contains("time step") && w_fine.contains("cell"),
        "{w_fine}"
    );
}

#[test]
fn the_quick_density_sweep_pairs_md_with_dsmc_and_fits_the_n_to_0_limit() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("bench");
    let o = bin()
        .args(["bench", "--sweep", "density", "--quick"])
        .args(["--out", out.to_str().expect("utf-8")])
        .output()
        .expect("bench");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("[4/4]"), "progress lines: {err}");
    let d = out.join("density");
    // Both engines at both densities: the paper's box (L = 80 lambda_H) is unstable for
    // either, so every run clusters, within tau 10..200 (the sweep's length).
    let points = rows(&d.join("points.csv"));
    assert_eq!(points.len(), 4, "{points:?}");
    for r in &points {
        assert_eq!(num(r, "unclustered"), 0.0, "{r:?}");
        let onset = num(r, "onset");
        assert!((10.0..200.0).contains(&onset), "{r:?}");
    }
    let engines: Vec<&str> = points.iter().map(|r| r["engine"].as_str()).collect();
    assert_eq!(engines, ["md", "dsmc", "md", "dsmc"]);
    // density.csv: 2 densities x 7 quantities; where both engines have tau_cl the
    // difference is MD minus DSMC.
    let csv = std::fs::read_to_string(d.join("density.csv")).expect("density.csv");
    let lines: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(lines.len(), 14, "{csv}");
    for l in lines.iter().filter(|l| l.contains(",tau_cl,")) {
        let f: Vec<f64> = l
            .split(',')
            .filter_map(|x| x.parse().ok())
            .collect::<Vec<_>>();
        // n, particles, md, md_err, dsmc, dsmc_err, diff, diff_err
        assert_eq!(f.len(), 8, "{l}");
        assert!((f[6] - (f[2] - f[4])).abs() < 1e-9, "{l}");
        assert!((f[7] - f[3].hypot(f[5])).abs() < 1e-9, "{l}");
    }
    let table = std::fs::read_to_string(d.join("table.md")).expect("table.md");
    assert!(
        table.contains("| τ_cl |") && table.contains("n → 0"),
        "{table}"
    );
    let reading = std::fs::read_to_string(d.join("reading.txt")).expect("reading");
    assert!(reading.contains("τ_cl: n -> 0 intercept"), "{reading}");
    for ext in ["svg", "png"] {
        let f = d.join(format!("density_tau_cl.{ext}"));
        assert!(
            f.metadata().is_ok_and(|m| m.len() > 1000),
            "{}",
            f.display()
        );
    }
}

#[test]
fn the_quick_scaling_benchmark_writes_its_table_and_chart() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = bin()
        .args(["bench", "--scaling", "--quick", "--out"])
        .arg(dir.path())
        .output()
        .expect("bench");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d = dir.path().join("scaling");
    let csv = std::fs::read_to_string(d.join("scaling.csv")).expect("scaling.csv");
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().expect("header").split(',').collect();
    let rows: Vec<std::collections::BTreeMap<&str, f64>> = lines
        .map(|l| {
            head.iter()
                .copied()
                .zip(l.split(',').map(|x| x.parse().expect("number")))
                .collect()
        })
        .collect();
    // n = 0.05 and 0.0125 at N = 4000 and 16000; at least 20 collisions per disk (10 N
    // binary collisions) and 10^6 collisions.
    assert_eq!(rows.len(), 4, "{csv}");
    for r in &rows {
        assert!(
            r["collisions"] >= 10.0 * r["particles"] && r["collisions"] >= 1e6,
            "{r:?}"
        );
        assert!(r["ns_per_event"] > 0.0 && r["ns_per_event"] < r["ns_per_collision"]);
        assert!(r["bytes_per_disk"] > 0.0, "{r:?}");
    }
    // Crossings per collision: a disk's path between collisions, Enskog's mean free path
    // 1/(2 sqrt 2 n sigma g0(n)), over the cell side L/cells. Between the two densities at
    // N = 4000 that ratio is known; the elastic runs average 10^6 collisions (statistical
    // error < 0.1 %), so the 2 % allowed is for what Enskog's lambda leaves out at n = 0.05
    // (velocity correlations, about 1 %).
    let per_collision = |r: &std::collections::BTreeMap<&str, f64>| {
        let n = r["density"];
        let lambda = 1.0 / (2.0 * 2f64.sqrt() * n * gran_node::theory::g0_henderson(n));
        let cell = (r["particles"] / n).sqrt() / r["cells_per_side"];
        lambda / cell
    };
    let (dense, dilute) = (&rows[0], &rows[2]);
    let want = per_collision(dilute) / per_collision(dense);
    let got = dilute["crossings_per_collision"] / dense["crossings_per_collision"];
    assert!(
        (got / want - 1.0).abs() < 0.02,
        "crossings ratio {got} vs {want}: {rows:?}"
    );
    let table = std::fs::read_to_string(d.join("table.md")).expect("table.md");
    assert!(table.starts_with("Machine: ") && table.contains("| ns / collision |"));
    for ext in ["svg", "png"] {
        let f = d.join(format!("ns_per_collision.{ext}"));
        assert!(
            f.metadata().is_ok_and(|m| m.len() > 1000),
            "{}",
            f.display()
        );
    }
}

/// `--baseline` runs every point twice as child processes; with this same binary as the
/// baseline, the two runs of a point are the same deterministic run, so their collision
/// and crossing counts must agree exactly, and the table gets the speed-up lines.
#[test]
fn a_scaling_baseline_runs_each_point_beside_this_build() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = bin()
        .args(["bench", "--scaling", "--quick", "--baseline"])
        .arg(env!("CARGO_BIN_EXE_gran-node"))
        .arg("--out")
        .arg(dir.path())
        .output()
        .expect("bench");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d = dir.path().join("scaling");
    let read = |f: &str| std::fs::read_to_string(d.join(f)).expect(f);
    let cols = |t: String| -> Vec<Vec<String>> {
        t.lines()
            .skip(1)
            .map(|l| l.split(',').map(String::from).collect())
            .collect()
    };
    let (now, old) = (cols(read("scaling.csv")), cols(read("baseline.csv")));
    assert_eq!(now.len(), 4);
    for (a, b) in now.iter().zip(&old) {
        // density, particles, collisions, crossings per collision.
        for k in [0, 1, 3, 4] {
            assert_eq!(a[k], b[k], "{a:?} vs {b:?}");
        }
    }
    let table = read("table.md");
    assert!(
        table.contains("| speed-up |") && table.contains("over N = 4000"),
        "{table}"
    );
}

/// The onset sweep's rows of onset.csv as (header -> value) maps.
fn onset_rows(path: &std::path::Path) -> Vec<Row> {
    csv_rows(path, |l| l.split(',').map(String::from).collect())
}

#[test]
fn the_quick_onset_sweep_finds_the_shear_instability_around_l_c() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("bench");
    let o = bin()
        .args(["bench", "--sweep", "onset", "--quick"])
        .args(["--out", out.to_str().expect("utf-8")])
        .output()
        .expect("bench");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let d = out.join("onset");
    for s in ["onset_growth_2d", "onset_growth_3d", "onset_tau_cl"] {
        for ext in ["svg", "png"] {
            let f = d.join(format!("{s}.{ext}"));
            assert!(
                f.metadata().is_ok_and(|m| m.len() > 1000),
                "{}",
                f.display()
            );
        }
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("onset.json")).expect("json"))
            .expect("onset.json");
    assert_eq!(json.as_array().map(Vec::len), Some(4), "{json}");
    let index = std::fs::read_to_string(out.join("index.html")).expect("index");
    assert!(index.contains("onset/index.html"), "{index}");
    let reading = std::fs::read_to_string(d.join("reading.txt")).expect("reading");
    let rows = onset_rows(&d.join("onset.csv"));
    for series in ["MD 2D", "DSMC 2D", "MD 3D", "DSMC 3D"] {
        let boxes: Vec<_> = rows.iter().filter(|r| r["series"] == series).collect();
        assert_eq!(boxes.len(), 3, "{series}: {rows:?}");
        // Below L_c (0.8 L_c) the shear mode is stable: R sits at the HCS's enhanced
        // level 1/(1 - 0.64) = 2.8 (the quick runs peaked at 7) and a run "grows" only
        // at R = 20, which 2D's R (a mean of two Exp variables) exceeds from a level of
        // 2.8 with probability 2e-5 per independent snapshot (3D's six modes: less).
        let small = boxes[0];
        assert_eq!(num(small, "grown"), 0.0, "{small:?}");
        // The largest box (1.5-2.4 L_c): every run grows, s > 0 by 5 SE (SE over the
        // runs in 2D, the one run's regression SE in 3D; the quick runs gave 30-200 SE)
        // and within 25 % of s_perp (measured 4-8 % below it: the window rule's own
        // bias, bounded by 15 % in its unit test, and the spread over 2 runs, 2-10 %).
        let big = boxes[2];
        assert_eq!(num(big, "grown"), num(big, "runs"), "{big:?}");
        let (s, se, st) = (num(big, "s"), num(big, "s_err"), num(big, "s_theory"));
        assert!(s > 5.0 * se && (s / st - 1.0).abs() < 0.25, "{big:?}");
        // A measured L_c for every series, within 25 % of its theory: the fits through
        // 2 boxes (2D) and 2 boxes (3D) gave 2-10 % off with propagated errors of
        // 0.3-2.2 lambda_H, so 25 % is 3 SE of the 2D fits.
        let line = reading
            .lines()
            .find(|l| l.starts_with(&format!("{series}: ")))
            .unwrap_or_else(|| panic!("{series} in {reading}"));
        let series_json = json
            .as_array()
            .and_then(|a| a.iter().find(|x| x["series"] == series))
            .expect("series in json");
        let (lc, lc_theory) = (
            series_json["lc"].as_f64(),
            series_json["lc_theory"].as_f64().expect("theory"),
        );
        let lc = lc.unwrap_or_else(|| panic!("no L_c: {line}"));
        assert!((lc / lc_theory - 1.0).abs() < 0.25, "{line}");
        assert!(line.contains("measured L_c = "), "{line}");
        // Clustering: the contrast is measured in 2D and 3D (the cubic field grid), and
        // below L_c no run clusters; in the MD 2D box of 2.4 L_c both runs clustered, at
        // tau 54 and 61 of 100.
        assert_eq!(small["contrast_measured"], "true", "{small:?}");
        assert_eq!(num(small, "clustered"), 0.0, "{small:?}");
        if series == "MD 2D" {
            assert_eq!(num(big, "clustered"), num(big, "runs"), "{big:?}");
        }
    }
}
