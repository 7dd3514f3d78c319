//! Foxglove message bodies the analyzer publishes (JSON, Foxglove's own schemas).
//!
//! Owns: the `foxglove.CompressedImage` body of a field map, the `foxglove.PointCloud`
//! body of a 3D snapshot's particle positions (served live only, never recorded), their
//! published JSON schemas, and the time stamp they and the live server use.

use base64::Engine as _;

/// Foxglove's published JSON schema of `foxglove.CompressedImage`.
pub const IMAGE_SCHEMA: &str = include_str!("foxglove/CompressedImage.json");
/// Its schema name.
pub const IMAGE_SCHEMA_NAME: &str = "foxglove.CompressedImage";

/// Foxglove's published JSON schema of `foxglove.PointCloud`.
pub const POINT_CLOUD_SCHEMA: &str = include_str!("foxglove/PointCloud.json");
/// Its schema name.
pub const POINT_CLOUD_SCHEMA_NAME: &str = "foxglove.PointCloud";
/// Bytes per point of [`point_cloud`]: x, y, z as little-endian f32.
pub const POINT_STRIDE: usize = 12;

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

/// The JSON body of points `xyz` (x, y, z of each, in sigma) in frame `frame_id` at
/// `ns` since the epoch: fields x, y, z as FLOAT32 (type 7), stride 12, identity pose.
pub fn point_cloud(ns: u64, frame_id: &str, xyz: &[f32]) -> String {
    let (sec, nsec) = stamp(ns);
    let mut data = Vec::with_capacity(xyz.len() * 4);
    for v in xyz {
        data.extend_from_slice(&v.to_le_bytes());
    }
    let field =
        |name: &str, offset: u32| serde_json::json!({"name": name, "offset": offset, "type": 7});
    serde_json::json!({
        "timestamp": {"sec": sec, "nsec": nsec},
        "frame_id": frame_id,
        "pose": {
            "position": {"x": 0.0, "y": 0.0, "z": 0.0},
            "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        },
        "point_stride": POINT_STRIDE,
        "fields": [field("x", 0), field("y", 4), field("z", 8)],
        "data": base64::engine::general_purpose::STANDARD.encode(&data),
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

    #[test]
    fn a_point_cloud_body_packs_xyz_as_f32() {
        let body: serde_json::Value =
            serde_json::from_str(&point_cloud(1_000_000_002, "a/md/0", &[1.0, 2.0, 3.5])).unwrap();
        assert_eq!(body["timestamp"]["nsec"], 2);
        assert_eq!(body["point_stride"], 12);
        assert_eq!(body["fields"][2]["name"], "z");
        assert_eq!(body["fields"][2]["offset"], 8);
        assert_eq!(body["fields"][2]["type"], 7);
        assert_eq!(body["pose"]["orientation"]["w"], 1.0);
        let data = base64::engine::general_purpose::STANDARD
            .decode(body["data"].as_str().unwrap())
            .unwrap();
        assert_eq!(data.len(), 12);
        assert_eq!(f32::from_le_bytes(data[8..12].try_into().unwrap()), 3.5);
        let schema: serde_json::Value = serde_json::from_str(POINT_CLOUD_SCHEMA).unwrap();
        assert_eq!(schema["title"], POINT_CLOUD_SCHEMA_NAME);
        for k in schema["required"].as_array().unwrap() {
            assert!(body.get(k.as_str().unwrap()).is_some(), "{k}");
        }
    }
}
