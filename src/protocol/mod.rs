//! The wire format: one versioned codec entry point for every message gran-node sends.
//!
//! Owns: the envelope ([`Header`]), the message bodies ([`body`]), the blob layouts
//! ([`blob`]) and the only calls to bincode in the crate ([`encode`], [`decode`]).
//! Must not touch: transport or files; it turns values into bytes and back.
//!
//! Layout (bincode 2, fixed-width little-endian integers; documented in the README for
//! readers in other languages): a 44-byte header, then the body of the header's kind.
//!
//! | offset | field | type |
//! | --- | --- | --- |
//! | 0 | magic `b"GRAN"` | 4 bytes |
//! | 4 | format version: [`VERSION_2D`] or [`VERSION_3D`] | u16 |
//! | 6 | kind ([`Kind`]) | u16 |
//! | 8 | run index | u32 |
//! | 12 | producer id | u64 |
//! | 20 | sequence number (per publisher and key) | u64 |
//! | 28 | tau | f64 |
//! | 36 | wall-clock time, ns since the Unix epoch | u64 |
//!
//! The version is read from bytes 4..6 before anything else is decoded, so a message of
//! another version is reported as such, never as garbage. Decoding enforces
//! [`MAX_MESSAGE`] and rejects trailing bytes.
//!
//! Two versions, one per dimension; every message of a run carries its run's:
//!
//! | version | runs | run start | snapshot data, per particle | collision record | cells |
//! | --- | --- | --- | --- | --- | --- |
//! | 1 | 2D (disks) | the v1 fields | x, y, vx, vy: 32 bytes | 40 bytes, angle of sigma_hat | 30 x 30 grid |
//! | 2 | 3D (spheres) | `dimension: u8` (= 3), then the v1 fields | x, y, z, vx, vy, vz: 48 bytes | 56 bytes, sigma_hat's 3 components | none |
//!
//! Every other layout (header, status, run end, the fixed fields of snapshots and
//! batches) is the same in both. Version 1 is byte for byte what it always was. A
//! decoded body says its dimension (`RunStart::dimension`, `Snapshot::dimension`,
//! `CollisionBatch::dimension`, [`Header::version`]); the blobs are read through
//! `Snapshot::points` and `CollisionBatch::records`, typed by the reader's dimension
//! ([`blob::WireVector`]), so a 2D reader gets one line about a 3D body, never a misread.
//! 3D runs send no reduced snapshots (the 30 x 30 grid is the 2D analysis'; a 3D run's
//! cubic field grid is built from its full snapshots): a v2 cells message does not decode.

pub mod audit;
pub mod blob;
pub mod body;
pub mod cells;
pub mod foxglove;
pub mod keys;
pub mod ledger;
pub mod meta;
pub mod stream;

use bincode::config::{Configuration, Fixint, Limit, LittleEndian};
use serde::{Deserialize, Serialize};

pub use body::{Cells, CollisionBatch, RunEnd, RunStart, Snapshot, Status};

/// Wire format version of 2D runs (the first; unchanged).
pub const VERSION_2D: u16 = 1;
/// Wire format version of 3D runs.
pub const VERSION_3D: u16 = 2;
/// Every version this build reads and writes (any layout change adds one).
pub const VERSIONS: [u16; 2] = [VERSION_2D, VERSION_3D];
/// First four bytes of every message.
pub const MAGIC: [u8; 4] = *b"GRAN";
/// Largest encoded message (bigger payloads are split into numbered parts).
pub const MAX_MESSAGE: usize = 8 << 20;
/// Encoded size of [`Header`].
pub const HEADER_BYTES: usize = 44;

type Wire = Configuration<LittleEndian, Fixint, Limit<MAX_MESSAGE>>;

const fn wire() -> Wire {
    bincode::config::standard()
        .with_little_endian()
        .with_fixed_int_encoding()
        .with_limit::<MAX_MESSAGE>()
}

/// What a message carries (header bytes 6..8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u16)]
pub enum Kind {
    /// [`RunStart`]: the run's metadata.
    RunStart = 1,
    /// [`Snapshot`]: positions and velocities (or part of them).
    Snapshot = 2,
    /// [`CollisionBatch`]: the collision records of one interval (or part of them).
    CollisionBatch = 3,
    /// [`Status`]: progress, may be dropped.
    Status = 4,
    /// [`RunEnd`]: totals and checksum.
    RunEnd = 5,
    /// [`Cells`]: a reduced snapshot, per-cell sums on the 30 x 30 analysis grid.
    Cells = 6,
}

impl Kind {
    /// The kind of code `k`, if any.
    pub fn from_code(k: u16) -> Option<Self> {
        Some(match k {
            1 => Self::RunStart,
            2 => Self::Snapshot,
            3 => Self::CollisionBatch,
            4 => Self::Status,
            5 => Self::RunEnd,
            6 => Self::Cells,
            _ => return None,
        })
    }

    /// The lower-case name used in key expressions.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::RunStart => "run_start",
            Self::Snapshot => "snapshot",
            Self::CollisionBatch => "collisions",
            Self::Status => "status",
            Self::RunEnd => "run_end",
            Self::Cells => "cells",
        }
    }
}

/// The wire format version of runs in `dimension` (2: v1, 3: v2), if any.
pub fn version_for(dimension: u8) -> Option<u16> {
    match dimension {
        2 => Some(VERSION_2D),
        3 => Some(VERSION_3D),
        _ => None,
    }
}

/// The dimension of runs of wire format `version`, if it is one of [`VERSIONS`].
pub fn dimension_of(version: u16) -> Option<u8> {
    match version {
        VERSION_2D => Some(2),
        VERSION_3D => Some(3),
        _ => None,
    }
}

/// The envelope every message starts with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Header {
    /// Wire format version: [`VERSION_2D`] for every message of a 2D run, [`VERSION_3D`]
    /// for a 3D run's ([`version_for`]).
    pub version: u16,
    /// Kind of the body that follows.
    pub kind: Kind,
    /// Replica index of the run.
    pub run: u32,
    /// Identity of the publisher (stable for one process and key).
    pub producer: u64,
    /// Sequence number, contiguous per publisher and key from 0.
    pub seq: u64,
    /// Tau the message refers to.
    pub tau: f64,
    /// Wall-clock time of sending, ns since the Unix epoch (excluded from checksums).
    pub wall_ns: u64,
}

/// The header exactly as laid out on the wire.
#[derive(Serialize, Deserialize)]
struct RawHeader {
    magic: [u8; 4],
    version: u16,
    kind: u16,
    run: u32,
    producer: u64,
    seq: u64,
    tau: f64,
    wall_ns: u64,
}

/// A decoded message.
#[derive(Debug, Clone, PartialEq)]
pub enum Body {
    /// See [`RunStart`].
    RunStart(RunStart),
    /// See [`Snapshot`].
    Snapshot(Snapshot),
    /// See [`CollisionBatch`].
    CollisionBatch(CollisionBatch),
    /// See [`Status`].
    Status(Status),
    /// See [`RunEnd`].
    RunEnd(RunEnd),
    /// See [`Cells`].
    Cells(Cells),
}

impl Body {
    /// The dimension of a body whose layout depends on it (cells are 2D); None for
    /// status and run end.
    pub fn dimension(&self) -> Option<u8> {
        match self {
            Self::RunStart(b) => Some(b.dimension),
            Self::Snapshot(b) => Some(b.dimension),
            Self::CollisionBatch(b) => Some(b.dimension),
            Self::Cells(_) => Some(2),
            Self::Status(_) | Self::RunEnd(_) => None,
        }
    }

    /// The body's own consistency checks ([`body::Check`]).
    fn check(&self) -> Result<(), String> {
        use body::Check;
        match self {
            Self::RunStart(b) => b.check(),
            Self::Snapshot(b) => b.check(),
            Self::CollisionBatch(b) => b.check(),
            Self::Status(b) => b.check(),
            Self::RunEnd(b) => b.check(),
            Self::Cells(b) => b.check(),
        }
    }

    /// The kind of this body.
    pub fn kind(&self) -> Kind {
        match self {
            Self::RunStart(_) => Kind::RunStart,
            Self::Snapshot(_) => Kind::Snapshot,
            Self::CollisionBatch(_) => Kind::CollisionBatch,
            Self::Status(_) => Kind::Status,
            Self::RunEnd(_) => Kind::RunEnd,
            Self::Cells(_) => Kind::Cells,
        }
    }
}

/// Why bytes could not be decoded (or a value encoded).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProtocolError {
    /// Shorter than a header.
    #[error("message of {0} bytes is shorter than the {HEADER_BYTES}-byte header")]
    Short(usize),
    /// Not a gran-node message.
    #[error("not a gran-node message (magic {0:02x?}, expected \"GRAN\")")]
    Magic([u8; 4]),
    /// Another format version.
    #[error("peer speaks wire format v{found}, this build speaks v1 (2D) and v2 (3D)")]
    Version {
        /// Version found in the message.
        found: u16,
    },
    /// Unknown kind code.
    #[error("unknown message kind {0}")]
    Kind(u16),
    /// Over the size limit.
    #[error("message of {0} bytes exceeds the {MAX_MESSAGE}-byte limit")]
    TooLarge(usize),
    /// Bytes left after the body.
    #[error("{0} trailing bytes after a {1} body")]
    Trailing(usize, &'static str),
    /// The body does not decode.
    #[error("malformed {kind} body: {reason}")]
    Body {
        /// Kind name.
        kind: &'static str,
        /// What bincode or a blob check said.
        reason: String,
    },
    /// A value could not be encoded.
    #[error("cannot encode: {0}")]
    Encode(String),
}

/// Encodes `header` (its kind is taken from `body`) and `body` into one message of the
/// header's version; a body that cannot travel in that version (another dimension, cells
/// in v2) is refused.
pub fn encode(header: &Header, body: &Body) -> Result<Vec<u8>, ProtocolError> {
    travels_in(header.version, body).map_err(ProtocolError::Encode)?;
    let raw = RawHeader {
        magic: MAGIC,
        version: header.version,
        kind: body.kind() as u16,
        run: header.run,
        producer: header.producer,
        seq: header.seq,
        tau: header.tau,
        wall_ns: header.wall_ns,
    };
    let mut out = enc(&raw)?;
    out.extend(match body {
        Body::RunStart(b) if header.version == VERSION_3D => enc(&(b.dimension, b))?,
        Body::RunStart(b) => enc(b)?,
        Body::Snapshot(b) => enc(b)?,
        Body::CollisionBatch(b) => enc(b)?,
        Body::Status(b) => enc(b)?,
        Body::RunEnd(b) => enc(b)?,
        Body::Cells(b) => enc(b)?,
    });
    if out.len() > MAX_MESSAGE {
        return Err(ProtocolError::TooLarge(out.len()));
    }
    Ok(out)
}

fn enc<T: Serialize>(v: &T) -> Result<Vec<u8>, ProtocolError> {
    bincode::serde::encode_to_vec(v, wire()).map_err(|e| ProtocolError::Encode(e.to_string()))
}

/// Why a message of `kind` has no place in wire format `version`, if it has none.
fn kind_in(version: u16, kind: Kind) -> Result<(), String> {
    match dimension_of(version) {
        None => Err(format!(
            "wire format v{version} is neither v1 (2D) nor v2 (3D)"
        )),
        Some(3) if kind == Kind::Cells => {
            Err("reduced snapshots (cells) are 2D only: wire format v2 (3D) has none".into())
        }
        Some(_) => Ok(()),
    }
}

/// `Err(reason)` unless `body` may travel in wire format `version`: its kind has a place
/// there, and a body that has a dimension has the version's.
fn travels_in(version: u16, body: &Body) -> Result<(), String> {
    kind_in(version, body.kind())?;
    let want = dimension_of(version).unwrap_or(0);
    match body.dimension() {
        Some(found) if found != want => Err(format!(
            "a {} of a {found}D run in wire format v{version}, the format of {want}D runs",
            body.kind().as_str()
        )),
        _ => Ok(()),
    }
}

/// Decodes one message: header checks first (size, magic, version, kind), then the body
/// of the header's version.
pub fn decode(bytes: &[u8]) -> Result<(Header, Body), ProtocolError> {
    let header = decode_header(bytes)?;
    let body = decode_body(&header, &bytes[HEADER_BYTES..])?;
    Ok((header, body))
}

/// The body after a checked header: its version's layout, its dimension set, checked.
fn decode_body(h: &Header, rest: &[u8]) -> Result<Body, ProtocolError> {
    let kind = h.kind;
    let bad = |reason: String| ProtocolError::Body {
        kind: kind.as_str(),
        reason,
    };
    kind_in(h.version, kind).map_err(bad)?;
    let dimension = dimension_of(h.version).unwrap_or(0);
    let body = match kind {
        Kind::RunStart if h.version == VERSION_3D => {
            let (dimension, s): (u8, RunStart) = dec(rest, kind)?;
            Body::RunStart(RunStart { dimension, ..s })
        }
        Kind::RunStart => Body::RunStart(RunStart {
            dimension,
            ..dec(rest, kind)?
        }),
        Kind::Snapshot => Body::Snapshot(Snapshot {
            dimension,
            ..dec(rest, kind)?
        }),
        Kind::CollisionBatch => Body::CollisionBatch(CollisionBatch {
            dimension,
            ..dec(rest, kind)?
        }),
        Kind::Status => Body::Status(dec(rest, kind)?),
        Kind::RunEnd => Body::RunEnd(dec(rest, kind)?),
        Kind::Cells => Body::Cells(dec(rest, kind)?),
    };
    travels_in(h.version, &body).map_err(bad)?;
    body.check().map_err(bad)?;
    Ok(body)
}

/// Decodes and checks only the header (cheap: recorders use it to index messages).
pub fn decode_header(bytes: &[u8]) -> Result<Header, ProtocolError> {
    if bytes.len() < HEADER_BYTES {
        return Err(ProtocolError::Short(bytes.len()));
    }
    if bytes.len() > MAX_MESSAGE {
        return Err(ProtocolError::TooLarge(bytes.len()));
    }
    let magic: [u8; 4] = [bytes[0], bytes[1], bytes[2], bytes[3]];
    if magic != MAGIC {
        return Err(ProtocolError::Magic(magic));
    }
    let found = u16::from_le_bytes([bytes[4], bytes[5]]);
    if !VERSIONS.contains(&found) {
        return Err(ProtocolError::Version { found });
    }
    let (raw, _): (RawHeader, usize) =
        bincode::serde::decode_from_slice(&bytes[..HEADER_BYTES], wire()).map_err(|e| {
            ProtocolError::Body {
                kind: "header",
                reason: e.to_string(),
            }
        })?;
    let kind = Kind::from_code(raw.kind).ok_or(ProtocolError::Kind(raw.kind))?;
    Ok(Header {
        version: raw.version,
        kind,
        run: raw.run,
        producer: raw.producer,
        seq: raw.seq,
        tau: raw.tau,
        wall_ns: raw.wall_ns,
    })
}

/// One value of a body's layout, the whole of `bytes` (trailing bytes refused).
fn dec<T: serde::de::DeserializeOwned>(bytes: &[u8], kind: Kind) -> Result<T, ProtocolError> {
    let (v, used): (T, usize) =
        bincode::serde::decode_from_slice(bytes, wire()).map_err(|e| ProtocolError::Body {
            kind: kind.as_str(),
            reason: e.to_string(),
        })?;
    if used != bytes.len() {
        return Err(ProtocolError::Trailing(bytes.len() - used, kind.as_str()));
    }
    Ok(v)
}

/// Hash of one message for [`RunEnd::checksum`]: xxh3-64 of the encoded message with its
/// wall-clock field (bytes 36..44) taken as zero.
pub fn message_hash(message: &[u8]) -> u64 {
    let mut h = xxhash_rust::xxh3::Xxh3::new();
    if message.len() >= HEADER_BYTES {
        h.update(&message[..36]);
        h.update(&[0; 8]);
        h.update(&message[HEADER_BYTES..]);
    } else {
        h.update(message);
    }
    h.digest()
}

/// Folds the next message hash into a run checksum (start from 0, fold in sequence
/// order): `xxh3_64_with_seed(hash as 8 LE bytes, acc)`.
pub fn fold_checksum(acc: u64, hash: u64) -> u64 {
    xxhash_rust::xxh3::xxh3_64_with_seed(&hash.to_le_bytes(), acc)
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_v2;
