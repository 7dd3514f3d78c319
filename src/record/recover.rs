//! `info` and `recover`: what a recording holds, and saving what a killed recorder left.
//!
//! Owns: the linear scan of a possibly damaged recording, the per-run summary of its
//! messages (counts, tau range, completeness from the wire audit) and the rewrite of
//! every readable message into a complete file.

use super::{Channel, RecordError, Recorded, Recorder, read_any};
use crate::protocol::ledger::{Ledger, Tally};
use crate::protocol::stream::Audit;
use crate::protocol::{Body, Header};
use std::collections::BTreeMap;
use std::io::{Read, Seek, Write};

/// What one copy of a run in a recording adds up to.
#[derive(Debug, Clone, Default)]
pub struct RunInfo {
    /// Messages per kind name.
    pub kinds: BTreeMap<&'static str, u64>,
    /// Smallest and largest tau seen.
    pub tau: Option<(f64, f64)>,
    /// Sequence audit of the run's data messages.
    pub audit: Audit,
}

impl Tally for RunInfo {
    fn audit(&self) -> &Audit {
        &self.audit
    }
    fn audit_mut(&mut self) -> &mut Audit {
        &mut self.audit
    }
    fn take(&mut self, h: &Header, _: &Body) {
        *self.kinds.entry(h.kind.as_str()).or_default() += 1;
        self.tau = Some(
            self.tau
                .map_or((h.tau, h.tau), |(a, z)| (a.min(h.tau), z.max(h.tau))),
        );
    }
    fn set_lost(&mut self) {}
}

/// Summary of a recording.
#[derive(Debug, Default)]
pub struct Info {
    /// Every copy of every run, and the messages that are not valid wire messages.
    pub ledger: Ledger<RunInfo>,
    /// Messages per key.
    pub channels: BTreeMap<String, u64>,
    /// Messages read.
    pub messages: u64,
    /// Payload bytes read.
    pub bytes: u64,
    /// Records of the rejected channel (messages the recorder refused), and the first
    /// few of their keys.
    pub rejected: (u64, Vec<String>),
    /// Why the scan stopped early, if it did (damaged or unfinished file).
    pub damage: Option<String>,
}

impl Info {
    fn add(&mut self, m: &Recorded) {
        self.messages += 1;
        self.bytes += m.data.len() as u64;
        *self.channels.entry(m.key.clone()).or_default() += 1;
        self.ledger.admit(&m.key, &m.data);
    }
}

/// Scans a recording from start to end (or to the first damage).
pub fn info<R: Read>(r: R) -> Result<Info, RecordError> {
    let mut info = Info::default();
    for m in read_any(r) {
        match m {
            Ok((m, Channel::Wire)) => info.add(&m),
            Ok((m, Channel::Rejected)) => {
                info.rejected.0 += 1;
                if info.rejected.1.len() < 3 {
                    info.rejected.1.push(m.key);
                }
            }
            Ok((_, Channel::Json(_))) => {}
            Err(RecordError::Mcap(e)) if info.messages + info.rejected.0 > 0 => {
                info.damage = Some(e.to_string());
                break;
            }
            Err(e) => return Err(e),
        }
    }
    Ok(info)
}

/// Copies every readable message of `input` into a new, complete recording; returns
/// the number of messages saved and why the input ended early, if it did.
pub fn recover<R: Read, W: Write + Seek>(
    input: R,
    output: W,
) -> Result<(u64, Option<String>), RecordError> {
    let mut out = Recorder::new(
        output,
        &BTreeMap::from([("recovered".into(), "true".into())]),
    )?;
    let mut damage = None;
    for m in read_any(input) {
        match m {
            Ok((m, Channel::Wire)) => out.write(&m.key, &m.data, m.log_time, m.publish_time)?,
            Ok((m, Channel::Json(kind))) => out.write_json(&m.key, kind, &m.data, m.log_time)?,
            Ok((m, Channel::Rejected)) => {
                out.write_rejected(&m.key, &m.data, m.log_time)?;
            }
            Err(RecordError::Mcap(e)) => {
                damage = Some(e.to_string());
                break;
            }
            Err(e) => return Err(e),
        }
    }
    let saved = out.messages;
    out.finish()?;
    Ok((saved, damage))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    #[test]
    fn a_truncated_recording_gives_back_every_complete_chunk() {
        let mut r = Recorder::new(Cursor::new(Vec::new()), &BTreeMap::new()).expect("new");
        for k in 0..3000u32 {
            r.write(
                "gran/data/a/md/0/status",
                &k.to_le_bytes().repeat(300),
                1,
                1,
            )
            .expect("write");
            if k == 999 {
                r.flush().expect("flush");
            }
        }
        r.flush().expect("flush");
        let full = r.finish().expect("finish").into_inner();
        // Cut inside the last chunks: at least the first flushed 1000 survive.
        let cut = &full[..full.len() * 6 / 10];
        let mut out = Cursor::new(Vec::new());
        let (saved, damage) = recover(Cursor::new(cut), &mut out).expect("recover");
        assert!((1000..3000).contains(&saved), "saved {saved}");
        assert!(damage.is_some());
        let again = info(Cursor::new(out.into_inner())).expect("info");
        assert_eq!(again.messages, saved);
        assert!(again.damage.is_none());
    }

    #[test]
    fn recover_keeps_the_json_channels_with_their_schemas() {
        use super::super::json::JsonKind;
        let mut r = Recorder::new(Cursor::new(Vec::new()), &BTreeMap::new()).expect("new");
        r.write("gran/data/a/md/0/status", b"wire", 1, 1)
            .expect("wire");
        let image = br#"{"timestamp":{"sec":1,"nsec":2},"frame_id":"a/md/0","data":"iVBORw==","format":"png"}"#;
        let key = "gran/analysis/a/md/0/map/density";
        r.write_json(key, JsonKind::Image, image, 3).expect("image");
        r.write_json("scalars/a/md/0", JsonKind::Scalars, br#"{"tau":1.0}"#, 4)
            .expect("scalars");
        r.write_rejected("gran/x/1", b"{}", 5).expect("rejected");
        let full = r.finish().expect("finish").into_inner();
        let mut out = Cursor::new(Vec::new());
        let (saved, damage) = recover(Cursor::new(full), &mut out).expect("recover");
        assert_eq!((saved, damage), (1, None));
        let got: Vec<(String, Channel)> = read_any(Cursor::new(out.into_inner()))
            .map(|m| m.expect("message"))
            .map(|(m, k)| (m.key, k))
            .collect();
        assert_eq!(
            got,
            vec![
                ("gran/data/a/md/0/status".to_string(), Channel::Wire),
                (key.to_string(), Channel::Json(JsonKind::Image)),
                (
                    "scalars/a/md/0".to_string(),
                    Channel::Json(JsonKind::Scalars)
                ),
                ("gran/x/1".to_string(), Channel::Rejected),
            ]
        );
    }
}
