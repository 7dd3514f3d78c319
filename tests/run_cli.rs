//! `gran-node run` end to end: router, recorder, analyzer and engines as child
//! processes over loopback, real MCAP, the report; and Ctrl-C.

use crate::procs::{audit, bin, read_all};
use std::time::{Duration, Instant};

#[test]
fn a_small_suite_runs_end_to_end_and_reports_theory() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    let o = bin()
        .args([
            "run",
            "nodes/small-hcs.toml",
            "nodes/small-dsmc-hcs.toml",
            "--out",
            out.to_str().expect("utf-8"),
        ])
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // The model statement of each scene.
    assert!(
        err.contains("small-hcs: MD") && err.contains("stable HCS"),
        "{err}"
    );
    assert!(err.contains("auto: homogeneous"), "{err}");
    // Every run arrived whole in the recording: 20 MD runs and 3 DSMC runs.
    let msgs = read_all(&out.join("recording.mcap"));
    let mut runs = std::collections::BTreeSet::new();
    for m in &msgs {
        if let Some((rk, _)) = gran_node::protocol::keys::RunKey::parse_data(&m.key) {
            runs.insert((rk.scene.to_string(), rk.run));
        }
    }
    assert_eq!(runs.len(), 23, "{runs:?}");
    let run0: Vec<_> = msgs
        .iter()
        .filter(|m| m.key.starts_with("gran/data/small-dsmc-hcs/dsmc/0/"))
        .cloned()
        .collect();
    audit(&run0).verdict().expect("DSMC run 0 complete");
    let analysis = out.join("analysis");
    let (m, d) = (
        crate::procs::summary_of(&analysis, "small-hcs/md"),
        crate::procs::summary_of(&analysis, "small-dsmc-hcs/dsmc"),
    );
    let num = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k}: {v}"));
    assert!(m["complete"] == true && d["complete"] == true, "{m} {d}");
    // The stable-scene bands of the paper issue: zeta 1 % of 0.0943; a2 -0.030 +- 0.006
    // (MD) and -0.0305 +- 0.0015 (DSMC); g_HCS 2 %; <phi>_el 0.002 pi of 0.5952 pi.
    for v in [&m, &d] {
        assert!(
            (num(v, "zeta_star_measured") / 0.0943 - 1.0).abs() < 0.01,
            "{v}"
        );
        assert!(
            (num(v, "phi_mean_elastic_over_pi") - 0.5952).abs() < 0.002,
            "{v}"
        );
    }
    assert!((num(&m, "a2_hcs") + 0.030).abs() < 0.006, "{m}");
    assert!((num(&d, "a2_hcs") + 0.0305).abs() < 0.0015, "{d}");
    let g_hcs = gran_node::theory::g_hcs(0.0125, 0.9);
    assert!((num(&m, "g_contact_hcs") / g_hcs - 1.0).abs() < 0.02, "{m}");
    // The report names both scenes, shows the numbers and links the figures.
    let html = std::fs::read_to_string(out.join("index.html")).expect("index.html");
    for want in [
        "small-hcs (md)",
        "small-dsmc-hcs (dsmc)",
        "g_HCS",
        "fig1_energy.svg",
    ] {
        assert!(html.contains(want), "index.html lacks {want}");
    }
    // No null: an absent number is a dash with the analysis's reason (the stable box
    // never clusters, so it has no tau_st); a caption under each of the ten figures and a
    // reading per scene.
    assert!(!html.contains("null"), "index.html prints null");
    assert!(
        html.contains("— (no clustering seen"),
        "no reason for the absent tau_st"
    );
    assert_eq!(html.matches("<figcaption>").count(), 10, "captions");
    assert_eq!(html.matches("class=\"reading\"").count(), 2, "readings");
    // The field strips of run 0 of each scene, then the page in a real browser: every
    // image loads, no console error, no wider than a 1280 px window.
    for scene in ["small-hcs/md", "small-dsmc-hcs/dsmc"] {
        let want = format!("analysis/{scene}/maps/run-0-density.png");
        assert!(html.contains(&want), "index.html lacks {want}");
    }
    let shot = crate::util::repo("target/test-artefacts/report.png");
    let b = std::process::Command::new("python3")
        .arg(crate::util::repo("tests/python/browser_report.py"))
        .arg(out.join("index.html"))
        .arg(&shot)
        .output()
        .expect("python3 (.ci/run installs chromium, chromium-driver and selenium)");
    assert!(
        b.status.success(),
        "browser: {}{}",
        String::from_utf8_lossy(&b.stdout),
        String::from_utf8_lossy(&b.stderr)
    );
    // The analyzer's field maps were recorded on JSON channels Foxglove reads: every
    // JSON message validates against its channel's schema (Python mcap + jsonschema).
    let f = std::process::Command::new("python3")
        .arg(crate::util::repo("tests/python/foxglove_channels.py"))
        .arg(out.join("recording.mcap"))
        .output()
        .expect("python3");
    assert!(
        f.status.success(),
        "foxglove channels: {}{}",
        String::from_utf8_lossy(&f.stdout),
        String::from_utf8_lossy(&f.stderr)
    );
    // The overlay figure labels each curve with its engine and the scene's density
    // (for DSMC, not its simulated particles per area).
    let svg = std::fs::read_to_string(out.join("analysis/figures/fig1_energy.svg")).expect("svg");
    assert!(
        svg.contains("MD, n = 0.0125") && svg.contains("DSMC, n = 0.0125"),
        "overlay labels"
    );
}

#[test]
fn ctrl_c_stops_every_child_and_keeps_the_recording() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    let mut child = bin()
        .args([
            "run",
            "nodes/paper-md-n0.05.toml",
            "--jobs",
            "1",
            "--out",
            out.to_str().expect("utf-8"),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("run");
    // Let the first run publish for a while, then interrupt.
    let file = out.join("recording.mcap");
    let end = Instant::now() + Duration::from_secs(60);
    while std::fs::metadata(&file).map_or(0, |m| m.len()) < 5_000_000 && Instant::now() < end {
        std::thread::sleep(Duration::from_millis(100));
    }
    // SAFETY: kill(2) on our own child's pid.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGINT);
    }
    let end = Instant::now() + Duration::from_secs(60);
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        assert!(
            Instant::now() < end,
            "gran-node run did not stop within 60 s"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(status.code(), Some(130));
    // The recorder closed its file: it reads to the end, with the run's start in it.
    let msgs = read_all(&file);
    assert!(msgs.len() > 5, "{} messages", msgs.len());
    assert!(msgs.iter().any(|m| m.key.ends_with("/run_start")));
    assert!(out.join("index.html").is_file());
}

#[test]
fn an_unstable_dsmc_scene_clusters_at_the_shear_mode_rate() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    let o = bin()
        .args([
            "run",
            "nodes/unstable-dsmc.toml",
            "--out",
            out.to_str().expect("utf-8"),
        ])
        .output()
        .expect("run");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = crate::procs::summary_of(&out.join("analysis"), "unstable-dsmc/dsmc");
    eprintln!("unstable-dsmc summary: {s}");
    let num = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{k}: {s}"));
    // (tau_st < tau* holds by construction and tells nothing.) Both carry a bootstrap
    // error over the 3 runs, and the a2 maximum its significance.
    for k in [
        "tau_star_err",
        "tau_st_err",
        "tau_star_rise_se",
        "s_n_corrected_err",
    ] {
        assert!(num(k).is_finite() && num(k) > 0.0, "{k}: {s}");
    }
    // The noise-corrected s_n within 25 % of 2 s_perp = 0.173 (the paper issue's band;
    // the 3 runs' SE is about 0.014); the paper's literal fit is the one biased low by
    // the noise maximum of 900 cells and is not compared with the theory.
    let two_s_perp = 2.0 * gran_node::theory::s_perp(0.9, gran_node::theory::a2_vne(0.9), 80.0);
    assert!(
        (num("s_n_corrected") / two_s_perp - 1.0).abs() < 0.25,
        "s_n_corrected {} vs {two_s_perp}",
        num("s_n_corrected")
    );
}
