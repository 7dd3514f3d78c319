//! `gran-node bench --bus`: what the bus costs an engine, and how fast recording and
//! replay go.
//!
//! Owns: the bus benchmark. In one run it starts, as child processes of this binary,
//! the engine alone (pinned to core 0), then the engine with a router and recorder
//! (engine on core 0, the others on core 1) over loopback, then a replay of that
//! recording into a second recorder. Rates are collisions per wall-second of the run
//! (after start-up), from the engine's own `--out` report.

use anyhow::{Context, bail};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Instant;

fn pinned(core: u32, exe: &Path, args: &[&str]) -> anyhow::Result<Child> {
    let mut c = if which_taskset() {
        let mut c = Command::new("taskset");
        c.arg("-c").arg(core.to_string()).arg(exe);
        c
    } else {
        Command::new(exe)
    };
    c.args(args).stdout(Stdio::piped()).stderr(Stdio::piped());
    c.spawn().with_context(|| format!("starting {args:?}"))
}

fn which_taskset() -> bool {
    Command::new("taskset")
        .arg("-V")
        .output()
        .is_ok_and(|o| o.status.success())
}

fn done(c: Child, what: &str) -> anyhow::Result<String> {
    let o = c.wait_with_output().with_context(|| what.to_string())?;
    if !o.status.success() {
        bail!(
            "{what} failed: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        );
    }
    Ok(String::from_utf8_lossy(&o.stdout).into_owned())
}

/// (collisions, wall seconds) of run 0 from an `--out` directory.
fn report(out: &Path, scene: &str) -> anyhow::Result<(f64, f64)> {
    let p = out.join(scene).join("md").join("run-0.json");
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?,
    )?;
    Ok((
        v["collisions"].as_f64().unwrap_or(0.0),
        v["wall_seconds"].as_f64().unwrap_or(1.0),
    ))
}

fn recorded_bytes(stdout: &str) -> f64 {
    stdout
        .split_whitespace()
        .find_map(|w| w.strip_prefix('(').and_then(|n| n.parse::<f64>().ok()))
        .unwrap_or(0.0)
}

/// Runs the bus benchmark on run 0 of `scene` (a scene file).
pub fn run(scene_file: &Path) -> anyhow::Result<()> {
    let exe = std::env::current_exe()?;
    let scene = crate::config::load_scenes(scene_file)?.remove(0).name;
    let dir = tempdir()?;
    let s = scene_file.to_str().context("scene path is not UTF-8")?;
    let d = |sub: &str| dir.join(sub).to_string_lossy().into_owned();

    done(
        pinned(
            0,
            &exe,
            &[
                "md",
                "--offline",
                "--scene",
                s,
                "--run",
                "0",
                "--out",
                &d("alone"),
            ],
        )?,
        "md alone",
    )?;
    let (coll, alone) = report(&dir.join("alone"), &scene)?;

    let port = std::net::TcpListener::bind("127.0.0.1:0")?
        .local_addr()?
        .port();
    let ep = format!("tcp/127.0.0.1:{port}");
    let mut router = pinned(1, &exe, &["router", "--listen", &ep])?;
    std::thread::sleep(std::time::Duration::from_millis(500));
    let rec = pinned(
        1,
        &exe,
        &[
            "record",
            "--connect",
            &ep,
            "-o",
            &d("bus.mcap"),
            "--runs",
            "1",
        ],
    )?;
    let md = pinned(
        0,
        &exe,
        &[
            "md",
            "--connect",
            &ep,
            "--scene",
            s,
            "--run",
            "0",
            "--out",
            &d("bus"),
            "--wait-for",
            "record",
        ],
    )?;
    done(md, "md with recorder")?;
    let bytes = recorded_bytes(&done(rec, "recorder")?);
    let (_, with_bus) = report(&dir.join("bus"), &scene)?;

    let rec2 = pinned(
        1,
        &exe,
        &[
            "record",
            "--connect",
            &ep,
            "-o",
            &d("again.mcap"),
            "--runs",
            "1",
        ],
    )?;
    std::thread::sleep(std::time::Duration::from_millis(800));
    let t = Instant::now();
    done(
        pinned(0, &exe, &["replay", "--connect", &ep, &d("bus.mcap")])?,
        "replay",
    )?;
    let replay = t.elapsed().as_secs_f64();
    done(rec2, "second recorder")?;
    let _ = router.kill();
    let _ = router.wait();
    let _ = std::fs::remove_dir_all(&dir);

    println!("{scene} run 0 ({coll:.0} collisions), engine on core 0:");
    println!(
        "  alone:         {:.3} M collisions/s ({alone:.2} s)",
        coll / alone / 1e6
    );
    println!(
        "  with recorder: {:.3} M collisions/s ({with_bus:.2} s): {:.3}x slower (target <= 1.15)",
        coll / with_bus / 1e6,
        with_bus / alone
    );
    println!(
        "  recorder kept pace at {:.0} MB/s ({:.0} MB)",
        bytes / with_bus / 1e6,
        bytes / 1e6
    );
    println!(
        "  replay: {:.0} MB/s ({replay:.2} s, into a second recorder)",
        bytes / replay / 1e6
    );
    Ok(())
}

fn tempdir() -> anyhow::Result<PathBuf> {
    let d = std::env::temp_dir().join(format!("gran-bench-bus-{}", std::process::id()));
    std::fs::create_dir_all(&d)?;
    Ok(d)
}
