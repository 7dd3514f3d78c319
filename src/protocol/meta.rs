//! The scene metadata a run start carries as JSON (`RunStart::meta_json`), typed.
//!
//! Owns: [`SceneMeta`], written by the engines' publisher and read once per run start
//! by the analysis and the ledger. The wire form is unchanged: the same keys, in the
//! same (alphabetical) order, so the same scene gives the same bytes. Reading is
//! lenient, field by field: the text is untrusted, and a missing or mistyped key is
//! None, never a failed run start.

use serde::{Deserialize, Deserializer, Serialize};

/// One key of the metadata, None when absent or not of its type.
fn lenient<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    let v = serde_json::Value::deserialize(d)?;
    Ok(T::deserialize(v).ok())
}

/// The scene behind a run, as its run start describes it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SceneMeta {
    /// Box side in lambda_H.
    #[serde(default, deserialize_with = "lenient")]
    pub box_mfp: Option<f64>,
    /// Box side in sigma.
    #[serde(default, deserialize_with = "lenient")]
    pub box_side: Option<f64>,
    /// Delta tau of the collisional averages.
    #[serde(default, deserialize_with = "lenient")]
    pub collision_window: Option<f64>,
    /// The scene's number density n (DSMC's simulated particles per area differ).
    #[serde(default, deserialize_with = "lenient")]
    pub density: Option<f64>,
    /// The DSMC knobs (`[dsmc]` after defaults), a JSON object (text in older recordings).
    #[serde(default, deserialize_with = "lenient")]
    pub dsmc: Option<serde_json::Value>,
    /// Engine name.
    #[serde(default, deserialize_with = "lenient")]
    pub engine: Option<String>,
    /// Tau between full snapshots.
    #[serde(default, deserialize_with = "lenient")]
    pub full_snapshot_every: Option<f64>,
    /// The MD knobs (`[md]` after defaults), a JSON object (text in older recordings).
    #[serde(default, deserialize_with = "lenient")]
    pub md: Option<serde_json::Value>,
    /// The scene's disks (DSMC: the real particles it stands for).
    #[serde(default, deserialize_with = "lenient")]
    pub particles: Option<u64>,
    /// Collision records kept with this probability.
    #[serde(default, deserialize_with = "lenient")]
    pub record_probability: Option<f64>,
    /// alpha.
    #[serde(default, deserialize_with = "lenient")]
    pub restitution: Option<f64>,
    /// Replica index.
    #[serde(default, deserialize_with = "lenient")]
    pub run: Option<u32>,
    /// The replica's seed.
    #[serde(default, deserialize_with = "lenient")]
    pub run_seed: Option<u64>,
    /// Replicas of the scene.
    #[serde(default, deserialize_with = "lenient")]
    pub runs: Option<u32>,
    /// Scene name.
    #[serde(default, deserialize_with = "lenient")]
    pub scene: Option<String>,
    /// Scene seed.
    #[serde(default, deserialize_with = "lenient")]
    pub seed: Option<u64>,
    /// Tau between snapshots.
    #[serde(default, deserialize_with = "lenient")]
    pub snapshot_every: Option<f64>,
    /// Length of the inelastic part.
    #[serde(default, deserialize_with = "lenient")]
    pub tau_max: Option<f64>,
    /// Length of the elastic warm-up.
    #[serde(default, deserialize_with = "lenient")]
    pub warmup_tau: Option<f64>,
}

impl SceneMeta {
    /// Reads `meta_json`; anything unreadable is the empty metadata.
    pub fn parse(json: &str) -> Self {
        serde_json::from_str(json).unwrap_or_default()
    }

    /// The JSON text a run start carries.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// The density, if it is a positive finite number.
    pub fn density(&self) -> Option<f64> {
        self.density.filter(|d| d.is_finite() && *d > 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mistyped_key_is_none_and_the_rest_is_read() {
        let m = SceneMeta::parse(r#"{"density": "0.05", "warmup_tau": 10, "tau_max": 200.5}"#);
        assert_eq!(m.density, None);
        assert_eq!((m.warmup_tau, m.tau_max), (Some(10.0), Some(200.5)));
        assert_eq!(SceneMeta::parse("not json"), SceneMeta::default());
        assert_eq!(SceneMeta::parse(r#"{"density": -1}"#).density(), None);
    }
}
