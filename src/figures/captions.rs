//! The sentence under each figure of a report.
//!
//! Owns: what a reader should look for in each of the paper's figures (by file stem), in
//! words that hold for disks and spheres alike.

/// One sentence under figure `stem` in a report: what to look for in it.
pub fn caption(stem: &str) -> &'static str {
    match stem {
        "fig1_energy" => {
            "T/T(0) on a log scale against τ: while the gas is homogeneous it follows Haff's \
             law (the straight line); clustering bends it above."
        }
        "fig2a_a2_early" => {
            "The kurtosis a2 relaxing from the elastic start (0) to the homogeneous cooling \
             value (the Sonine line) within a few τ."
        }
        "fig2b_a2" => {
            "a2 over the whole run: a plateau in the homogeneous state, then a rise to a \
             maximum at τ* as the clusters form."
        }
        "fig3_delta" => {
            "Density fluctuations over their homogeneous value: 1 while homogeneous; the \
             growth marks the onset of clustering (τ_st)."
        }
        "fig4_n_max" => {
            "The densest cell of the field grid (30 × 30 for disks) over n_H: it leaves its noise band when \
             clusters form."
        }
        "fig5_delta_u" => {
            "Velocity-field fluctuations over their elastic value: vortices grow before the \
             clusters (the shear instability comes first)."
        }
        "fig6_g_contact" => {
            "The pair correlation at contact per Δτ window (MD): flat at g_HCS while \
             homogeneous, rising in the clusters."
        }
        "fig7_gamma" => {
            "The velocity correlation of colliding pairs Γ: 0 without pre-collisional \
             correlations (molecular chaos); departures show correlated collisions."
        }
        "fig8_p_phi" => {
            "The distribution of the angle between colliding velocities against the elastic \
             (molecular-chaos) curve."
        }
        "fig9_phi_mean" => {
            "The mean collision angle ⟨φ⟩/π per window against the elastic 0.59: it falls \
             as velocities align in the clustered state."
        }
        _ => "",
    }
}
