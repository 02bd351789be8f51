//! From a labelled skeleton to the bodies of a simulated character: which bones become bodies,
//! which merge into their parent, and each body's shape, mass and inertia.
//!
//! Frames: a body's frame is the rest frame of the skeleton joint it starts at (aligned with the
//! skeleton's world axes at rest), with its origin at that joint. Everything here is in that
//! frame, in metres and kilograms.
//!
//! Masses follow de Leva (1996), "Adjustments to Zatsiorsky-Seluyanov's segment inertia
//! parameters", J. Biomech. 29(9), table 4 (male): head and neck 6.94 %, trunk 43.46 % (upper
//! 15.96, middle 16.33, lower 11.17), upper arm 2.71, forearm 1.62, hand 0.61, thigh 14.16, shank
//! 4.33, foot 1.37. The neck takes 1.2 % of the head's share, each clavicle 0.5 % of the upper
//! trunk's; the middle trunk is split over the spine bodies by length. Inertias are those of the
//! body's collision shape filled uniformly with its mass.

use glam::{DMat3, DQuat, DVec3};
use mocap::Skeleton;

use crate::anatomy::{Part, Side};

/// Parameters of the body plan.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanParams {
    /// Total mass of the character, kg.
    pub total_mass_kg: f64,
    /// Spine, neck and unrecognised bones shorter than this merge into their parent body, m.
    pub merge_below_m: f64,
    /// Capsule radius as a fraction of the segment length, for limbs.
    pub limb_radius_ratio: f64,
    /// Use hinge joints (one DoF) for knees.
    pub hinge_knees: bool,
    /// Use hinge joints (one DoF) for elbows.
    pub hinge_elbows: bool,
    /// Per foot (left, right): the sole's up direction in the foot's body frame, when known
    /// from the motion (see [`crate::track::sole_directions`]); `None` takes the direction
    /// opposite the shin at rest.
    pub sole_up: [Option<DVec3>; 2],
}

impl Default for PlanParams {
    fn default() -> PlanParams {
        PlanParams {
            total_mass_kg: 70.0,
            merge_below_m: 0.04,
            limb_radius_ratio: 0.14,
            hinge_knees: false,
            hinge_elbows: false,
            sole_up: [None; 2],
        }
    }
}

/// Joint that connects a planned body to its parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlannedJoint {
    /// Six DoF: the character's root.
    Free,
    /// Three rotational DoF.
    Ball,
    /// One rotational DoF about a unit axis in the parent joint frame (= the body frame at rest).
    Hinge(DVec3),
}

/// A collision (and mass) shape in body coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlannedShape {
    /// A capsule around the segment from `a` to `b`, m.
    Capsule {
        /// One end of the axis.
        a: DVec3,
        /// The other end.
        b: DVec3,
        /// Radius.
        radius: f64,
    },
    /// A box with the given half extents, centred at `center`, rotated by `rotation`.
    Box {
        /// Centre in body coordinates.
        center: DVec3,
        /// Orientation of the box axes in body coordinates.
        rotation: DQuat,
        /// Half extents along the box's own axes.
        half_extents: DVec3,
    },
    /// A sphere.
    Sphere {
        /// Centre in body coordinates.
        center: DVec3,
        /// Radius.
        radius: f64,
    },
}

/// One body of the character.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedBody {
    /// Name of the skeleton joint it starts at.
    pub name: String,
    /// Body part.
    pub part: Part,
    /// Skeleton joint at which this body's joint sits.
    pub joint: usize,
    /// Parent body, `None` for the root.
    pub parent: Option<usize>,
    /// Skeleton joints between the parent body's joint (exclusive) and this body's joint
    /// (inclusive), top-down: their rotations compose into this body's joint rotation. For the
    /// root, the chain from the skeleton root down to the pelvis.
    pub chain: Vec<usize>,
    /// Rest position of this body's joint in the parent body's frame, m (root: in the world).
    pub joint_in_parent: DVec3,
    /// The joint connecting it to its parent.
    pub joint_kind: PlannedJoint,
    /// Collision shape.
    pub shape: PlannedShape,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in body coordinates, m.
    pub com: DVec3,
    /// Rotational inertia about the centre of mass, in body axes, kg·m².
    pub inertia: DMat3,
}

/// The bodies of a character and how skeleton joints map onto them.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyPlan {
    /// Bodies, parents first; body 0 is the root (pelvis).
    pub bodies: Vec<PlannedBody>,
    /// For every skeleton joint, the body it belongs to (its own or the one it merged into).
    pub body_of_joint: Vec<usize>,
    /// Rest position of every skeleton joint in the frame of the body it belongs to, m.
    pub joint_in_body: Vec<DVec3>,
}

/// Why a skeleton cannot become a character.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The skeleton has no joints.
    #[error("the skeleton has no joints")]
    Empty,
    /// The skeleton has several roots; a character is one tree.
    #[error("the skeleton has {0} roots; a character needs exactly one")]
    SeveralRoots(usize),
    /// The skeleton is too small to carry any mass.
    #[error("the skeleton's bones are all shorter than 1 mm")]
    Degenerate,
    /// A parameter is out of range.
    #[error("invalid parameter: {0}")]
    Param(&'static str),
}

fn de_leva_fraction(part: Part) -> f64 {
    match part {
        Part::Head => 0.0694 - 0.012,
        Part::Neck => 0.012,
        Part::Pelvis => 0.1117,
        Part::Spine => 0.1633,
        Part::Chest => 0.1596 - 0.01,
        Part::Clavicle(_) => 0.005,
        Part::UpperArm(_) => 0.0271,
        Part::Forearm(_) => 0.0162,
        Part::Hand(_) => 0.0061,
        Part::Thigh(_) => 0.1416,
        Part::Shin(_) => 0.0433,
        Part::Foot(_) => 0.0137,
        Part::Placeholder | Part::HipBone(_) | Part::Extremity | Part::Other => 0.0,
    }
}

/// Whether the joint starts a body of its own.
fn keeps_body(part: Part, bone_len: f64, is_root: bool, params: &PlanParams) -> bool {
    if is_root {
        return true;
    }
    match part {
        Part::Placeholder | Part::HipBone(_) | Part::Extremity => false,
        Part::Spine | Part::Neck | Part::Other => bone_len >= params.merge_below_m,
        _ => true,
    }
}

/// Plans the bodies of `skeleton`, labelled by `parts` (from [`crate::anatomy::label_joints`]).
pub fn plan_bodies(
    skeleton: &Skeleton,
    parts: &[Part],
    params: &PlanParams,
) -> Result<BodyPlan, PlanError> {
    if !(params.total_mass_kg > 0.0 && params.total_mass_kg.is_finite()) {
        return Err(PlanError::Param("total mass must be positive"));
    }
    if !(params.merge_below_m >= 0.0 && params.limb_radius_ratio > 0.0) {
        return Err(PlanError::Param(
            "merge threshold must be ≥ 0 and radius ratio > 0",
        ));
    }
    let n = skeleton.len();
    if n == 0 {
        return Err(PlanError::Empty);
    }
    let roots = skeleton
        .joints
        .iter()
        .filter(|j| j.parent.is_none())
        .count();
    if roots != 1 {
        return Err(PlanError::SeveralRoots(roots));
    }
    debug_assert_eq!(parts.len(), n);
    let children: Vec<Vec<usize>> = (0..n).map(|j| skeleton.children(j).collect()).collect();

    // The root body starts at the pelvis (or the skeleton root when there is no pelvis).
    let root_joint = parts.iter().position(|&p| p == Part::Pelvis).unwrap_or(0);
    let rest = skeleton.rest_positions();

    // Bone length of a joint: distance to its farthest child or end site.
    let bone_len = |j: usize| {
        let to_children = children[j]
            .iter()
            .map(|&c| skeleton.joints[c].offset.length());
        let end = skeleton.joints[j].end_site.map(|e| e.length());
        to_children.chain(end).fold(0.0, f64::max)
    };

    let mut bodies: Vec<PlannedBody> = Vec::new();
    let mut body_of_joint = vec![usize::MAX; n];
    let mut joint_in_body = vec![DVec3::ZERO; n];

    // Root chain: skeleton root down to the pelvis; placeholders fold into the root's pose.
    let mut root_chain = vec![root_joint];
    while let Some(p) = skeleton.joints[*root_chain.last().unwrap_or(&0)].parent {
        root_chain.push(p);
    }
    root_chain.reverse();
    bodies.push(PlannedBody {
        name: skeleton.joints[root_joint].name.clone(),
        part: parts[root_joint],
        joint: root_joint,
        parent: None,
        chain: root_chain.clone(),
        joint_in_parent: rest[root_joint],
        joint_kind: PlannedJoint::Free,
        shape: PlannedShape::Sphere {
            center: DVec3::ZERO,
            radius: 0.0,
        },
        mass: 0.0,
        com: DVec3::ZERO,
        inertia: DMat3::ZERO,
    });
    for &j in &root_chain {
        body_of_joint[j] = 0;
        joint_in_body[j] = rest[j] - rest[root_joint];
    }

    // Parents-first walk. Joints above the pelvis that are not on the root chain (rare: a
    // placeholder root with other branches) attach to the root body too.
    for j in 0..n {
        if body_of_joint[j] != usize::MAX {
            continue;
        }
        let Some(parent) = skeleton.joints[j].parent else {
            continue;
        };
        let host = body_of_joint[parent];
        debug_assert!(host != usize::MAX, "parents come first");
        if keeps_body(parts[j], bone_len(j), false, params) {
            // Chain of merged joints from the host's joint down to j.
            let mut chain = vec![j];
            let mut k = parent;
            while bodies[host].joint != k && body_of_joint[k] == host && !root_chain.contains(&k) {
                chain.push(k);
                match skeleton.joints[k].parent {
                    Some(p) => k = p,
                    None => break,
                }
            }
            chain.reverse();
            let idx = bodies.len();
            bodies.push(PlannedBody {
                name: skeleton.joints[j].name.clone(),
                part: parts[j],
                joint: j,
                parent: Some(host),
                chain,
                joint_in_parent: joint_in_body[parent] + skeleton.joints[j].offset,
                joint_kind: PlannedJoint::Ball,
                shape: PlannedShape::Sphere {
                    center: DVec3::ZERO,
                    radius: 0.0,
                },
                mass: 0.0,
                com: DVec3::ZERO,
                inertia: DMat3::ZERO,
            });
            body_of_joint[j] = idx;
            joint_in_body[j] = DVec3::ZERO;
        } else {
            body_of_joint[j] = host;
            joint_in_body[j] = joint_in_body[parent] + skeleton.joints[j].offset;
        }
    }

    // Shapes: each body spans the points of its own joints and its children's joints.
    let height = {
        let (lo, hi) = rest.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        });
        (hi - lo).max(bone_extent(skeleton))
    };
    if height < 1e-3 {
        return Err(PlanError::Degenerate);
    }
    let trunk_radius = trunk_radius(parts, &rest).unwrap_or(0.09 * height);
    for b in 0..bodies.len() {
        let shape = body_shape(
            skeleton,
            &bodies,
            b,
            &body_of_joint,
            &joint_in_body,
            params,
            trunk_radius,
        );
        bodies[b].shape = shape;
    }

    // Hinges.
    for b in 0..bodies.len() {
        let axis = match bodies[b].part {
            Part::Shin(side) if params.hinge_knees => Some(hinge_axis(&bodies, b, side, true)),
            Part::Forearm(side) if params.hinge_elbows => Some(hinge_axis(&bodies, b, side, false)),
            _ => None,
        };
        if let Some(axis) = axis {
            bodies[b].joint_kind = PlannedJoint::Hinge(axis);
        }
    }

    assign_masses(&mut bodies, params.total_mass_kg);
    Ok(BodyPlan {
        bodies,
        body_of_joint,
        joint_in_body,
    })
}

/// Longest root-to-leaf path length: a height estimate for skeletons whose rest pose is not
/// upright.
fn bone_extent(skeleton: &Skeleton) -> f64 {
    let mut depth = vec![0.0; skeleton.len()];
    let mut best: f64 = 0.0;
    for (i, j) in skeleton.joints.iter().enumerate() {
        let d = j.parent.map_or(0.0, |p| depth[p]) + j.offset.length();
        depth[i] = d;
        best = best.max(d + j.end_site.map_or(0.0, |e| e.length()));
    }
    best * 0.5
}

/// Half the distance between the hips, as the trunk's radius.
fn trunk_radius(parts: &[Part], rest: &[DVec3]) -> Option<f64> {
    let thigh = |side| parts.iter().position(|&p| p == Part::Thigh(side));
    let (l, r) = (thigh(Side::Left)?, thigh(Side::Right)?);
    let d = (rest[l] - rest[r]).length();
    (d > 1e-3).then_some(0.55 * d)
}

fn body_shape(
    skeleton: &Skeleton,
    bodies: &[PlannedBody],
    b: usize,
    body_of_joint: &[usize],
    joint_in_body: &[DVec3],
    params: &PlanParams,
    trunk_radius: f64,
) -> PlannedShape {
    let body = &bodies[b];
    // Points the body spans: its merged joints and their end sites, and its child bodies' joints.
    let mut points: Vec<DVec3> = vec![DVec3::ZERO];
    for (j, joint) in skeleton.joints.iter().enumerate() {
        if body_of_joint[j] == b {
            points.push(joint_in_body[j]);
            if let Some(e) = joint.end_site {
                points.push(joint_in_body[j] + e);
            }
        }
    }
    let child = |pred: &dyn Fn(Part) -> bool| {
        bodies
            .iter()
            .find(|c| c.parent == Some(b) && pred(c.part))
            .map(|c| c.joint_in_parent)
    };
    points.extend(
        bodies
            .iter()
            .filter(|c| c.parent == Some(b))
            .map(|c| c.joint_in_parent),
    );
    let far = points
        .iter()
        .copied()
        .max_by(|a, c| a.length().total_cmp(&c.length()))
        .unwrap_or(DVec3::ZERO);
    let capsule = |tip: DVec3, r: f64| {
        let (a, c) = shrink_segment(DVec3::ZERO, tip, r);
        PlannedShape::Capsule { a, b: c, radius: r }
    };
    let thighs = (
        child(&|p| p == Part::Thigh(Side::Left)),
        child(&|p| p == Part::Thigh(Side::Right)),
    );
    match (body.part, thighs) {
        (Part::Foot(side), _) => {
            let up = params.sole_up[match side {
                Side::Left => 0,
                Side::Right => 1,
            }];
            foot_box(skeleton, body, &points, up)
        }
        (Part::Pelvis, (Some(l), Some(r))) => {
            // Across the hips, halfway between the pelvis joint and the hip joints.
            let radius = 0.8 * trunk_radius;
            let (a, c) = (l * 0.5, r * 0.5);
            let (a, c) = shrink_segment(a, c, radius);
            PlannedShape::Capsule { a, b: c, radius }
        }
        (Part::Pelvis | Part::Spine | Part::Chest, _) => {
            // Along the spine, toward the next trunk or neck body.
            let tip = child(&|p| matches!(p, Part::Spine | Part::Chest | Part::Neck | Part::Head))
                .unwrap_or(far);
            let r = if body.part == Part::Chest {
                trunk_radius
            } else {
                0.8 * trunk_radius
            };
            capsule(tip, r)
        }
        (Part::Head, _) => {
            let len = far.length();
            let r = (0.5 * len).clamp(0.06, 0.12);
            let up = if len > 1e-6 {
                far / len
            } else {
                body.joint_in_parent.normalize_or(DVec3::Y)
            };
            PlannedShape::Sphere {
                center: up * r,
                radius: r,
            }
        }
        (Part::Hand(_), _) => {
            let dir = far.normalize_or(body.joint_in_parent.normalize_or(DVec3::X));
            let tip = dir * far.length().max(0.08);
            capsule(
                tip,
                (params.limb_radius_ratio * tip.length()).clamp(0.02, 0.045),
            )
        }
        _ => {
            let tip = bodies
                .iter()
                .find(|c| c.parent == Some(b))
                .map(|c| c.joint_in_parent)
                .unwrap_or(far);
            let l = tip.length();
            if l < 1e-4 {
                return PlannedShape::Sphere {
                    center: DVec3::ZERO,
                    radius: 0.02,
                };
            }
            capsule(tip, (params.limb_radius_ratio * l).max(0.015))
        }
    }
}

/// Pulls the ends of a segment in by `r` (so the capsule's round caps end at the joints), but
/// never past the middle.
fn shrink_segment(a: DVec3, b: DVec3, r: f64) -> (DVec3, DVec3) {
    let d = b - a;
    let l = d.length();
    if l < 1e-9 {
        return (a, b);
    }
    let s = (r / l).min(0.45);
    (a + d * s, b - d * s)
}

/// A box from the heel to the toe tip, its sole below the ankle, aligned with the foot bone and
/// with "up" `sole_up` when given, else opposite the shin (so it works on skeletons whose rest
/// pose is not upright).
fn foot_box(
    skeleton: &Skeleton,
    body: &PlannedBody,
    points: &[DVec3],
    sole_up: Option<DVec3>,
) -> PlannedShape {
    let tip = points
        .iter()
        .copied()
        .max_by(|a, c| a.length().total_cmp(&c.length()))
        .unwrap_or(DVec3::ZERO);
    // Shin direction: this foot's joint offset (from the knee) in the rest frame.
    let shin = skeleton.joints[body.joint].offset;
    let down = shin.normalize_or(DVec3::NEG_Y);
    let up = sole_up.and_then(|u| u.try_normalize()).unwrap_or(-down);
    let fwd_raw = tip - up * tip.dot(up);
    let fwd = fwd_raw.normalize_or(up.any_orthonormal_vector());
    let side = up.cross(fwd).normalize_or(DVec3::X);
    let along = tip.dot(fwd).max(0.08);
    let drop = (-tip.dot(up)).max(0.0);
    let height = (drop + 0.025).clamp(0.04, 0.12);
    // The farthest point may be the ball of the foot (a toe joint without an end site): the
    // foot is at least 0.3 of the leg (thigh plus shin; a foot is about 0.152 of the stature
    // and a leg 0.53, Drillis & Contini 1966), since the length of the sole is the room the
    // centre of pressure has to balance in.
    let knee = skeleton.joints[body.joint].parent;
    let leg = shin.length() + knee.map_or(0.0, |k| skeleton.joints[k].offset.length());
    let length = (along * 1.3).max(0.3 * leg);
    let width = (0.38 * length).clamp(0.06, 0.12);
    // Heel a quarter of the length behind the ankle; sole `height` below the ankle.
    let center = fwd * (0.25 * length) - up * (height * 0.5);
    let rotation = DQuat::from_mat3(&DMat3::from_cols(side, up, fwd));
    PlannedShape::Box {
        center,
        rotation,
        half_extents: DVec3::new(0.5 * width, 0.5 * height, 0.5 * length),
    }
}

/// Hinge axis: perpendicular to the limb plane. Knees bend about the lateral axis found from the
/// foot's forward direction; elbows about the lateral axis of the body (the cross product of
/// the forearm and the trunk's up direction).
fn hinge_axis(bodies: &[PlannedBody], b: usize, side: Side, knee: bool) -> DVec3 {
    let limb = bodies
        .iter()
        .find(|c| c.parent == Some(b))
        .map(|c| c.joint_in_parent);
    let shank = limb.unwrap_or(DVec3::NEG_Y).normalize_or(DVec3::NEG_Y);
    if knee {
        // Forward: the foot body's box axis.
        let fwd = bodies
            .iter()
            .find(|c| c.parent == Some(b))
            .and_then(|f| match f.shape {
                PlannedShape::Box { rotation, .. } => Some(rotation * DVec3::Z),
                _ => None,
            })
            .unwrap_or(DVec3::Z);
        shank.cross(fwd).normalize_or(DVec3::X)
    } else {
        let up = DVec3::Y;
        let axis = shank.cross(up).normalize_or(DVec3::Z);
        match side {
            Side::Left => axis,
            Side::Right => -axis,
        }
    }
}

/// Distributes `total` over the bodies by de Leva fractions (spine share by length), and fills
/// in COM and inertia from each body's shape. Bodies with no share (unrecognised skeletons) get
/// mass by shape volume.
fn assign_masses(bodies: &mut [PlannedBody], total: f64) {
    let spine_len: f64 = bodies
        .iter()
        .filter(|b| b.part == Part::Spine)
        .map(|b| shape_length(&b.shape))
        .sum();
    let mut fractions: Vec<f64> = bodies
        .iter()
        .map(|b| match b.part {
            Part::Spine if spine_len > 0.0 => {
                de_leva_fraction(Part::Spine) * shape_length(&b.shape) / spine_len
            }
            Part::Neck => {
                let necks = bodies
                    .iter()
                    .filter(|c| c.part == Part::Neck)
                    .count()
                    .max(1);
                de_leva_fraction(Part::Neck) / necks as f64
            }
            p => de_leva_fraction(p),
        })
        .collect();
    // Shares of missing parts (no spine bodies, no neck, ...) go to the shapes by volume.
    let covered: f64 = fractions.iter().sum();
    let volumes: Vec<f64> = bodies.iter().map(|b| shape_volume(&b.shape)).collect();
    let free_volume: f64 = bodies
        .iter()
        .zip(&volumes)
        .zip(&fractions)
        .filter(|&(_, &f)| f == 0.0)
        .map(|((_, &v), _)| v)
        .sum();
    let rest = (1.0 - covered).max(0.0);
    if free_volume > 0.0 {
        for (f, &v) in fractions.iter_mut().zip(&volumes) {
            if *f == 0.0 {
                *f = rest * v / free_volume;
            }
        }
    }
    let sum: f64 = fractions.iter().sum();
    for (body, f) in bodies.iter_mut().zip(fractions) {
        let mass = (total * f / sum).max(1e-3 * total / 100.0);
        let (com, inertia) = shape_mass_properties(&body.shape, mass);
        body.mass = mass;
        body.com = com;
        body.inertia = inertia;
    }
}

fn shape_length(s: &PlannedShape) -> f64 {
    match *s {
        PlannedShape::Capsule { a, b, radius } => (b - a).length() + 2.0 * radius,
        PlannedShape::Box { half_extents, .. } => 2.0 * half_extents.max_element(),
        PlannedShape::Sphere { radius, .. } => 2.0 * radius,
    }
}

fn shape_volume(s: &PlannedShape) -> f64 {
    use std::f64::consts::PI;
    match *s {
        PlannedShape::Capsule { a, b, radius } => {
            PI * radius * radius * ((b - a).length() + 4.0 / 3.0 * radius)
        }
        PlannedShape::Box {
            half_extents: h, ..
        } => 8.0 * h.x * h.y * h.z,
        PlannedShape::Sphere { radius, .. } => 4.0 / 3.0 * PI * radius.powi(3),
    }
}

/// Centre of mass and inertia about it (body axes) of a solid shape of the given mass.
pub fn shape_mass_properties(s: &PlannedShape, mass: f64) -> (DVec3, DMat3) {
    use std::f64::consts::PI;
    match *s {
        PlannedShape::Sphere { center, radius } => {
            let r = radius.max(1e-3);
            (
                center,
                DMat3::from_diagonal(DVec3::splat(0.4 * mass * r * r)),
            )
        }
        PlannedShape::Box {
            center,
            rotation,
            half_extents: h,
        } => {
            let k = mass / 3.0;
            let d = DVec3::new(
                k * (h.y * h.y + h.z * h.z),
                k * (h.x * h.x + h.z * h.z),
                k * (h.x * h.x + h.y * h.y),
            );
            let r = DMat3::from_quat(rotation);
            (center, r * DMat3::from_diagonal(d) * r.transpose())
        }
        PlannedShape::Capsule { a, b, radius: r } => {
            // Cylinder of height h plus two hemispheres, split by volume (standard result, e.g.
            // the capsule inertia used by PhysX and Bullet).
            let axis = b - a;
            let h = axis.length();
            let vc = PI * r * r * h;
            let vs = 4.0 / 3.0 * PI * r.powi(3);
            let mc = mass * vc / (vc + vs);
            let ms = mass - mc;
            let along = mc * r * r / 2.0 + ms * 2.0 * r * r / 5.0;
            let across = mc * (r * r / 4.0 + h * h / 12.0)
                + ms * (2.0 * r * r / 5.0 + h * h / 4.0 + 3.0 * h * r / 8.0);
            let u = axis.normalize_or(DVec3::Y);
            let rot = DMat3::from_quat(DQuat::from_rotation_arc(DVec3::Y, u));
            let local = DMat3::from_diagonal(DVec3::new(across, along, across));
            ((a + b) * 0.5, rot * local * rot.transpose())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anatomy::{Overrides, label_joints};
    use mocap::Joint;

    fn humanoid() -> Skeleton {
        let rows: &[(&str, &str, [f64; 3])] = &[
            ("Hips", "", [0.0, 0.95, 0.0]),
            ("LHipJoint", "Hips", [0.08, -0.05, 0.0]),
            ("LeftHip", "LHipJoint", [0.02, -0.05, 0.0]),
            ("LeftKnee", "LeftHip", [0.0, -0.42, 0.0]),
            ("LeftAnkle", "LeftKnee", [0.0, -0.40, 0.0]),
            ("LeftToe", "LeftAnkle", [0.0, -0.04, 0.13]),
            ("RHipJoint", "Hips", [-0.08, -0.05, 0.0]),
            ("RightHip", "RHipJoint", [-0.02, -0.05, 0.0]),
            ("RightKnee", "RightHip", [0.0, -0.42, 0.0]),
            ("RightAnkle", "RightKnee", [0.0, -0.40, 0.0]),
            ("RightToe", "RightAnkle", [0.0, -0.04, 0.13]),
            ("lowerback", "Hips", [0.0, 0.1, 0.0]),
            ("Chest", "lowerback", [0.0, 0.12, 0.0]),
            ("Chest2", "Chest", [0.0, 0.12, 0.0]),
            ("Neck", "Chest2", [0.0, 0.18, 0.0]),
            ("Head", "Neck", [0.0, 0.08, 0.0]),
            ("LeftCollar", "Chest2", [0.03, 0.14, 0.0]),
            ("LeftShoulder", "LeftCollar", [0.15, 0.0, 0.0]),
            ("LeftElbow", "LeftShoulder", [0.28, 0.0, 0.0]),
            ("LeftWrist", "LeftElbow", [0.25, 0.0, 0.0]),
            ("LFingers", "LeftWrist", [0.03, 0.0, 0.0]),
            ("LFingerTip", "LFingers", [0.03, 0.0, 0.0]),
            ("RightCollar", "Chest2", [-0.03, 0.14, 0.0]),
            ("RightShoulder", "RightCollar", [-0.15, 0.0, 0.0]),
            ("RightElbow", "RightShoulder", [-0.28, 0.0, 0.0]),
            ("RightWrist", "RightElbow", [-0.25, 0.0, 0.0]),
        ];
        let s = crate::test_skeletons::from_rows(rows, 1);
        crate::test_skeletons::with_end_site(s, "Head", [0.0, 0.18, 0.0])
    }

    fn plan(params: &PlanParams) -> (Skeleton, BodyPlan) {
        let s = humanoid();
        let parts = label_joints(&s, &Overrides::default());
        let p = plan_bodies(&s, &parts, params).expect("humanoid plans");
        (s, p)
    }

    #[test]
    fn masses_sum_to_the_total_and_fingers_merge_into_the_hand() {
        let (s, p) = plan(&PlanParams::default());
        let total: f64 = p.bodies.iter().map(|b| b.mass).sum();
        assert!((total - 70.0).abs() < 1e-9, "{total}");
        let hand = p.body_of_joint[s.find("LeftWrist").expect("wrist")];
        assert_eq!(p.body_of_joint[s.find("LFingerTip").expect("tip")], hand);
        assert_eq!(p.bodies[hand].part, Part::Hand(Side::Left));
        // Hip bones merge into the pelvis; the thigh's joint sits at the hip joint.
        let thigh = p.body_of_joint[s.find("LeftHip").expect("thigh")];
        assert_eq!(p.bodies[thigh].parent, Some(0));
        assert!((p.bodies[thigh].joint_in_parent - DVec3::new(0.1, -0.1, 0.0)).length() < 1e-12);
        assert_eq!(p.bodies[thigh].chain.len(), 2, "LHipJoint then LeftHip");
        // Body count: pelvis, 3 spine/chest, neck, head, 2×(clavicle, upper, fore, hand), 2×(thigh, shin, foot).
        assert_eq!(
            p.bodies.len(),
            1 + 3 + 2 + 8 + 6,
            "{:?}",
            p.bodies.iter().map(|b| &b.name).collect::<Vec<_>>()
        );
        let thigh_mass = p.bodies[thigh].mass;
        assert!((thigh_mass - 0.1416 * 70.0).abs() < 1e-9);
        for b in &p.bodies {
            let d = b.inertia.to_cols_array();
            assert!(
                d[0] > 0.0 && d[4] > 0.0 && d[8] > 0.0,
                "{} has a positive inertia",
                b.name
            );
        }
    }

    #[test]
    fn foot_box_sole_is_below_the_ankle_and_points_forward() {
        let (s, p) = plan(&PlanParams::default());
        let foot = p.body_of_joint[s.find("LeftAnkle").expect("ankle")];
        let PlannedShape::Box {
            center,
            rotation,
            half_extents,
        } = p.bodies[foot].shape
        else {
            panic!("feet are boxes");
        };
        let sole = center.y - half_extents.y;
        assert!(sole < -0.03 && sole > -0.13, "sole at {sole}");
        let fwd = rotation * DVec3::Z;
        assert!(fwd.z > 0.99, "{fwd}");
        assert!(
            center.z + half_extents.z > 0.12,
            "the box reaches the toe tip"
        );
    }

    #[test]
    fn hinge_knees_bend_about_the_lateral_axis() {
        let params = PlanParams {
            hinge_knees: true,
            hinge_elbows: true,
            ..PlanParams::default()
        };
        let (s, p) = plan(&params);
        let shin = p.body_of_joint[s.find("LeftKnee").expect("knee")];
        let PlannedJoint::Hinge(axis) = p.bodies[shin].joint_kind else {
            panic!("knee is a hinge");
        };
        assert!(axis.x.abs() > 0.99, "{axis}");
        let fore = p.body_of_joint[s.find("LeftElbow").expect("elbow")];
        assert!(matches!(p.bodies[fore].joint_kind, PlannedJoint::Hinge(_)));
    }

    #[test]
    fn capsule_inertia_matches_a_long_rod_limit() {
        // A very thin capsule of length L about its middle: I = m L² / 12.
        let s = PlannedShape::Capsule {
            a: DVec3::ZERO,
            b: DVec3::new(0.0, 1.0, 0.0),
            radius: 1e-4,
        };
        let (com, i) = shape_mass_properties(&s, 2.0);
        assert!((com.y - 0.5).abs() < 1e-12);
        // The caps add mass at the ends: a relative excess of about 4r/(3L) / 2.
        assert!((i.x_axis.x - 2.0 / 12.0).abs() < 1e-4, "{}", i.x_axis.x);
        assert!(i.y_axis.y < 1e-6);
    }

    #[test]
    fn several_roots_and_empty_skeletons_are_errors() {
        let mut s = humanoid();
        s.joints.push(Joint {
            name: "x".into(),
            parent: None,
            offset: DVec3::ZERO,
            channels: vec![],
            end_site: None,
        });
        let parts = label_joints(&s, &Overrides::default());
        assert_eq!(
            plan_bodies(&s, &parts, &PlanParams::default()),
            Err(PlanError::SeveralRoots(2))
        );
        let e = Skeleton {
            joints: vec![],
            source_unit_m: 1.0,
        };
        assert_eq!(
            plan_bodies(&e, &[], &PlanParams::default()),
            Err(PlanError::Empty)
        );
    }
}
