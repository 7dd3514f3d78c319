//! Stage 2, the box: the scene's dimension, density and box size, checked together.
//!
//! Owns: what `scene.dimension`, `scene.density`, `scene.box_mfp` and `scene.particles`
//! mean in two and three dimensions, and their bounds. In d = 2 the density is an area
//! density (sigma^-2) and lambda_H = 1 / (2 sqrt(2) n sigma); in d = 3 it is a volume
//! density (sigma^-3) and lambda_H = 1 / (sqrt(2) pi n sigma^2). Either way
//! N = n L^d and L = box_mfp lambda_H.

use std::f64::consts::SQRT_2;

use super::check::{Checked, Checker, Num};
use super::{Dimension, MAX_PARTICLES, MIN_BOX_SIDE};

/// A checked box: its side, its side in mean free paths, its particle count.
pub(super) struct Geometry {
    pub(super) box_side: f64,
    pub(super) box_mfp: f64,
    pub(super) particles: usize,
}

impl Dimension {
    /// Number density of close packing: hexagonal disks `2 / sqrt(3)`, FCC spheres
    /// `sqrt(2)` (packing fractions `pi / (2 sqrt 3)` and `pi / (3 sqrt 2)`).
    pub fn close_packing_density(self) -> f64 {
        match self {
            Self::Two => 2.0 / 3f64.sqrt(),
            Self::Three => SQRT_2,
        }
    }

    /// Largest packing fraction the random sequential start reaches within its budget:
    /// 0.5 for disks (jamming near 0.547), 0.3 for spheres (jamming near 0.384).
    pub fn max_start_packing(self) -> f64 {
        match self {
            Self::Two => 0.5,
            Self::Three => 0.3,
        }
    }

    /// The side whose `L^d` is `volume`.
    pub fn side(self, volume: f64) -> f64 {
        match self {
            Self::Two => volume.sqrt(),
            Self::Three => volume.cbrt(),
        }
    }

    /// Particles `n L^d` (before rounding), in the 2D code's order of operations.
    fn count(self, n: f64, side: f64) -> f64 {
        match self {
            Self::Two => n * side * side,
            Self::Three => n * side * side * side,
        }
    }
}

impl Checker<'_> {
    pub(super) fn dimension(&self, v: Option<i64>) -> Checked<Dimension> {
        match v {
            None | Some(2) => Ok(Dimension::Two),
            Some(3) => Ok(Dimension::Three),
            Some(d) => Err(self.bad("scene.dimension", d, "must be 2 (disks) or 3 (spheres)")),
        }
    }

    pub(super) fn density(&self, d: Dimension, v: Option<f64>) -> Checked<f64> {
        let key = "scene.density";
        let n = match d {
            Dimension::Two => {
                let rule = "in (0, 1.1547) sigma^-2 (below close packing 2/sqrt(3))";
                self.float(key, v, |n| n > 0.0 && n < 2.0 / 3f64.sqrt(), rule)?
            }
            Dimension::Three => {
                let rule = "in (0, 1.4142) sigma^-3 (below close packing sqrt(2))";
                self.float(key, v, |n| n > 0.0 && n < SQRT_2, rule)?
            }
        };
        let (packing, max) = (d.packing_fraction(n), d.max_start_packing());
        if packing > max {
            let formula = if d == Dimension::Two {
                "pi n/4"
            } else {
                "pi n/6"
            };
            let rule = format!(
                "gives packing fraction {formula} = {packing:.4}, must be <= {max} \
                 (n <= {:.4}): the random start cannot place {} beyond that",
                max / d.packing_fraction(1.0),
                if d == Dimension::Two {
                    "disks"
                } else {
                    "spheres"
                }
            );
            return Err(self.gives(key, Num(n), &rule));
        }
        Ok(n)
    }

    pub(super) fn geometry(
        &self,
        d: Dimension,
        n: f64,
        box_mfp: Option<f64>,
        particles: Option<i64>,
    ) -> Checked<Geometry> {
        match (box_mfp, particles) {
            (Some(m), None) => self.box_from_mfp(d, n, m),
            (None, Some(p)) => self.box_from_particles(d, n, p),
            (Some(_), Some(_)) => Err(self.fail(
                "scene.box_mfp",
                "scene.box_mfp and scene.particles are both given; give exactly one".into(),
            )),
            (None, None) => Err(self.fail(
                "scene.box_mfp",
                "neither scene.box_mfp nor scene.particles is given; give exactly one \
                 (box side in mean free paths, or particle count)"
                    .into(),
            )),
        }
    }

    fn box_from_mfp(&self, d: Dimension, n: f64, box_mfp: f64) -> Checked<Geometry> {
        let key = "scene.box_mfp";
        let m = self.number(key, box_mfp, |m| m > 0.0, "> 0")?;
        let box_side = m * d.lambda_h(n);
        self.min_box_side(key, Num(m), box_side, n)?;
        let count = d.count(n, box_side).round();
        if count > MAX_PARTICLES as f64 {
            let rule = format!(
                "gives N = {}, must give N <= {MAX_PARTICLES} (memory)",
                Num(count)
            );
            return Err(self.gives(key, Num(m), &rule));
        }
        if count < 2.0 {
            return Err(self.gives(key, Num(m), &format!("gives N = {count}, must give N >= 2")));
        }
        Ok(Geometry {
            box_side,
            box_mfp: m,
            // A whole number in [2, MAX_PARTICLES].
            particles: count as usize,
        })
    }

    fn box_from_particles(&self, d: Dimension, n: f64, particles: i64) -> Checked<Geometry> {
        let key = "scene.particles";
        if particles > MAX_PARTICLES as i64 {
            let rule = format!("must be <= {MAX_PARTICLES} (memory)");
            return Err(self.bad(key, particles, &rule));
        }
        // In [2, MAX_PARTICLES] after this check.
        let count = self.int_value(key, particles, 2, MAX_PARTICLES as i64)? as usize;
        let box_side = d.side(count as f64 / n);
        self.min_box_side(key, count, box_side, n)?;
        Ok(Geometry {
            box_side,
            box_mfp: box_side / d.lambda_h(n),
            particles: count,
        })
    }

    fn min_box_side(
        &self,
        key: &str,
        value: impl std::fmt::Display,
        side: f64,
        n: f64,
    ) -> Checked<()> {
        if side >= MIN_BOX_SIDE {
            return Ok(());
        }
        let rule = format!(
            "gives box side L = {side:.4} sigma at density {}, must give L >= 4 sigma",
            Num(n)
        );
        Err(self.gives(key, value, &rule))
    }
}

/// Dilute hard-disk mean free path lambda_H = 1 / (2 sqrt(2) n sigma), sigma = 1.
#[cfg(test)]
pub(super) fn mean_free_path(density: f64) -> f64 {
    Dimension::Two.lambda_h(density)
}
