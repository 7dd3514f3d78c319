//! Shared test harness: reference values, small scenes, observers, statistics.

use gran_node::engine::md::{MdKnobs, MdParams};
use gran_node::engine::{CollisionRecord, Control, Observer, Snapshot};
use std::path::PathBuf;

/// Path of a file in the repository.
pub fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A reference value from `tests/data/theory_values.json` (a copy kept in the repo).
pub fn theory(key: &str) -> f64 {
    let text = std::fs::read_to_string(repo("tests/data/theory_values.json")).expect("theory data");
    let v: serde_json::Value = serde_json::from_str(&text).expect("theory json");
    v[key].as_f64().unwrap_or_else(|| panic!("no key {key}"))
}

/// MD params for `n` disks at density `density`.
pub fn params(
    n: usize,
    density: f64,
    alpha: f64,
    warmup: f64,
    tau_max: f64,
    every: f64,
    seed: u64,
) -> MdParams {
    MdParams {
        particles: n,
        box_side: (n as f64 / density).sqrt(),
        restitution: alpha,
        warmup_tau: warmup,
        tau_max,
        snapshot_every: every,
        seed,
        knobs: MdKnobs::default(),
    }
}

/// What a test wants to know of each snapshot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snap {
    pub tau: f64,
    pub time: f64,
    pub collisions: u64,
    pub energy: f64,
    pub temperature: f64,
    pub a2: f64,
    pub momentum: f64,
    pub elastic: bool,
}

/// Records snapshots and, between consecutive snapshots, the summed energy loss of the
/// collision records.
#[derive(Default)]
pub struct Recorder {
    pub snaps: Vec<Snap>,
    pub losses: Vec<f64>,
    pub records: u64,
    pub pending_loss: f64,
    pub keep_records: bool,
    pub kept: Vec<CollisionRecord>,
}

impl Observer for Recorder {
    fn on_collision(&mut self, c: &CollisionRecord) {
        assert!(
            c.tau > 0.0 || c.restitution == 1.0,
            "warm-up collision at tau {} has restitution {}",
            c.tau,
            c.restitution
        );
        self.pending_loss += c.energy_loss();
        self.records += 1;
        if self.keep_records {
            self.kept.push(*c);
        }
    }
    fn on_snapshot(&mut self, s: &Snapshot<'_>) -> Control {
        let p: glam::DVec2 = s.vel.iter().copied().sum();
        let n = s.vel.len() as f64;
        self.snaps.push(Snap {
            tau: s.tau,
            time: s.time,
            collisions: s.collisions,
            energy: s.kinetic_energy_per_particle() * n,
            temperature: s.temperature(),
            a2: s.a2(),
            momentum: p.length() * s.velocity_scale,
            elastic: s.elastic,
        });
        if !self.snaps.is_empty() {
            self.losses.push(self.pending_loss);
        }
        self.pending_loss = 0.0;
        Control::Continue
    }
}

/// Mean and standard error of the mean of independent values.
pub fn mean_se(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (var / n).sqrt())
}

/// Least-squares slope of y against x.
pub fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

/// The paper's nine figures (ten files: Fig. 2 has two panels) are in `dir` as SVG
/// with drawn curves and as 900 x 600 PNG.
pub fn assert_figures(dir: &std::path::Path) {
    for stem in gran_node::figures::STEMS {
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg")))
            .unwrap_or_else(|e| panic!("{stem}.svg: {e}"));
        assert!(
            svg.starts_with("<svg") && (svg.contains("<polyline") || svg.contains("<path")),
            "{stem}.svg has no curve"
        );
        let png = std::fs::read(dir.join(format!("{stem}.png")))
            .unwrap_or_else(|e| panic!("{stem}.png: {e}"));
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{stem}.png is not a PNG");
        let dim = |at: usize| u32::from_be_bytes(png[at..at + 4].try_into().expect("4 bytes"));
        assert_eq!((dim(16), dim(20)), (900, 600), "{stem}.png size");
    }
}
