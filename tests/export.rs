//! `gran-node export`: H5MD and extended XYZ read back by h5py and ASE, GSD by gsd,
//! MDAnalysis, freud and OVITO, of a 2D and of a real 3D run; and the rules
//! (one file per run, reduced snapshots skipped and counted, tau ranges, an output that
//! is the input refused).

use crate::procs::bin;
use crate::util::{params, repo};
use gran_node::engine::Control;
use gran_node::engine::md::Md;
use gran_node::protocol::keys::{Id, RunKey};
use gran_node::protocol::stream::{RunStream, Sink};
use gran_node::protocol::{Kind, RunStart};
use gran_node::record::Recorder;

fn export(args: &[&std::ffi::OsStr]) -> std::process::Output {
    bin().arg("export").args(args).output().expect("export")
}

#[cfg(feature = "h5md")]
#[test]
fn every_format_reads_back_in_the_fields_tools_with_the_recorded_values() {
    let dir = tempfile::tempdir().expect("tempdir");
    let demo = repo("recordings/demo.mcap");
    let (h5, xyz) = (dir.path().join("demo.h5"), dir.path().join("demo.xyz"));
    for (format, out) in [("h5md", &h5), ("extxyz", &xyz)] {
        let o = export(&[
            demo.as_os_str(),
            "--format".as_ref(),
            format.as_ref(),
            "--out".as_ref(),
            out.as_os_str(),
            "--scene".as_ref(),
            "demo".as_ref(),
            "--run".as_ref(),
            "0".as_ref(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let check = std::process::Command::new("python3")
        .arg(repo("tests/python/check_export.py"))
        .args([demo.as_os_str(), h5.as_os_str(), xyz.as_os_str()])
        .output()
        .expect("python3 (.ci/run installs h5py and ase)");
    assert!(
        check.status.success(),
        "{}{}",
        String::from_utf8_lossy(&check.stdout),
        String::from_utf8_lossy(&check.stderr)
    );
    // GSD in gsd, MDAnalysis, freud and OVITO (a headless Tachyon render of frame 0),
    // against the H5MD values.
    let gsd = dir.path().join("demo.gsd");
    let o = export(&[
        demo.as_os_str(),
        "--format".as_ref(),
        "gsd".as_ref(),
        "--out".as_ref(),
        gsd.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = repo("target/test-artefacts/demo-gsd-ovito.png");
    std::fs::create_dir_all(png.parent().expect("dir")).expect("artefacts");
    let check = std::process::Command::new("python3")
        .arg(repo("tests/python/check_gsd.py"))
        .args([gsd.as_os_str(), h5.as_os_str(), png.as_os_str()])
        .output()
        .expect("python3 (.ci/run installs gsd, MDAnalysis, freud and ovito)");
    assert!(
        check.status.success(),
        "{}{}",
        String::from_utf8_lossy(&check.stdout),
        String::from_utf8_lossy(&check.stderr)
    );
}

/// A small 3D MD scene (3d-small-hcs at L = 6 lambda_H: 985 spheres, tau -1 to 3, one run)
/// in `dir`, run for real with `gran-node run` (engine and recorder on the bus): the
/// recording.
#[cfg(feature = "h5md")]
fn spheres_recording(dir: &std::path::Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(repo("nodes/3d-small-hcs.toml")).expect("scene");
    let scene = text
        .replace("name = \"3d-small-hcs\"", "name = \"x3\"")
        .replace("box_mfp = 10.0", "box_mfp = 6.0")
        .replace("warmup_tau = 5.0", "warmup_tau = 1.0")
        .replace("tau_max = 30.0", "tau_max = 3.0")
        .replace("runs = 10", "runs = 1");
    let path = dir.join("x3.toml");
    std::fs::write(&path, scene).expect("write");
    let out = dir.join("bus");
    let o = bin()
        .arg("run")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("run");
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success() && said.contains("1 completed"), "{said}");
    out.join("recording.mcap")
}

/// A real 3D run exports to GSD, H5MD and extended XYZ, and gsd, MDAnalysis, freud, OVITO,
/// h5py and ASE read back the spheres the recording holds (the Python package decodes
/// them independently).
#[cfg(feature = "h5md")]
#[test]
fn a_3d_run_exports_to_every_format_and_reads_back_in_the_fields_tools() {
    let dir = tempfile::tempdir().expect("tempdir");
    let rec = spheres_recording(dir.path());
    let out = |ext: &str| dir.path().join(format!("x3.{ext}"));
    for (format, ext) in [("h5md", "h5"), ("extxyz", "xyz"), ("gsd", "gsd")] {
        let o = export(&[
            rec.as_os_str(),
            "--format".as_ref(),
            format.as_ref(),
            "--out".as_ref(),
            out(ext).as_os_str(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{format}: {err}");
        assert!(
            err.contains("of 1 runs") && err.contains(" 0 refused messages"),
            "{err}"
        );
    }
    let check = std::process::Command::new("python3")
        .arg(repo("tests/python/check_export_3d.py"))
        .arg(&rec)
        .arg("x3")
        .args([out("h5"), out("xyz"), out("gsd")])
        .env("PYTHONPATH", repo("python"))
        .output()
        .expect("python3 (.ci/run installs h5py, ase, gsd, MDAnalysis, freud and ovito)");
    let said = String::from_utf8_lossy(&check.stdout);
    assert!(
        check.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&check.stderr)
    );
    eprintln!("check_export_3d: {said}");
}

/// Writes every message of a stream into a recording.
/// A sink into a recording, on the keys of run `.1`.
pub struct ToFile<'a>(
    pub &'a mut Recorder<std::io::BufWriter<std::fs::File>>,
    pub RunKey,
);

impl Sink for ToFile<'_> {
    fn send(&mut self, kind: Kind, message: Vec<u8>) -> Control {
        self.0
            .write(&self.1.data(kind), &message, 1, 1)
            .expect("write");
        Control::Continue
    }
}

/// A real MD run (N = 400, tau 0 to 6, a snapshot per tau) recorded with full dumps
/// only at even snapshot indices: the odd ones are reduced (cell sums only).
fn mixed_recording(path: &std::path::Path) {
    let f = std::io::BufWriter::new(std::fs::File::create(path).expect("file"));
    let mut rec = Recorder::new(f, &Default::default()).expect("recorder");
    md_into(&mut rec, "mix", 2);
    rec.finish().expect("finish");
}

/// That run as scene `scene` (producer 7) into `rec`, full dumps every `full_every`
/// snapshots.
pub fn md_into(
    rec: &mut Recorder<std::io::BufWriter<std::fs::File>>,
    scene: &str,
    full_every: u32,
) {
    let start = RunStart {
        scene: scene.into(),
        collision_window: 1.0,
        ..crate::wire::start()
    };
    let rk = RunKey {
        scene: Id::new("scene", scene).expect("id"),
        engine: Id::new("engine", "md").expect("id"),
        run: 0,
    };
    let mut stream = RunStream::new(ToFile(rec, rk), &start, 7)
        .expect("start")
        .with_full_every(full_every);
    let r = Md::new(params(400, 0.05, 0.9, 2.0, 6.0, 1.0, 3))
        .expect("md")
        .run(&mut stream);
    stream
        .finish(0, r.events.collisions, 0.0, "")
        .expect("finish");
}

#[test]
fn reduced_snapshots_are_skipped_and_counted_and_runs_get_their_own_files() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("mix.mcap");
    mixed_recording(&file);
    // Snapshots at tau = -2 ... 6 (indices -2 ... 6): full at even indices (5), reduced
    // at odd ones (4). Without --scene/--run, --out is a folder of one file per run.
    let out = dir.path().join("exported");
    let o = export(&[
        file.as_os_str(),
        "--format".as_ref(),
        "extxyz".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("5 frames of 1 runs") && err.contains("skipped 4 reduced"),
        "{err}"
    );
    let text = std::fs::read_to_string(out.join("mix-md-run-0.xyz")).expect("per-run file");
    assert_eq!(text.matches("Lattice=").count(), 5);
    // A tau range keeps the frames inside it: tau 0, 2, 4.
    let one = dir.path().join("one.xyz");
    let o = export(&[
        file.as_os_str(),
        "--format".as_ref(),
        "extxyz".as_ref(),
        "--out".as_ref(),
        one.as_os_str(),
        "--scene".as_ref(),
        "mix".as_ref(),
        "--run".as_ref(),
        "0".as_ref(),
        "--tau".as_ref(),
        "0:4".as_ref(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&one).expect("one file");
    let taus: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split("tau=").nth(1))
        .map(|t| t.split(' ').next().unwrap_or(""))
        .collect();
    assert_eq!(taus, ["0.0", "2.0", "4.0"]);
}

#[test]
fn an_output_that_is_the_input_is_refused_with_exit_2() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("in.mcap");
    std::fs::copy(repo("recordings/demo.mcap"), &file).expect("copy");
    let before = std::fs::read(&file).expect("read");
    let o = export(&[
        file.as_os_str(),
        "--format".as_ref(),
        "extxyz".as_ref(),
        "--out".as_ref(),
        file.as_os_str(),
        "--scene".as_ref(),
        "demo".as_ref(),
        "--run".as_ref(),
        "0".as_ref(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("refusing to overwrite the recording being read")
    );
    assert_eq!(
        std::fs::read(&file).expect("read"),
        before,
        "the input must be untouched"
    );
}

/// Built without the `h5md` feature (no libhdf5), H5MD is refused up front with exit 2.
#[cfg(not(feature = "h5md"))]
#[test]
fn h5md_without_the_feature_is_refused_with_exit_2() {
    let dir = tempfile::tempdir().expect("tempdir");
    let demo = repo("recordings/demo.mcap");
    let out = dir.path().join("x.h5");
    let o = export(&[
        demo.as_os_str(),
        "--format".as_ref(),
        "h5md".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("--features h5md") && !out.exists());
}
