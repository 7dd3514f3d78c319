//! The engine nodes: `gran-node md` and `gran-node dsmc`.
//!
//! Owns: running an engine on a scene's runs, publishing through an observer, and the
//! flags both share (`args`); the engines themselves (`crate::engine`) know nothing of
//! this.

pub mod args;
pub mod dsmc;
pub mod md;
