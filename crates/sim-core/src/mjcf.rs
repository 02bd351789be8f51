//! MJCF export, for cross-checking against MuJoCo. MuJoCo is Z-up; the Y-up world is rotated
//! into it by [`zup_from_yup`], applied only at the top level (root bodies, static geoms,
//! gravity). Body-local data (inertias, joint axes, shapes) is written as is, except that
//! capsules and planes, whose axis is local Y here and local Z in MuJoCo, get a fixed extra
//! rotation.

use std::fmt::Write;

use glam::{DMat3, DQuat, DVec3};

use crate::kinematics::joint_transform;
use crate::model::{BodyId, JointKind, Model};
use crate::shape::{Shape, ShapeKind};
use crate::spatial::Transform;

/// What to include in the export.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MjcfOptions {
    /// Write geoms that collide (otherwise `contact` is disabled in `<option>`).
    pub contact: bool,
    /// Write the passive joint damping.
    pub damping: bool,
    /// Add a `<motor>` on every hinge joint (MuJoCo motors do not drive ball joints the way
    /// `tau` does, so ball joints get none).
    pub actuators: bool,
    /// `<option timestep>`, s.
    pub timestep: f64,
}

impl Default for MjcfOptions {
    fn default() -> Self {
        Self {
            contact: false,
            damping: false,
            actuators: false,
            timestep: 0.001,
        }
    }
}

/// Why a model cannot be exported.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MjcfError {
    /// MuJoCo allows free joints only on children of the world.
    #[error("body {0}: MuJoCo allows free joints only on children of the world")]
    FreeJointNotRoot(usize),
    /// `q` has the wrong length.
    #[error("q has {got} values, the model needs {expected}")]
    BadQ {
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
}

/// The one rotation between the worlds: MuJoCo's Z-up from Puppetry's Y-up (+90° about X,
/// taking +Y to +Z).
pub fn zup_from_yup() -> DQuat {
    DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2)
}

/// MuJoCo's capsule/plane axis is local Z; ours is local Y. This rotation (−90° about X)
/// takes a MuJoCo geom frame's Z onto our shape frame's Y.
fn shape_from_mjgeom() -> DQuat {
    DQuat::from_rotation_x(-std::f64::consts::FRAC_PI_2)
}

fn v3(v: DVec3) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

fn quat(q: DQuat) -> String {
    format!("{} {} {} {}", q.w, q.x, q.y, q.z)
}

fn body_name(model: &Model, i: usize) -> String {
    let n = &model.bodies()[i].name;
    if n.is_empty() {
        format!("body{i}")
    } else {
        n.clone()
    }
}

/// Writes `<mujoco>` for `model`, with free-joint bodies placed at configuration `q`.
pub fn export(model: &Model, q: &[f64], options: &MjcfOptions) -> Result<String, MjcfError> {
    if q.len() != model.nq() {
        return Err(MjcfError::BadQ {
            expected: model.nq(),
            got: q.len(),
        });
    }
    let z = Transform::from_rotation(zup_from_yup());
    let mut s = String::new();
    let g = zup_from_yup() * model.gravity;
    let _ = writeln!(s, "<mujoco model=\"puppetry\">");
    let _ = writeln!(s, "  <compiler angle=\"radian\"/>");
    let _ = writeln!(
        s,
        "  <option timestep=\"{}\" gravity=\"{}\" integrator=\"Euler\">",
        options.timestep,
        v3(g)
    );
    if !options.contact {
        let _ = writeln!(s, "    <flag contact=\"disable\"/>");
    }
    let _ = writeln!(s, "  </option>");
    let _ = writeln!(s, "  <worldbody>");
    for shape in model.shapes().iter().filter(|sh| sh.body == BodyId::WORLD) {
        write_geom(&mut s, 2, shape, z, model, options);
    }
    write_children(&mut s, model, q, 0, 2, options)?;
    let _ = writeln!(s, "  </worldbody>");
    if options.contact && !model.contact.self_collision {
        let _ = writeln!(s, "  <contact>");
        for i in 1..model.body_count() {
            for j in i + 1..model.body_count() {
                let same = model.bodies()[i].tree == model.bodies()[j].tree;
                if same && !model.adjacent(BodyId(i as u32), BodyId(j as u32)) {
                    let _ = writeln!(
                        s,
                        "    <exclude body1=\"{}\" body2=\"{}\"/>",
                        body_name(model, i),
                        body_name(model, j)
                    );
                }
            }
        }
        let _ = writeln!(s, "  </contact>");
    }
    if options.actuators {
        let _ = writeln!(s, "  <actuator>");
        for (i, b) in model.bodies().iter().enumerate().skip(1) {
            if let JointKind::Hinge { .. } = b.joint {
                let _ = writeln!(
                    s,
                    "    <motor joint=\"j_{}\" gear=\"1\"/>",
                    body_name(model, i)
                );
            }
        }
        let _ = writeln!(s, "  </actuator>");
    }
    let _ = writeln!(s, "</mujoco>");
    Ok(s)
}

fn write_children(
    s: &mut String,
    model: &Model,
    q: &[f64],
    parent: usize,
    depth: usize,
    options: &MjcfOptions,
) -> Result<(), MjcfError> {
    let pad = "  ".repeat(depth);
    for (i, b) in model.bodies().iter().enumerate().skip(1) {
        if b.parent.index() != parent {
            continue;
        }
        // A free joint's MuJoCo pose is the body's whole world pose; others sit at the joint.
        let mut pose = b.parent_from_joint;
        if b.joint == JointKind::Free {
            if parent != 0 {
                return Err(MjcfError::FreeJointNotRoot(i));
            }
            pose = pose * joint_transform(&b.joint, &q[b.q_offset..b.q_offset + 7]);
        }
        if parent == 0 {
            pose = Transform::from_rotation(zup_from_yup()) * pose;
        }
        let name = body_name(model, i);
        let _ = writeln!(
            s,
            "{pad}<body name=\"{name}\" pos=\"{}\" quat=\"{}\">",
            v3(pose.translation),
            quat(pose.rotation)
        );
        let damping = if options.damping { b.damping } else { 0.0 };
        match b.joint {
            JointKind::Free => {
                let _ = writeln!(s, "{pad}  <freejoint name=\"j_{name}\"/>");
            }
            JointKind::Ball => {
                let _ = writeln!(
                    s,
                    "{pad}  <joint name=\"j_{name}\" type=\"ball\" damping=\"{damping}\"/>"
                );
            }
            JointKind::Hinge { axis } => {
                let _ = writeln!(
                    s,
                    "{pad}  <joint name=\"j_{name}\" type=\"hinge\" axis=\"{}\" damping=\"{damping}\"/>",
                    v3(axis)
                );
            }
            JointKind::Fixed => {}
        }
        let m = b.inertia;
        let _ = writeln!(
            s,
            "{pad}  <inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
            v3(b.com),
            b.mass,
            m.x_axis.x,
            m.y_axis.y,
            m.z_axis.z,
            m.y_axis.x,
            m.z_axis.x,
            m.z_axis.y
        );
        for shape in model.shapes().iter().filter(|sh| sh.body.index() == i) {
            write_geom(s, depth + 1, shape, Transform::IDENTITY, model, options);
        }
        write_children(s, model, q, i, depth + 1, options)?;
        let _ = writeln!(s, "{pad}</body>");
    }
    Ok(())
}

fn write_geom(
    s: &mut String,
    depth: usize,
    shape: &Shape,
    frame: Transform,
    model: &Model,
    options: &MjcfOptions,
) {
    let pad = "  ".repeat(depth);
    let mut pose = frame * shape.body_from_shape;
    let (kind, size) = match shape.kind {
        ShapeKind::Sphere { radius } => ("sphere", format!("{radius}")),
        ShapeKind::Capsule {
            radius,
            half_length,
        } => {
            pose = pose * Transform::from_rotation(shape_from_mjgeom());
            ("capsule", format!("{radius} {half_length}"))
        }
        ShapeKind::Box { half_extents } => ("box", v3(half_extents)),
        ShapeKind::Plane => {
            pose = pose * Transform::from_rotation(shape_from_mjgeom());
            ("plane", "0 0 1".to_string())
        }
    };
    let contype = if options.contact { 1 } else { 0 };
    let _ = writeln!(
        s,
        "{pad}<geom type=\"{kind}\" size=\"{size}\" pos=\"{}\" quat=\"{}\" contype=\"{contype}\" conaffinity=\"{contype}\" friction=\"{} 0.005 0.0001\"/>",
        v3(pose.translation),
        quat(pose.rotation),
        model.contact.friction
    );
}

/// Converts Puppetry coordinates to MuJoCo's for the exported model: returns
/// `(qpos, qvel, qacc, qfrc)` from `(q, v, a, tau)`.
///
/// Free joints: qpos is the world pose (Z-up) of the body; qvel is the world-frame linear
/// velocity of the body origin, then the body-frame angular velocity; qacc is their time
/// derivative; qfrc is the world-frame force, then the body-frame torque. Ball joints and
/// hinges use the same local coordinates as here.
pub fn to_mujoco(model: &Model, q: &[f64], v: &[f64], a: &[f64], tau: &[f64]) -> [Vec<f64>; 4] {
    let (mut qpos, mut qvel, mut qacc, mut qfrc) =
        (q.to_vec(), v.to_vec(), a.to_vec(), tau.to_vec());
    let zr = zup_from_yup();
    for b in &model.bodies()[1..] {
        if b.joint != JointKind::Free {
            continue;
        }
        let (oq, ov) = (b.q_offset, b.v_offset);
        let world = Transform::from_rotation(zr)
            * b.parent_from_joint
            * joint_transform(&b.joint, &q[oq..oq + 7]);
        qpos[oq..oq + 3].copy_from_slice(&world.translation.to_array());
        qpos[oq + 3..oq + 7].copy_from_slice(&[
            world.rotation.w,
            world.rotation.x,
            world.rotation.y,
            world.rotation.z,
        ]);
        let r = DMat3::from_quat(world.rotation);
        let w = DVec3::from_slice(&v[ov..ov + 3]);
        let lin = DVec3::from_slice(&v[ov + 3..ov + 6]);
        let dw = DVec3::from_slice(&a[ov..ov + 3]);
        let dlin = DVec3::from_slice(&a[ov + 3..ov + 6]);
        let n = DVec3::from_slice(&tau[ov..ov + 3]);
        let f = DVec3::from_slice(&tau[ov + 3..ov + 6]);
        qvel[ov..ov + 3].copy_from_slice(&(r * lin).to_array());
        qvel[ov + 3..ov + 6].copy_from_slice(&w.to_array());
        qacc[ov..ov + 3].copy_from_slice(&(r * (dlin + w.cross(lin))).to_array());
        qacc[ov + 3..ov + 6].copy_from_slice(&dw.to_array());
        qfrc[ov..ov + 3].copy_from_slice(&(r * f).to_array());
        qfrc[ov + 3..ov + 6].copy_from_slice(&n.to_array());
    }
    [qpos, qvel, qacc, qfrc]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenes;

    #[test]
    fn export_has_every_body_and_turns_y_up_into_z_up() {
        let scene = scenes::ragdoll(1.0).unwrap();
        let xml = export(&scene.model, &scene.q0, &MjcfOptions::default()).unwrap();
        assert_eq!(xml.matches("<body ").count(), 15);
        assert_eq!(xml.matches("type=\"ball\"").count(), 10);
        assert_eq!(xml.matches("type=\"hinge\"").count(), 4);
        assert!(xml.contains("<flag contact=\"disable\"/>"));
        assert!((zup_from_yup() * DVec3::Y - DVec3::Z).length() < 1e-15);
        // The pelvis starts 1.98 m up: in MuJoCo that is its z.
        let [qpos, ..] = to_mujoco(&scene.model, &scene.q0, &[0.0; 40], &[0.0; 40], &[0.0; 40]);
        assert!((qpos[2] - 1.98).abs() < 1e-12 && qpos[1].abs() < 1e-12);
    }

    #[test]
    fn options_add_contact_exclusions_damping_and_motors() {
        let scene = scenes::ragdoll(1.0).unwrap();
        let options = MjcfOptions {
            contact: true,
            damping: true,
            actuators: true,
            timestep: 1e-3,
        };
        let xml = export(&scene.model, &scene.q0, &options).unwrap();
        assert!(!xml.contains("contact=\"disable\""));
        // 15 bodies, 14 joints: 91 non-adjacent pairs within the one tree are excluded.
        assert_eq!(xml.matches("<exclude ").count(), 91);
        assert_eq!(xml.matches("<motor ").count(), 4);
        assert!(xml.contains("damping=\"0.5\""));
    }

    #[test]
    fn bad_q_is_an_error() {
        let scene = scenes::pendulum(1.0, 1.0).unwrap();
        assert!(matches!(
            export(&scene.model, &[], &MjcfOptions::default()),
            Err(MjcfError::BadQ { .. })
        ));
    }
}
