//! Export of a recording's particle data to the field's own formats.
//!
//! Owns: turning the full snapshots of a recording into frames — parts joined in particle
//! order (each part placed at its `first`), velocities in real units (the stored scale
//! applied), T and a2 of each frame — filtered by scene, run and tau, with every message
//! checked against its run start; and the writers ([`gsd`], [`h5md`], [`extxyz`]), with the pairs in contact of each
//! frame ([`contacts`]). Reduced
//! snapshots (per-cell sums only) have no particles and are counted as skipped. Runs of
//! both dimensions are exported (disks, wire format v1, and spheres, v2: 3D runs send no
//! reduced snapshots), by the same code written once over the dimension ([`Point`]).

pub mod contacts;
pub mod extxyz;
pub mod gsd;
#[cfg(feature = "h5md")]
pub mod h5md;

use crate::analysis::fields::snapshot_stats;
use crate::engine::Vector;
use crate::protocol::blob::WireVector;
use crate::protocol::keys::RunKey;
use crate::protocol::ledger::{Bounds, Ledger};
use crate::protocol::stream::Audit;
use crate::protocol::{Body, Kind, RunStart, Snapshot, decode};
use crate::record::{RecordError, read};
use glam::{DVec2, DVec3};
use std::collections::{BTreeMap, HashMap};
use std::io::Read;

/// Most snapshots of one run being joined at once (an engine sends a snapshot's parts
/// together; an older unfinished one is dropped and counted).
const OPEN: usize = 2;

/// One exported frame: a whole full snapshot, in particle-id order, real units; of
/// disks (`DVec2`) or spheres (`DVec3`).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame<V = DVec2> {
    /// Snapshot index.
    pub index: i64,
    /// Tau.
    pub tau: f64,
    /// Real time.
    pub time: f64,
    /// Binary collisions so far (the frame's step).
    pub collisions: u64,
    /// Positions in the box.
    pub pos: Vec<V>,
    /// Real velocities.
    pub vel: Vec<V>,
    /// Temperature <v^2>/d.
    pub temperature: f64,
    /// Kurtosis a2.
    pub a2: f64,
    /// The pairs in contact (ids, sorted): the pair that just collided at least, in MD.
    pub contacts: Vec<(u32, u32)>,
}

/// A frame of either dimension, as a run's start says it.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyFrame {
    /// Disks.
    Two(Frame<DVec2>),
    /// Spheres.
    Three(Frame<DVec3>),
}

impl AnyFrame {
    /// The snapshot index.
    pub fn index(&self) -> i64 {
        match self {
            Self::Two(f) => f.index,
            Self::Three(f) => f.index,
        }
    }
}

/// What export needs of a dimension's vector, beyond the wire's.
pub trait Point: WireVector {
    /// T = <v^2>/d and a2 = d <v^4> / ((d + 2) <v^2>^2) - 1 of a whole frame (real
    /// velocities) in a box of side `l`.
    fn stats(pos: &[Self], vel: &[Self], l: f64) -> (f64, f64);
    /// The frame as the dimension's variant.
    fn any(f: Frame<Self>) -> AnyFrame;
    /// The snapshots of this dimension being joined, if `o` holds them.
    fn open(o: &mut Open) -> Option<&mut BTreeMap<i64, Partial<Self>>>;
}

impl Point for DVec2 {
    fn stats(pos: &[Self], vel: &[Self], l: f64) -> (f64, f64) {
        // The analysis' own estimators (the 2D exports have always carried them).
        let st = snapshot_stats(pos, vel, l, 1.0);
        (st.temperature, st.a2)
    }
    fn any(f: Frame<Self>) -> AnyFrame {
        AnyFrame::Two(f)
    }
    fn open(o: &mut Open) -> Option<&mut BTreeMap<i64, Partial<Self>>> {
        match o {
            Open::Two(m) => Some(m),
            Open::Three(_) => None,
        }
    }
}

impl Point for DVec3 {
    fn stats(_pos: &[Self], vel: &[Self], _l: f64) -> (f64, f64) {
        let (mut s2, mut s4) = (0.0, 0.0);
        for v in vel {
            let v2 = v.length_squared();
            s2 += v2;
            s4 += v2 * v2;
        }
        let n = vel.len() as f64;
        let (m2, m4) = (s2 / n, s4 / n);
        let d = Self::D as f64;
        (m2 / d, d * m4 / ((d + 2.0) * m2 * m2) - 1.0)
    }
    fn any(f: Frame<Self>) -> AnyFrame {
        AnyFrame::Three(f)
    }
    fn open(o: &mut Open) -> Option<&mut BTreeMap<i64, Partial<Self>>> {
        match o {
            Open::Three(m) => Some(m),
            Open::Two(_) => None,
        }
    }
}

/// A run's snapshots being joined, by index, in its dimension.
pub enum Open {
    /// Disks.
    Two(BTreeMap<i64, Partial<DVec2>>),
    /// Spheres.
    Three(BTreeMap<i64, Partial<DVec3>>),
}

impl Open {
    fn of(dimension: u8) -> Self {
        match dimension {
            3 => Self::Three(BTreeMap::new()),
            _ => Self::Two(BTreeMap::new()),
        }
    }

    fn len(&self) -> usize {
        match self {
            Self::Two(m) => m.len(),
            Self::Three(m) => m.len(),
        }
    }
}

/// Which frames to export.
#[derive(Debug, Clone, Default)]
pub struct Filter {
    /// Only this scene.
    pub scene: Option<String>,
    /// Only this run.
    pub run: Option<u32>,
    /// Only tau in [a, b].
    pub tau: Option<(f64, f64)>,
}

impl Filter {
    /// Whether run `rk` is selected.
    pub fn run(&self, rk: &RunKey) -> bool {
        self.scene.as_deref().is_none_or(|s| rk.scene.as_str() == s)
            && self.run.is_none_or(|r| rk.run == r)
    }

    fn tau(&self, tau: f64) -> bool {
        self.tau.is_none_or(|(a, b)| tau >= a && tau <= b)
    }
}

/// What an export read and skipped.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Tally {
    /// Frames handed to the writer.
    pub frames: u64,
    /// Reduced-only snapshots (cell sums, no full dump of the same index) of selected
    /// runs, skipped.
    pub reduced: u64,
    /// Messages refused: undecodable, not agreeing with their run start, or a part
    /// overlapping one already received.
    pub refused: u64,
    /// Snapshots left unfinished (parts missing).
    pub unfinished: u64,
    /// Messages of a copy of a run other than the one the analysis uses, left out.
    pub other_copies: u64,
    /// Runs refused, one line each: their frames would not fit the memory budget.
    pub too_big: Vec<String>,
    /// Those runs: their other messages are left out, not counted.
    pub refused_runs: std::collections::BTreeSet<RunKey>,
}

/// What the reader hands on: a whole frame, or the end of a run (its file can close).
pub enum Event {
    /// A whole full snapshot.
    Frame(AnyFrame),
    /// The run end of the copy being exported.
    End,
}

/// A snapshot being joined.
pub struct Partial<V> {
    pos: Vec<V>,
    vel: Vec<V>,
    filled: usize,
    /// The particle ranges received, by first particle: a part overlapping one of them is
    /// refused (never zero-filled, never double-counted).
    ranges: BTreeMap<usize, usize>,
}

/// Per run copy: its start, the producer it came from, the snapshots being joined.
struct Run {
    start: RunStart,
    producer: u64,
    open: Open,
    cells: std::collections::BTreeSet<i64>,
    full: std::collections::BTreeSet<i64>,
}

/// Bytes one run's frames need at most: [`OPEN`] snapshots of positions and velocities
/// of `dimension` f64 components each (64 bytes a disk, 96 a sphere).
pub fn bytes_needed(particles: u32, dimension: u8) -> u64 {
    u64::from(particles) * 2 * 8 * u64::from(dimension) * OPEN as u64
}

/// The copy of each run that the analysis uses (a first pass over the recording through
/// the same ledger): the first that ended whole, else the first with a run start.
pub fn chosen_copies<R: Read>(r: R) -> anyhow::Result<HashMap<RunKey, u64>> {
    let mut ledger: Ledger<Audit> = Ledger::default();
    for m in read(r) {
        let m = match m {
            Ok(m) => m,
            Err(RecordError::Mcap(e)) => anyhow::bail!("the recording is damaged: {e}"),
            Err(e) => return Err(e.into()),
        };
        ledger.admit(&m.key, &m.data);
    }
    Ok(ledger
        .chosen_all()
        .map(|(rk, c)| (rk.clone(), c.producer))
        .collect())
}

/// Reads every message of `r` and hands each whole full snapshot of a selected run, and
/// its run end, to `out` with its run key and run start, in recording order. Only the
/// copy `chosen` names is read of each run; a run whose frames need more than `budget`
/// bytes ([`bytes_needed`]) is refused before anything is allocated for it.
pub fn frames<R: Read>(
    r: R,
    filter: &Filter,
    chosen: &HashMap<RunKey, u64>,
    budget: u64,
    mut out: impl FnMut(&RunKey, &RunStart, Event) -> anyhow::Result<()>,
) -> anyhow::Result<Tally> {
    let mut runs: HashMap<RunKey, Run> = HashMap::new();
    let mut t = Tally::default();
    for m in read(r) {
        let m = match m {
            Ok(m) => m,
            Err(RecordError::Mcap(e)) => anyhow::bail!("the recording is damaged: {e}"),
            Err(e) => return Err(e.into()),
        };
        let Some((rk, kind)) = RunKey::parse_data(&m.key) else {
            continue;
        };
        let wanted = matches!(
            kind,
            Kind::RunStart | Kind::Snapshot | Kind::Cells | Kind::RunEnd
        );
        if !filter.run(&rk) || !wanted {
            continue;
        }
        let Ok((h, body)) = decode(&m.data) else {
            t.refused += 1;
            continue;
        };
        if chosen.get(&rk) != Some(&h.producer) {
            t.other_copies += 1;
            continue;
        }
        match body {
            Body::RunStart(s) if !runs.contains_key(&rk) && !t.refused_runs.contains(&rk) => {
                match exportable(&rk, &s, budget) {
                    Ok(()) => {
                        let run = Run {
                            open: Open::of(s.dimension),
                            start: s,
                            producer: h.producer,
                            cells: Default::default(),
                            full: Default::default(),
                        };
                        runs.insert(rk, run);
                    }
                    Err(line) => {
                        t.too_big.push(line);
                        t.refused_runs.insert(rk);
                    }
                }
            }
            _ if t.refused_runs.contains(&rk) => {}
            Body::Cells(c) if filter.tau(h.tau) => {
                if let Some(run) = runs.get_mut(&rk)
                    && Bounds::of(&run.start)
                        .check(&h, &Body::Cells(c.clone()))
                        .is_ok()
                {
                    run.cells.insert(c.index);
                }
            }
            Body::Snapshot(s) if filter.tau(h.tau) => {
                let Some(run) = runs.get_mut(&rk) else {
                    t.refused += 1;
                    continue;
                };
                if Bounds::of(&run.start)
                    .check(&h, &Body::Snapshot(s.clone()))
                    .is_err()
                {
                    t.refused += 1;
                    continue;
                }
                let f = match run.start.dimension {
                    3 => join::<DVec3>(run, &s, h.tau, &mut t),
                    _ => join::<DVec2>(run, &s, h.tau, &mut t),
                };
                if let Some(f) = f {
                    run.full.insert(f.index());
                    out(&rk, &run.start, Event::Frame(f))?;
                    t.frames += 1;
                }
            }
            Body::RunEnd(_) => {
                if let Some(run) = runs.get(&rk) {
                    debug_assert_eq!(run.producer, h.producer);
                    out(&rk, &run.start, Event::End)?;
                }
            }
            _ => {}
        }
    }
    for r in runs.values() {
        t.unfinished += r.open.len() as u64;
        t.reduced += r.cells.difference(&r.full).count() as u64;
    }
    Ok(t)
}

/// `Err(line)` if run `rk` of `s` is not to be exported: its frames need more than
/// `budget` bytes.
fn exportable(rk: &RunKey, s: &RunStart, budget: u64) -> Result<(), String> {
    let name = format!("{}/{}/{}", rk.scene, rk.engine, rk.run);
    let need = bytes_needed(s.particles, s.dimension);
    if need > budget {
        return Err(format!(
            "{name}: {} particles need {:.2} GiB to join its frames, over the budget of \
             {:.2} GiB (--max-memory): not exported",
            s.particles,
            need as f64 / (1u64 << 30) as f64,
            budget as f64 / (1u64 << 30) as f64
        ));
    }
    Ok(())
}

/// Adds one part, of `V`'s dimension (the run's); the whole frame once every particle
/// of the snapshot has arrived. A part out of range, of another dimension, or
/// overlapping a part already received, is refused.
fn join<V: Point>(run: &mut Run, s: &Snapshot, tau: f64, t: &mut Tally) -> Option<AnyFrame> {
    let n = run.start.particles as usize;
    let box_side = run.start.box_side;
    let Ok((pos, vel)) = s.points::<V>() else {
        t.refused += 1;
        return None;
    };
    let first = s.first as usize;
    let Some(end) = first
        .checked_add(pos.len())
        .filter(|&e| e <= n && e > first)
    else {
        t.refused += 1;
        return None;
    };
    let Some(open) = V::open(&mut run.open) else {
        t.refused += 1;
        return None;
    };
    if !open.contains_key(&s.index) && open.len() >= OPEN {
        open.pop_first();
        t.unfinished += 1;
    }
    let p = open.entry(s.index).or_insert_with(|| Partial {
        pos: vec![V::ZERO; n],
        vel: vec![V::ZERO; n],
        filled: 0,
        ranges: BTreeMap::new(),
    });
    let before = p.ranges.range(..end).next_back();
    if before.is_some_and(|(_, &e)| e > first) {
        t.refused += 1;
        return None;
    }
    p.ranges.insert(first, end);
    p.pos[first..end].copy_from_slice(&pos);
    for (k, v) in vel.iter().enumerate() {
        p.vel[first + k] = *v * s.velocity_scale;
    }
    p.filled += end - first;
    if p.filled < n {
        return None;
    }
    let p = open.remove(&s.index)?;
    let (temperature, a2) = V::stats(&p.pos, &p.vel, box_side);
    let contacts = contacts::contacts(&p.pos, box_side);
    Some(V::any(Frame {
        index: s.index,
        tau,
        time: s.time,
        collisions: s.collisions,
        pos: p.pos,
        vel: p.vel,
        temperature,
        a2,
        contacts,
    }))
}
