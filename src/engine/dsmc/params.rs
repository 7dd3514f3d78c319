//! What a DSMC run needs: the scene's physics and the `[dsmc]` knobs, and the choice of
//! model.

use crate::theory;

/// Which DSMC model a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Model {
    /// Homogeneous below L_c, spatial above it.
    Auto,
    /// 0D: one collision cell for the whole box, no streaming (positions are drawn once,
    /// uniformly, so that the field estimators see a homogeneous gas).
    Homogeneous,
    /// Bird's spatial DSMC on square cells.
    Spatial,
}

/// `[dsmc]` settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DsmcKnobs {
    /// Simulated particles.
    pub particles: usize,
    /// Collision-cell side in units of lambda_H.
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
    /// Real number density n (sets the collision rate 2 n sigma sqrt(pi T)).
    pub density: f64,
    /// Box side L in sigma.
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
    /// lambda_H = 1 / (2 sqrt 2 n sigma).
    pub fn lambda(&self) -> f64 {
        theory::lambda_h(self.density)
    }

    /// Box side in mean free paths.
    pub fn box_mfp(&self) -> f64 {
        self.box_side / self.lambda()
    }

    /// The model actually used and why (printed by the node, kept in the report).
    pub fn model(&self) -> (Model, String) {
        let lc = theory::lc_over_lambda_h(self.restitution, theory::a2_vne(self.restitution));
        let l = self.box_mfp();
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

    /// Cells per box side of the spatial model.
    pub fn cells_per_side(&self) -> usize {
        ((self.box_mfp() / self.knobs.cell_size).round() as usize).max(1)
    }
}
