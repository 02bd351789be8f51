//! What a run's world holds besides the ground, the characters and the props: static shapes on
//! the world body (a table, a net), shapes fixed to the characters (a paddle in the hand),
//! and the props' surface (a light ball needs its own contact material,
//! [`sim_core::material`]). Set in [`crate::track::TrackOptions::scenery`]; the viewer draws
//! every model shape, so scenery shows without more code.

use sim_core::{ContactMaterial, ShapeKind, Transform};

use crate::anatomy::Part;

/// A static shape on the world body.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticShape {
    /// Geometry (not a plane: the ground is already there).
    pub kind: ShapeKind,
    /// Placement in the world frame.
    pub world_from_shape: Transform,
    /// Its own contact material; `None` uses the model's.
    pub material: Option<ContactMaterial>,
}

/// A shape fixed to one of a character's bodies (it adds no mass).
#[derive(Clone, Debug, PartialEq)]
pub struct HeldShape {
    /// The body it rides on, by part; a character without that part is an error.
    pub part: Part,
    /// Geometry (not a plane).
    pub kind: ShapeKind,
    /// Placement in that body's frame (for a hand: the mocap hand joint's frame).
    pub body_from_shape: Transform,
    /// Its own contact material; `None` uses the model's.
    pub material: Option<ContactMaterial>,
}

/// The props' surface and drag.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PropSurface {
    /// Contact material of every prop's sphere.
    pub material: ContactMaterial,
    /// Implicit damping of each prop's free joint, N·s/m on the linear and N·m·s/rad on the
    /// angular velocity.
    pub damping: f64,
}

/// Static shapes, held shapes and the props' surface of a run's world.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scenery {
    /// Shapes on the world body, in addition to the ground plane.
    pub statics: Vec<StaticShape>,
    /// Shapes fixed to every character of the world (the run's own and its companions', each
    /// right after its own shapes).
    pub held: Vec<HeldShape>,
    /// The props' material and damping; `None`: the model's contact and 0.02 N·s/m.
    pub prop_surface: Option<PropSurface>,
}

impl Scenery {
    /// Whether the scenery adds nothing.
    pub fn is_empty(&self) -> bool {
        self.statics.is_empty() && self.held.is_empty() && self.prop_surface.is_none()
    }
}
