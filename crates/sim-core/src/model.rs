//! The immutable model: bodies, joints, inertias, shapes, contact parameters (built by
//! [`crate::builder`]).

use glam::{DMat3, DVec3};

use crate::shape::Shape;
use crate::spatial::{Motion, SpatialInertia, Transform};

/// Index of a body in a [`Model`]; body 0 is the fixed world. The joint of body `i` (which
/// connects it to its parent) is also named by `BodyId(i)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct BodyId(pub u32);

impl BodyId {
    /// The fixed world body.
    pub const WORLD: BodyId = BodyId(0);

    /// The index as `usize`.
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// The kind of joint connecting a body to its parent.
///
/// Coordinates, per joint (all velocities in the **child body frame**):
///
/// | kind | q | v |
/// |---|---|---|
/// | `Free` | position of the body origin in the parent frame (3, m), then orientation quaternion `w, x, y, z` (4) | angular velocity (3, rad/s), then linear velocity of the body origin (3, m/s), both in body axes |
/// | `Ball` | quaternion `w, x, y, z` (4) | angular velocity in body axes (3, rad/s) |
/// | `Hinge` | angle (1, rad) | angular rate (1, rad/s) |
/// | `Fixed` | — | — |
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// Six degrees of freedom (a floating base).
    Free,
    /// Three rotational degrees of freedom about the joint origin.
    Ball,
    /// One rotation about `axis` (unit, joint frame = body frame).
    Hinge {
        /// Unit rotation axis in the joint frame.
        axis: DVec3,
    },
    /// No degrees of freedom: the body is welded to its parent.
    Fixed,
}

impl JointKind {
    /// Number of position coordinates.
    pub fn nq(&self) -> usize {
        match self {
            JointKind::Free => 7,
            JointKind::Ball => 4,
            JointKind::Hinge { .. } => 1,
            JointKind::Fixed => 0,
        }
    }

    /// Number of velocity coordinates (degrees of freedom).
    pub fn nv(&self) -> usize {
        match self {
            JointKind::Free => 6,
            JointKind::Ball => 3,
            JointKind::Hinge { .. } => 1,
            JointKind::Fixed => 0,
        }
    }

    /// Column `k` of the motion subspace `S` in body coordinates (constant for every kind).
    pub fn axis(&self, k: usize) -> Motion {
        let e = |i: usize| DVec3::AXES[i];
        match *self {
            JointKind::Free if k < 3 => Motion::new(e(k), DVec3::ZERO),
            JointKind::Free => Motion::new(DVec3::ZERO, e(k - 3)),
            JointKind::Ball => Motion::new(e(k), DVec3::ZERO),
            JointKind::Hinge { axis } => Motion::new(axis, DVec3::ZERO),
            JointKind::Fixed => Motion::ZERO,
        }
    }
}

/// A body with the joint that connects it to its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Name, for export and diagnostics.
    pub name: String,
    /// Parent body (`parent < self`); the world's parent is itself.
    pub parent: BodyId,
    /// Joint kind.
    pub joint: JointKind,
    /// Placement of the joint frame in the parent body frame. The body frame is the joint
    /// frame moved by the joint: `parent_from_body = parent_from_joint * joint_motion(q)`.
    pub parent_from_joint: Transform,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: DVec3,
    /// Rotational inertia about the centre of mass, body axes, kg·m².
    pub inertia: DMat3,
    /// Passive joint damping per degree of freedom, N·m·s/rad (N·s/m for free-joint
    /// translation), treated implicitly.
    pub damping: f64,
    /// First index of this joint's coordinates in `q`.
    pub q_offset: usize,
    /// First index of this joint's coordinates in `v`.
    pub v_offset: usize,
    /// The root body of the tree this body belongs to (a child of the world); the world's is 0.
    pub tree: BodyId,
}

impl Body {
    /// Number of position coordinates of the joint.
    pub fn nq(&self) -> usize {
        self.joint.nq()
    }

    /// Number of velocity coordinates of the joint.
    pub fn nv(&self) -> usize {
        self.joint.nv()
    }

    /// The body's spatial inertia about its origin in body coordinates.
    pub fn spatial_inertia(&self) -> SpatialInertia {
        SpatialInertia::rigid(self.mass, self.com, self.inertia)
    }
}

/// Definition of a body for [`crate::ModelBuilder::add_body`] (Box2D style: fields with defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct BodyDef {
    /// Name, for export and diagnostics.
    pub name: String,
    /// Parent body; must already exist.
    pub parent: BodyId,
    /// Joint kind.
    pub joint: JointKind,
    /// Placement of the joint frame in the parent body frame.
    pub parent_from_joint: Transform,
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: DVec3,
    /// Rotational inertia about the centre of mass, body axes, kg·m² (symmetric positive definite).
    pub inertia: DMat3,
    /// Passive joint damping per degree of freedom, N·m·s/rad.
    pub damping: f64,
}

impl Default for BodyDef {
    fn default() -> Self {
        Self {
            name: String::new(),
            parent: BodyId::WORLD,
            joint: JointKind::Free,
            parent_from_joint: Transform::IDENTITY,
            mass: 1.0,
            com: DVec3::ZERO,
            inertia: DMat3::from_diagonal(DVec3::splat(0.01)),
            damping: 0.0,
        }
    }
}

/// Penalty contact parameters, shared by every contact of a model.
///
/// The springs and dampers are explicit, so each contact point must satisfy, roughly,
/// `damping·dt / m_eff < 1` and `sqrt(stiffness / m_eff)·dt < 1`, where `m_eff` is the
/// effective mass the point feels (for a corner of a free box, about a third of its mass, shared
/// between the corners that touch). The defaults suit human-sized bodies (≥ ~1 kg per
/// touching body) at dt = 1 ms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactParams {
    /// Normal spring stiffness per contact point, N/m.
    pub stiffness: f64,
    /// Normal damping per contact point, N·s/m.
    pub damping: f64,
    /// Coulomb friction coefficient (dimensionless).
    pub friction: f64,
    /// Tangential (friction) spring stiffness per contact point, N/m.
    pub tangential_stiffness: f64,
    /// Tangential damping per contact point, N·s/m.
    pub tangential_damping: f64,
    /// Contacts allowed per step; extra contacts are dropped (and counted).
    pub capacity: usize,
    /// Whether non-adjacent bodies of the same tree collide with each other.
    pub self_collision: bool,
}

impl Default for ContactParams {
    fn default() -> Self {
        Self {
            stiffness: 5.0e4,
            damping: 200.0,
            friction: 0.9,
            tangential_stiffness: 2.0e4,
            tangential_damping: 100.0,
            capacity: 256,
            self_collision: false,
        }
    }
}

/// Why a model could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A parent index names a body that does not exist yet (bodies are added parents-first).
    #[error("body {body} ('{name}'): parent {parent} does not exist (add parents before children)")]
    UnknownParent {
        /// Index the body would get.
        body: usize,
        /// Its name.
        name: String,
        /// The parent index given.
        parent: usize,
    },
    /// Mass is not a positive finite number.
    #[error("body {body} ('{name}'): mass must be positive and finite, got {mass}")]
    BadMass {
        /// Body index.
        body: usize,
        /// Its name.
        name: String,
        /// The mass given, kg.
        mass: f64,
    },
    /// Rotational inertia is not symmetric positive definite.
    #[error("body {body} ('{name}'): inertia must be symmetric positive definite")]
    BadInertia {
        /// Body index.
        body: usize,
        /// Its name.
        name: String,
    },
    /// A hinge axis is not a unit vector.
    #[error("body {body} ('{name}'): hinge axis must be unit length, got {axis}")]
    AxisNotUnit {
        /// Body index.
        body: usize,
        /// Its name.
        name: String,
        /// The axis given.
        axis: DVec3,
    },
    /// A transform, centre of mass or damping is not finite, or a rotation is not unit.
    #[error("body {body} ('{name}'): {what} is not finite or not normalised")]
    BadValue {
        /// Body index.
        body: usize,
        /// Its name.
        name: String,
        /// Which value.
        what: &'static str,
    },
    /// A shape refers to a body that does not exist.
    #[error("shape {shape}: body {body} does not exist")]
    UnknownShapeBody {
        /// Shape index.
        shape: usize,
        /// The body index given.
        body: usize,
    },
    /// A shape has a non-positive or non-finite size, a non-unit rotation, or a material with
    /// a negative or non-finite field.
    #[error(
        "shape {shape}: sizes must be positive and finite, its rotation unit and its material finite and non-negative"
    )]
    BadShape {
        /// Shape index.
        shape: usize,
    },
    /// A plane is attached to a moving body.
    #[error("shape {shape}: planes may only be attached to the world body")]
    PlaneNotOnWorld {
        /// Shape index.
        shape: usize,
    },
    /// Contact parameters are negative, not finite, or the capacity is zero.
    #[error("contact parameters must be finite and non-negative, and the capacity positive")]
    BadContactParams,
}

/// A candidate collision pair of shapes, in canonical order (`a` has the higher shape rank;
/// the contact normal points from `b` to `a`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShapePair {
    /// Index of shape `a`.
    pub a: u32,
    /// Index of shape `b`, the reference shape.
    pub b: u32,
}

/// An immutable multibody model: bodies parents-first, shapes, collision pairs, gravity and
/// contact parameters. Build it with [`crate::ModelBuilder`].
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub(crate) bodies: Vec<Body>,
    pub(crate) inertias: Vec<SpatialInertia>,
    pub(crate) axes: Vec<Motion>,
    /// `nv`: `Some(j)` where the axis is the unit motion `e_j` (ball and free joints, hinges
    /// about a coordinate axis), so algorithms can pick components instead of multiplying.
    pub(crate) unit_axes: Vec<Option<u8>>,
    pub(crate) shapes: Vec<Shape>,
    pub(crate) pairs: Vec<ShapePair>,
    pub(crate) nq: usize,
    pub(crate) nv: usize,
    /// Gravity, m/s², world frame.
    pub gravity: DVec3,
    /// Contact parameters.
    pub contact: ContactParams,
}

impl Model {
    /// Number of bodies, including the world.
    pub fn body_count(&self) -> usize {
        self.bodies.len()
    }

    /// Body `i`. Panics if out of range (indices come from the model itself).
    pub fn body(&self, i: BodyId) -> &Body {
        &self.bodies[i.index()]
    }

    /// All bodies, parents-first, world first.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// Finds a body by name.
    pub fn body_by_name(&self, name: &str) -> Option<BodyId> {
        self.bodies
            .iter()
            .position(|b| b.name == name)
            .map(|i| BodyId(i as u32))
    }

    /// Spatial inertia of each body about its origin, body coordinates.
    pub fn inertias(&self) -> &[SpatialInertia] {
        &self.inertias
    }

    /// Motion-subspace columns of every degree of freedom (`nv`), body coordinates:
    /// `axes()[v_offset + k]` is column `k` of body's `S`.
    #[inline]
    pub fn axes(&self) -> &[Motion] {
        &self.axes
    }

    /// For each degree of freedom (`nv`), `Some(j)` when its axis is the unit spatial motion
    /// `e_j` (`j` in 0..6: angular x, y, z, then linear x, y, z).
    #[inline]
    pub fn unit_axes(&self) -> &[Option<u8>] {
        &self.unit_axes
    }

    /// All shapes.
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// Candidate collision pairs (filtered by tree, adjacency and group/mask at build time).
    pub fn pairs(&self) -> &[ShapePair] {
        &self.pairs
    }

    /// Number of position coordinates.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Number of velocity coordinates (degrees of freedom).
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// First index of body `i`'s joint in `q`.
    pub fn q_offset(&self, i: BodyId) -> usize {
        self.bodies[i.index()].q_offset
    }

    /// First index of body `i`'s joint in `v`.
    pub fn v_offset(&self, i: BodyId) -> usize {
        self.bodies[i.index()].v_offset
    }

    /// Total mass of the moving bodies, kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().skip(1).map(|b| b.mass).sum()
    }

    /// The neutral configuration: zero angles, identity quaternions, free joints at their
    /// placement (zero offset).
    pub fn neutral_q(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq];
        for b in &self.bodies[1..] {
            match b.joint {
                JointKind::Free => q[b.q_offset + 3] = 1.0,
                JointKind::Ball => q[b.q_offset] = 1.0,
                JointKind::Hinge { .. } | JointKind::Fixed => {}
            }
        }
        q
    }

    /// Whether bodies `a` and `b` are directly connected by a joint.
    pub fn adjacent(&self, a: BodyId, b: BodyId) -> bool {
        self.bodies[a.index()].parent == b || self.bodies[b.index()].parent == a
    }
}
