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
//! | [`model`] | immutable `Model`: bodies, joints, inertias, contact parameters |
//! | [`builder`] | `ModelBuilder`: validation, collision pairs |
//! | [`shape`] | collision shapes and filters |
//! | [`material`] | per-shape contact materials (spring, damper, friction; restitution) |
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
//! | [`ray`] | ray casts against the collision shapes (picking) |
//! | [`world`] | `World`: inputs, `step`, queries |
//! | [`health`] | the health check: non-finite state, runaway speeds and energy |
//! | [`mjcf`] | MJCF export for cross-checks against MuJoCo |
//! | [`scenes`] | test scenes shared by tests, benchmarks and the viewer |
//!
//! # Using a world
//!
//! ```
//! use sim_core::{scenes, BodyId, World};
//! use glam::DVec3;
//!
//! let scene = scenes::ragdoll(1.0).expect("built-in scene");
//! let mut world: World = scene.world();
//! let pelvis = BodyId(1);
//! for _ in 0..100 {
//!     world.tau_mut()[6] = 1.0; // explicit joint torque, cleared after the step
//!     world.apply_force(pelvis, world.world_from_body(pelvis).translation, DVec3::X).unwrap();
//!     world.step(1e-3);
//! }
//! assert!(world.state().t > 0.099);
//! let _ = (world.com(), world.energy(), world.momentum(), world.contacts(), world.state_hash());
//! ```
//!
//! API at a glance (names the control crate builds on):
//!
//! - Building: [`ModelBuilder::new`], [`ModelBuilder::add_body`]`(`[`BodyDef`]`)`,
//!   [`ModelBuilder::add_shape`]`(`[`ShapeDef`]`)`, [`ModelBuilder::contact`]`(`[`ContactParams`]`)`,
//!   [`ModelBuilder::gravity`], [`ModelBuilder::build`] → `Result<`[`Model`]`, `[`ModelError`]`>`.
//! - Model: [`Model::body`], [`Model::bodies`], [`Model::nq`], [`Model::nv`], [`Model::q_offset`],
//!   [`Model::v_offset`], [`Model::shapes`], [`Model::pairs`], [`Model::neutral_q`].
//! - Inputs for the next step: [`World::tau_mut`] (cleared after the step),
//!   [`World::apply_force`] / [`World::apply_torque`] (one step), [`World::set_pd`] /
//!   [`World::pd_mut`] (stable-PD targets and gains, persistent), [`World::set_kinematic`]
//!   (hybrid dynamics, one step).
//! - Stepping: [`World::step`] (allocation-free), [`World::set_momentum_projection`].
//! - State: [`World::state`], [`World::state_mut`], [`World::set_state`] (save, load, scrub);
//!   posing without stepping: [`World::set_q`], [`World::set_v`], [`World::update_kinematics`].
//! - Queries: [`World::world_from_body`], [`World::body_velocity`], [`World::point_velocity`],
//!   [`World::qacc`], [`World::contacts`], [`World::com`], [`World::com_velocity`],
//!   [`World::energy`], [`World::momentum`], [`World::state_hash`], [`World::mass_matrix`],
//!   [`World::stability_report`], [`World::workspace`].
//! - Algorithms on a [`Workspace`] (for tools and controllers): [`kinematics::update`],
//!   [`rnea::inverse_dynamics`], [`crba::mass_matrix`], [`aba::forward_dynamics`],
//!   [`jacobian::point_jacobian`], [`jacobian::body_jacobian`], [`jacobian::com_jacobian`],
//!   [`com::center_of_mass`], [`com::momentum`].
//!
//! # Step
//!
//! Semi-implicit Euler on the joint manifold: penalty contact forces at the current state,
//! joint forces (explicit `tau`, stable PD and implicit damping folded into ABA as a diagonal
//! armature, see [`pd`]), hybrid ABA, `v += dt·a`, `q ⊕= dt·v` (quaternions by the exponential
//! map), kinematics of the new state.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod aba;
pub mod builder;
pub mod com;
pub mod contact;
pub mod crba;
pub mod health;
pub mod jacobian;
pub mod kinematics;
pub mod material;
pub mod mjcf;
pub mod model;
pub mod momentum;
pub mod pd;
pub mod ray;
pub mod rnea;
pub mod scenes;
pub mod shape;
pub mod spatial;
pub mod state;
pub mod workspace;
pub mod world;

pub use builder::ModelBuilder;
pub use contact::Contact;
pub use health::{HealthIssue, HealthLimits};
pub use material::ContactMaterial;
pub use model::{Body, BodyDef, BodyId, ContactParams, JointKind, Model, ModelError, ShapePair};
pub use pd::{DofStability, PdTargets};
pub use ray::RayHit;
pub use shape::{CollisionFilter, Shape, ShapeDef, ShapeKind};
pub use spatial::{Force, Motion, SpatialInertia, SpatialTransform, Transform};
pub use state::{Anchor, ContactAnchors, ContactKey, State};
pub use workspace::Workspace;
pub use world::{World, WorldError};
