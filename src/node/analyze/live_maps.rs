//! The live analyzer's field maps on the bus, for Foxglove and any other viewer.
//!
//! Owns: which runs have a map newer than the one last published, and their messages:
//! per run and field, the newest map (fine where it is the newest, else 30 x 30) as a
//! PNG in a `foxglove.CompressedImage` JSON body on
//! `gran/analysis/<scene>/<engine>/<run>/map/<field>`.

use crate::analysis::maps::FieldMap;
use crate::analysis::run::RunAnalysis;
use crate::figures::maps::{Field, png};
use crate::protocol::foxglove::compressed_image;
use crate::protocol::keys::{Id, RunKey};
use crate::protocol::ledger::Ledger;
use std::collections::HashMap;

/// The two fields published.
const FIELDS: [Field; 2] = [Field::Density, Field::Vorticity];

/// One map message: its key and JSON body.
pub struct MapMessage {
    /// Bus key.
    pub key: String,
    /// `foxglove.CompressedImage` JSON.
    pub json: String,
}

/// The newest map index published per run.
#[derive(Default)]
pub struct LiveMaps {
    published: HashMap<RunKey, i64>,
}

/// The newest map of a run and its snapshot index.
fn newest(r: &RunAnalysis) -> Option<(i64, &FieldMap)> {
    let coarse = r.maps.coarse.iter().next_back();
    let fine = r.maps.fine.iter().next_back();
    match (coarse, fine) {
        (Some(c), Some(f)) if f.0 >= c.0 => Some((*f.0, f.1)),
        (Some(c), _) => Some((*c.0, c.1)),
        (None, f) => f.map(|(k, m)| (*k, m)),
    }
}

impl LiveMaps {
    /// The messages of every run whose newest map was not published yet, stamped `ns`.
    pub fn fresh(&mut self, ledger: &Ledger<RunAnalysis>, ns: u64) -> Vec<MapMessage> {
        let mut out = Vec::new();
        for (rk, c) in ledger.chosen_all() {
            let Some((index, map)) = newest(&c.tally) else {
                continue;
            };
            if self.published.get(rk) == Some(&index) {
                continue;
            }
            self.published.insert(rk.clone(), index);
            let frame = format!("{}/{}/{}", rk.scene, rk.engine, rk.run);
            for f in FIELDS {
                let (Ok(field), Ok(bytes)) = (Id::new("field", f.name()), png(map, f, &frame))
                else {
                    continue;
                };
                out.push(MapMessage {
                    key: rk.map(&field),
                    json: compressed_image(ns, &frame, &bytes),
                });
            }
        }
        out
    }
}
