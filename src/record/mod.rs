//! MCAP recordings: writing messages as they arrive, reading them back.
//!
//! Owns: the recording format. One MCAP channel per key of an admitted message, every
//! wire channel with the schema of its wire format version, [`SCHEMA_NAME`] (v1, 2D runs)
//! or [`SCHEMA_NAME_3D`] (v2, 3D runs: a channel has the version of its first message;
//! each message's header says its own), message encoding [`ENCODING`], zstd chunks; the
//! file metadata's `wire_format` stays 1 (the format of 2D runs, so a 2D recording is
//! what it always was) and a 3D run's metadata record says `dimension` 3; JSON channels
//! for analysis results ([`json`]); at most [`MAX_CHANNELS`] channels, and one more,
//! [`rejected::TOPIC`], for every refused message with its key inside ([`rejected`]).
//! Messages are stored as received: the payload is the wire message unchanged, so a
//! recording replays bit-exactly. Generic over `Write + Seek` / `Read`, so tests need no
//! disk. Must not touch: transport; the nodes feed it (and decide what is refused).

pub mod json;
pub mod recover;
pub mod rejected;
pub mod scalars;

use crate::protocol::{VERSION_2D, VERSION_3D};
use json::JsonKind;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions, Writer};
use std::collections::{BTreeMap, HashMap};
use std::io::{Read, Seek, Write};

/// Name of the schema of wire channels of 2D runs (wire format v1).
pub const SCHEMA_NAME: &str = "gran-node.wire.v1";
/// Name of the schema of wire channels of 3D runs (wire format v2).
pub const SCHEMA_NAME_3D: &str = "gran-node.wire.v2";
/// What the wire schemas say of themselves.
const SCHEMA_ABOUT: &str =
    "gran-node wire messages: 44-byte header then body; see README, Wire format";
/// Message encoding of every channel (the gran-node wire format, see `protocol`).
pub const ENCODING: &str = "x-gran-bincode";
/// Bytes of MCAP framing allowed above [`crate::protocol::MAX_MESSAGE`] in one record.
pub const RECORD_FRAMING: usize = 64 << 10;
/// Uncompressed chunk size: what a killed recorder can lose at most, with `flush`.
pub const CHUNK_BYTES: u64 = 1 << 20;
/// Most channels of a recording, the rejected channel aside (an MCAP file holds at most
/// 65 535; the paper suite needs about 300).
pub const MAX_CHANNELS: usize = 10_000;

/// Errors of reading or writing a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The MCAP library refused.
    #[error("mcap: {0}")]
    Mcap(#[from] mcap::McapError),
    /// A file of another wire format version.
    #[error(
        "recording of wire format {found}, this build reads {SCHEMA_NAME} and {SCHEMA_NAME_3D}"
    )]
    Version {
        /// The version the file declares.
        found: String,
    },
    /// Not a gran-node recording.
    #[error("not a gran-node recording: {0}")]
    Foreign(String),
    /// The recording holds [`MAX_CHANNELS`] channels already.
    #[error("the recording holds {MAX_CHANNELS} channels already: no channel for {0}")]
    Channels(String),
}

/// The channel a recorded message came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// A wire channel: the message is a gran-node wire message on its key.
    Wire,
    /// A JSON channel of this kind.
    Json(JsonKind),
    /// The rejected channel: a refused message, with the key it came on.
    Rejected,
}

/// Writes messages into an MCAP file.
pub struct Recorder<W: Write + Seek> {
    writer: Writer<W>,
    schema: u16,
    /// The v2 schema, added with the first channel of a 3D run.
    schema_3d: Option<u16>,
    json_schemas: HashMap<JsonKind, u16>,
    channels: HashMap<String, u16>,
    sequence: HashMap<u16, u32>,
    rejected: Option<u16>,
    /// Messages written.
    pub messages: u64,
    /// Payload bytes written.
    pub bytes: u64,
    /// Refused messages kept on the rejected channel, and their payload bytes.
    pub rejected_kept: (u64, u64),
    /// Refused messages only counted (the rejected channel's budget was spent).
    pub rejected_dropped: u64,
}

impl<W: Write + Seek> Recorder<W> {
    /// Starts a recording; `meta` goes into the file's `gran-node` metadata record.
    pub fn new(w: W, meta: &BTreeMap<String, String>) -> Result<Self, RecordError> {
        let mut writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .chunk_size(Some(CHUNK_BYTES))
            .profile("gran-node")
            .library(concat!("gran-node ", env!("CARGO_PKG_VERSION")))
            .create(w)?;
        let schema = writer.add_schema(SCHEMA_NAME, ENCODING, SCHEMA_ABOUT.as_bytes())?;
        let mut metadata = meta.clone();
        metadata.insert("wire_format".into(), VERSION_2D.to_string());
        metadata.insert("software".into(), env!("CARGO_PKG_VERSION").into());
        writer.write_metadata(&Metadata {
            name: "gran-node".into(),
            metadata,
        })?;
        Ok(Self {
            writer,
            schema,
            schema_3d: None,
            json_schemas: HashMap::new(),
            channels: HashMap::new(),
            sequence: HashMap::new(),
            rejected: None,
            messages: 0,
            bytes: 0,
            rejected_kept: (0, 0),
            rejected_dropped: 0,
        })
    }

    /// Appends one message received on `key` at `log_time` (ns), published at
    /// `publish_time` (ns).
    pub fn write(
        &mut self,
        key: &str,
        payload: &[u8],
        log_time: u64,
        publish_time: u64,
    ) -> Result<(), RecordError> {
        self.put(key, None, payload, log_time, publish_time)?;
        self.messages += 1;
        self.bytes += payload.len() as u64;
        Ok(())
    }

    /// Keeps a message refused on `key` on the rejected channel, while its budget
    /// ([`rejected::BUDGET`]) lasts; false if it was only counted.
    pub fn write_rejected(
        &mut self,
        key: &str,
        payload: &[u8],
        log_time: u64,
    ) -> Result<bool, RecordError> {
        if self.rejected_kept.1 + payload.len() as u64 > rejected::BUDGET {
            self.rejected_dropped += 1;
            return Ok(false);
        }
        let record = rejected::encode(key, payload);
        self.write_rejected_record(&record, log_time)?;
        Ok(true)
    }

    /// Appends one record of the rejected channel as it is (`recover`).
    fn write_rejected_record(&mut self, record: &[u8], log_time: u64) -> Result<(), RecordError> {
        let channel = match self.rejected {
            Some(c) => c,
            None => {
                let schema = self.writer.add_schema(
                    rejected::SCHEMA,
                    rejected::ENCODING,
                    rejected::ABOUT.as_bytes(),
                )?;
                let c = self.writer.add_channel(
                    schema,
                    rejected::TOPIC,
                    rejected::ENCODING,
                    &BTreeMap::new(),
                )?;
                *self.rejected.insert(c)
            }
        };
        self.sequenced(channel, record, log_time, log_time)?;
        self.rejected_kept.0 += 1;
        self.rejected_kept.1 += record.len() as u64;
        Ok(())
    }

    /// Whether `topic` has its channel already.
    pub fn has_channel(&self, topic: &str) -> bool {
        self.channels.contains_key(topic)
    }

    /// Channels so far (the rejected channel aside).
    pub fn channels(&self) -> usize {
        self.channels.len()
    }

    /// Appends a JSON message of `kind` (see [`json`]) on `topic`.
    pub fn write_json(
        &mut self,
        topic: &str,
        kind: JsonKind,
        json: &[u8],
        log_time: u64,
    ) -> Result<(), RecordError> {
        self.put(topic, Some(kind), json, log_time, log_time)
    }

    /// Writes on the channel of `topic`, creating it (wire, or JSON of `json`) on first
    /// use.
    fn put(
        &mut self,
        topic: &str,
        json: Option<JsonKind>,
        data: &[u8],
        log_time: u64,
        publish_time: u64,
    ) -> Result<(), RecordError> {
        let channel = match self.channels.get(topic) {
            Some(&c) => c,
            None if self.channels.len() >= MAX_CHANNELS => {
                return Err(RecordError::Channels(topic.to_string()));
            }
            None => {
                let (schema, encoding) = match json {
                    None => (self.wire_schema(data)?, ENCODING),
                    Some(kind) => (self.json_schema(kind)?, scalars::JSON),
                };
                let c = self
                    .writer
                    .add_channel(schema, topic, encoding, &BTreeMap::new())?;
                self.channels.insert(topic.to_string(), c);
                c
            }
        };
        self.sequenced(channel, data, log_time, publish_time)
    }

    /// Writes on a known channel with the channel's next sequence number.
    fn sequenced(
        &mut self,
        channel: u16,
        data: &[u8],
        log_time: u64,
        publish_time: u64,
    ) -> Result<(), RecordError> {
        let seq = self.sequence.entry(channel).or_insert(0);
        let header = MessageHeader {
            channel_id: channel,
            sequence: *seq,
            log_time,
            publish_time,
        };
        *seq = seq.wrapping_add(1);
        Ok(self.writer.write_to_known_channel(&header, data)?)
    }

    /// The schema of a wire channel whose first message is `data`: v2 for a message of
    /// wire format v2 (added on first use), else v1.
    fn wire_schema(&mut self, data: &[u8]) -> Result<u16, RecordError> {
        let v2 = data.get(..6).is_some_and(|h| {
            h[..4] == crate::protocol::MAGIC && h[4..6] == VERSION_3D.to_le_bytes()
        });
        if !v2 {
            return Ok(self.schema);
        }
        if let Some(id) = self.schema_3d {
            return Ok(id);
        }
        let id = self
            .writer
            .add_schema(SCHEMA_NAME_3D, ENCODING, SCHEMA_ABOUT.as_bytes())?;
        Ok(*self.schema_3d.insert(id))
    }

    /// The schema id of JSON channels of `kind`, added on first use.
    fn json_schema(&mut self, kind: JsonKind) -> Result<u16, RecordError> {
        if let Some(&id) = self.json_schemas.get(&kind) {
            return Ok(id);
        }
        let id =
            self.writer
                .add_schema(kind.schema_name(), "jsonschema", kind.schema().as_bytes())?;
        self.json_schemas.insert(kind, id);
        Ok(id)
    }

    /// Adds a metadata record (e.g. a run's scene, when its start message arrives).
    pub fn metadata(
        &mut self,
        name: &str,
        meta: BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        Ok(self.writer.write_metadata(&Metadata {
            name: name.into(),
            metadata: meta,
        })?)
    }

    /// Closes the open chunk, so that it survives a crash of this process.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        Ok(self.writer.flush()?)
    }

    /// Writes the summary and footer; the file is complete afterwards.
    pub fn finish(mut self) -> Result<W, RecordError> {
        self.writer.finish()?;
        Ok(self.writer.into_inner())
    }
}

/// One recorded message.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// Key expression it was received on.
    pub key: String,
    /// The wire message.
    pub data: Vec<u8>,
    /// When the recorder received it (ns since the Unix epoch).
    pub log_time: u64,
    /// When the publisher sent it (ns since the Unix epoch).
    pub publish_time: u64,
}

/// The 8 bytes every MCAP file starts with.
pub const MCAP_MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// Checks that a file starts like an MCAP file (before a reader makes less clear errors).
pub fn check_magic<R: Read>(mut r: R) -> Result<(), RecordError> {
    let mut head = [0u8; 8];
    let n = r
        .read(&mut head)
        .map_err(|e| RecordError::Foreign(e.to_string()))?;
    if n < 8 || &head != MCAP_MAGIC {
        return Err(RecordError::Foreign("not an MCAP file (bad magic)".into()));
    }
    Ok(())
}

/// Reads the wire messages of a recording in file order (JSON companion channels and
/// the rejected channel are skipped). Stops with an error at the first damaged record
/// (a truncated file yields every complete chunk, then the error).
pub fn read<R: Read>(r: R) -> impl Iterator<Item = Result<Recorded, RecordError>> {
    read_any(r).filter_map(|m| match m {
        Ok((m, Channel::Wire)) => Some(Ok(m)),
        Ok(_) => None,
        Err(e) => Some(Err(e)),
    })
}

/// Every message of a recording with its channel: a rejected one comes on the key it
/// was refused on, with its bytes (see [`rejected`]).
pub fn read_any<R: Read>(r: R) -> impl Iterator<Item = Result<(Recorded, Channel), RecordError>> {
    let mut checked = HashMap::new();
    // No record may declare more than a wire message and its framing: a corrupt length
    // is an error, never an allocation of what it declares.
    let options = mcap::sans_io::LinearReaderOptions::default()
        .with_record_length_limit(crate::protocol::MAX_MESSAGE + RECORD_FRAMING);
    mcap::io::MessageReader::new_with_options(r, options).map(move |m| {
        let m = m?;
        let kind = match checked.get(&m.channel.id) {
            Some(&k) => k,
            None => {
                let k = check_channel(&m.channel)?;
                checked.insert(m.channel.id, k);
                k
            }
        };
        let (key, data) = match kind {
            Channel::Rejected => {
                let (key, data) = rejected::decode(&m.data).ok_or_else(|| {
                    RecordError::Foreign(format!(
                        "a record of {} that is not a key and a message",
                        rejected::TOPIC
                    ))
                })?;
                (key, data.to_vec())
            }
            _ => (m.channel.topic.clone(), m.data.into_owned()),
        };
        let rec = Recorded {
            key,
            data,
            log_time: m.log_time,
            publish_time: m.publish_time,
        };
        Ok((rec, kind))
    })
}

/// A JSON channel of a known kind, the rejected channel, or a wire channel of this
/// version; anything else is refused.
fn check_channel(c: &mcap::Channel<'_>) -> Result<Channel, RecordError> {
    if c.message_encoding == scalars::JSON {
        let name = c.schema.as_ref().map_or("", |s| s.name.as_str());
        return JsonKind::named(name).map(Channel::Json).ok_or_else(|| {
            RecordError::Foreign(format!("channel {} has JSON schema {name:?}", c.topic))
        });
    }
    if c.message_encoding == rejected::ENCODING {
        let schema = c.schema.as_ref().map_or("", |s| s.name.as_str());
        if c.topic != rejected::TOPIC || schema != rejected::SCHEMA {
            return Err(RecordError::Foreign(format!(
                "channel {} of encoding {} has schema {schema:?}",
                c.topic,
                rejected::ENCODING
            )));
        }
        return Ok(Channel::Rejected);
    }
    check_wire_channel(c).map(|()| Channel::Wire)
}

/// Refuses channels that are not gran-node wire messages of a version this build reads.
fn check_wire_channel(c: &mcap::Channel<'_>) -> Result<(), RecordError> {
    if c.message_encoding != ENCODING {
        return Err(RecordError::Foreign(format!(
            "channel {} has message encoding {:?}",
            c.topic, c.message_encoding
        )));
    }
    match &c.schema {
        Some(s) if s.name == SCHEMA_NAME || s.name == SCHEMA_NAME_3D => Ok(()),
        Some(s) => Err(RecordError::Version {
            found: s.name.clone(),
        }),
        None => Err(RecordError::Foreign(format!(
            "channel {} has no schema",
            c.topic
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn recording(n: usize) -> Vec<u8> {
        let mut r = Recorder::new(Cursor::new(Vec::new()), &BTreeMap::new()).expect("new");
        for k in 0..n {
            let key = if k % 2 == 0 {
                "gran/data/a/md/0/snapshot"
            } else {
                "gran/data/a/md/0/status"
            };
            r.write(key, &[k as u8; 1000], k as u64, k as u64)
                .expect("write");
        }
        r.finish().expect("finish").into_inner()
    }

    #[test]
    fn messages_come_back_in_order_and_unchanged() {
        let bytes = recording(50);
        let got: Vec<Recorded> = read(Cursor::new(&bytes))
            .collect::<Result<_, _>>()
            .expect("read");
        assert_eq!(got.len(), 50);
        for (k, m) in got.iter().enumerate() {
            assert_eq!(m.data, vec![k as u8; 1000]);
            assert_eq!(m.log_time, k as u64);
        }
        assert_eq!(got[1].key, "gran/data/a/md/0/status");
    }

    #[test]
    fn a_file_that_is_not_mcap_is_an_error() {
        let mut it = read(Cursor::new(b"definitely not an mcap file".to_vec()));
        assert!(matches!(it.next(), Some(Err(RecordError::Mcap(_)))));
    }
}
