//! Bird's no-time-counter collisions in one chunk of cells.
//!
//! Owns: candidate counts (1/2 N_c (N_c - 1) F_N sigma_T g_max dt / A_c, with the
//! fractional part carried per cell), acceptance with probability |g| / g_max (the
//! hard-disk rate), the contact direction from a uniform impact parameter b in [-1, 1]
//! (sin chi = b, the hard-disk law), and the paper's Eq. (1):
//! v_i' = v_i - (1+alpha)/2 (g . s) s, v_j' = v_j + (1+alpha)/2 (g . s) s.
//! g_max lives in scaled units and is never multiplied by the cooling rescale.
//! Everything random comes from the chunk's own stream, so results do not depend on
//! which thread ran the chunk.

use super::state::P;
use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// One collision as the chunk saw it (global ids, pre-collision scaled velocities).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Id of the first particle.
    pub i: u32,
    /// Id of the second.
    pub j: u32,
    /// Pre-collision scaled velocity of i.
    pub vi: DVec2,
    /// Pre-collision scaled velocity of j.
    pub vj: DVec2,
    /// Contact unit vector, oriented so that (vi - vj) . s < 0.
    pub s: DVec2,
}

/// What one chunk did in one step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ChunkOut {
    /// Collisions.
    pub collisions: u64,
    /// Scaled kinetic energy removed, sum of (1 - alpha^2)/4 (g . s)^2.
    pub loss: f64,
    /// Collisions of a pair that had collided with each other last.
    pub recollisions: u64,
    /// The collisions in order (only when records are wanted).
    pub hits: Vec<Hit>,
}

/// One chunk of cells (a contiguous particle range).
pub struct Chunk<'a> {
    /// The chunk's particles.
    pub p: &'a mut [P],
    /// Index of the chunk's first particle in the whole array.
    pub offset: usize,
    /// Offsets of the chunk's cells into these slices (len cells + 1, from 0).
    pub start: Vec<usize>,
    /// Per-cell g_max (scaled units).
    pub gmax: &'a mut [f64],
    /// Per-cell carried fraction of a candidate.
    pub carry: &'a mut [f64],
}

/// The step's constants.
#[derive(Debug, Clone, Copy)]
pub struct StepConst {
    /// 1/2 F_N sigma_T dt / A_c: candidates = this * N_c (N_c - 1) * g_max.
    pub coef: f64,
    /// Restitution of this step.
    pub alpha: f64,
    /// Seed of this chunk's stream for this step.
    pub seed: u64,
    /// Keep the hits.
    pub record: bool,
}

#[inline]
fn uniform(r: &mut Xoshiro256PlusPlus) -> f64 {
    (r.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

#[inline]
fn below(r: &mut Xoshiro256PlusPlus, n: usize) -> usize {
    ((u128::from(r.next_u64()) * n as u128) >> 64) as usize
}

/// A partner for `i` drawn uniformly among the other `n - 1` particles from `a`.
#[inline]
fn partner(rng: &mut Xoshiro256PlusPlus, a: usize, n: usize, i: usize) -> usize {
    let j = a + below(rng, n - 1);
    if j >= i { j + 1 } else { j }
}

/// Runs the NTC collisions of every cell of the chunk.
pub fn collide(c: &mut Chunk<'_>, k: StepConst) -> ChunkOut {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(k.seed);
    let mut out = ChunkOut::default();
    let half = (1.0 + k.alpha) / 2.0;
    let lose = (1.0 - k.alpha * k.alpha) / 4.0;
    for cell in 0..c.gmax.len() {
        let (a, n) = (c.start[cell], c.start[cell + 1] - c.start[cell]);
        if n < 2 {
            continue;
        }
        let want = k.coef * (n * (n - 1)) as f64 * c.gmax[cell] + c.carry[cell];
        let m = want.floor();
        c.carry[cell] = want - m;
        for _ in 0..m as u64 {
            let i = a + below(&mut rng, n);
            let j = partner(&mut rng, a, n, i);
            let (idi, idj) = (c.p[i].id, c.p[j].id);
            let (vi, vj) = (c.p[i].v, c.p[j].v);
            let g = vi - vj;
            let gl = g.length();
            if gl > c.gmax[cell] {
                c.gmax[cell] = gl;
            }
            if uniform(&mut rng) * c.gmax[cell] >= gl || gl == 0.0 {
                continue;
            }
            let b = 2.0 * uniform(&mut rng) - 1.0;
            let cos = (1.0 - b * b).sqrt();
            let u = g / gl;
            let s = -(u * cos + u.perp() * b);
            let gs = g.dot(s);
            let d = s * (half * gs);
            c.p[i].v -= d;
            c.p[j].v += d;
            out.collisions += 1;
            out.loss += lose * gs * gs;
            if c.p[i].last == idj && c.p[j].last == idi {
                // Two particles that collided with each other last, again: counted (an
                // indicator of too few particles per cell), not prevented, since refusing
                // or redrawing such pairs biases the collision rate.
                out.recollisions += 1;
            }
            c.p[i].last = idj;
            c.p[j].last = idi;
            if k.record {
                out.hits.push(Hit {
                    i: idi,
                    j: idj,
                    vi,
                    vj,
                    s,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::state::NO_PARTNER;
    use super::*;

    #[test]
    fn a_collision_conserves_momentum_and_loses_the_eq_1_energy() {
        let vel = [(1.0, 0.2), (-0.5, 0.4), (0.3, -1.0)];
        let mut p: Vec<P> = vel
            .iter()
            .enumerate()
            .map(|(k, &(a, b))| P {
                v: DVec2::new(a, b),
                x: 0,
                y: 0,
                id: k as u32,
                last: NO_PARTNER,
            })
            .collect();
        let (mut gmax, mut carry) = (vec![10.0], vec![0.0]);
        let e = |p: &[P]| p.iter().map(|q| q.v.length_squared()).sum::<f64>() / 2.0;
        let (e0, p0) = (e(&p), p.iter().map(|q| q.v).sum::<DVec2>());
        let mut chunk = Chunk {
            p: &mut p,
            offset: 0,
            start: vec![0, 3],
            gmax: &mut gmax,
            carry: &mut carry,
        };
        let k = StepConst {
            coef: 1.0,
            alpha: 0.9,
            seed: 5,
            record: true,
        };
        let out = collide(&mut chunk, k);
        assert!(out.collisions > 0);
        let e1 = e(&p);
        assert!((e0 - e1 - out.loss).abs() < 1e-12, "{e0} {e1} {}", out.loss);
        assert!((p.iter().map(|q| q.v).sum::<DVec2>() - p0).length() < 1e-12);
        for h in &out.hits {
            assert!((h.vi - h.vj).dot(h.s) < 0.0 && (h.s.length() - 1.0).abs() < 1e-12);
        }
    }
}
