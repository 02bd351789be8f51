//! Derived data, grouped by the pass that writes it. Allocated once per model; nothing in a
//! step allocates. Shapes: `nb` bodies (world included), `nv` velocity coordinates, `nc`
//! contact capacity.

use crate::contact::Contact;
use crate::model::Model;
use crate::spatial::{Force, Motion, SpatialInertia, SpatialTransform, Transform};
use crate::state::ContactAnchors;

/// Scratch and results of every pass. Fields are public to read; the passes overwrite them.
#[derive(Clone, Debug)]
pub struct Workspace {
    // --- kinematics.rs: positions ---
    /// `nb`: parent-from-body transform of each body (Plücker form).
    pub parent_from_body: Vec<SpatialTransform>,
    /// `nb`: world-from-body transform of each body (Plücker form).
    pub world_from_body_x: Vec<SpatialTransform>,
    /// `nb`: world-from-body transform of each body.
    pub world_from_body: Vec<Transform>,
    /// Centre of mass of these poses, world frame, m: filled on first use by `World::com`
    /// (controllers ask for it several times a step), emptied by every pose update.
    pub(crate) com: std::sync::OnceLock<glam::DVec3>,
    // --- kinematics.rs: velocities ---
    /// `nb`: spatial velocity of each body in body coordinates.
    pub body_velocity: Vec<Motion>,
    /// `nb`: velocity-product acceleration `v × (S q̇)` of each body, body coordinates.
    pub bias_acceleration: Vec<Motion>,
    /// Whether the two groups above match the state.
    pub kinematics_valid: bool,
    // --- contact.rs ---
    /// `≤ nc`: contacts found in the last step, with their forces.
    pub contacts: Vec<Contact>,
    /// `≤ nc`: anchors being built for the next state (swapped into `State`).
    pub next_anchors: ContactAnchors,
    /// Contacts dropped in the last step because the capacity was full.
    pub contacts_dropped: usize,
    /// `nb`: external spatial force on each body, world coordinates about the world origin
    /// (user forces plus contact forces), N·m and N.
    pub external_force: Vec<Force>,
    // --- integrate.rs: joint-space inputs to ABA ---
    /// `nv`: total joint torque given to ABA (explicit + PD + damping), N·m or N.
    pub joint_force: Vec<f64>,
    /// `nv`: diagonal added to the joint-space inertia (implicit PD and damping), kg·m².
    pub armature: Vec<f64>,
    // --- aba.rs ---
    /// `nb`: articulated-body inertia of each body, body coordinates.
    pub articulated_inertia: Vec<SpatialInertia>,
    /// `nb`: articulated bias force of each body, body coordinates.
    pub bias_force: Vec<Force>,
    /// `nv`: `U = IA S`, one column per degree of freedom.
    pub u_cols: Vec<Force>,
    /// `nb`: `D⁻¹` of each joint but the ball joints (top-left `nv×nv` block used).
    pub d_inv: Vec<[[f64; 6]; 6]>,
    /// `nb`: `D⁻¹` of each ball joint (3×3; its `d_inv` is not written).
    pub d_inv3: Vec<glam::DMat3>,
    /// `nv`: `u = τ − Sᵀ pA`.
    pub u: Vec<f64>,
    /// `nb`: spatial acceleration of each body, body coordinates, with gravity folded in
    /// (the base accelerates at `-g`).
    pub body_acceleration: Vec<Motion>,
    /// `nv`: joint accelerations (output of ABA), rad/s² or m/s².
    pub qacc: Vec<f64>,
    /// `nv`: joint force that realises the prescribed acceleration of kinematic joints (zero
    /// elsewhere), N·m or N.
    pub kinematic_force: Vec<f64>,
    // --- momentum.rs ---
    /// `nb`: momentum target of each free-floating tree, at its root's index (world
    /// coordinates about the origin).
    pub momentum_target: Vec<Force>,
    // --- rnea.rs / crba.rs (analysis passes, not used by the step) ---
    /// `nb`: body forces of RNEA, or composite inertias' products in CRBA.
    pub body_force: Vec<Force>,
    /// `nb`: composite-rigid-body inertias (each body with its subtree, body coordinates).
    pub composite_inertia: Vec<SpatialInertia>,
    /// Whether `composite_inertia` matches the poses (cleared by every pose update; the
    /// stance gains and the tracker's inertia diagonal share one pass a step).
    pub(crate) composites_valid: bool,
}

impl Workspace {
    /// Allocates every buffer for `model`.
    pub fn new(model: &Model) -> Self {
        let nb = model.body_count();
        let nv = model.nv();
        let nc = model.contact.capacity;
        Self {
            parent_from_body: vec![SpatialTransform::default(); nb],
            world_from_body_x: vec![SpatialTransform::default(); nb],
            world_from_body: vec![Transform::IDENTITY; nb],
            com: std::sync::OnceLock::new(),
            body_velocity: vec![Motion::ZERO; nb],
            bias_acceleration: vec![Motion::ZERO; nb],
            kinematics_valid: false,
            composites_valid: false,
            contacts: Vec::with_capacity(nc),
            next_anchors: ContactAnchors::with_capacity(nc),
            contacts_dropped: 0,
            external_force: vec![Force::ZERO; nb],
            joint_force: vec![0.0; nv],
            armature: vec![0.0; nv],
            articulated_inertia: vec![SpatialInertia::ZERO; nb],
            bias_force: vec![Force::ZERO; nb],
            u_cols: vec![Force::ZERO; nv],
            d_inv: vec![[[0.0; 6]; 6]; nb],
            d_inv3: vec![glam::DMat3::ZERO; nb],
            u: vec![0.0; nv],
            body_acceleration: vec![Motion::ZERO; nb],
            qacc: vec![0.0; nv],
            kinematic_force: vec![0.0; nv],
            momentum_target: vec![Force::ZERO; nb],
            body_force: vec![Force::ZERO; nb],
            composite_inertia: vec![SpatialInertia::ZERO; nb],
        }
    }
}
