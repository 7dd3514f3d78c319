//! One collision pass over the cell grid, in parallel and deterministic.
//!
//! Owns: cutting the cells into fixed chunks of [`CHUNK_CELLS`] (each with its particle
//! range and its own random stream, seeded by the run seed, the step and the chunk),
//! grouping the chunks into one consecutive block per thread, and (spatial model)
//! streaming each chunk's particles right after its collisions, while they are in
//! cache, counting them into their new cells for the sort that follows. Results come
//! back in chunk order, so the output does not depend on the number of threads.

use super::collide::{self, Chunk, ChunkOut, StepConst};
use super::state::{self, P, State};
use crate::engine::Vector;
use rayon::prelude::*;

/// Cells handled by one parallel task (fixed, so results do not depend on threads).
pub const CHUNK_CELLS: usize = 64;

/// What one collision pass returns: the chunks' results in order, and the per-block
/// cell counts and particle ranges of the sort that follows.
pub type Pass<V> = (Vec<ChunkOut<V>>, Vec<Vec<u32>>, Vec<(usize, usize)>);

/// One block's results: its chunks' outputs, its per-cell counts, its particle range.
type Block<V> = (Vec<ChunkOut<V>>, Vec<u32>, (usize, usize));

/// The constants of one pass.
#[derive(Debug, Clone, Copy)]
pub struct PassConst {
    /// 1/2 F_N Omega dt / V_c (see [`StepConst::coef`]).
    pub coef: f64,
    /// Restitution of this step.
    pub alpha: f64,
    /// Run seed.
    pub seed: u64,
    /// Step number.
    pub step: u64,
    /// Keep the hits.
    pub record: bool,
    /// Stream and count after colliding (spatial model).
    pub spatial: bool,
    /// Scaled dt in fixed-point units per sigma.
    pub units: f64,
}

/// Collides every cell of `st` (per-cell `gmax` and `carry`) and, for the spatial
/// model, streams every particle, returning what the sort needs.
pub fn run<V: Vector>(
    st: &mut State<V>,
    gmax: &mut [f64],
    carry: &mut [f64],
    k: PassConst,
) -> Pass<V> {
    let cells_n = gmax.len();
    let grid = &st.cells;
    let chunks = chunks(&mut st.p, &grid.start, gmax, carry);
    let blocks = rayon::current_num_threads()
        .clamp(1, 64)
        .min(chunks.len().max(1));
    let per = chunks.len().div_ceil(blocks).max(1);
    let mut groups: Vec<Vec<(usize, Chunk<'_, V>)>> = Vec::new();
    for (i, c) in chunks.into_iter().enumerate() {
        if i % per == 0 {
            groups.push(Vec::with_capacity(per));
        }
        if let Some(g) = groups.last_mut() {
            g.push((i, c));
        }
    }
    let done: Vec<Block<V>> = groups
        .into_par_iter()
        .map(|group| {
            let mut h = if k.spatial {
                vec![0u32; cells_n]
            } else {
                vec![]
            };
            let mut outs = Vec::with_capacity(group.len());
            let first = group.first().map_or(0, |(_, c)| c.offset);
            let mut end = first;
            for (i, mut c) in group {
                let s = StepConst {
                    coef: k.coef,
                    alpha: k.alpha,
                    seed: mix(k.seed, k.step, i as u64),
                    record: k.record,
                };
                outs.push(collide::collide(&mut c, s));
                if k.spatial {
                    state::stream_block(c.p, &mut h, k.units, grid);
                }
                end = c.offset + c.p.len();
            }
            (outs, h, (first, end))
        })
        .collect();
    let mut outs = Vec::with_capacity(cells_n.div_ceil(CHUNK_CELLS));
    let (mut counts, mut ranges) = (Vec::new(), Vec::new());
    for (o, h, r) in done {
        outs.extend(o);
        counts.push(h);
        ranges.push(r);
    }
    (outs, counts, ranges)
}

/// The chunks of cells, each with its particle range, in order.
fn chunks<'a, V: Vector>(
    p: &'a mut [P<V>],
    start: &[u32],
    gmax: &'a mut [f64],
    carry: &'a mut [f64],
) -> Vec<Chunk<'a, V>> {
    let cells = gmax.len();
    let (mut p, mut gmax, mut carry) = (p, gmax, carry);
    let mut out = Vec::with_capacity(cells.div_ceil(CHUNK_CELLS));
    for c0 in (0..cells).step_by(CHUNK_CELLS) {
        let c1 = (c0 + CHUNK_CELLS).min(cells);
        let a = start[c0] as usize;
        let (p0, p1) = std::mem::take(&mut p).split_at_mut(start[c1] as usize - a);
        let (g0, g1) = std::mem::take(&mut gmax).split_at_mut(c1 - c0);
        let (k0, k1) = std::mem::take(&mut carry).split_at_mut(c1 - c0);
        (p, gmax, carry) = (p1, g1, k1);
        out.push(Chunk {
            p: p0,
            offset: a,
            start: start[c0..=c1].iter().map(|&s| s as usize - a).collect(),
            gmax: g0,
            carry: k0,
        });
    }
    out
}

/// The seed of chunk `k` at step `step`.
fn mix(seed: u64, step: u64, k: u64) -> u64 {
    crate::engine::splitmix64(
        seed ^ crate::engine::splitmix64(step.wrapping_mul(0x9E37_79B9) ^ (k << 40)),
    )
}
