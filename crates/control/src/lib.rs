//! Characters built from mocap skeletons and the controllers that drive them: tracking, balance,
//! assists, reactions, state machines, actions, scenarios and metrics.
//!
//! This crate joins [`mocap`] and [`sim_core`]; neither of those depends on the other.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod anatomy;
pub mod body_plan;
pub mod character;
pub mod joint_map;
pub mod reference;
pub mod track;
pub mod tracking;

pub use character::{Character, CharacterError, CharacterParams};

pub use mocap;
pub use sim_core;
