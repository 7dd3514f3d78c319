//! `gran-node bench --sweep`: speed against accuracy, and where the methods fail.
//!
//! Owns: running one variant of a scene in process (every replica through the engine,
//! the wire format and the analysis: the bus's code path without the bus), the
//! [`Point`] it yields (wall and CPU time, the summary's numbers, the HCS collision
//! rate, each run's outcome and guard warnings), the sweep plans ([`plan`]), their
//! charts ([`charts`]) and their files ([`output`]). MD replicas of a point run in
//! parallel (one per core); a DSMC run uses every core itself. So a point's wall time
//! is what it costs on this machine.

pub mod charts;
pub mod density;
pub mod maps;
pub mod onset;
pub mod onset_charts;
pub mod output;
pub mod plan;
pub mod shear;

use crate::analysis::run::RunAnalysis;
use crate::analysis::stats::Est;
use crate::analysis::summary::{Numbers, Summary, summary};
use crate::analysis::table::table;
use crate::bus::publish::run_start;
use crate::config::{Dimension, EngineKind, Scene};
use crate::engine::dsmc::DsmcCore;
use crate::engine::md::{MdCore, Outcome};
use crate::engine::{CollisionRecord, Control, Observer, Snapshot, Vector};
use crate::protocol::blob::WireVector;
use crate::protocol::stream::{RunStream, Sink};
use crate::protocol::{self, Kind};
use crate::theory;
use anyhow::Context;
use cpu_time::ProcessTime;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::time::Instant;

/// One configuration to run: a scene (its `runs` replicas) and where it is charted.
#[derive(Debug, Clone)]
pub struct Variant {
    /// The curve it belongs to ("DSMC dt", "MD n = 0.05", "reference", ...).
    pub group: String,
    /// What was varied, as text ("dt = 0.4").
    pub label: String,
    /// The varied parameter's value.
    pub x: f64,
    /// A second parameter (density, cell size) for two-parameter maps.
    pub y: f64,
    /// The scene, with the engine that runs it.
    pub scene: Scene,
}

/// How one run ended.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// "completed", "collapsed", "stalled" or "stopped".
    pub outcome: &'static str,
    /// Tau reached.
    pub tau: f64,
    /// DSMC guard warnings (each once, with the tau it first fired at).
    pub warnings: Vec<crate::engine::dsmc::Warning>,
    /// The shear modes' R(tau) at every snapshot, warm-up included ([`shear::ratio`]).
    pub shear: Vec<(f64, f64)>,
    /// This run's clustering onset tau_cl ([`onset`]), None if it never clustered or
    /// its density contrast is not measured (NaN).
    pub onset: Option<f64>,
    /// Whether the run's density contrast is measured (finite at some snapshot).
    pub contrast_measured: bool,
}

/// What a variant gave.
#[derive(Debug, Clone)]
pub struct Point {
    /// The variant.
    pub variant: Variant,
    /// Wall seconds of all its runs.
    pub wall: f64,
    /// CPU seconds of all its runs.
    pub cpu: f64,
    /// The analysis summary (as in summary.json).
    pub summary: Summary,
    /// HCS collisions per unit time over the Boltzmann-Sonine rate 2nσ√(πT)(1 − a2/16),
    /// on the HCS plateau; mean and SE over runs.
    pub hcs_rate: Est,
    /// Clustering onset: per run the first tau >= 10 where the density contrast
    /// delta/n_H above its warm-up noise floor reaches 0.5 (the rule behind tau*); mean and SE over the runs that
    /// cluster.
    pub onset: Est,
    /// Runs that never reached the contrast.
    pub unclustered: usize,
    /// Run-averaged n_M/n_H per snapshot: (tau, mean).
    pub clustering: Vec<(f64, f64)>,
    /// delta_u / delta_u^el at the snapshot nearest tau = 100 (NaN if none within 1).
    pub delta_u_100: Est,
    /// Per run.
    pub runs: Vec<RunOutcome>,
}

impl Point {
    /// A number of the point and its error (0 when not known); None when it has none.
    pub fn get(&self, q: Q) -> Option<(f64, f64)> {
        let e = match q {
            Q::Num(f) => f(&self.summary.numbers)?,
            Q::Onset => self.onset,
            Q::HcsRate => self.hcs_rate,
            Q::DeltaU100 => self.delta_u_100,
        };
        e.value.is_finite().then(|| (e.value, e.err_or_zero()))
    }

    /// Its engine.
    pub fn engine(&self) -> EngineKind {
        self.variant.scene.engine
    }
}

/// A number a point can be judged by: one of the summary's, or one the sweep measures.
#[derive(Debug, Clone, Copy)]
pub enum Q {
    /// A summary number.
    Num(fn(&Numbers) -> Option<Est>),
    /// The clustering onset tau_cl ([`Point::onset`]).
    Onset,
    /// The HCS collision rate over Boltzmann-Sonine's ([`Point::hcs_rate`]).
    HcsRate,
    /// delta_u / delta_u^el at tau = 100.
    DeltaU100,
}

/// The numbers the sweeps read.
pub mod q {
    use super::Q;
    /// zeta* on the plateau.
    pub const ZETA: Q = Q::Num(|n| n.zeta_star_measured);
    /// a2 on the plateau.
    pub const A2: Q = Q::Num(|n| n.a2_hcs);
    /// tau*.
    pub const TAU_STAR: Q = Q::Num(|n| n.tau_star);
    /// tau_st.
    pub const TAU_ST: Q = Q::Num(|n| n.tau_st);
    /// The smoothed a2 at tau*.
    pub const A2_MAX: Q = Q::Num(|n| n.a2_max);
    /// The paper's s_n.
    pub const S_N: Q = Q::Num(|n| n.s_n);
    /// The noise-corrected s_n.
    pub const S_N_CORRECTED: Q = Q::Num(|n| n.s_n_corrected);
    /// T/T_Haff at tau* (total energy, zeta*).
    pub const HAFF_AT_TAU_STAR: Q = Q::Num(|n| n.t_over_haff_at_tau_star);
    /// tau_cl.
    pub const ONSET: Q = Q::Onset;
    /// The HCS collision rate.
    pub const HCS_RATE: Q = Q::HcsRate;
    /// delta_u / delta_u^el at tau = 100.
    pub const DELTA_U_100: Q = Q::DeltaU100;
}

/// Feeds encoded messages straight into one run's analysis.
struct Feed<'a>(&'a mut RunAnalysis);

impl Sink for Feed<'_> {
    fn send(&mut self, _: Kind, m: Vec<u8>) -> Control {
        if let Ok((h, b)) = protocol::decode(&m)
            && h.kind != Kind::Status
        {
            self.0.add(&h, &b, &m);
        }
        Control::Continue
    }
}

/// Passes snapshots on and no collision records: the sweeps use the snapshot
/// observables only, and records would cost more than the run.
struct SnapshotsOnly<'a, O>(&'a mut O);

impl<V: Vector, O: Observer<V>> Observer<V> for SnapshotsOnly<'_, O> {
    fn on_collision(&mut self, _: &CollisionRecord<V>) {}
    fn on_snapshot(&mut self, s: &Snapshot<'_, V>) -> Control {
        self.0.on_snapshot(s)
    }
    fn wants_collisions(&self) -> bool {
        false
    }
}

/// Runs every replica of the variant and measures it (snapshots only: the sweeps need
/// no collision records, so their collisional averages are zero).
pub fn run(v: Variant) -> anyhow::Result<Point> {
    run_with(v, false)
}

/// [`run`] with every collision record kept (MD): g(sigma+), P(b), <phi> as well.
pub fn run_with_collisions(v: Variant) -> anyhow::Result<Point> {
    run_with(v, true)
}

fn run_with(v: Variant, collisions: bool) -> anyhow::Result<Point> {
    let (cpu, wall) = (ProcessTime::now(), Instant::now());
    let s = &v.scene;
    let one = |k| match (s.engine, s.dimension) {
        (EngineKind::Md, Dimension::Two) => run_md::<DVec2>(s, k, collisions),
        (EngineKind::Md, Dimension::Three) => run_md::<DVec3>(s, k, collisions),
        (EngineKind::Dsmc, Dimension::Two) => run_dsmc::<DVec2>(s, k),
        (EngineKind::Dsmc, Dimension::Three) => run_dsmc::<DVec3>(s, k),
    };
    let results: Vec<(RunAnalysis, RunOutcome)> = match s.engine {
        EngineKind::Md => (0..s.runs)
            .into_par_iter()
            .map(one)
            .collect::<anyhow::Result<_>>()?,
        EngineKind::Dsmc => (0..s.runs).map(one).collect::<anyhow::Result<_>>()?,
    };
    let (wall, cpu) = (wall.elapsed().as_secs_f64(), cpu.elapsed().as_secs_f64());
    let (analyses, runs): (Vec<RunAnalysis>, Vec<RunOutcome>) = results.into_iter().unzip();
    let refs: Vec<&RunAnalysis> = analyses.iter().collect();
    let engine = s.engine.as_str();
    let summary = summary(&s.name, engine, &refs);
    let t = table(&s.name, engine, &refs);
    let clustering = t.snapshots.iter().map(|r| (r.tau, r.n_max.value)).collect();
    let delta_u_100 = t
        .snapshots
        .iter()
        .filter(|r| (r.tau - 100.0).abs() <= 1.0)
        .min_by(|a, b| (a.tau - 100.0).abs().total_cmp(&(b.tau - 100.0).abs()))
        .map_or(Est::UNKNOWN, |r| r.delta_u_over_el);
    let end = summary.numbers.tau_st.map_or(f64::INFINITY, |e| e.value);
    let rates: Vec<f64> = refs
        .iter()
        .filter_map(|r| hcs_rate(r, s.density, end))
        .collect();
    let onsets: Vec<f64> = runs.iter().filter_map(|r| r.onset).collect();
    Ok(Point {
        unclustered: refs.len() - onsets.len(),
        onset: Est::of(&onsets).unwrap_or(Est::UNKNOWN),
        hcs_rate: Est::of(&rates).unwrap_or(Est::UNKNOWN),
        variant: v,
        wall,
        cpu,
        summary,
        clustering,
        delta_u_100,
        runs,
    })
}

/// Runs MD replica `k` of `s` in `V::D` dimensions into its analysis.
fn run_md<V: WireVector>(
    s: &Scene,
    k: u32,
    collisions: bool,
) -> anyhow::Result<(RunAnalysis, RunOutcome)> {
    let mut an = RunAnalysis::default();
    let start = run_start(s, EngineKind::Md, k);
    let mut stream = RunStream::new(Feed(&mut an), &start, 1)?.with_full_every(s.full_every);
    let mut md = MdCore::<V>::new(s.md_params(k)).with_context(|| s.name.clone())?;
    let mut series = Vec::new();
    let r = match collisions {
        true => md.run(&mut shear::Probe::new(&mut stream, &mut series)),
        false => md.run(&mut shear::Probe::new(
            SnapshotsOnly(&mut stream),
            &mut series,
        )),
    };
    let (code, outcome) = match r.outcome {
        Outcome::Completed => (0, "completed"),
        Outcome::Stopped => (1, "stopped"),
        Outcome::Collapsed(_) => (2, "collapsed"),
        Outcome::Stalled => (3, "stalled"),
    };
    stream.finish(code, r.events.collisions, r.tc_fraction(), "")?;
    let o = RunOutcome {
        outcome,
        tau: r.tau,
        warnings: vec![],
        onset: onset(&an),
        contrast_measured: an.rows.values().any(|x| x.stats.delta.is_finite()),
        shear: series,
    };
    Ok((an, o))
}

/// Runs DSMC replica `k` of `s` in `V::D` dimensions into its analysis.
fn run_dsmc<V: WireVector>(s: &Scene, k: u32) -> anyhow::Result<(RunAnalysis, RunOutcome)> {
    let mut an = RunAnalysis::default();
    let start = run_start(s, EngineKind::Dsmc, k);
    let mut stream = RunStream::new(Feed(&mut an), &start, 1)?.with_full_every(s.full_every);
    let mut series = Vec::new();
    let r = DsmcCore::<V>::new(s.dsmc_params(k)).run(&mut shear::Probe::new(
        SnapshotsOnly(&mut stream),
        &mut series,
    ));
    let outcome = match r.outcome {
        crate::engine::dsmc::Outcome::Completed => "completed",
        crate::engine::dsmc::Outcome::Stopped => "stopped",
    };
    stream.finish(
        0,
        r.collisions,
        0.0,
        &crate::node::engines::dsmc::joined(&r.warnings),
    )?;
    let o = RunOutcome {
        outcome,
        tau: r.tau,
        warnings: r.warnings,
        onset: onset(&an),
        contrast_measured: an.rows.values().any(|x| x.stats.delta.is_finite()),
        shear: series,
    };
    Ok((an, o))
}

/// First tau >= 10 where delta/n_H above the run's warm-up noise floor reaches
/// [`CONTRAST`](crate::analysis::derived::CONTRAST); None when it never does or the
/// contrast is not measured (NaN rows).
fn onset(r: &RunAnalysis) -> Option<f64> {
    use crate::analysis::derived::{CONTRAST, above_noise};
    let floor = r.elastic_mean(|s| s.delta).unwrap_or(0.0);
    r.rows
        .values()
        .find(|x| x.tau >= 10.0 && above_noise(x.stats.delta, floor) >= CONTRAST)
        .map(|x| x.tau)
}

/// The mean over snapshot intervals in [5, end] of 2Δτ / (Δt ν_B(T̄)(1 − a2/16)), ν_B
/// the Boltzmann frequency at the scene density and √T̄ the logarithmic mean of √T at
/// the interval's ends (exact for an exponential decay at a constant rate per collision).
fn hcs_rate(r: &RunAnalysis, density: f64, end: f64) -> Option<f64> {
    let rows: Vec<_> = r
        .rows
        .values()
        .filter(|x| x.tau >= 5.0 && x.tau <= end)
        .collect();
    let ratios: Vec<f64> = rows
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (sa, sb) = (a.stats.temperature.sqrt(), b.stats.temperature.sqrt());
            let sqrt_t = if (sa - sb).abs() > 1e-12 * sa {
                (sa - sb) / (sa / sb).ln()
            } else {
                sa
            };
            let a2 = 0.5 * (a.stats.a2 + b.stats.a2);
            let nu = theory::boltzmann_collision_frequency(density, sqrt_t * sqrt_t)
                * theory::collision_frequency_hcs_factor(a2);
            2.0 * (b.tau - a.tau) / ((b.time - a.time) * nu)
        })
        .collect();
    (!ratios.is_empty()).then(|| ratios.iter().sum::<f64>() / ratios.len() as f64)
}
