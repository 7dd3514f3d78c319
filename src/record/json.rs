//! The JSON channels of a recording: what Foxglove and other MCAP viewers can show.
//!
//! Owns: the kinds of JSON channel ([`JsonKind`]: per-snapshot scalars, the analyzer's
//! field maps as `foxglove.CompressedImage`, other analysis results), their schema names
//! and JSON schemas, which kind an analysis key is recorded as, and the check that a
//! message bound for a JSON channel is a JSON object.

use crate::protocol::{foxglove, keys};

/// JSON schema of the scalar channels.
const SCALARS_SCHEMA: &str = r#"{"type":"object","properties":{"tau":{"type":"number"},"time":{"type":"number"},"collisions":{"type":"integer"},"temperature":{"type":"number"},"a2":{"type":"number"},"elastic":{"type":"boolean"}}}"#;
/// Analysis results (e.g. a group's summary.json).
const ANALYSIS_SCHEMA: &str = r#"{"type":"object"}"#;

/// A kind of JSON channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum JsonKind {
    /// Per-snapshot scalars written by the recorder (`scalars/<scene>/<engine>/<run>`).
    Scalars,
    /// A field map from the analyzer, as `foxglove.CompressedImage`.
    Image,
    /// Any other analysis result published on `gran/analysis/...`.
    Analysis,
}

impl JsonKind {
    /// Every kind.
    pub const ALL: [JsonKind; 3] = [Self::Scalars, Self::Image, Self::Analysis];

    /// The schema name in the recording.
    pub fn schema_name(self) -> &'static str {
        match self {
            Self::Scalars => "gran-node.scalars",
            Self::Image => foxglove::IMAGE_SCHEMA_NAME,
            Self::Analysis => "gran-node.analysis",
        }
    }

    /// The JSON schema text.
    pub fn schema(self) -> &'static str {
        match self {
            Self::Scalars => SCALARS_SCHEMA,
            Self::Image => foxglove::IMAGE_SCHEMA,
            Self::Analysis => ANALYSIS_SCHEMA,
        }
    }

    /// The kind with this schema name.
    pub fn named(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.schema_name() == name)
    }

    /// How a message on `key` is recorded: `None` for a wire message (and for the
    /// analyzer's empty acknowledgements); the kind of JSON channel for an analysis
    /// result.
    pub fn of_key(key: &str) -> Option<Self> {
        let rest = key.strip_prefix(keys::ANALYSIS_PREFIX)?;
        if rest.contains("/ack/") {
            return None;
        }
        Some(if rest.contains("/map/") {
            Self::Image
        } else {
            Self::Analysis
        })
    }
}

/// Whether `bytes` is one JSON object (what every JSON channel holds).
pub fn is_json_object(bytes: &[u8]) -> bool {
    matches!(
        serde_json::from_slice::<serde_json::Value>(bytes),
        Ok(serde_json::Value::Object(_))
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn analysis_keys_are_json_and_data_keys_are_not() {
        assert_eq!(
            JsonKind::of_key("gran/analysis/a/md/0/map/density"),
            Some(JsonKind::Image)
        );
        assert_eq!(
            JsonKind::of_key("gran/analysis/a/md/summary"),
            Some(JsonKind::Analysis)
        );
        assert_eq!(JsonKind::of_key("gran/data/a/md/0/snapshot"), None);
        assert_eq!(JsonKind::of_key("gran/analysis/a/md/0/ack/r-1"), None);
        for k in JsonKind::ALL {
            assert_eq!(JsonKind::named(k.schema_name()), Some(k));
            assert!(is_json_object(k.schema().as_bytes()), "{k:?}");
        }
        assert!(!is_json_object(b"[1]") && !is_json_object(b"\xff"));
    }
}
