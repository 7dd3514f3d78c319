//! One run's analysis, message by message.
//!
//! Owns: turning a run's decoded messages into per-snapshot rows and per-window
//! collisional averages. Windows are `collision_window` long and aligned to tau = 0
//! (window w covers [w dtau, (w+1) dtau)); their real duration comes from the bounding
//! snapshots' times. Snapshot parts are joined before they are measured; a reduced
//! snapshot (per-cell sums) gives the same row as the full one. Completeness is the
//! wire audit's verdict. What arrives here was admitted by the
//! [`crate::protocol::ledger`] (checked, against the run start where there is one, and
//! never a duplicate); snapshots that came before the run start are checked against it
//! when it comes. At most [`OPEN_PARTS`] snapshots are being joined at once.
//!
//! 3D runs (wire format v2) are measured by the same rows and windows: a snapshot gives
//! its row on the cubic field grid ([`super::fields::sphere_stats`],
//! [`super::fields::grid_side_3d`]) and its slice and projection maps
//! ([`super::maps3`]), a collision record the 3D forms of the collisional averages
//! ([`IntervalSums::add3`]).

use super::collisions::{IntervalStats, IntervalSums};
use super::fields::CellStats;
use super::fields::{GRID, SnapshotStats, snapshot_stats};
use super::maps::{FieldMap, fine_side};
use super::maps3::{Views, fine_side_3d};
use crate::protocol::blob::WireVector;
use crate::protocol::ledger::{Bounds, Tally};
use crate::protocol::meta::SceneMeta;
use crate::protocol::stream::Audit;
use crate::protocol::{Body, Header, RunStart, blob};
use crate::theory::Dim;
use glam::{DVec2, DVec3};
use std::collections::BTreeMap;

/// Most snapshots whose parts are joined at once (an engine sends the parts of one
/// snapshot together); an older unfinished one is dropped and shows as lacking.
pub const OPEN_PARTS: usize = 2;

/// One snapshot's row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Tau.
    pub tau: f64,
    /// Real time.
    pub time: f64,
    /// Collisions so far.
    pub collisions: u64,
    /// The snapshot's observables.
    pub stats: SnapshotStats,
}

/// One window's averages.
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    /// Window index w: tau in [w dtau, (w+1) dtau).
    pub index: i64,
    /// Start tau.
    pub tau: f64,
    /// The averages.
    pub stats: IntervalStats,
    /// Collisions per particle per unit time in the window.
    pub rate: f64,
}

/// Everything gathered of one run so far.
#[derive(Debug, Default)]
pub struct RunAnalysis {
    /// The run's metadata, once received.
    pub start: Option<RunStart>,
    /// Its scene metadata, read once from the run start.
    pub meta: SceneMeta,
    /// Per snapshot, in tau order.
    pub rows: BTreeMap<i64, Row>,
    /// Real time of each snapshot index (for window durations).
    times: BTreeMap<i64, (f64, u64)>,
    /// Collision sums per window index.
    sums: BTreeMap<i64, IntervalSums>,
    parts: BTreeMap<i64, (Vec<DVec2>, Vec<DVec2>)>,
    /// The same for a 3D run.
    parts3: BTreeMap<i64, (Vec<DVec3>, Vec<DVec3>)>,
    /// Snapshots that arrived before the run's start (measured once it comes).
    pending: Vec<(Header, crate::protocol::Snapshot)>,
    /// Sequence audit of the run's data messages.
    pub audit: Audit,
    /// The sender's clock (ns since the epoch) on the newest message.
    pub last_sent_ns: u64,
    /// The run's engine went away before its run end (live analysis only).
    pub lost: bool,
    /// Density and flow maps per snapshot index: on the 30 x 30 grid from every
    /// snapshot, and on the fine grid (about one lambda_H per cell) from full ones.
    pub maps: Maps,
}

/// A run's field maps, by snapshot index. Fine maps are kept at every `stride`-th
/// snapshot from the first; when more than [`Maps::MAX_FINE`] are held, the stride
/// doubles and those off it are dropped (evenly spaced, bounded: a strip shows seven).
/// A 3D run's maps are the mid-plane slices ([`super::maps3`]) in `coarse` and `fine`,
/// and its projections in `projected` and `projected_fine`.
#[derive(Debug, Default)]
pub struct Maps {
    /// 30 x 30 (3D: the field grid), from full snapshots and cell sums alike.
    pub coarse: BTreeMap<i64, FieldMap>,
    /// About one lambda_H per cell, from full snapshots only.
    pub fine: BTreeMap<i64, FieldMap>,
    /// A 3D run's projections on the field grid (empty for disks).
    pub projected: BTreeMap<i64, FieldMap>,
    /// A 3D run's projections on the fine grid, beside `fine` (empty for disks).
    pub projected_fine: BTreeMap<i64, FieldMap>,
    /// Index of the first fine map, and the spacing of those kept.
    fine_grid: Option<(i64, i64)>,
}

impl Maps {
    /// Most fine maps held per run.
    pub const MAX_FINE: usize = 2 * crate::analysis::maps::STRIP_PANELS;

    /// Whether a fine map of snapshot `index` is kept (the first index seen starts the
    /// grid).
    fn keeps_fine(&mut self, index: i64) -> bool {
        let (first, stride) = *self.fine_grid.get_or_insert((index, 1));
        (index - first).rem_euclid(stride) == 0
    }

    fn add_fine(&mut self, index: i64, m: FieldMap, projected: Option<FieldMap>) {
        if !self.keeps_fine(index) {
            return;
        }
        self.fine.insert(index, m);
        if let Some(p) = projected {
            self.projected_fine.insert(index, p);
        }
        if self.fine.len() > Self::MAX_FINE
            && let Some((first, stride)) = self.fine_grid
        {
            let stride = stride.saturating_mul(2);
            self.fine_grid = Some((first, stride));
            let on = |k: &i64| (k - first).rem_euclid(stride) == 0;
            self.fine.retain(|k, _| on(k));
            self.projected_fine.retain(|k, _| on(k));
        }
    }
}

impl RunAnalysis {
    /// The run's dimension (2 until its run start is seen).
    pub fn dim(&self) -> Dim {
        self.start
            .as_ref()
            .and_then(|s| Dim::from_d(usize::from(s.dimension)))
            .unwrap_or_default()
    }

    fn every(&self) -> f64 {
        self.start.as_ref().map_or(1.0, |s| s.snapshot_every)
    }

    /// Snapshots per collision window (at least 1: run starts are checked for it).
    fn per_window(&self) -> i64 {
        self.start.as_ref().map_or(5, |s| {
            ((s.collision_window / s.snapshot_every).round() as i64).max(1)
        })
    }

    /// Snapshots missing between the run's first one (the start of its warm-up, index
    /// -round(warmup_tau / snapshot_every)) and the newest received, as inclusive tau
    /// ranges: what an analyzer that joined late, or lost messages, lacks.
    pub fn lacking(&self) -> Vec<(f64, f64)> {
        let Some(start) = &self.start else {
            return vec![];
        };
        let every = start.snapshot_every;
        let warm = self
            .meta
            .warmup_tau
            .filter(|w| w.is_finite())
            .unwrap_or(0.0);
        let first = -(warm / every).round() as i64;
        // Gaps between the rows that arrived: as many steps as rows, never a walk over
        // an index range read off the wire.
        let mut ranges: Vec<(i64, i64)> = Vec::new();
        let mut next = first;
        for &k in self.rows.keys().filter(|&&k| k >= first) {
            if k > next {
                ranges.push((next, k - 1));
            }
            next = k.saturating_add(1);
        }
        ranges
            .into_iter()
            .map(|(a, b)| (a as f64 * every, b as f64 * every))
            .collect()
    }

    /// Takes one decoded message of this run: audited, then (if it is not a duplicate)
    /// measured. The ledger does the same in two steps; this is for a single stream.
    pub fn add(&mut self, h: &Header, b: &Body, raw: &[u8]) {
        if self.audit.add(h, b, raw) {
            self.take_message(h, b);
        }
    }

    /// Measures one audited message.
    fn take_message(&mut self, h: &Header, b: &Body) {
        self.last_sent_ns = self.last_sent_ns.max(h.wall_ns);
        match b {
            Body::RunStart(s) => self.start(s),
            Body::Snapshot(s) if self.start.is_none() => self.pending.push((*h, s.clone())),
            Body::Snapshot(s) => self.snapshot(h, s),
            Body::Cells(c) => {
                let sums = blob::decode_cells(&c.sums);
                let stats = sums.stats(c.velocity_scale);
                if let Some(st) = &self.start {
                    let l = st.box_side;
                    let n = self
                        .meta
                        .density()
                        .unwrap_or(sums.count.iter().sum::<f64>() / (l * l));
                    let m = FieldMap::of_cells(h.tau, &sums, (l, n));
                    self.maps.coarse.entry(c.index).or_insert(m);
                }
                self.insert(h.tau, c.index, c.time, c.collisions, stats);
            }
            Body::CollisionBatch(c) => {
                let w = c.interval.div_euclid(self.per_window());
                let dim = self.dim();
                if dim == Dim::Three {
                    let Ok(records) = c.records::<DVec3>() else {
                        return;
                    };
                    let sums = self.sums.entry(w).or_insert_with(|| IntervalSums::new(dim));
                    records.for_each(|r| sums.add3(&r, c.probability));
                    return;
                }
                let Ok(records) = c.records::<DVec2>() else {
                    return;
                };
                let sums = self.sums.entry(w).or_default();
                records.for_each(|r| sums.add(&r, c.probability));
            }
            _ => {}
        }
    }

    /// Takes the run start: the snapshots that came before it are checked against it
    /// and measured.
    fn start(&mut self, s: &RunStart) {
        self.start = Some(s.clone());
        self.meta = SceneMeta::parse(&s.meta_json);
        let pending = std::mem::take(&mut self.pending);
        let bounds = Bounds::of(s);
        for (h, snap) in pending {
            // Checked now that the start it must agree with is known.
            let snap = Body::Snapshot(snap);
            if bounds.check(&h, &snap).is_ok()
                && let Body::Snapshot(snap) = snap
            {
                self.snapshot(&h, &snap);
            }
        }
    }

    fn snapshot(&mut self, h: &Header, s: &crate::protocol::Snapshot) {
        let l = self.start.as_ref().map_or(0.0, |st| st.box_side);
        if self.dim() == Dim::Three {
            if let Some((pos, vel)) = join(&mut self.parts3, s)
                && l > 0.0
            {
                self.snapshot3(h.tau, s, l, &pos, &vel);
            }
            return;
        }
        let Some((pos, vel)) = join(&mut self.parts, s) else {
            return;
        };
        if l <= 0.0 {
            return;
        }
        let stats = snapshot_stats(&pos, &vel, l, s.velocity_scale);
        let n = self.meta.density().unwrap_or(pos.len() as f64 / (l * l));
        let fine = FieldMap::of_particles(h.tau, &pos, &vel, (l, n), fine_side(l, n));
        self.maps.add_fine(s.index, fine, None);
        let coarse = FieldMap::of_particles(h.tau, &pos, &vel, (l, n), GRID);
        self.maps.coarse.insert(s.index, coarse);
        self.insert(h.tau, s.index, s.time, s.collisions, stats);
    }

    /// A whole 3D snapshot: its row on the cubic field grid, and its maps.
    fn snapshot3(
        &mut self,
        tau: f64,
        s: &crate::protocol::Snapshot,
        l: f64,
        pos: &[DVec3],
        vel: &[DVec3],
    ) {
        let n = self
            .meta
            .density()
            .unwrap_or(pos.len() as f64 / (l * l * l));
        let side = super::fields::grid_side_3d(n * l * l * l);
        let stats = super::fields::sphere_stats(pos, vel, l, side, s.velocity_scale);
        let coarse = Views::of(tau, pos, vel, (l, n), side);
        self.maps.coarse.insert(s.index, coarse.slice);
        self.maps.projected.insert(s.index, coarse.projection);
        if self.maps.keeps_fine(s.index) {
            let fine = Views::of(tau, pos, vel, (l, n), fine_side_3d(l, n));
            self.maps
                .add_fine(s.index, fine.slice, Some(fine.projection));
        }
        self.insert(tau, s.index, s.time, s.collisions, stats);
    }

    /// One snapshot's row (a full and a reduced snapshot of the same index give the
    /// same row).
    fn insert(&mut self, tau: f64, index: i64, time: f64, collisions: u64, stats: SnapshotStats) {
        self.times.insert(index, (time, collisions));
        self.rows.insert(
            index,
            Row {
                tau,
                time,
                collisions,
                stats,
            },
        );
    }

    /// Bytes of snapshot data held: parts being joined, snapshots before the start.
    pub fn held_bytes(&self) -> usize {
        let parts: usize = self.parts.values().map(|(p, _)| p.len() * 32).sum();
        let parts3: usize = self.parts3.values().map(|(p, _)| p.len() * 48).sum();
        parts
            + parts3
            + self
                .pending
                .iter()
                .map(|(_, s)| s.data.len())
                .sum::<usize>()
    }

    /// The windows whose bounding snapshots both arrived.
    pub fn windows(&self) -> Vec<Window> {
        let Some(start) = &self.start else {
            return vec![];
        };
        let (n, l) = (f64::from(start.particles), start.box_side);
        // The scene's density: a DSMC run's simulated particles per area differ from it
        // (each stands for several real disks), and g(sigma+) is relative to the real gas.
        let volume = if self.dim() == Dim::Three {
            l * l * l
        } else {
            l * l
        };
        let density = self.meta.density().unwrap_or(n / volume);
        let k = self.per_window();
        self.sums
            .iter()
            .filter_map(|(&w, sums)| {
                let (t0, c0) = *self.times.get(&(w * k))?;
                let (t1, c1) = *self.times.get(&((w + 1) * k))?;
                let dt = t1 - t0;
                Some(Window {
                    index: w,
                    tau: (w * k) as f64 * self.every(),
                    stats: sums.finish(n, density, dt),
                    rate: 2.0 * (c1 - c0) as f64 / (n * dt),
                })
            })
            .collect()
    }

    /// Mean of `f` over the warm-up snapshots after the random start (tau in
    /// (tau_first, 0]): the elastic reference of a field.
    pub fn elastic_mean(&self, f: impl Fn(&SnapshotStats) -> f64) -> Option<f64> {
        let first = self.rows.keys().next().copied()?;
        let v: Vec<f64> = self
            .rows
            .iter()
            .filter(|(k, r)| **k > first && r.tau <= 0.0)
            .map(|(_, r)| f(&r.stats))
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }
}

impl Tally for RunAnalysis {
    fn audit(&self) -> &Audit {
        &self.audit
    }
    fn audit_mut(&mut self) -> &mut Audit {
        &mut self.audit
    }
    fn take(&mut self, h: &Header, b: &Body) {
        self.take_message(h, b);
    }
    fn held(&self) -> usize {
        self.held_bytes()
    }
    fn set_lost(&mut self) {
        self.lost = true;
    }
}

/// Adds a snapshot part of `V`'s dimension to the parts being joined; the whole
/// snapshot once its last part came. At most [`OPEN_PARTS`] are joined at once.
fn join<V: WireVector>(
    parts: &mut BTreeMap<i64, (Vec<V>, Vec<V>)>,
    s: &crate::protocol::Snapshot,
) -> Option<(Vec<V>, Vec<V>)> {
    let (pos, vel) = s.points::<V>().ok()?;
    if !parts.contains_key(&s.index) && parts.len() >= OPEN_PARTS {
        parts.pop_first();
    }
    let part = parts.entry(s.index).or_default();
    part.0.extend(pos);
    part.1.extend(vel);
    if part.0.len() < s.particles as usize {
        return None;
    }
    parts.remove(&s.index)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fine_maps_are_thinned_evenly_and_stay_bounded() {
        let mut m = Maps::default();
        for k in 0..100 {
            let map = FieldMap::of_particles(k as f64, &[], &[], (10.0, 0.05), 30);
            m.add_fine(k, map, None);
            assert!(m.fine.len() <= Maps::MAX_FINE);
        }
        let idx: Vec<i64> = m.fine.keys().copied().collect();
        // 100 snapshots: stride 8 from 0 (13 maps; stride 4 would hold 25 > 14).
        assert_eq!(idx, (0..100).step_by(8).collect::<Vec<i64>>());
    }
}
