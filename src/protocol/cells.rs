//! The per-cell sums of a snapshot on the analysis grid: the payload of a reduced
//! snapshot ([`super::Cells`]), so it belongs to the wire format.
//!
//! Owns: [`CellSums`] and how particles are binned into cells. What the sums mean
//! (temperature, a2, density and flow fields) is `analysis::fields`'.

use super::blob::CELL_GRID;
use glam::DVec2;

/// Exact sums per cell of the analysis grid: what a reduced snapshot carries. Every
/// field of a snapshot follows from them, so full and reduced snapshots give the same
/// numbers (bit for bit: the full path goes through these sums too).
#[derive(Debug, Clone, PartialEq)]
pub struct CellSums {
    /// Particles per cell (row-major, cell = y * CELL_GRID + x).
    pub count: Vec<f64>,
    /// Sum of the velocities per cell.
    pub sum_v: Vec<DVec2>,
    /// Sum of v^2 per cell.
    pub sum_v2: Vec<f64>,
    /// Sum of v^4 per cell.
    pub sum_v4: Vec<f64>,
}

impl CellSums {
    /// The sums of particles at `pos` with velocities `vel` in a box of side `l`.
    pub fn of(pos: &[DVec2], vel: &[DVec2], l: f64) -> Self {
        let cells = CELL_GRID * CELL_GRID;
        let mut c = CellSums {
            count: vec![0.0; cells],
            sum_v: vec![DVec2::ZERO; cells],
            sum_v2: vec![0.0; cells],
            sum_v4: vec![0.0; cells],
        };
        let k = CELL_GRID as f64 / l;
        for (p, v) in pos.iter().zip(vel) {
            let cx = ((p.x * k) as usize).min(CELL_GRID - 1);
            let cy = ((p.y * k) as usize).min(CELL_GRID - 1);
            let i = cy * CELL_GRID + cx;
            let v2 = v.length_squared();
            c.count[i] += 1.0;
            c.sum_v[i] += *v;
            c.sum_v2[i] += v2;
            c.sum_v4[i] += v2 * v2;
        }
        c
    }
}
