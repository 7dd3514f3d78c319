//! Typed, already-validated parameters of the event-driven MD engine.
//!
//! Owns: [`MdParams`] (the scene as MD needs it) and [`MdKnobs`] (engine settings with
//! documented defaults). Built by `config` from a scene file; the engine trusts them.

/// Engine settings of the `[md]` table. Every field has a default (see [`Default`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MdKnobs {
    /// Side of a neighbour cell in sigma; `None` picks it from the density
    /// (about 2.5 sigma at n = 0.05, 6 sigma at n = 0.0125; never below 1). Default: auto.
    pub cell_size: Option<f64>,
    /// TC model (Luding & McNamara): a collision is made elastic when either disk
    /// collided less than `tc` mean free times ago. `None` = off. Default: off.
    pub tc: Option<f64>,
    /// Inelastic-collapse detector: this many collisions of one disk ...
    /// Default: 1000.
    pub collapse_collisions: u32,
    /// ... within this many mean free times stop the run with a diagnostic.
    /// Default: 1e-6.
    pub collapse_window: f64,
    /// Velocities are rescaled (exactly; hard-disk dynamics is scale invariant) at a
    /// snapshot when the scaled temperature has fallen below this. Default: 0.25.
    pub rescale_below: f64,
    /// Overlaps deeper than this (sigma) at a snapshot are reported. Default: 1e-9.
    pub overlap_tolerance: f64,
    /// Tau between renumberings of the disks' memory slots in cell order (at the next
    /// snapshot); 0 renumbers only at the start. Changes speed only. Default: 2.
    pub renumber_every: f64,
}

impl Default for MdKnobs {
    fn default() -> Self {
        Self {
            cell_size: None,
            tc: None,
            collapse_collisions: 1000,
            collapse_window: 1e-6,
            rescale_below: 0.25,
            overlap_tolerance: 1e-9,
            renumber_every: 2.0,
        }
    }
}

/// One MD run: the physical scene plus the run's seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MdParams {
    /// Number of disks N.
    pub particles: usize,
    /// Side L of the periodic square box, in sigma.
    pub box_side: f64,
    /// Normal restitution alpha in (0, 1], switched on at tau = 0.
    pub restitution: f64,
    /// Length of the elastic warm-up, in tau (binary collisions / N).
    pub warmup_tau: f64,
    /// Length of the inelastic part, in tau.
    pub tau_max: f64,
    /// Tau between snapshots; snapshots fall at tau = k * snapshot_every.
    pub snapshot_every: f64,
    /// Seed of this run (already derived from the scene seed and the run index).
    pub seed: u64,
    /// Engine settings.
    pub knobs: MdKnobs,
}

impl MdParams {
    /// Number density n = N / L^2 (disks).
    pub fn density(&self) -> f64 {
        self.density_in(2)
    }

    /// Number density n = N / L^d in `d` dimensions.
    pub fn density_in(&self, d: usize) -> f64 {
        let volume = (0..d).fold(1.0, |v, _| v * self.box_side);
        self.particles as f64 / volume
    }
}
