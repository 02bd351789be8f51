//! Articulated rigid-body dynamics with penalty contact: the simulation core of Puppetry.
//!
//! # Conventions
//!
//! - SI units: m, kg, s, rad, N, N·m.
//! - World frame: right-handed, **Y up**, gravity `-9.81 Y` by default.
//! - Scalars are `f64` (glam `DVec3`, `DQuat`, `DMat3`).
//! - Spatial vectors are (angular, linear).
//! - A transform named `a_from_b` maps b-coordinates to a-coordinates:
//!   `p_in_world = world_from_body * p_in_body`.
//! - Bodies are stored parents-first (`parent[i] < i`); body 0 is the fixed world.
//! - Quaternions in `q` are stored `w, x, y, z`. Joint velocities are in the child body's
//!   axes; a free joint's `v` is (angular, linear) of the body in body axes (see [`JointKind`]).
//!
//! # Contents
//!
//! | module | what |
//! |---|---|
//! | [`spatial`] | `Motion`, `Force`, `SpatialInertia`, `Transform`, `SpatialTransform` |
//! | [`model`] | `ModelBuilder` → immutable `Model`: bodies, joints, inertias, contact parameters |
//! | [`shape`] | collision shapes and filters |
//! | [`state`] | `State` (q, v, t, contact anchors) and its hash |
//! | [`workspace`] | `Workspace`: derived data grouped by pass |
//! | [`kinematics`] | forward kinematics and integration on the joint manifold |
//! | [`rnea`] | inverse dynamics |
//! | [`crba`] | joint-space inertia matrix |
//! | [`aba`] | forward dynamics, hybrid (kinematic joints) |
//! | [`jacobian`] | point, body and centre-of-mass Jacobians |
//! | [`com`] | centre of mass, momentum, energy |
//! | [`momentum`] | optional discrete momentum balance for free-floating trees |
//! | [`pd`] | stable PD servos, implicit damping, stability report |
//! | [`contact`] | penalty contact with anchored friction |
//! | [`world`] | `World`: inputs, `step`, queries |
//! | [`mjcf`] | MJCF export for cross-checks against MuJoCo |
//! | [`scenes`] | test scenes shared by tests, benchmarks and the viewer |
//!
//! # Using a world
//!
//! `World::new(model)`; each step fill [`World::tau_mut`], [`World::apply_force`],
//! [`World::set_pd`] / [`World::pd_mut`], [`World::set_kinematic`], then
//! [`World::step`]`(dt)`. Read [`World::world_from_body`], [`World::body_velocity`],
//! [`World::contacts`], [`World::com`], [`World::energy`], [`World::momentum`],
//! [`World::state_hash`]. [`World::set_q`] poses the model without stepping.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod aba;
pub mod com;
pub mod contact;
pub mod crba;
pub mod jacobian;
pub mod kinematics;
pub mod mjcf;
pub mod model;
pub mod momentum;
pub mod pd;
pub mod rnea;
pub mod scenes;
pub mod shape;
pub mod spatial;
pub mod state;
pub mod workspace;
pub mod world;

pub use contact::Contact;
pub use model::{
    Body, BodyDef, BodyId, ContactParams, JointKind, Model, ModelBuilder, ModelError, ShapePair,
};
pub use pd::{DofStability, PdTargets};
pub use shape::{CollisionFilter, Shape, ShapeDef, ShapeKind};
pub use spatial::{Force, Motion, SpatialInertia, SpatialTransform, Transform};
pub use state::{Anchor, ContactAnchors, ContactKey, State};
pub use workspace::Workspace;
pub use world::{World, WorldError};
