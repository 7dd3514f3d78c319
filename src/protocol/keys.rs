//! Key expressions: every key gran-node uses is built here, nowhere else.
//!
//! Owns: the key layout and the validation of the ids in it. Planes:
//!
//! | key | payload | published by | read by |
//! | --- | --- | --- | --- |
//! | `gran/data/<scene>/<engine>/<run>/<kind>` | a [`super::Kind`] message | engines | recorder, analyzer |
//! | `gran/meta/<scene>/<engine>/<run>` | [`super::RunStart`] (queryable) | engines | late joiners |
//! | `gran/alive/<role>/<id>` | liveliness token | every node | every node |
//! | `gran/ack/<scene>/<engine>/<run>/<role>/<id>` | empty: "run end received" | recorder | the engine (closes only after its `--wait-for` roles acked) |
//! | `gran/analysis/<scene>/<engine>/<what>` | analysis results | analyzer | recorder (never re-ingested as data) |
//! | `gran/analysis/<scene>/<engine>/<run>/ack/<id>` | empty: the analyzer's "run end received" | analyzer | the engine |
//! | `gran/analysis/<scene>/<engine>/<run>/map/<field>` | JSON `foxglove.CompressedImage` (PNG) | analyzer | recorder (a JSON channel) |
//!
//! Ids are single key chunks: non-empty printable ASCII without `/ * $ ? #` or spaces,
//! and never `.` or `..` (ids become folder names under an analysis's `--out`).

use super::Kind;
use std::fmt;

/// The role name of the analyzer (`--wait-for analyze`).
pub const ANALYZER_ROLE: &str = "analyze";

/// Everything gran-node publishes.
pub const ALL: &str = "gran/**";
/// Every data message of every run.
pub const ALL_DATA: &str = "gran/data/**";
/// Every run's metadata.
pub const ALL_META: &str = "gran/meta/**";
/// Every liveliness token.
pub const ALL_ALIVE: &str = "gran/alive/**";
/// What every analysis key starts with.
pub const ANALYSIS_PREFIX: &str = "gran/analysis/";

/// A validated key chunk.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(String);

/// An id that cannot be a key chunk.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{what} {value:?} is not a valid key chunk: {why}")]
pub struct KeyError {
    /// What the id names (scene, engine, role...).
    pub what: &'static str,
    /// The offending value.
    pub value: String,
    /// The rule it breaks.
    pub why: &'static str,
}

impl Id {
    /// Validates `value` as the id of `what`.
    pub fn new(what: &'static str, value: &str) -> Result<Self, KeyError> {
        let err = |why| KeyError {
            what,
            value: value.to_string(),
            why,
        };
        if value.is_empty() {
            return Err(err("it is empty"));
        }
        if !value.chars().all(|c| c.is_ascii_graphic()) {
            return Err(err("only printable ASCII without spaces is allowed"));
        }
        if value.contains(['/', '*', '$', '?', '#']) {
            return Err(err("it contains one of / * $ ? #"));
        }
        if value == "." || value == ".." {
            return Err(err("`.` and `..` name folders, not runs"));
        }
        Ok(Self(value.to_string()))
    }

    /// The id as text.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for Id {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// Where one run's messages live.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RunKey {
    /// Scene name.
    pub scene: Id,
    /// Engine name.
    pub engine: Id,
    /// Replica index.
    pub run: u32,
}

impl RunKey {
    /// Key of this run's messages of `kind`.
    pub fn data(&self, kind: Kind) -> String {
        format!(
            "gran/data/{}/{}/{}/{}",
            self.scene,
            self.engine,
            self.run,
            kind.as_str()
        )
    }

    /// Key expression matching all of this run's data.
    pub fn all_data(&self) -> String {
        format!("gran/data/{}/{}/{}/*", self.scene, self.engine, self.run)
    }

    /// Key of this run's metadata queryable.
    pub fn meta(&self) -> String {
        format!("gran/meta/{}/{}/{}", self.scene, self.engine, self.run)
    }

    /// Key on which node `id` of `role` acknowledges having received this run's end.
    /// The analyzer's acknowledgement is one of its results, on the analysis plane: an
    /// analyzer publishes nowhere else (the access rules of the TLS router rely on it).
    pub fn ack(&self, role: &Id, id: &Id) -> String {
        let (s, e, r) = (&self.scene, &self.engine, self.run);
        if role.as_str() == ANALYZER_ROLE {
            format!("gran/analysis/{s}/{e}/{r}/ack/{id}")
        } else {
            format!("gran/ack/{s}/{e}/{r}/{role}/{id}")
        }
    }

    /// Key of this run's newest field map `field` (`density`, `vorticity`).
    pub fn map(&self, field: &Id) -> String {
        format!(
            "gran/analysis/{}/{}/{}/map/{field}",
            self.scene, self.engine, self.run
        )
    }

    /// Key expressions matching every acknowledgement of this run.
    pub fn acks(&self) -> [String; 2] {
        let (s, e, r) = (&self.scene, &self.engine, self.run);
        [
            format!("gran/ack/{s}/{e}/{r}/*/*"),
            format!("gran/analysis/{s}/{e}/{r}/ack/*"),
        ]
    }

    /// The role that sent the acknowledgement on `key` (a key of [`Self::ack`]).
    pub fn ack_role(key: &str) -> Option<&str> {
        let c: Vec<&str> = key.split('/').collect();
        match c.as_slice() {
            ["gran", "ack", _, _, _, role, _] => Some(role),
            ["gran", "analysis", _, _, _, "ack", _] => Some(ANALYZER_ROLE),
            _ => None,
        }
    }

    /// Parses a data key back into its run and kind.
    pub fn parse_data(key: &str) -> Option<(Self, Kind)> {
        let mut it = key.split('/');
        let (g, d) = (it.next()?, it.next()?);
        let (scene, engine, run, kind) = (it.next()?, it.next()?, it.next()?, it.next()?);
        if g != "gran" || d != "data" || it.next().is_some() {
            return None;
        }
        let kind = [
            Kind::RunStart,
            Kind::Snapshot,
            Kind::CollisionBatch,
            Kind::Status,
            Kind::RunEnd,
            Kind::Cells,
        ]
        .into_iter()
        .find(|k| k.as_str() == kind)?;
        let rk = Self {
            scene: Id::new("scene", scene).ok()?,
            engine: Id::new("engine", engine).ok()?,
            run: run.parse().ok()?,
        };
        Some((rk, kind))
    }
}

/// What a key is, by the grammar of the table in the module doc. Keys of no plane
/// (anything else a bus peer may put under `gran/`) are foreign: a listener counts and
/// names them, and never lets one size anything (a channel, a run).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Plane {
    /// `gran/data/<scene>/<engine>/<run>/<kind>`.
    Data(RunKey, Kind),
    /// A run end's acknowledgement: `gran/ack/<scene>/<engine>/<run>/<role>/<id>` or the
    /// analyzer's `gran/analysis/<scene>/<engine>/<run>/ack/<id>`.
    Ack(RunKey),
    /// A run's field map, `gran/analysis/<scene>/<engine>/<run>/map/<field>`.
    Map(RunKey),
    /// A group's result, `gran/analysis/<scene>/<engine>/<what>`.
    Analysis(Id, Id),
}

impl Plane {
    /// The plane of `key`; `None` for a foreign key.
    pub fn of(key: &str) -> Option<Self> {
        let c: Vec<&str> = key.split('/').collect();
        let run = |s: &str, e: &str, r: &str| -> Option<RunKey> {
            Some(RunKey {
                scene: Id::new("scene", s).ok()?,
                engine: Id::new("engine", e).ok()?,
                run: r.parse().ok()?,
            })
        };
        let id = |what, v: &str| Id::new(what, v).ok();
        match c.as_slice() {
            ["gran", "data", ..] => RunKey::parse_data(key).map(|(rk, k)| Self::Data(rk, k)),
            ["gran", "ack", s, e, r, role, i] => {
                id("role", role)?;
                id("id", i)?;
                run(s, e, r).map(Self::Ack)
            }
            ["gran", "analysis", s, e, r, "ack", i] => {
                id("id", i)?;
                run(s, e, r).map(Self::Ack)
            }
            ["gran", "analysis", s, e, r, "map", f] => {
                id("field", f)?;
                run(s, e, r).map(Self::Map)
            }
            ["gran", "analysis", s, e, w] => {
                id("what", w)?;
                Some(Self::Analysis(id("scene", s)?, id("engine", e)?))
            }
            _ => None,
        }
    }
}

/// Data of every run, optionally narrowed to one scene and/or engine.
pub fn data_filter(scene: Option<&Id>, engine: Option<&Id>) -> String {
    let s = scene.map_or("*", Id::as_str);
    let e = engine.map_or("*", Id::as_str);
    format!("gran/data/{s}/{e}/**")
}

/// Liveliness token of a node.
pub fn alive(role: &Id, id: &Id) -> String {
    format!("gran/alive/{role}/{id}")
}

/// Key expression of every liveliness token of `role`.
pub fn alive_of(role: &Id) -> String {
    format!("gran/alive/{role}/*")
}

/// Key of an analysis result.
pub fn analysis(scene: &Id, engine: &Id, what: &Id) -> String {
    format!("gran/analysis/{scene}/{engine}/{what}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(s: &str) -> Id {
        Id::new("test", s).expect("valid")
    }

    #[test]
    fn keys_round_trip_and_ids_are_checked() {
        let rk = RunKey {
            scene: id("paper-md-n0.05"),
            engine: id("md"),
            run: 3,
        };
        let k = rk.data(Kind::Snapshot);
        assert_eq!(k, "gran/data/paper-md-n0.05/md/3/snapshot");
        assert_eq!(RunKey::parse_data(&k), Some((rk.clone(), Kind::Snapshot)));
        assert_eq!(rk.meta(), "gran/meta/paper-md-n0.05/md/3");
        assert!(RunKey::parse_data("gran/analysis/a/md/3/snapshot").is_none());
        assert!(RunKey::parse_data("gran/data/a/md/x/snapshot").is_none());
        for bad in ["", "a/b", "a*", "$x", "q?", "#", "a b", "é", ".", ".."] {
            assert!(Id::new("scene", bad).is_err(), "{bad:?}");
        }
        assert_eq!(data_filter(None, Some(&id("dsmc"))), "gran/data/*/dsmc/**");
        assert_eq!(alive(&id("record"), &id("r1")), "gran/alive/record/r1");
        // Acknowledgements: the analyzer's on the analysis plane, each matched by acks().
        for (role, key) in [
            ("record", "gran/ack/paper-md-n0.05/md/3/record/r-1"),
            ("analyze", "gran/analysis/paper-md-n0.05/md/3/ack/r-1"),
        ] {
            let k = rk.ack(&id(role), &id("r-1"));
            assert_eq!(k, key);
            assert_eq!(RunKey::ack_role(&k), Some(role));
            // (That `acks()` matches them is checked where key expressions are: bus.)
        }
        assert_eq!(RunKey::ack_role("gran/analysis/a/md/3/summary"), None);
    }

    #[test]
    fn every_key_gran_node_puts_has_its_plane_and_others_none() {
        let rk = RunKey {
            scene: id("s"),
            engine: id("md"),
            run: 2,
        };
        assert_eq!(
            Plane::of(&rk.data(Kind::Cells)),
            Some(Plane::Data(rk.clone(), Kind::Cells))
        );
        for role in ["record", "analyze"] {
            let k = rk.ack(&id(role), &id("x-1"));
            assert_eq!(Plane::of(&k), Some(Plane::Ack(rk.clone())), "{k}");
        }
        assert_eq!(
            Plane::of(&rk.map(&id("density"))),
            Some(Plane::Map(rk.clone()))
        );
        let summary = analysis(&id("s"), &id("md"), &id("summary"));
        assert_eq!(
            Plane::of(&summary),
            Some(Plane::Analysis(id("s"), id("md")))
        );
        for foreign in [
            "gran/x/1",
            "gran",
            "other/data/s/md/0/snapshot",
            "gran/data/s/md/0/nonsense",
            "gran/data/s/md/0/snapshot/extra",
            "gran/ack/s/md/zero/record/r",
            "gran/analysis/s/md/0/map/a/b",
            "gran/analysis/s/md",
            "gran/meta/s/md/0",
            "gran/alive/record/r-1",
        ] {
            assert_eq!(Plane::of(foreign), None, "{foreign}");
        }
    }
}
