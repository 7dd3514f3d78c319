//! The rejected channel: every message a listener refused, kept apart in one channel.
//!
//! Owns: the layout of a rejected record and its bounds. A bus peer can put anything on
//! any key; what the recorder refuses (a key of no plane, a message the ledger rejects,
//! a key beyond the channel bound) is never given a channel of its own, so keys cannot
//! size the file. Each record of the channel [`TOPIC`] holds the key it came on and its
//! bytes: `u16` key length (LE), the key (UTF-8, at most [`MAX_KEY`] bytes: longer keys
//! are cut at a character boundary), then the message unchanged. At most [`BUDGET`]
//! payload bytes are kept; beyond that rejected messages are only counted. Readers never
//! take these records for data: `read` skips them, `replay` does not publish them,
//! `info` counts them, `recover` keeps them.

/// Topic of the rejected channel (outside `gran/`: no key of the bus is ever this).
pub const TOPIC: &str = "gran-node/rejected";
/// Its schema name.
pub const SCHEMA: &str = "gran-node.rejected.v1";
/// Its message encoding.
pub const ENCODING: &str = "x-gran-rejected";
/// Most key bytes kept in a record.
pub const MAX_KEY: usize = 1024;
/// Most payload bytes the rejected channel holds in one recording.
pub const BUDGET: u64 = 64 << 20;
/// The schema's description, stored in the file.
pub const ABOUT: &str = "a message the recorder refused: u16 LE key length, key, message";

/// The record of a message refused on `key`.
pub fn encode(key: &str, bytes: &[u8]) -> Vec<u8> {
    let mut cut = key.len().min(MAX_KEY);
    while !key.is_char_boundary(cut) {
        cut -= 1;
    }
    let mut out = Vec::with_capacity(2 + cut + bytes.len());
    out.extend_from_slice(&(cut as u16).to_le_bytes());
    out.extend_from_slice(&key.as_bytes()[..cut]);
    out.extend_from_slice(bytes);
    out
}

/// The key and message of a record; `None` if it is not one (a damaged file).
pub fn decode(record: &[u8]) -> Option<(String, &[u8])> {
    let len = usize::from(u16::from_le_bytes(record.get(..2)?.try_into().ok()?));
    if len > MAX_KEY {
        return None;
    }
    let key = std::str::from_utf8(record.get(2..2 + len)?).ok()?;
    Some((key.to_string(), &record[2 + len..]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_gives_back_its_key_and_bytes() {
        let r = encode("gran/x/1", b"{}");
        assert_eq!(decode(&r), Some(("gran/x/1".to_string(), &b"{}"[..])));
        let long = "é".repeat(MAX_KEY);
        let r = encode(&long, b"");
        let (k, rest) = decode(&r).expect("decodes");
        assert!(k.len() <= MAX_KEY && long.starts_with(&k) && rest.is_empty());
        assert_eq!(decode(b"\x05\x00ab"), None);
        assert_eq!(decode(&[0xff, 0xff]), None);
        assert_eq!(decode(b"\x02\x00\xff\xfe"), None);
    }
}
