//! What a DSMC run needs: the scene's physics and the `[dsmc]` knobs, and the choice of
//! model and grid for a given [`Dimension`].
//!
//! The dimension is not a field here (adding one would change every struct literal of
//! these types): the engine takes it from its vector type (`Dsmc` 2D, `Dsmc3` 3D), and
//! the `_in` methods answer for either. Without `_in` they answer for 2D, as before.

use super::dim::Dimension;

/// Which DSMC model a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// Homogeneous below L_c, spatial above it.
    Auto,
    /// 0D: one collision cell for the whole box, no streaming (positions are drawn once,
    /// uniformly, so that the field estimators see a homogeneous gas).
    Homogeneous,
    /// Bird's spatial DSMC on square (2D) or cubic (3D) cells.
    Spatial,
}

/// `[dsmc]` settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DsmcKnobs {
    /// Simulated particles.
    pub particles: usize,
    /// Collision-cell side in mean free paths (lambda_H in 2D).
    pub cell_size: f64,
    /// Time step as a fraction of the mean free time at the current temperature.
    pub dt: f64,
    /// Model.
    pub model: Model,
}

impl Default for DsmcKnobs {
    fn default() -> Self {
        Self {
            particles: 100_000,
            cell_size: 0.2,
            dt: 0.15,
            model: Model::Auto,
        }
    }
}

/// Everything a DSMC run needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DsmcParams {
    /// Real number density n in sigma^-d (sets the collision rate per particle,
    /// 2 n sigma sqrt(pi T) in 2D, 4 n sigma^2 sqrt(pi T) in 3D).
    pub density: f64,
    /// Box side L in sigma (a square or a cube).
    pub box_side: f64,
    /// Restitution alpha, switched on at tau = 0.
    pub restitution: f64,
    /// Elastic warm-up in tau.
    pub warmup_tau: f64,
    /// Inelastic part in tau.
    pub tau_max: f64,
    /// Tau between snapshots.
    pub snapshot_every: f64,
    /// Seed of this run.
    pub seed: u64,
    /// Knobs.
    pub knobs: DsmcKnobs,
}

impl DsmcParams {
    /// lambda_H = 1 / (2 sqrt 2 n sigma) (2D).
    pub fn lambda(&self) -> f64 {
        self.lambda_in(Dimension::Two)
    }

    /// The mean free path in `dim`: 1 / (2 sqrt 2 n sigma) (2D), 1 / (sqrt 2 pi n
    /// sigma^2) (3D).
    pub fn lambda_in(&self, dim: Dimension) -> f64 {
        dim.lambda(self.density)
    }

    /// Box side in mean free paths (2D).
    pub fn box_mfp(&self) -> f64 {
        self.box_mfp_in(Dimension::Two)
    }

    /// Box side in mean free paths of `dim`.
    pub fn box_mfp_in(&self, dim: Dimension) -> f64 {
        self.box_side / self.lambda_in(dim)
    }

    /// The model actually used and why, for 2D (printed by the node, kept in the report).
    pub fn model(&self) -> (Model, String) {
        self.model_in(Dimension::Two)
    }

    /// The model actually used in `dim` and why: `Auto` compares the box with the
    /// first-Sonine L_c of that dimension.
    pub fn model_in(&self, dim: Dimension) -> (Model, String) {
        let lc = dim.lc_over_lambda(self.restitution);
        let l = self.box_mfp_in(dim);
        match self.knobs.model {
            Model::Auto if self.restitution < 1.0 && l >= lc => (
                Model::Spatial,
                format!(
                    "auto: spatial, the box (L = {l:.1} lambda_H) is above L_c = {lc:.1} lambda_H, so the HCS is unstable"
                ),
            ),
            Model::Auto => (
                Model::Homogeneous,
                format!(
                    "auto: homogeneous (no cells), the box (L = {l:.1} lambda_H) is below L_c = {lc:.1} lambda_H, so the gas stays homogeneous"
                ),
            ),
            Model::Spatial => (Model::Spatial, "spatial, as the scene asks".into()),
            Model::Homogeneous => (Model::Homogeneous, "homogeneous, as the scene asks".into()),
        }
    }

    /// Cells per box side of the spatial model (2D).
    pub fn cells_per_side(&self) -> usize {
        self.cells_per_side_in(Dimension::Two)
    }

    /// Cells per box side of the spatial model in `dim` (cell side `knobs.cell_size`
    /// mean free paths of that dimension).
    pub fn cells_per_side_in(&self, dim: Dimension) -> usize {
        ((self.box_mfp_in(dim) / self.knobs.cell_size).round() as usize).max(1)
    }
}
