//! Bird's no-time-counter collisions in one chunk of cells, for disks and spheres.
//!
//! Owns: candidate counts (1/2 N_c (N_c - 1) F_N Omega g_max dt / V_c, with the
//! fractional part carried per cell; Omega = 2 sigma or pi sigma^2), acceptance with
//! probability |g| / g_max (the hard-core rate), the contact direction s drawn with
//! weight |g . s| over the hemisphere facing g (a uniform impact parameter over the
//! disk's diameter or the sphere's cross-section, see [`contact`]), and the paper's
//! Eq. (1): v_i' = v_i - (1+alpha)/2 (g . s) s, v_j' = v_j + (1+alpha)/2 (g . s) s.
//! g_max lives in scaled units and is never multiplied by the cooling rescale.
//! Everything random comes from the chunk's own stream, so results do not depend on
//! which thread ran the chunk.

use super::state::P;
use crate::engine::Vector;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// One collision as the chunk saw it (global ids, pre-collision scaled velocities).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit<V: Vector> {
    /// Id of the first particle.
    pub i: u32,
    /// Id of the second.
    pub j: u32,
    /// Pre-collision scaled velocity of i.
    pub vi: V,
    /// Pre-collision scaled velocity of j.
    pub vj: V,
    /// Contact unit vector, oriented so that (vi - vj) . s < 0.
    pub s: V,
}

/// What one chunk did in one step.
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkOut<V: Vector> {
    /// Collisions.
    pub collisions: u64,
    /// Scaled kinetic energy removed, sum of (1 - alpha^2)/4 (g . s)^2.
    pub loss: f64,
    /// Collisions of a pair that had collided with each other last.
    pub recollisions: u64,
    /// The collisions in order (only when records are wanted).
    pub hits: Vec<Hit<V>>,
}

impl<V: Vector> Default for ChunkOut<V> {
    fn default() -> Self {
        Self {
            collisions: 0,
            loss: 0.0,
            recollisions: 0,
            hits: Vec::new(),
        }
    }
}

/// One chunk of cells (a contiguous particle range).
pub struct Chunk<'a, V: Vector> {
    /// The chunk's particles.
    pub p: &'a mut [P<V>],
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
    /// 1/2 F_N Omega dt / V_c: candidates = this * N_c (N_c - 1) * g_max.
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

/// The contact unit vector s of a pair with relative velocity `g` (length `gl` > 0),
/// drawn with weight |g . s| over the hemisphere g . s < 0: the impact parameter b
/// (sin of the angle between s and -g) is uniform over the cross-section.
/// - 2D: b uniform in [-1, 1], s = -(u cos + u_perp b), u = g / |g|.
/// - 3D: b^2 uniform in [0, 1] (P(b) = 2b), azimuth phi uniform in [0, 2 pi) about u,
///   s = -(u cos + (e1 cos phi + e2 sin phi) b), with (u, e1, e2) orthonormal.
#[inline]
pub fn contact<V: Vector>(rng: &mut Xoshiro256PlusPlus, g: V, gl: f64) -> V {
    if V::D == 2 {
        let b = 2.0 * uniform(rng) - 1.0;
        let cos = (1.0 - b * b).sqrt();
        let u = g / gl;
        let perp = V::from_fn(|a| if a == 0 { -u[1] } else { u[0] });
        // Times -1 rather than 0 - x: the same bits as negation, zeros included.
        (u * cos + perp * b) * -1.0
    } else {
        let b2 = uniform(rng);
        let phi = std::f64::consts::TAU * uniform(rng);
        let (b, cos) = (b2.sqrt(), (1.0 - b2).sqrt());
        let u = g / gl;
        let (e1, e2) = basis(u);
        let t = e1 * phi.cos() + e2 * phi.sin();
        (u * cos + t * b) * -1.0
    }
}

/// Two unit vectors completing the unit 3-vector `u` to an orthonormal basis (Duff et
/// al. 2017, "Building an orthonormal basis, revisited": no branch but the sign).
#[inline]
fn basis<V: Vector>(u: V) -> (V, V) {
    let (x, y, z) = (u[0], u[1], u[2]);
    let sign = 1.0f64.copysign(z);
    let a = -1.0 / (sign + z);
    let b = x * y * a;
    let e1 = [1.0 + sign * x * x * a, sign * b, -sign * x];
    let e2 = [b, sign + y * y * a, -y];
    (V::from_fn(|k| e1[k]), V::from_fn(|k| e2[k]))
}

/// Runs the NTC collisions of every cell of the chunk.
pub fn collide<V: Vector>(c: &mut Chunk<'_, V>, k: StepConst) -> ChunkOut<V> {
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
            let s = contact(&mut rng, g, gl);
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
    use glam::{DVec2, DVec3};

    /// Three particles in one cell, many candidates: momentum kept, the energy lost is
    /// the reported Eq. (1) loss, every contact is a unit vector facing g.
    fn one_cell<V: Vector>() {
        let vel = [[1.0, 0.2, -0.3], [-0.5, 0.4, 0.8], [0.3, -1.0, 0.1]];
        let mut p: Vec<P<V>> = vel
            .iter()
            .enumerate()
            .map(|(k, v)| P {
                v: V::from_fn(|a| v[a]),
                x: V::Fixed::default(),
                id: k as u32,
                last: NO_PARTNER,
            })
            .collect();
        let (mut gmax, mut carry) = (vec![10.0], vec![0.0]);
        let e = |p: &[P<V>]| p.iter().map(|q| q.v.length_squared()).sum::<f64>() / 2.0;
        let (e0, p0) = (e(&p), p.iter().map(|q| q.v).sum::<V>());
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
        assert!((p.iter().map(|q| q.v).sum::<V>() - p0).length() < 1e-12);
        for h in &out.hits {
            assert!((h.vi - h.vj).dot(h.s) < 0.0 && (h.s.length() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn a_collision_conserves_momentum_and_loses_the_eq_1_energy() {
        one_cell::<DVec2>();
        one_cell::<DVec3>();
    }

    #[test]
    fn the_3d_contact_has_the_hard_sphere_law() {
        // For s drawn with weight |g . s| on the hemisphere: cos^2 of the angle to -g is
        // 1 - b^2 with b^2 uniform (mean 1/2, variance 1/12); the part of s across g has
        // zero mean (each component variance 1/4) and, along a fixed w normal to g,
        // <(s . w)^2> = <b^2> <cos^2 phi> = 1/4 (variance 1/8 - 1/16). 2e5 draws: SEs
        // 6.5e-4, 1.1e-3 per component and 5.6e-4; bands of 4 SE.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let g = DVec3::new(0.3, -1.2, 0.7);
        let u = g.normalize();
        let w = DVec3::new(1.0, 0.25, 0.0).normalize();
        assert!(w.dot(g).abs() < 1e-15);
        let (mut c2, mut across, mut w2) = (0.0, DVec3::ZERO, 0.0);
        let n = 200_000;
        for _ in 0..n {
            let s = contact(&mut rng, g, g.length());
            assert!((s.length() - 1.0).abs() < 1e-12 && s.dot(g) < 0.0);
            let c = -s.dot(u);
            c2 += c * c;
            across += s + u * c;
            w2 += s.dot(w) * s.dot(w);
        }
        let (c2, across, w2) = (c2 / n as f64, across / n as f64, w2 / n as f64);
        assert!((c2 - 0.5).abs() < 4.0 * 6.5e-4, "<cos^2> {c2}");
        assert!(across.abs().max_element() < 4.0 * 1.1e-3, "{across:?}");
        assert!((w2 - 0.25).abs() < 4.0 * 5.6e-4, "<(s . w)^2> {w2}");
        for u in [DVec3::Z, -DVec3::Z, DVec3::X, DVec3::new(0.0, 0.6, -0.8)] {
            let (e1, e2) = basis(u);
            for (a, b) in [(e1, e2), (e1, u), (e2, u)] {
                assert!(a.dot(b).abs() < 1e-15 && (a.length() - 1.0).abs() < 1e-15);
            }
        }
    }
}
