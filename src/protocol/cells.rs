//! The per-cell sums of a snapshot on the analysis grid: the payload of a reduced
//! snapshot ([`super::Cells`]), so it belongs to the wire format.
//!
//! Owns: [`CellSums`] and how particles are binned into cells (a square grid for disks,
//! a cubic one for spheres; only the 2D 30 x 30 sums travel on the wire). What the sums
//! mean (temperature, a2, density and flow fields) is `analysis::fields`'.

use super::blob::CELL_GRID;
use crate::engine::Vector;
use glam::DVec2;

/// Exact sums per cell of the analysis grid: what a reduced snapshot carries. Every
/// field of a snapshot follows from them, so full and reduced snapshots give the same
/// numbers (bit for bit: the full path goes through these sums too).
#[derive(Debug, Clone, PartialEq)]
pub struct CellSums<V: Vector = DVec2> {
    /// Particles per cell (x fastest: cell = x + side (y + side z)).
    pub count: Vec<f64>,
    /// Sum of the velocities per cell.
    pub sum_v: Vec<V>,
    /// Sum of v^2 per cell.
    pub sum_v2: Vec<f64>,
    /// Sum of v^4 per cell.
    pub sum_v4: Vec<f64>,
}

impl CellSums<DVec2> {
    /// The sums of disks at `pos` with velocities `vel` in a box of side `l`, on the
    /// 30 x 30 grid.
    pub fn of(pos: &[DVec2], vel: &[DVec2], l: f64) -> Self {
        Self::on_grid(pos, vel, l, CELL_GRID)
    }
}

impl<V: Vector> CellSums<V> {
    /// The sums of particles at `pos` with velocities `vel` in a box of side `l`, on a
    /// grid of `side` cells an axis (side^d cells; `side` at least 1).
    pub fn on_grid(pos: &[V], vel: &[V], l: f64, side: usize) -> Self {
        let side = side.max(1);
        let cells = side.pow(V::D as u32);
        let mut c = CellSums {
            count: vec![0.0; cells],
            sum_v: vec![V::ZERO; cells],
            sum_v2: vec![0.0; cells],
            sum_v4: vec![0.0; cells],
        };
        let k = side as f64 / l;
        for (p, v) in pos.iter().zip(vel) {
            let i = p
                .as_slice()
                .iter()
                .rev()
                .fold(0, |i, x| i * side + ((x * k) as usize).min(side - 1));
            let v2 = v.length_squared();
            c.count[i] += 1.0;
            c.sum_v[i] += *v;
            c.sum_v2[i] += v2;
            c.sum_v4[i] += v2 * v2;
        }
        c
    }
}
