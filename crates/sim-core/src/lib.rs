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

#![forbid(unsafe_code)]
#![warn(missing_docs)]
