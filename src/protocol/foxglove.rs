//! Foxglove message bodies the analyzer publishes (JSON, Foxglove's own schemas).
//!
//! Owns: the `foxglove.CompressedImage` body of a field map and its published JSON
//! schema, and the time stamp both it and the live server use.

use base64::Engine as _;

/// Foxglove's published JSON schema of `foxglove.CompressedImage`.
pub const IMAGE_SCHEMA: &str = include_str!("foxglove/CompressedImage.json");
/// Its schema name.
pub const IMAGE_SCHEMA_NAME: &str = "foxglove.CompressedImage";

/// Seconds and nanoseconds of `ns` since the Unix epoch.
pub fn stamp(ns: u64) -> (u64, u32) {
    (ns / 1_000_000_000, (ns % 1_000_000_000) as u32)
}

/// The JSON body of a PNG image in frame `frame_id` at `ns` since the epoch.
pub fn compressed_image(ns: u64, frame_id: &str, png: &[u8]) -> String {
    let (sec, nsec) = stamp(ns);
    serde_json::json!({
        "timestamp": {"sec": sec, "nsec": nsec},
        "frame_id": frame_id,
        "data": base64::engine::general_purpose::STANDARD.encode(png),
        "format": "png",
    })
    .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_image_body_carries_its_png_in_base64() {
        let body: serde_json::Value =
            serde_json::from_str(&compressed_image(3_000_000_007, "a/md/0", b"\x89PNG")).unwrap();
        assert_eq!(body["timestamp"]["sec"], 3);
        assert_eq!(body["timestamp"]["nsec"], 7);
        assert_eq!(body["data"], "iVBORw==");
        assert_eq!(body["format"], "png");
        let schema: serde_json::Value = serde_json::from_str(IMAGE_SCHEMA).unwrap();
        assert_eq!(schema["title"], IMAGE_SCHEMA_NAME);
    }
}
