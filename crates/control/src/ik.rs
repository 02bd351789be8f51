//! Inverse kinematics on a mocap pose: an analytic two-bone solver for arms and legs with a
//! swivel (pole) choice, damped least squares for longer chains, and the offsets
//! `Δ = θ_ik ⊖ θ_ref` that action editing blends into a clip.
//!
//! Two-bone: the law of cosines sets the middle joint's bend for the root–target distance, a
//! shortest-arc rotation of the root joint then points the limb at the target, and a rotation
//! about the root–target axis places the middle joint (the swivel). Damped least squares:
//! Wampler (1986), Buss (2004, "Introduction to inverse kinematics with Jacobian transpose,
//! pseudoinverse and damped least squares methods", §5): `Δθ = Jᵀ (J Jᵀ + λ² I)⁻¹ e`.
//!
//! Poses are a skeleton's local joint rotations and translations (as in a [`mocap::Clip`]
//! frame or a [`mocap::Pose`]); the solvers change the rotations of the chain's joints only.
//! Offsets are rotation vectors in each joint's local frame, applied on the right:
//! `θ = θ_ref · exp(w Δ)`, so `w = 1` gives the IK pose and `w = 0` the reference.

use glam::{DMat3, DQuat, DVec3};
use mocap::Skeleton;

use crate::anatomy::{Overrides, Part, Side, label_joints};

/// Lengths below this are degenerate (a zero-length bone, a target on the root), m.
const DEGENERATE_M: f64 = 1e-9;

/// A limb of two bones: the root joint (shoulder, hip), the middle joint (elbow, knee) and the
/// joint carrying the effector (wrist, ankle) with the effector point in its frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBoneChain {
    /// The root joint (mocap joint index).
    pub root: usize,
    /// The middle joint; a descendant of `root`.
    pub mid: usize,
    /// The joint the effector rides on; a descendant of `mid` (or `mid` itself).
    pub end: usize,
    /// The effector point in `end`'s frame, m.
    pub tip: DVec3,
}

impl TwoBoneChain {
    /// The arm of `side`: upper arm, forearm, and the middle of the hand bone (halfway to the
    /// hand's end site, or its first child; the wrist when it has neither).
    pub fn arm(skeleton: &Skeleton, side: Side) -> Option<TwoBoneChain> {
        Self::limb(
            skeleton,
            Part::UpperArm(side),
            Part::Forearm(side),
            Part::Hand(side),
        )
    }

    /// The leg of `side`: thigh, shin, and the ankle (the foot joint).
    pub fn leg(skeleton: &Skeleton, side: Side) -> Option<TwoBoneChain> {
        let mut c = Self::limb(
            skeleton,
            Part::Thigh(side),
            Part::Shin(side),
            Part::Foot(side),
        )?;
        c.tip = DVec3::ZERO;
        Some(c)
    }

    fn limb(skeleton: &Skeleton, root: Part, mid: Part, end: Part) -> Option<TwoBoneChain> {
        let parts = label_joints(skeleton, &Overrides::default());
        let find = |p: Part| parts.iter().position(|&q| q == p);
        let (root, mid, end) = (find(root)?, find(mid)?, find(end)?);
        if !(is_ancestor(skeleton, root, mid) && is_ancestor(skeleton, mid, end)) {
            return None;
        }
        let joint = &skeleton.joints[end];
        let tip = joint
            .end_site
            .or_else(|| {
                skeleton
                    .children(end)
                    .next()
                    .map(|c| skeleton.joints[c].offset)
            })
            .map_or(DVec3::ZERO, |o| 0.5 * o);
        Some(TwoBoneChain {
            root,
            mid,
            end,
            tip,
        })
    }
}

/// Where the middle joint (elbow, knee) goes around the root–target axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Swivel {
    /// As close to the current bend plane as the shortest-arc rotation leaves it.
    Keep,
    /// Toward a pole point (world frame, m): the middle joint ends in the half plane through
    /// the root–target axis that holds the pole.
    Pole(DVec3),
    /// Rotated by this angle about the root–target axis from where `Keep` would put it, rad.
    Angle(f64),
}

/// What a solve achieved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkReport {
    /// Distance from the effector to the target after the solve, m (infinite for a target
    /// that is not finite; the pose is then unchanged).
    pub error_m: f64,
    /// Whether the target was within the chain's reach.
    pub reachable: bool,
}

/// World positions and orientations of every joint (forward kinematics of one pose).
pub fn world_pose(
    skeleton: &Skeleton,
    rotations: &[DQuat],
    translations: &[DVec3],
    positions: &mut Vec<DVec3>,
    orientations: &mut Vec<DQuat>,
) {
    positions.clear();
    orientations.clear();
    for (j, joint) in skeleton.joints.iter().enumerate() {
        let r = rotations.get(j).copied().unwrap_or(DQuat::IDENTITY);
        let t = translations.get(j).copied().unwrap_or(joint.offset);
        let (p, o) = match joint.parent {
            Some(parent) if parent < j => {
                let po = orientations[parent];
                (positions[parent] + po * t, (po * r).normalize())
            }
            _ => (t, r.normalize()),
        };
        positions.push(p);
        orientations.push(o);
    }
}

fn is_ancestor(skeleton: &Skeleton, a: usize, mut b: usize) -> bool {
    if a >= skeleton.len() || b >= skeleton.len() {
        return false;
    }
    loop {
        if a == b {
            return true;
        }
        match skeleton.joints[b].parent {
            Some(p) if p < b => b = p,
            _ => return false,
        }
    }
}

/// Turns joint `j` by the world rotation `r` (about the joint): `L ← P⁻¹ r P L` with `P` the
/// parent's world orientation.
fn turn(skeleton: &Skeleton, orientations: &[DQuat], rotations: &mut [DQuat], j: usize, r: DQuat) {
    let parent = skeleton.joints[j]
        .parent
        .map_or(DQuat::IDENTITY, |p| orientations[p]);
    rotations[j] = (parent.inverse() * r * parent * rotations[j]).normalize();
}

/// Turns joint `j` of the pose (`rotations`, `translations`) by the world rotation `r` about
/// the joint: its children follow. Nothing for a joint the skeleton lacks.
pub fn turn_in_world(
    skeleton: &Skeleton,
    rotations: &mut [DQuat],
    translations: &[DVec3],
    j: usize,
    r: DQuat,
) {
    if j >= skeleton.len() || rotations.len() != skeleton.len() || !r.is_finite() {
        return;
    }
    let (mut positions, mut orientations) = (Vec::new(), Vec::new());
    world_pose(
        skeleton,
        rotations,
        translations,
        &mut positions,
        &mut orientations,
    );
    turn(skeleton, &orientations, rotations, j, r.normalize());
}

fn effector(c: &TwoBoneChain, positions: &[DVec3], orientations: &[DQuat]) -> DVec3 {
    positions[c.end] + orientations[c.end] * c.tip
}

/// Moves the effector of `chain` to `target` (world frame, m) by turning the chain's root and
/// middle joints in `rotations`; out of reach, the limb points at the target, as straight (or
/// as folded) as it goes. The pose is left unchanged for a non-finite target, a chain that
/// does not fit the skeleton, or bones of zero length.
pub fn solve_two_bone(
    skeleton: &Skeleton,
    chain: &TwoBoneChain,
    rotations: &mut [DQuat],
    translations: &[DVec3],
    target: DVec3,
    swivel: Swivel,
) -> IkReport {
    let mut positions = Vec::with_capacity(skeleton.len());
    let mut orientations = Vec::with_capacity(skeleton.len());
    let fits = rotations.len() == skeleton.len()
        && is_ancestor(skeleton, chain.root, chain.mid)
        && is_ancestor(skeleton, chain.mid, chain.end)
        && chain.root != chain.mid
        && chain.tip.is_finite();
    let swivel_finite = match swivel {
        Swivel::Keep => true,
        Swivel::Pole(p) => p.is_finite(),
        Swivel::Angle(a) => a.is_finite(),
    };
    if !fits || !target.is_finite() || !swivel_finite {
        return IkReport {
            error_m: f64::INFINITY,
            reachable: false,
        };
    }
    world_pose(
        skeleton,
        rotations,
        translations,
        &mut positions,
        &mut orientations,
    );
    let a = positions[chain.root];
    let b = positions[chain.mid];
    let c = effector(chain, &positions, &orientations);
    let (l1, l2) = ((b - a).length(), (c - b).length());
    let reach = target - a;
    let d_target = reach.length();
    let reachable = d_target <= l1 + l2 && d_target >= (l1 - l2).abs();
    if l1 < DEGENERATE_M || l2 < DEGENERATE_M {
        return IkReport {
            error_m: (c - target).length(),
            reachable,
        };
    }

    // 1. The bend: the interior angle at the middle joint that puts the effector at the
    //    target's distance from the root (law of cosines).
    let d = d_target.clamp((l1 - l2).abs(), l1 + l2);
    let cos_want = ((l1 * l1 + l2 * l2 - d * d) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
    let (u, v) = (a - b, c - b);
    let have = u.angle_between(v);
    let mut axis = u.cross(v);
    if axis.length() < DEGENERATE_M * l1 * l2 {
        // Straight (or folded) limb: bend toward the pole when there is one, else about any
        // axis across the bone.
        let hint = match swivel {
            Swivel::Pole(p) => u.cross(p - b),
            _ => DVec3::ZERO,
        };
        axis = if hint.length() > DEGENERATE_M {
            hint
        } else {
            u.any_orthonormal_vector()
        };
    }
    // Turning v about u × v by a positive angle moves it away from u: opens the joint.
    let bend = DQuat::from_axis_angle(axis.normalize(), cos_want.acos() - have);
    turn(skeleton, &orientations, rotations, chain.mid, bend);
    world_pose(
        skeleton,
        rotations,
        translations,
        &mut positions,
        &mut orientations,
    );

    // 2. Aim: the shortest arc from the root–effector line to the root–target line.
    let c = effector(chain, &positions, &orientations);
    let (from, to) = ((c - a).normalize_or_zero(), reach.normalize_or_zero());
    let aim = if from == DVec3::ZERO || to == DVec3::ZERO {
        DQuat::IDENTITY
    } else if from.dot(to) < -1.0 + 1e-12 {
        DQuat::from_axis_angle(from.any_orthonormal_vector(), std::f64::consts::PI)
    } else {
        DQuat::from_rotation_arc(from, to)
    };

    // 3. Swivel about the root–target axis.
    let k = if to == DVec3::ZERO { from } else { to };
    let angle = match swivel {
        Swivel::Keep => 0.0,
        Swivel::Angle(phi) => phi,
        Swivel::Pole(p) => {
            let elbow = aim * (b - a);
            let e = elbow - k * elbow.dot(k);
            let f = (p - a) - k * (p - a).dot(k);
            if e.length() < DEGENERATE_M || f.length() < DEGENERATE_M {
                0.0
            } else {
                e.cross(f).dot(k).atan2(e.dot(f))
            }
        }
    };
    let swing = if k == DVec3::ZERO {
        DQuat::IDENTITY
    } else {
        DQuat::from_axis_angle(k, angle)
    };
    turn(skeleton, &orientations, rotations, chain.root, swing * aim);
    world_pose(
        skeleton,
        rotations,
        translations,
        &mut positions,
        &mut orientations,
    );
    IkReport {
        error_m: (effector(chain, &positions, &orientations) - target).length(),
        reachable,
    }
}

/// Settings of the damped least-squares solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DlsParams {
    /// Iterations at most.
    pub iterations: usize,
    /// Damping λ, m: larger is steadier near singular poses and slower to converge.
    pub damping_m: f64,
    /// Stop once the effector is this close to the target, m.
    pub tolerance_m: f64,
    /// Largest rotation of one joint in one iteration, rad.
    pub max_step_rad: f64,
}

impl Default for DlsParams {
    fn default() -> DlsParams {
        DlsParams {
            iterations: 200,
            damping_m: 0.05,
            tolerance_m: 1e-4,
            max_step_rad: 0.2,
        }
    }
}

/// Moves the point `tip` (in the frame of joint `end`) toward `target` (world, m) by turning the
/// ball joints `joints` (ancestors of `end`, or `end` itself) by damped least squares. Out of
/// reach it settles where the effector is closest. The pose is unchanged for a non-finite
/// target, tip or parameters, or joints that are not on `end`'s chain.
pub fn solve_dls(
    skeleton: &Skeleton,
    joints: &[usize],
    end: usize,
    tip: DVec3,
    rotations: &mut [DQuat],
    translations: &[DVec3],
    target: DVec3,
    params: &DlsParams,
) -> IkReport {
    let fits = rotations.len() == skeleton.len()
        && !joints.is_empty()
        && joints.iter().all(|&j| is_ancestor(skeleton, j, end));
    let finite = target.is_finite()
        && tip.is_finite()
        && params.damping_m.is_finite()
        && params.tolerance_m.is_finite()
        && params.max_step_rad.is_finite();
    if !fits || !finite {
        return IkReport {
            error_m: f64::INFINITY,
            reachable: false,
        };
    }
    let mut positions = Vec::with_capacity(skeleton.len());
    let mut orientations = Vec::with_capacity(skeleton.len());
    world_pose(
        skeleton,
        rotations,
        translations,
        &mut positions,
        &mut orientations,
    );
    // Reach: the chain from its first joint, straightened.
    let first = joints
        .iter()
        .copied()
        .min_by_key(|&j| depth(skeleton, j))
        .unwrap_or(end);
    let mut reach = (positions[end] + orientations[end] * tip - positions[end]).length();
    let mut j = end;
    while j != first {
        reach += skeleton.joints[j].offset.length();
        match skeleton.joints[j].parent {
            Some(p) => j = p,
            None => break,
        }
    }
    let reachable = (target - positions[first]).length() <= reach;
    let lambda2 = params.damping_m.max(0.0).powi(2);
    let mut steps = vec![DVec3::ZERO; joints.len()];
    for _ in 0..params.iterations {
        let p = positions[end] + orientations[end] * tip;
        let e = target - p;
        if e.length() <= params.tolerance_m.max(0.0) {
            break;
        }
        // J maps world rotation vectors of the joints to the effector's velocity:
        // column block i is −[p − x_i]×, so J Jᵀ = Σ_i −[r_i]×² (3×3).
        let mut jjt = DMat3::from_diagonal(DVec3::splat(lambda2));
        for &j in joints {
            let r = p - positions[j];
            jjt += DMat3::from_diagonal(DVec3::splat(r.length_squared()))
                - DMat3::from_cols(r * r.x, r * r.y, r * r.z);
        }
        if jjt.determinant().abs() < 1e-18 {
            break;
        }
        let y = jjt.inverse() * e;
        // Δθ_i = J_iᵀ y = r_i × y.
        for (k, &j) in joints.iter().enumerate() {
            let w = (p - positions[j]).cross(y);
            steps[k] = w.clamp_length_max(params.max_step_rad);
        }
        // Turn the joints from the end up, so each turn uses its parent's orientation before
        // the iteration changed anything above it.
        let mut order: Vec<usize> = (0..joints.len()).collect();
        order.sort_by_key(|&k| std::cmp::Reverse(depth(skeleton, joints[k])));
        for k in order {
            let w = steps[k];
            if w.length() > 0.0 {
                turn(
                    skeleton,
                    &orientations,
                    rotations,
                    joints[k],
                    DQuat::from_scaled_axis(w),
                );
            }
        }
        world_pose(
            skeleton,
            rotations,
            translations,
            &mut positions,
            &mut orientations,
        );
    }
    IkReport {
        error_m: (positions[end] + orientations[end] * tip - target).length(),
        reachable,
    }
}

fn depth(skeleton: &Skeleton, mut j: usize) -> usize {
    let mut d = 0;
    while let Some(p) = skeleton.joints.get(j).and_then(|jt| jt.parent) {
        if p >= j {
            break;
        }
        j = p;
        d += 1;
    }
    d
}

/// Offsets from a reference pose to a solved one: `Δ_j = log(θ_ref,j⁻¹ θ_ik,j)`, a rotation
/// vector in joint `j`'s frame (rad), zero where the two agree. Sizes follow the shorter input.
pub fn offsets(reference: &[DQuat], solved: &[DQuat], out: &mut Vec<DVec3>) {
    out.clear();
    out.extend(reference.iter().zip(solved).map(|(r, s)| {
        let d = r.inverse() * *s;
        // The shorter way round: q and −q are the same rotation.
        let d = if d.w < 0.0 { -d } else { d };
        let v = d.normalize().to_scaled_axis();
        if v.is_finite() { v } else { DVec3::ZERO }
    }));
}

/// Applies offsets with weight `weight` (0 leaves `rotations`, 1 gives the solved pose):
/// `θ_j ← θ_j · exp(weight Δ_j)`. Non-finite weights apply nothing.
pub fn apply_offsets(rotations: &mut [DQuat], offsets: &[DVec3], weight: f64) {
    if !weight.is_finite() {
        return;
    }
    for (r, d) in rotations.iter_mut().zip(offsets) {
        *r = (*r * DQuat::from_scaled_axis(weight * *d)).normalize();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_skeletons::{from_rows, with_end_site};

    /// 1 mm: the reach the issue asks of IK.
    const REACH_M: f64 = 1e-3;

    /// A humanoid; the right shoulder joint (RightArm, 6) is at (−0.2, 1.55, 0).
    fn body() -> Skeleton {
        let s = from_rows(
            &[
                ("Hips", "", [0.0, 1.0, 0.0]),
                ("Spine", "Hips", [0.0, 0.2, 0.0]),
                ("Chest", "Spine", [0.0, 0.25, 0.0]),
                ("Neck", "Chest", [0.0, 0.15, 0.0]),
                ("Head", "Neck", [0.0, 0.1, 0.0]),
                ("RightShoulder", "Chest", [-0.05, 0.1, 0.0]),
                ("RightArm", "RightShoulder", [-0.15, 0.0, 0.0]),
                ("RightForeArm", "RightArm", [-0.28, 0.0, 0.0]),
                ("RightHand", "RightForeArm", [-0.25, 0.0, 0.0]),
                ("LeftShoulder", "Chest", [0.05, 0.1, 0.0]),
                ("LeftArm", "LeftShoulder", [0.15, 0.0, 0.0]),
                ("LeftForeArm", "LeftArm", [0.28, 0.0, 0.0]),
                ("LeftHand", "LeftForeArm", [0.25, 0.0, 0.0]),
                ("LeftUpLeg", "Hips", [0.1, -0.05, 0.0]),
                ("LeftLeg", "LeftUpLeg", [0.0, -0.42, 0.0]),
                ("LeftFoot", "LeftLeg", [0.0, -0.41, 0.0]),
                ("RightUpLeg", "Hips", [-0.1, -0.05, 0.0]),
                ("RightLeg", "RightUpLeg", [0.0, -0.42, 0.0]),
                ("RightFoot", "RightLeg", [0.0, -0.41, 0.0]),
            ],
            1,
        );
        let s = with_end_site(s, "Head", [0.0, 0.2, 0.0]);
        let s = with_end_site(s, "LeftHand", [0.18, 0.0, 0.0]);
        with_end_site(s, "RightHand", [-0.18, 0.0, 0.0])
    }

    fn rest(s: &Skeleton) -> (Vec<DQuat>, Vec<DVec3>) {
        (
            vec![DQuat::IDENTITY; s.len()],
            s.joints.iter().map(|j| j.offset).collect(),
        )
    }

    fn tip_of(s: &Skeleton, c: &TwoBoneChain, r: &[DQuat], t: &[DVec3]) -> (DVec3, DVec3) {
        let (mut p, mut o) = (Vec::new(), Vec::new());
        world_pose(s, r, t, &mut p, &mut o);
        (effector(c, &p, &o), p[c.mid])
    }

    /// Deterministic points in a ball (a small LCG; no dependency).
    fn points(n: usize, radius: f64) -> Vec<DVec3> {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut out = Vec::new();
        while out.len() < n {
            let p = DVec3::new(next(), next(), next());
            if p.length() <= 1.0 {
                out.push(p * radius);
            }
        }
        out
    }

    #[test]
    fn the_arm_chain_is_found_with_the_middle_of_the_hand_as_tip() {
        let s = body();
        let c = TwoBoneChain::arm(&s, Side::Right).expect("right arm");
        assert_eq!((c.root, c.mid, c.end), (6, 7, 8));
        assert!((c.tip - DVec3::new(-0.09, 0.0, 0.0)).length() < 1e-12);
        assert_eq!(TwoBoneChain::arm(&s, Side::Left).map(|c| c.mid), Some(11));
        let leg = TwoBoneChain::leg(&s, Side::Left).expect("left leg");
        assert_eq!((leg.root, leg.mid, leg.end), (13, 14, 15));
    }

    #[test]
    fn two_bone_reaches_reachable_targets_within_1_mm_with_every_swivel() {
        let s = body();
        let c = TwoBoneChain::arm(&s, Side::Right).expect("arm");
        let (r0, t) = rest(&s);
        let (mut pos, mut ori) = (Vec::new(), Vec::new());
        world_pose(&s, &r0, &t, &mut pos, &mut ori);
        let shoulder = pos[c.root];
        let (l1, l2): (f64, f64) = (0.28, 0.25 + 0.09);
        let mut worst: f64 = 0.0;
        for p in points(300, 1.0) {
            // Scale into the reachable shell |l1 − l2| < d < l1 + l2.
            let (lo, hi) = ((l1 - l2).abs() + 1e-4, l1 + l2 - 1e-4);
            let d = lo + p.length() * (hi - lo);
            let target = shoulder + p.normalize_or(DVec3::X) * d;
            for swivel in [
                Swivel::Keep,
                Swivel::Angle(0.7),
                Swivel::Pole(shoulder + DVec3::new(0.0, -1.0, -0.3)),
            ] {
                let mut r = r0.clone();
                let rep = solve_two_bone(&s, &c, &mut r, &t, target, swivel);
                assert!(rep.reachable, "{target} at {d}");
                let (tip, _) = tip_of(&s, &c, &r, &t);
                worst = worst.max((tip - target).length());
                assert!((tip - target).length() < REACH_M, "{swivel:?} {target}");
                assert!((rep.error_m - (tip - target).length()).abs() < 1e-12);
                // Only the arm's two joints turn.
                for j in (0..s.len()).filter(|&j| j != c.root && j != c.mid) {
                    assert_eq!(r[j], r0[j], "joint {j}");
                }
            }
        }
        assert!(worst < 1e-9, "analytic: {worst}");
    }

    #[test]
    fn the_pole_puts_the_elbow_on_its_side() {
        let s = body();
        let c = TwoBoneChain::arm(&s, Side::Right).expect("arm");
        let (r0, t) = rest(&s);
        let (mut pos, mut ori) = (Vec::new(), Vec::new());
        world_pose(&s, &r0, &t, &mut pos, &mut ori);
        let shoulder = pos[c.root];
        let target = shoulder + DVec3::new(0.0, 0.0, 0.45);
        for pole_dir in [DVec3::NEG_Y, DVec3::X, DVec3::NEG_X, DVec3::Y] {
            let mut r = r0.clone();
            let rep = solve_two_bone(
                &s,
                &c,
                &mut r,
                &t,
                target,
                Swivel::Pole(shoulder + pole_dir),
            );
            assert!(rep.error_m < REACH_M);
            let (_, elbow) = tip_of(&s, &c, &r, &t);
            let off = elbow - shoulder;
            let across = off - DVec3::Z * off.z;
            assert!(
                across.normalize().dot(pole_dir) > 0.999,
                "pole {pole_dir}: elbow offset {across}"
            );
        }
    }

    #[test]
    fn unreachable_targets_clamp_to_a_straight_limb_pointing_at_them() {
        let s = body();
        let c = TwoBoneChain::arm(&s, Side::Right).expect("arm");
        let (r0, t) = rest(&s);
        let (mut pos, mut ori) = (Vec::new(), Vec::new());
        world_pose(&s, &r0, &t, &mut pos, &mut ori);
        let shoulder = pos[c.root];
        let reach = 0.28 + 0.34;
        for dir in [
            DVec3::Z,
            DVec3::new(1.0, -1.0, 0.5).normalize(),
            DVec3::NEG_X,
        ] {
            let target = shoulder + dir * 2.0;
            let mut r = r0.clone();
            let rep = solve_two_bone(&s, &c, &mut r, &t, target, Swivel::Keep);
            assert!(!rep.reachable);
            let (tip, _) = tip_of(&s, &c, &r, &t);
            assert!(
                (tip - (shoulder + dir * reach)).length() < REACH_M,
                "{dir}: {tip}"
            );
            assert!((rep.error_m - (2.0 - reach)).abs() < REACH_M);
        }
        // Closer than |l1 − l2|: folded, pointing at it.
        let target = shoulder + DVec3::new(0.0, -0.01, 0.02);
        let mut r = r0.clone();
        let rep = solve_two_bone(&s, &c, &mut r, &t, target, Swivel::Keep);
        assert!(!rep.reachable);
        assert!(
            (rep.error_m - (0.06 - 0.0224)).abs() < REACH_M,
            "{}",
            rep.error_m
        );
    }

    #[test]
    fn degenerate_inputs_leave_a_finite_pose() {
        let s = body();
        let c = TwoBoneChain::arm(&s, Side::Right).expect("arm");
        let (r0, t) = rest(&s);
        let (mut pos, mut ori) = (Vec::new(), Vec::new());
        world_pose(&s, &r0, &t, &mut pos, &mut ori);
        let shoulder = pos[c.root];
        let cases = [
            (shoulder, Swivel::Keep),
            (DVec3::NAN, Swivel::Keep),
            (DVec3::INFINITY, Swivel::Keep),
            (shoulder + DVec3::X, Swivel::Pole(DVec3::NAN)),
            (shoulder + DVec3::X, Swivel::Angle(f64::INFINITY)),
            // The straight rest arm asked to bend, pole on the bone's line.
            (
                shoulder + DVec3::new(-0.3, 0.0, 0.0),
                Swivel::Pole(shoulder),
            ),
            (shoulder + DVec3::new(-0.3, 0.0, 0.0), Swivel::Keep),
        ];
        for (target, swivel) in cases {
            let mut r = r0.clone();
            let rep = solve_two_bone(&s, &c, &mut r, &t, target, swivel);
            assert!(
                r.iter().all(|q| q.is_finite() && q.is_normalized()),
                "{target}"
            );
            let swivel_ok = match swivel {
                Swivel::Keep => true,
                Swivel::Pole(p) => p.is_finite(),
                Swivel::Angle(a) => a.is_finite(),
            };
            // Finite input gives a finite answer; non-finite input is refused (infinite error).
            assert_eq!(rep.error_m.is_finite(), target.is_finite() && swivel_ok);
        }
        // The straight arm bends to reach a point inside its reach.
        let mut r = r0.clone();
        let target = shoulder + DVec3::new(-0.3, 0.0, 0.0);
        assert!(solve_two_bone(&s, &c, &mut r, &t, target, Swivel::Keep).error_m < REACH_M);
        // Chains that do not fit, short rotation slices and zero-length bones change nothing.
        let bad = TwoBoneChain {
            root: 8,
            mid: 7,
            end: 6,
            tip: DVec3::ZERO,
        };
        let mut r = r0.clone();
        assert!(
            solve_two_bone(&s, &bad, &mut r, &t, DVec3::ONE, Swivel::Keep)
                .error_m
                .is_infinite()
        );
        assert_eq!(r, r0);
        let mut short = vec![DQuat::IDENTITY; 3];
        let rep = solve_two_bone(&s, &c, &mut short, &t, DVec3::ONE, Swivel::Keep);
        assert!(rep.error_m.is_infinite());
        let mut zero = s.clone();
        zero.joints[7].offset = DVec3::ZERO;
        let tz: Vec<DVec3> = zero.joints.iter().map(|j| j.offset).collect();
        let mut r = r0.clone();
        let rep = solve_two_bone(
            &zero,
            &c,
            &mut r,
            &tz,
            shoulder + DVec3::Z * 0.3,
            Swivel::Keep,
        );
        assert!(rep.error_m.is_finite());
        assert_eq!(r, r0);
    }

    #[test]
    fn damped_least_squares_reaches_with_the_spine_and_arm_and_settles_out_of_reach() {
        let s = body();
        let (r0, t) = rest(&s);
        let chain = [1, 2, 5, 6, 7, 8];
        let tip = DVec3::new(-0.09, 0.0, 0.0);
        let (mut pos, mut ori) = (Vec::new(), Vec::new());
        world_pose(&s, &r0, &t, &mut pos, &mut ori);
        let params = DlsParams::default();
        for p in points(40, 0.6) {
            let target = pos[6] + p + DVec3::new(0.0, 0.0, 0.2);
            let mut r = r0.clone();
            let rep = solve_dls(&s, &chain, 8, tip, &mut r, &t, target, &params);
            assert!(rep.reachable);
            assert!(rep.error_m < REACH_M, "{target}: {}", rep.error_m);
            let mut p2 = Vec::new();
            world_pose(&s, &r, &t, &mut p2, &mut ori);
            assert!(((p2[8] + ori[8] * tip) - target).length() < REACH_M);
        }
        // Out of reach: finite, and the effector on the line toward the target as far as the
        // straightened chain goes.
        let target = pos[1] + DVec3::new(0.0, 3.0, 3.0);
        let mut r = r0.clone();
        let rep = solve_dls(&s, &chain, 8, tip, &mut r, &t, target, &params);
        assert!(!rep.reachable && rep.error_m.is_finite());
        assert!(r.iter().all(|q| q.is_finite()));
        let reach = 0.25 + (0.05f64.powi(2) + 0.01).sqrt() + 0.15 + 0.28 + 0.25 + 0.09;
        let want = (target - pos[1]).length() - reach;
        assert!(rep.error_m < want + 0.02, "{} vs {want}", rep.error_m);
        // Bad input changes nothing.
        let mut r = r0.clone();
        for bad in [DVec3::NAN, DVec3::INFINITY] {
            assert!(
                solve_dls(&s, &chain, 8, tip, &mut r, &t, bad, &params)
                    .error_m
                    .is_infinite()
            );
        }
        assert!(
            solve_dls(&s, &[13], 8, tip, &mut r, &t, DVec3::ONE, &params)
                .error_m
                .is_infinite()
        );
        assert_eq!(r, r0);
    }

    #[test]
    fn offsets_take_the_reference_to_the_solved_pose() {
        let s = body();
        let c = TwoBoneChain::arm(&s, Side::Right).expect("arm");
        let (mut reference, t) = rest(&s);
        reference[6] = DQuat::from_rotation_z(-1.2);
        reference[7] = DQuat::from_rotation_y(0.8);
        let mut solved = reference.clone();
        let (mut pos, mut ori) = (Vec::new(), Vec::new());
        world_pose(&s, &reference, &t, &mut pos, &mut ori);
        let target = pos[c.root] + DVec3::new(0.1, -0.2, 0.4);
        solve_two_bone(&s, &c, &mut solved, &t, target, Swivel::Keep);
        let mut delta = Vec::new();
        offsets(&reference, &solved, &mut delta);
        assert_eq!(delta.len(), s.len());
        assert!(delta[0].length() == 0.0 && delta[c.mid].length() > 0.1);
        let mut full = reference.clone();
        apply_offsets(&mut full, &delta, 1.0);
        for (a, b) in full.iter().zip(&solved) {
            assert!(a.angle_between(*b) < 1e-9);
        }
        let mut none = reference.clone();
        apply_offsets(&mut none, &delta, 0.0);
        assert_eq!(none, reference);
        apply_offsets(&mut none, &delta, f64::NAN);
        assert_eq!(none, reference);
        // Halfway is the geodesic midpoint of each joint.
        let mut half = reference.clone();
        apply_offsets(&mut half, &delta, 0.5);
        let mid = reference[c.mid].slerp(solved[c.mid], 0.5);
        assert!(half[c.mid].angle_between(mid) < 1e-9);
    }
}
