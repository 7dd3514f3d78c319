//! The bus: Zenoh, and only here.
//!
//! Owns: the transport flags and the session ([`transport`]), an engine run's publisher
//! with its byte-bounded queue, metadata queryable and liveliness token ([`publish`],
//! [`queue`]), the liveliness watches of the roles an engine waits for ([`roles`]) and
//! of the engines a listener follows ([`engines`]), the listening driver of the
//! recorder and the live analyzer ([`listen`]), and the watch of acknowledged run ends
//! that `submit` judges runs by ([`ends`]). Nothing outside this module names the
//! Zenoh crate: nodes hold a [`Session`] and call the functions here.

pub mod ends;
pub mod engines;
pub mod listen;
pub mod publish;
mod queue;
pub mod roles;
pub mod transport;

pub use roles::{Watch, wait_for_roles};
pub use transport::{BadConfig, Mode, TransportArgs};

use zenoh::Wait;

/// An open connection to the bus.
pub type Session = zenoh::Session;

/// Closes a session (what is queued is sent first); errors are of no use at the end.
pub fn close(session: &Session) {
    session.close().wait().ok();
}

/// The endpoints a session listens on (a router's, once it is up).
pub fn locators(session: &Session) -> Vec<String> {
    session
        .info()
        .locators()
        .wait()
        .iter()
        .map(ToString::to_string)
        .collect()
}

/// The id of a session, as text.
pub fn id(session: &Session) -> String {
    session.zid().to_string()
}

/// Puts an analysis result (JSON) on `key`, never dropped under congestion.
pub fn put_result(session: &Session, key: &str, json: String) -> anyhow::Result<()> {
    session
        .put(key, json)
        .congestion_control(zenoh::qos::CongestionControl::Block)
        .wait()
        .map_err(|e| anyhow::anyhow!("publishing on {key}: {e}"))
}

/// Whether two key expressions intersect (false if either is not one).
pub fn intersects(a: &str, b: &str) -> bool {
    use zenoh::key_expr::KeyExpr;
    match (KeyExpr::try_from(a), KeyExpr::try_from(b)) {
        (Ok(a), Ok(b)) => a.intersects(&b),
        _ => false,
    }
}

/// Zenoh's own log on stderr, when `RUST_LOG` asks for it (e.g. `RUST_LOG=zenoh=warn`).
pub fn init_log() {
    if let Ok(filter) = tracing_subscriber::EnvFilter::try_from_default_env() {
        tracing_subscriber::fmt()
            .with_env_filter(filter)
            .with_writer(std::io::stderr)
            .init();
    }
}

#[cfg(test)]
mod tests {
    use crate::protocol::keys::{Id, RunKey};

    #[test]
    fn every_acknowledgement_of_a_run_is_matched_by_its_ack_expressions() {
        let id = |s: &str| Id::new("test", s).expect("valid");
        let rk = RunKey {
            scene: id("paper-md-n0.05"),
            engine: id("md"),
            run: 3,
        };
        for role in ["record", "analyze"] {
            let k = rk.ack(&id(role), &id("r-1"));
            assert!(rk.acks().iter().any(|e| super::intersects(e, &k)), "{k}");
        }
        assert!(!super::intersects("gran/data/a/**", &rk.all_data()));
        assert!(super::intersects(
            "gran/data/paper-md-n0.05/**",
            &rk.all_data()
        ));
    }
}
