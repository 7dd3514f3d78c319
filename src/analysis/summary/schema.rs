//! The typed `summary.json`: what the report, the figures and the sweeps read.
//!
//! Owns: [`Summary`] and its serde form, the only place a summary key is spelled. Every
//! measured number is an `Option<Est>` in [`Numbers`] and two keys in the file, `x` and
//! `x_err` (null when it does not apply, or the error is not known), so the file keeps the
//! flat layout scripts read.

use crate::analysis::stats::Est;
use serde::{Deserialize, Serialize};

/// Declares [`Numbers`] (typed) and its flat serde form (`x`, `x_err`).
macro_rules! numbers {
    ($($(#[doc = $doc:literal])+ $name:ident, $err:ident;)*) => {
        /// Every measured number of a summary: a value and its error; None when it does
        /// not apply.
        #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
        #[serde(from = "Flat", into = "Flat")]
        pub struct Numbers {
            $($(#[doc = $doc])+ pub $name: Option<Est>,)*
        }

        #[derive(Serialize, Deserialize, Default)]
        struct Flat {
            $(#[serde(default)] $name: Option<f64>, #[serde(default)] $err: Option<f64>,)*
        }

        /// Why each number of [`Numbers`] that is absent is absent (None: present).
        #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
        pub struct Reasons {
            $($(#[doc = $doc])+
            #[serde(default, skip_serializing_if = "Option::is_none")]
            pub $name: Option<Absent>,)*
        }

        impl Reasons {
            /// The reason of every number `numbers` lacks, given by `why` from its key.
            pub fn of(numbers: &Numbers, why: impl Fn(&str) -> Absent) -> Self {
                Reasons {
                    $($name: numbers.$name.is_none().then(|| why(stringify!($name))),)*
                }
            }
        }

        impl From<Flat> for Numbers {
            fn from(f: Flat) -> Self {
                Numbers {
                    $($name: f.$name.map(|value| Est {
                        value,
                        err: f.$err.unwrap_or(f64::NAN),
                    }),)*
                }
            }
        }

        impl From<Numbers> for Flat {
            fn from(n: Numbers) -> Self {
                Flat {
                    $($name: n.$name.map(|e| e.value).filter(|v| v.is_finite()),
                      $err: n.$name.and_then(|e| e.known_err()),)*
                }
            }
        }
    };
}

numbers! {
    /// tau_st: the end of the HCS plateau (bootstrap error).
    tau_st, tau_st_err;
    /// tau\*: the a2 maximum before the clusters form (bootstrap error).
    tau_star, tau_star_err;
    /// The smoothed, run-averaged a2 at tau\* (bootstrap error).
    a2_max, a2_max_err;
    /// The paper's literal s_n (bootstrap error).
    s_n, s_n_err;
    /// The noise-corrected s_n, to compare with 2 s_perp (bootstrap error).
    s_n_corrected, s_n_corrected_err;
    /// T/T_Haff at tau_st: total energy, zeta\*.
    t_over_haff_at_tau_st, t_over_haff_at_tau_st_err;
    /// T/T_Haff at tau_st: total energy, zeta_eff.
    t_over_haff_at_tau_st_sonine, t_over_haff_at_tau_st_sonine_err;
    /// T/T_Haff at tau_st: the cells' flow removed, zeta\*.
    t_over_haff_at_tau_st_granular, t_over_haff_at_tau_st_granular_err;
    /// T/T_Haff at tau_st: the cells' flow removed, zeta_eff.
    t_over_haff_at_tau_st_granular_sonine, t_over_haff_at_tau_st_granular_sonine_err;
    /// T/T_Haff at tau\*: total energy, zeta\* (what the paper plots).
    t_over_haff_at_tau_star, t_over_haff_at_tau_star_err;
    /// T/T_Haff at tau\*: total energy, zeta_eff.
    t_over_haff_at_tau_star_sonine, t_over_haff_at_tau_star_sonine_err;
    /// T/T_Haff at tau\*: the cells' flow removed, zeta\*.
    t_over_haff_at_tau_star_granular, t_over_haff_at_tau_star_granular_err;
    /// T/T_Haff at tau\*: the cells' flow removed, zeta_eff.
    t_over_haff_at_tau_star_granular_sonine, t_over_haff_at_tau_star_granular_sonine_err;
    /// Mean a2 over the HCS plateau.
    a2_hcs, a2_hcs_err;
    /// -1/2 the slope of ln T against tau over the plateau.
    zeta_star_measured, zeta_star_measured_err;
    /// <phi>/pi over the elastic windows.
    phi_mean_elastic_over_pi, phi_mean_elastic_over_pi_err;
    /// g(sigma+) over the elastic windows (MD only).
    g_contact_elastic, g_contact_elastic_err;
    /// g(sigma+) over the plateau's windows (MD only).
    g_contact_hcs, g_contact_hcs_err;
    /// The elastic collision rate over Enskog's (MD) or Boltzmann's (DSMC).
    collision_rate_elastic_over_theory, collision_rate_elastic_over_theory_err;
}

/// The fit windows behind the numbers.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Windows {
    /// The HCS plateau [5, end] (end null: the whole run); None when there is none.
    pub hcs_plateau: Option<[Option<f64>; 2]>,
    /// Every run's window of the literal s_n fit.
    #[serde(default)]
    pub s_n_fit_per_run: Vec<[f64; 2]>,
    /// Every run's window of the corrected s_n fit.
    #[serde(default)]
    pub s_n_corrected_fit_per_run: Vec<[f64; 2]>,
}

/// `summary.json` of one scene and engine.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Engine name.
    pub engine: String,
    /// Particles (DSMC: simulated); None without a run start.
    pub particles: Option<u32>,
    /// Runs analysed.
    #[serde(default)]
    pub runs: usize,
    /// Restitution alpha.
    pub alpha: Option<f64>,
    /// The scene's density n.
    pub density: Option<f64>,
    /// The box side in lambda_H.
    pub box_mfp: Option<f64>,
    /// The measured numbers.
    #[serde(flatten)]
    pub numbers: Numbers,
    /// How many standard errors the a2 maximum at tau\* stands above the plateau.
    #[serde(default)]
    pub tau_star_rise_se: Option<f64>,
    /// Fit windows.
    #[serde(default)]
    pub windows: Windows,
    /// Every run complete.
    pub complete: bool,
    /// What is missing, one line per run.
    #[serde(default)]
    pub missing: Vec<String>,
    /// Why each absent number (a key of [`Numbers`] that is null) is absent.
    #[serde(default)]
    pub absent: Reasons,
}

/// Why a number of a summary does not exist: decided by the analysis, so that a reader
/// (the report, a script) never has to guess.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Absent {
    /// The gas stayed homogeneous: no clustering, so no tau_st, tau\* or s_n.
    NoClustering,
    /// It clustered, but the rule found no value (no plateau end, or no a2 rise).
    NotFound,
    /// The runs never reached the window the number is measured in (the warm-up or the
    /// HCS plateau held no complete Delta tau window, or no snapshot fell in it).
    WindowNotReached,
    /// The number exists for MD only (DSMC has no pair correlation: g = 1).
    MdOnly,
    /// No run of the scene was seen at all.
    NoRuns,
}

impl Absent {
    /// The reason in words, for a table.
    pub fn words(self) -> &'static str {
        match self {
            Absent::NoClustering => "no clustering seen: the homogeneous state stayed stable",
            Absent::NotFound => "clustered, but the rule found no value",
            Absent::WindowNotReached => "no complete window to measure it in",
            Absent::MdOnly => "MD only: DSMC has no pair correlation",
            Absent::NoRuns => "no run seen",
        }
    }
}

impl Summary {
    /// The JSON text written to `summary.json` and published.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}
