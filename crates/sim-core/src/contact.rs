//! Penalty contact: shape-pair geometry, normal spring-damper, and friction as an anchored
//! tangential spring capped by the Coulomb cone.
//!
//! Per contact point with penetration depth `d > 0`, normal `n` (from shape `b` to shape `a`)
//! and relative velocity `v = v_a − v_b` at the point:
//!
//! - normal force `f_n = max(0, k·d − c·(v·n))` — it never pulls;
//! - tangential spring stretch `ξ` (kept in [`crate::State`] between steps, zero when the
//!   contact starts, i.e. anchored where contact began): `ξ ← P_n ξ + v_t·dt`, force
//!   `f_t = −k_t·ξ − c_t·v_t`; when `|f_t| > μ·f_n` the force is capped to the cone and the
//!   anchor slides so that `ξ = −f_t / k_t`.
//!
//! Integrating `ξ` from the relative velocity of the material points (rather than pinning a
//! point on each body) means rolling without slip leaves the spring relaxed.
//!
//! `k`, `c`, `μ`, `k_t`, `c_t` are the pair's material ([`crate::material`]): the model's
//! [`crate::ContactParams`] unless a shape brings its own.
//!
//! Geometry, per pair (feature numbers in parentheses, generated in increasing order):
//!
//! | pair | points |
//! |---|---|
//! | sphere–plane | centre (0) |
//! | capsule–plane | both segment ends (0, 1) |
//! | box–plane | eight corners (0–7) |
//! | sphere–sphere, sphere–capsule, capsule–capsule | closest points of the core segments (0) |
//! | sphere–box | closest point of the box to the centre (0) |
//! | capsule–box | **approximation**: spheres at both segment ends (0, 1) and at the segment point closest to the box centre (2) |
//! | box–box | **approximation**: normal from the face axis of least overlap (separating-axis test on the six face axes); points are the other box's corners below that face and inside its extent — corners of `a` (0–7) or of `b` (8–15); edge–edge contacts are missed |

use glam::DVec3;

use crate::material::ContactMaterial;
use crate::model::{BodyId, Model};
use crate::shape::ShapeKind;
use crate::spatial::{Force, Motion, Transform};
use crate::state::{Anchor, ContactAnchors, ContactKey};
use crate::workspace::Workspace;

/// A contact point found in the last step and the force it applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Which pair and feature.
    pub key: ContactKey,
    /// Body of shape `a`; it receives `+force`.
    pub body_a: BodyId,
    /// Body of shape `b` (often the world); it receives `−force`.
    pub body_b: BodyId,
    /// Contact point, world frame, m (midway through the penetration).
    pub point: DVec3,
    /// Unit normal from `b` to `a`, world frame.
    pub normal: DVec3,
    /// Penetration depth, m (> 0).
    pub depth: f64,
    /// Force on body `a` at `point`, world frame, N (normal plus friction).
    pub force: DVec3,
}

/// A contact point before forces: feature, world point, normal (b → a), depth.
#[derive(Clone, Copy, Debug, Default)]
struct Touch {
    feature: u32,
    point: DVec3,
    normal: DVec3,
    depth: f64,
}

/// Up to 16 touches of one pair (box–box is the largest).
struct Touches {
    items: [Touch; 16],
    len: usize,
}

impl Touches {
    fn push(&mut self, feature: u32, hit: Option<(DVec3, DVec3, f64)>) {
        if let Some((point, normal, depth)) = hit {
            self.items[self.len] = Touch {
                feature,
                point,
                normal,
                depth,
            };
            self.len += 1;
        }
    }
}

/// Finds every contact, computes penalty forces, adds them to `ws.external_force`, and writes
/// the updated anchors to `ws.next_anchors` (the caller swaps them into the state).
/// Poses and velocities in `ws` must be current.
pub fn update_contacts(model: &Model, ws: &mut Workspace, anchors: &ContactAnchors, dt: f64) {
    ws.contacts.clear();
    ws.next_anchors.entries.clear();
    ws.contacts_dropped = 0;
    let params = model.contact;
    let capacity = params.capacity;
    let shapes = model.shapes();
    let mut cursor = 0;
    let prev = &anchors.entries;
    let mut touches = Touches {
        items: [Touch::default(); 16],
        len: 0,
    };
    for (pair_index, pair) in model.pairs().iter().enumerate() {
        let (sa, sb) = (&shapes[pair.a as usize], &shapes[pair.b as usize]);
        let (body_a, body_b) = (
            ws.world_from_body[sa.body.index()],
            ws.world_from_body[sb.body.index()],
        );
        // Broadphase on the shapes' centres (the translation of the poses below): bounding
        // spheres, or the bounding sphere's height above a plane.
        let (centre_a, centre_b) = (
            body_a.transform_point(sa.body_from_shape.translation),
            body_b.transform_point(sb.body_from_shape.translation),
        );
        let radius_a = sa.kind.bounding_radius();
        if sb.kind == ShapeKind::Plane {
            let n = (body_b.rotation * sb.body_from_shape.rotation) * DVec3::Y;
            if (centre_a - centre_b).dot(n) > radius_a {
                continue;
            }
        } else {
            let reach = radius_a + sb.kind.bounding_radius();
            if (centre_a - centre_b).length_squared() > reach * reach {
                continue;
            }
        }
        let pose_a = body_a * sa.body_from_shape;
        let pose_b = body_b * sb.body_from_shape;
        touches.len = 0;
        collide(&sa.kind, &pose_a, &sb.kind, &pose_b, &mut touches);
        let (ia, ib) = (sa.body.index(), sb.body.index());
        // World-frame spatial velocities of both bodies, once per pair (the world is at rest).
        let world_velocity = |i: usize| {
            if i == 0 {
                Motion::ZERO
            } else {
                ws.world_from_body_x[i].apply_motion(ws.body_velocity[i])
            }
        };
        let (vel_a, vel_b) = (world_velocity(ia), world_velocity(ib));
        let rot_b = ws.world_from_body[ib].rotation;
        let m = ContactMaterial::of_pair(sa.material.as_ref(), sb.material.as_ref(), &params);
        for t in &touches.items[..touches.len] {
            let key = ContactKey {
                pair: pair_index as u32,
                feature: t.feature,
            };
            if ws.contacts.len() == capacity {
                ws.contacts_dropped += 1;
                continue;
            }
            while cursor < prev.len() && prev[cursor].key < key {
                cursor += 1;
            }
            let mut stretch = if cursor < prev.len() && prev[cursor].key == key {
                rot_b * prev[cursor].stretch_in_b
            } else {
                DVec3::ZERO
            };
            let v_rel = vel_a.point_velocity(t.point) - vel_b.point_velocity(t.point);
            let n = t.normal;
            let v_n = v_rel.dot(n);
            let v_t = v_rel - n * v_n;
            let f_n = (m.stiffness * t.depth - m.damping * v_n).max(0.0);
            stretch -= n * stretch.dot(n);
            stretch += v_t * dt;
            let mut f_t = -stretch * m.tangential_stiffness - v_t * m.tangential_damping;
            let cap = m.friction * f_n;
            let f_t_len = f_t.length();
            if f_t_len > cap {
                f_t *= cap / f_t_len;
                stretch = if m.tangential_stiffness > 0.0 {
                    -f_t / m.tangential_stiffness
                } else {
                    DVec3::ZERO
                };
            }
            let force = n * f_n + f_t;
            let spatial = Force::at_point(force, t.point);
            ws.external_force[ia] += spatial;
            ws.external_force[ib] -= spatial;
            ws.contacts.push(Contact {
                key,
                body_a: sa.body,
                body_b: sb.body,
                point: t.point,
                normal: n,
                depth: t.depth,
                force,
            });
            ws.next_anchors.entries.push(Anchor {
                key,
                stretch_in_b: rot_b.inverse() * stretch,
            });
        }
    }
}

/// Shape-pair geometry; `a` has the higher [`ShapeKind::rank`].
fn collide(ka: &ShapeKind, pa: &Transform, kb: &ShapeKind, pb: &Transform, out: &mut Touches) {
    use ShapeKind::*;
    match (*ka, *kb) {
        (Sphere { radius }, Plane) => {
            out.push(0, sphere_plane(pa.translation, radius, pb));
        }
        (
            Capsule {
                radius,
                half_length,
            },
            Plane,
        ) => {
            let (p0, p1) = segment(pa, half_length);
            out.push(0, sphere_plane(p0, radius, pb));
            out.push(1, sphere_plane(p1, radius, pb));
        }
        (Box { half_extents }, Plane) => {
            for (k, c) in corners(pa, half_extents).into_iter().enumerate() {
                out.push(k as u32, sphere_plane(c, 0.0, pb));
            }
        }
        (Sphere { radius: ra }, Sphere { radius: rb }) => {
            out.push(0, sphere_sphere(pa.translation, ra, pb.translation, rb));
        }
        (
            Sphere { radius: ra },
            Capsule {
                radius: rb,
                half_length,
            },
        ) => {
            let (b0, b1) = segment(pb, half_length);
            let cb = closest_on_segment(b0, b1, pa.translation);
            out.push(0, sphere_sphere(pa.translation, ra, cb, rb));
        }
        (
            Capsule {
                radius: ra,
                half_length: ha,
            },
            Capsule {
                radius: rb,
                half_length: hb,
            },
        ) => {
            let (a0, a1) = segment(pa, ha);
            let (b0, b1) = segment(pb, hb);
            let (ca, cb) = closest_between_segments(a0, a1, b0, b1);
            out.push(0, sphere_sphere(ca, ra, cb, rb));
        }
        (Sphere { radius }, Box { half_extents }) => {
            out.push(0, sphere_box(pa.translation, radius, pb, half_extents));
        }
        (
            Capsule {
                radius,
                half_length,
            },
            Box { half_extents },
        ) => {
            let (p0, p1) = segment(pa, half_length);
            let mid = closest_on_segment(p0, p1, pb.translation);
            out.push(0, sphere_box(p0, radius, pb, half_extents));
            out.push(1, sphere_box(p1, radius, pb, half_extents));
            out.push(2, sphere_box(mid, radius, pb, half_extents));
        }
        (Box { half_extents: ha }, Box { half_extents: hb }) => box_box(pa, ha, pb, hb, out),
        // Pairs are canonical (rank of a ≥ rank of b) and two planes never pair.
        _ => {}
    }
}

/// Box against box, approximated: the contact normal is the face axis (of either box) of least
/// overlap (separating-axis test over the six face axes); the contacts are the corners of the
/// other box that lie below that face, inside its extent. Edge–edge contacts are missed.
/// Features: corners of `a` [0–7] when `b` owns the face, corners of `b` [8–15] otherwise.
fn box_box(pa: &Transform, ha: DVec3, pb: &Transform, hb: DVec3, out: &mut Touches) {
    let axes_a = [
        pa.rotation * DVec3::X,
        pa.rotation * DVec3::Y,
        pa.rotation * DVec3::Z,
    ];
    let axes_b = [
        pb.rotation * DVec3::X,
        pb.rotation * DVec3::Y,
        pb.rotation * DVec3::Z,
    ];
    let radius = |axes: &[DVec3; 3], h: DVec3, l: DVec3| {
        h.x * axes[0].dot(l).abs() + h.y * axes[1].dot(l).abs() + h.z * axes[2].dot(l).abs()
    };
    let d = pa.translation - pb.translation; // from b to a
    let mut best = (f64::INFINITY, DVec3::ZERO, false); // (overlap, axis, face owned by a)
    for (owner_a, axes) in [(false, &axes_b), (true, &axes_a)] {
        for &l in axes.iter() {
            let overlap = radius(&axes_a, ha, l) + radius(&axes_b, hb, l) - d.dot(l).abs();
            if overlap <= 0.0 {
                return; // A separating axis.
            }
            if overlap < best.0 {
                best = (overlap, l, owner_a);
            }
        }
    }
    let (_, axis, face_on_a) = best;
    // Normal from b to a.
    let n = if d.dot(axis) >= 0.0 { axis } else { -axis };
    let (ref_pose, ref_h, inc_pose, inc_h, first, face_n) = if face_on_a {
        (pa, ha, pb, hb, 8, -n) // a's face looks towards b
    } else {
        (pb, hb, pa, ha, 0, n)
    };
    let local_n = ref_pose.rotation.inverse() * face_n;
    let k_axis = local_n.abs().max_position();
    let tolerance = 1e-9 * ref_h.max_element();
    let inv = ref_pose.inverse();
    for (k, c) in corners(inc_pose, inc_h).into_iter().enumerate() {
        let local = inv.transform_point(c);
        let depth = ref_h[k_axis] - local[k_axis] * local_n[k_axis].signum();
        let within = (0..3).all(|j| j == k_axis || local[j].abs() <= ref_h[j] + tolerance);
        if depth > 0.0 && within {
            // The point lies midway between the corner and the reference face.
            let toward_face = if face_on_a { -n } else { n };
            out.push(
                first + k as u32,
                Some((c + toward_face * (0.5 * depth), n, depth)),
            );
        }
    }
}

/// End points of a capsule's core segment (local ±Y), world frame.
fn segment(pose: &Transform, half_length: f64) -> (DVec3, DVec3) {
    let axis = pose.rotation * DVec3::Y * half_length;
    (pose.translation - axis, pose.translation + axis)
}

fn corners(pose: &Transform, h: DVec3) -> [DVec3; 8] {
    // The three half-edge vectors in world axes, then the eight sign combinations.
    let (x, y, z) = (
        pose.rotation * DVec3::new(h.x, 0.0, 0.0),
        pose.rotation * DVec3::new(0.0, h.y, 0.0),
        pose.rotation * DVec3::new(0.0, 0.0, h.z),
    );
    let mut out = [DVec3::ZERO; 8];
    for (k, c) in out.iter_mut().enumerate() {
        let sx = if k & 1 == 0 { -x } else { x };
        let sy = if k & 2 == 0 { -y } else { y };
        let sz = if k & 4 == 0 { -z } else { z };
        *c = pose.translation + sx + sy + sz;
    }
    out
}

/// Sphere (or point, `radius = 0`) against the half-space below a plane.
fn sphere_plane(c: DVec3, radius: f64, plane: &Transform) -> Option<(DVec3, DVec3, f64)> {
    let n = plane.rotation * DVec3::Y;
    let depth = radius - (c - plane.translation).dot(n);
    (depth > 0.0).then(|| (c - n * (radius - 0.5 * depth), n, depth))
}

fn sphere_sphere(ca: DVec3, ra: f64, cb: DVec3, rb: f64) -> Option<(DVec3, DVec3, f64)> {
    let d = ca - cb;
    let dist2 = d.length_squared();
    let reach = ra + rb;
    if dist2 >= reach * reach {
        return None;
    }
    let dist = dist2.sqrt();
    // Coincident centres have no defined normal; push along +Y.
    let n = if dist > 1e-12 { d / dist } else { DVec3::Y };
    let depth = reach - dist;
    Some((cb + n * (rb - 0.5 * depth), n, depth))
}

/// Sphere (or point, `radius = 0`) against a solid box; normal from the box to the sphere.
fn sphere_box(c: DVec3, radius: f64, pose: &Transform, h: DVec3) -> Option<(DVec3, DVec3, f64)> {
    let local = pose.inverse().transform_point(c);
    let clamped = local.clamp(-h, h);
    let outside = local - clamped;
    let dist2 = outside.length_squared();
    if dist2 > 0.0 {
        if dist2 >= radius * radius {
            return None;
        }
        let dist = dist2.sqrt();
        let n_local = outside / dist;
        let depth = radius - dist;
        let p_world = pose.transform_point(clamped - n_local * (0.5 * depth));
        return Some((p_world, pose.rotation * n_local, depth));
    }
    // Centre inside the box: leave through the nearest face.
    let gap = h - local.abs();
    let axis = if gap.x <= gap.y && gap.x <= gap.z {
        0
    } else if gap.y <= gap.z {
        1
    } else {
        2
    };
    let mut n_local = DVec3::ZERO;
    n_local[axis] = if local[axis] >= 0.0 { 1.0 } else { -1.0 };
    let depth = radius + gap[axis];
    let mut face = local;
    face[axis] = n_local[axis] * h[axis];
    let p_world = pose.transform_point(face - n_local * (0.5 * depth));
    Some((p_world, pose.rotation * n_local, depth))
}

fn closest_on_segment(p0: DVec3, p1: DVec3, x: DVec3) -> DVec3 {
    let d = p1 - p0;
    let len2 = d.length_squared();
    if len2 < 1e-24 {
        return p0;
    }
    p0 + d * ((x - p0).dot(d) / len2).clamp(0.0, 1.0)
}

/// Closest points of two segments (Ericson, Real-Time Collision Detection, §5.1.9).
fn closest_between_segments(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> (DVec3, DVec3) {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.length_squared();
    let e = d2.length_squared();
    let f = d2.dot(r);
    const EPS: f64 = 1e-24;
    let (s, t);
    if a <= EPS && e <= EPS {
        return (p1, p2);
    }
    if a <= EPS {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(r);
        if e <= EPS {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let s0 = if denom > EPS {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            } else {
                t = t0;
                s = s0;
            }
        }
    }
    (p1 + d1 * s, p2 + d2 * t)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DQuat;

    #[test]
    fn sphere_box_normal_points_out_of_the_box() {
        let pose = Transform::new(DQuat::from_rotation_y(0.3), DVec3::new(0.0, 1.0, 0.0));
        let h = DVec3::new(0.5, 0.5, 0.5);
        let (p, n, d) = sphere_box(DVec3::new(0.0, 1.6, 0.0), 0.2, &pose, h).unwrap();
        assert!((n - DVec3::Y).length() < 1e-12);
        assert!((d - 0.1).abs() < 1e-12);
        assert!((p.y - 1.45).abs() < 1e-12);
        // Inside: nearest face is +Y.
        let (_, n, d) = sphere_box(DVec3::new(0.0, 1.4, 0.0), 0.0, &pose, h).unwrap();
        assert!((n - DVec3::Y).length() < 1e-12 && (d - 0.1).abs() < 1e-12);
    }

    #[test]
    fn parallel_segments_have_a_closest_pair() {
        let (a, b) = closest_between_segments(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
        );
        assert!(((a - b).length() - 1.0).abs() < 1e-12);
    }
}
