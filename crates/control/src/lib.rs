//! Characters built from mocap skeletons and the controllers that drive them: tracking, balance,
//! assists, reactions, state machines, actions, scenarios and metrics.
//!
//! This crate joins [`mocap`] and [`sim_core`]; neither of those depends on the other.
//!
//! # Tracking a clip
//!
//! A character is built from any skeleton ([`anatomy`] labels the joints, [`body_plan`] sizes
//! the bodies, [`character`] adds them to a sim-core model), and a [`track::TrackRun`] follows
//! the clip with inertia-scaled PD servos ([`tracking`]) toward a spline-fitted reference
//! ([`reference`](mod@reference)):
//!
//! ```
//! use control::track::{TrackOptions, TrackRun};
//!
//! let bvh = "HIERARCHY
//! ROOT Hips
//! {
//!   OFFSET 0 95 0
//!   CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
//!   JOINT Chest
//!   {
//!     OFFSET 0 40 0
//!     CHANNELS 3 Zrotation Xrotation Yrotation
//!     End Site
//!     {
//!       OFFSET 0 30 0
//!     }
//!   }
//! }
//! MOTION
//! Frames: 3
//! Frame Time: 0.1
//! 0 95 0 0 0 0 0 0 0
//! 0 95 0 0 0 0 10 0 0
//! 0 95 0 0 0 0 20 0 0
//! ";
//! let clip = mocap::parse_bvh(bvh, &mocap::BvhOptions::default()).expect("valid BVH");
//! let mut run = TrackRun::new(&clip.skeleton, &clip.clip, TrackOptions::default())
//!     .expect("a character");
//! for _ in 0..200 {
//!     run.step(); // 1 ms each
//! }
//! // Each body's world transform, for rendering.
//! let chest = run.world.world_from_body(run.character.body_id(1));
//! assert!(chest.translation.y > 0.5);
//! assert!(!run.metrics().non_finite);
//! ```

//! # Balance
//!
//! In full mode, [`track::TrackOptions::balance`] adds a balance term ([`balance`]): the
//! support polygon and stance of the feet ([`support`]), a desired centre of mass taken from
//! the mocap and normalised between the feet ([`com_target`]), and a PD on the COM realised as
//! stance-leg torques `τ = −Jᵀ F`.
//!
//! # Assists
//!
//! [`track::TrackOptions::hand_of_god`] pushes the pelvis toward the desired COM from outside
//! ([`hand_of_god`]) and [`track::TrackOptions::glue`] holds stance feet where they landed
//! ([`glue`]); both are off by default and their forces are reported in the metrics.
//! [`track::TrackOptions::markers`] adds marker springs ([`marker_springs`], after Zordan &
//! Horst 2003): landmarks on the bodies pulled toward the same landmarks on the reference, with
//! gains per unit mass and damping relative to the reference's motion. They can add to joint
//! tracking or, with [`track::TrackOptions::joint_tracking`] off, drive the character alone;
//! their forces count as assists in the metrics and are also reported on their own.
//! [`grab`] is the viewer's mouse spring: a point of a body pulled toward a target with a
//! capped, damped spring (the viewer gives its force to the run as a push).

//! # Markers
//!
//! [`marker_set`] binds optical marker names to body landmarks and [`marker_solve`] maps marker
//! trajectories ([`mocap::markers`]) onto a character with marker springs and resistive joint
//! damping (Zordan & Horst 2003), optionally with foot plants, on the subject's skeleton or
//! another for retargeting.
//!
//! # Continuous play and actions
//!
//! [`state_machine`] chains clips: states play a clip looping or once, transitions fire on
//! timers, clip ends, commands, impacts or losing balance and blend over a window with matched
//! root heading and position; [`track::TrackRun::play`] makes a run follow one. Example actions
//! come from a [`clip_library`] of clips annotated with key times ([`clip_keys`]); [`action`]
//! warps, interpolates and speeds them up or down and corrects them with [`ik`] offsets so the
//! effector reaches a target at the hit.

//! # Many characters
//!
//! [`crowd::Crowd`] steps independent runs in parallel on a rayon pool, and [`crowd::bench`]
//! times the full controller stack on the default character (`puppetry bench`);
//! [`lod::LodCrowd`] adds level of detail: characters nothing touches sleep (play the mocap
//! kinematically, at almost no cost) and are simulated from a touch until they settle
//! (`puppetry bench --lod`). [`mjcf`]
//! writes a character with its servos for MuJoCo (`puppetry export-mjcf`).
//!
//! # Two characters
//!
//! [`duel::Duel`] steps two runs in one world, so their bodies touch through contact
//! ([`track::TrackRun::seated`]); [`boxing`] is the sparring scenario built on it
//! (`puppetry scenario boxing`). [`dance`] tracks a dance full body with balance and traces the
//! normalised COM (`puppetry scenario dance`).
//!
//! # Table tennis
//!
//! [`table_tennis`] returns served balls with a paddle: a table and a net as static shapes and
//! a paddle held in the hand ([`scenery`], [`track::TrackOptions::scenery`]), a light ball with
//! its own contact material ([`sim_core::material`]), and a swing built per ball by the action
//! builder and aimed at a third of the far half (`puppetry scenario table-tennis`);
//! [`table_tennis::volley`] has two players rally (`--players 2`).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod action;
pub mod anatomy;
pub mod balance;
pub mod body_plan;
pub mod boxing;
pub mod character;
pub mod clearance;
pub mod clip_keys;
pub mod clip_library;
pub mod com_shift;
pub mod com_target;
pub mod crowd;
pub mod dance;
pub mod duel;
pub mod glue;
pub mod grab;
pub mod hand_of_god;
pub mod ik;
pub mod joint_map;
pub mod lod;
pub mod marker_fit;
pub mod marker_set;
pub mod marker_solve;
pub mod marker_springs;
pub mod mjcf;
pub mod reactions;
pub mod reference;
pub mod rng;
pub mod scenario;
pub mod scenery;
pub mod stabilizer;
pub mod stance_gains;
pub mod state_machine;
pub mod stepping;
pub mod stress;
pub mod support;
pub mod table_tennis;
pub mod track;
pub mod tracking;
pub mod tuning;

#[cfg(test)]
mod test_skeletons;

pub use character::{Character, CharacterError, CharacterParams};

pub use mocap;
pub use sim_core;
