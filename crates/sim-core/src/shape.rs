//! Collision shapes and collision filters.

use glam::DVec3;

use crate::material::ContactMaterial;
use crate::model::BodyId;
use crate::spatial::Transform;

/// The geometry of a collision shape, in the shape's own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShapeKind {
    /// A sphere of the given radius (m) centred at the shape origin.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// A capsule along the shape's local **Y** axis: a segment from `-half_length` to
    /// `+half_length` swept by a sphere of `radius`.
    Capsule {
        /// Radius, m.
        radius: f64,
        /// Half the length of the inner segment, m (the total length is `2·(half_length + radius)`).
        half_length: f64,
    },
    /// A box centred at the shape origin with the given half extents along its local axes (m).
    Box {
        /// Half extents, m.
        half_extents: DVec3,
    },
    /// The half-space below the plane through the shape origin with normal along the shape's
    /// local **+Y**. Only allowed on the world body (body 0).
    Plane,
}

impl ShapeKind {
    /// Radius (m) of a sphere around the shape origin that contains the shape;
    /// `f64::INFINITY` for a plane.
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            ShapeKind::Sphere { radius } => radius,
            ShapeKind::Capsule {
                radius,
                half_length,
            } => radius + half_length,
            ShapeKind::Box { half_extents } => half_extents.length(),
            ShapeKind::Plane => f64::INFINITY,
        }
    }

    /// Ordering used to put each collision pair in a canonical order: the shape with the lower
    /// rank is the pair's reference shape `b` (the contact normal points from `b` to `a`).
    pub(crate) fn rank(&self) -> u8 {
        match self {
            ShapeKind::Plane => 0,
            ShapeKind::Box { .. } => 1,
            ShapeKind::Capsule { .. } => 2,
            ShapeKind::Sphere { .. } => 3,
        }
    }
}

/// Which shapes may touch: two shapes collide when `a.group & b.mask != 0` and
/// `b.group & a.mask != 0` (and they pass the tree and adjacency rules of the model).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CollisionFilter {
    /// Bits naming the groups this shape belongs to.
    pub group: u32,
    /// Bits naming the groups this shape collides with.
    pub mask: u32,
}

impl Default for CollisionFilter {
    fn default() -> Self {
        Self {
            group: 1,
            mask: u32::MAX,
        }
    }
}

impl CollisionFilter {
    /// Whether two filters allow a contact.
    pub fn allows(&self, other: &CollisionFilter) -> bool {
        self.group & other.mask != 0 && other.group & self.mask != 0
    }
}

/// A collision shape attached to a body.
#[derive(Clone, Debug, PartialEq)]
pub struct Shape {
    /// The body that carries the shape.
    pub body: BodyId,
    /// Geometry.
    pub kind: ShapeKind,
    /// Placement of the shape in its body's frame.
    pub body_from_shape: Transform,
    /// Collision filter.
    pub filter: CollisionFilter,
    /// The shape's own contact material; `None` uses the model's ([`crate::material`]).
    pub material: Option<ContactMaterial>,
}

/// Definition of a shape for [`crate::ModelBuilder::add_shape`] (Box2D style: fields with defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeDef {
    /// The body that carries the shape (`BodyId::WORLD` for static geometry).
    pub body: BodyId,
    /// Geometry.
    pub kind: ShapeKind,
    /// Placement of the shape in its body's frame.
    pub body_from_shape: Transform,
    /// Collision filter.
    pub filter: CollisionFilter,
    /// The shape's own contact material; `None` (the default) uses the model's
    /// ([`crate::material`]).
    pub material: Option<ContactMaterial>,
}

impl ShapeDef {
    /// A shape of `kind` on `body`, at the body origin, with the default filter.
    pub fn new(body: BodyId, kind: ShapeKind) -> Self {
        Self {
            body,
            kind,
            body_from_shape: Transform::IDENTITY,
            filter: CollisionFilter::default(),
            material: None,
        }
    }

    /// The same shape placed at `body_from_shape`.
    pub fn at(mut self, body_from_shape: Transform) -> Self {
        self.body_from_shape = body_from_shape;
        self
    }

    /// The same shape with its own contact material.
    pub fn with_material(mut self, material: ContactMaterial) -> Self {
        self.material = Some(material);
        self
    }
}
