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

/// Gains of one degree of freedom's servo in [`export_with_servos`]: `τ = kp (ctrl − q) − kv q̇`,
/// a MuJoCo `<position>` actuator for `kp` and joint damping for `kv`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Servo {
    /// Stiffness, N·m/rad.
    pub kp: f64,
    /// Damping, N·m·s/rad.
    pub kv: f64,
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
    /// The servo list does not have one entry per degree of freedom.
    #[error("{got} servos given, the model has {expected} degrees of freedom")]
    BadServos {
        /// Expected length (`nv`).
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A servo gain is negative or not finite.
    #[error("servo {0}: gains must be finite and non-negative")]
    BadGain(usize),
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
    write_model(model, q, options, None)
}

/// Writes `<mujoco>` for `model` posed at `q`, with a PD servo holding that pose on every
/// degree of freedom but the free joints' (`servos` has `nv` entries; those of free joints are
/// ignored; a servo with `kp = 0` gets no actuator).
///
/// The pose becomes MuJoCo's reference configuration: every body is placed at its pose in `q`
/// (not only free-joint bodies), so `qpos0` is `q`, hinge angles start at zero, and the servos
/// hold the pose with `ctrl = 0`. MuJoCo's `<position>` actuators act on scalar joints only, so
/// a ball joint is written as three hinges about the body's x, y and z axes in that order
/// (`j_NAME_x`, `_y`, `_z`), each with its servo. Near the pose this is the same joint (the
/// ball's angular velocity is in the body frame, as the hinges' axes are); the gimbal differs
/// only at large deflections (singular at 90° about y). `options.actuators` is ignored.
///
/// The servo's damping `kv` is written as joint damping (added to the passive damping), not as
/// the actuator's `kv`: MuJoCo's Euler integrator treats joint damping implicitly and actuator
/// damping explicitly, and Puppetry's servos damp implicitly (explicit damping at `b'·I` is
/// unstable on light bodies between heavy ones, whose coupled modes have far less inertia
/// than `I`), so joint damping is the same servo.
pub fn export_with_servos(
    model: &Model,
    q: &[f64],
    options: &MjcfOptions,
    servos: &[Servo],
) -> Result<String, MjcfError> {
    if servos.len() != model.nv() {
        return Err(MjcfError::BadServos {
            expected: model.nv(),
            got: servos.len(),
        });
    }
    let bad = |x: f64| !(x.is_finite() && x >= 0.0);
    if let Some(k) = servos.iter().position(|s| bad(s.kp) || bad(s.kv)) {
        return Err(MjcfError::BadGain(k));
    }
    write_model(model, q, options, Some(servos))
}

const HINGE_AXES: [(&str, DVec3); 3] = [("x", DVec3::X), ("y", DVec3::Y), ("z", DVec3::Z)];

fn write_model(
    model: &Model,
    q: &[f64],
    options: &MjcfOptions,
    servos: Option<&[Servo]>,
) -> Result<String, MjcfError> {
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
    write_children(&mut s, model, q, 0, 2, options, servos)?;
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
    if let Some(servos) = servos {
        let _ = writeln!(s, "  <actuator>");
        for (i, b) in model.bodies().iter().enumerate().skip(1) {
            let name = body_name(model, i);
            let ov = b.v_offset;
            let dofs: Vec<String> = match b.joint {
                JointKind::Ball => HINGE_AXES
                    .iter()
                    .map(|(a, _)| format!("j_{name}_{a}"))
                    .collect(),
                JointKind::Hinge { .. } => vec![format!("j_{name}")],
                JointKind::Free | JointKind::Fixed => Vec::new(),
            };
            for (k, joint) in dofs.iter().enumerate() {
                // The damping is the joint's (see `export_with_servos`).
                let kp = servos[ov + k].kp;
                if kp == 0.0 {
                    continue;
                }
                let _ = writeln!(
                    s,
                    "    <position name=\"servo_{joint}\" joint=\"{joint}\" kp=\"{kp}\"/>"
                );
            }
        }
        let _ = writeln!(s, "  </actuator>");
    } else if options.actuators {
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
    servos: Option<&[Servo]>,
) -> Result<(), MjcfError> {
    let posed = servos.is_some();
    let pad = "  ".repeat(depth);
    for (i, b) in model.bodies().iter().enumerate().skip(1) {
        if b.parent.index() != parent {
            continue;
        }
        // A free joint's MuJoCo pose is the body's whole world pose; others sit at the joint.
        let mut pose = b.parent_from_joint;
        if b.joint == JointKind::Free && parent != 0 {
            return Err(MjcfError::FreeJointNotRoot(i));
        }
        if b.joint == JointKind::Free || posed {
            pose = pose * joint_transform(&b.joint, &q[b.q_offset..b.q_offset + b.nq()]);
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
        let servo_damping = |k: usize| servos.map_or(0.0, |sv| sv[k].kv);
        match b.joint {
            JointKind::Free => {
                let _ = writeln!(s, "{pad}  <freejoint name=\"j_{name}\"/>");
            }
            JointKind::Ball if posed => {
                for (k, (a, axis)) in HINGE_AXES.into_iter().enumerate() {
                    let damping = damping + servo_damping(b.v_offset + k);
                    let _ = writeln!(
                        s,
                        "{pad}  <joint name=\"j_{name}_{a}\" type=\"hinge\" axis=\"{}\" damping=\"{damping}\"/>",
                        v3(axis)
                    );
                }
            }
            JointKind::Ball => {
                let _ = writeln!(
                    s,
                    "{pad}  <joint name=\"j_{name}\" type=\"ball\" damping=\"{damping}\"/>"
                );
            }
            JointKind::Hinge { axis } => {
                let damping = damping + servo_damping(b.v_offset);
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
        write_children(s, model, q, i, depth + 1, options, servos)?;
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
    fn servos_pose_the_bodies_split_balls_into_hinges_and_add_position_actuators() {
        let scene = scenes::ragdoll(1.0).unwrap();
        let (model, nv) = (&scene.model, scene.model.nv());
        let mut q = scene.q0.clone();
        // Bend the first hinge: its body's placement carries the angle.
        let (hinge, body) = model
            .bodies()
            .iter()
            .enumerate()
            .find(|(_, b)| matches!(b.joint, JointKind::Hinge { .. }))
            .unwrap();
        q[body.q_offset] = 0.3;
        let servos: Vec<Servo> = (0..nv)
            .map(|k| Servo {
                kp: 10.0 + k as f64,
                kv: 1.0,
            })
            .collect();
        let xml = export_with_servos(model, &q, &MjcfOptions::default(), &servos).unwrap();
        assert_eq!(xml.matches("type=\"ball\"").count(), 0);
        // 10 balls as 3 hinges each, 4 hinges; the free root has no servo.
        assert_eq!(xml.matches("type=\"hinge\"").count(), 34);
        assert_eq!(xml.matches("<position ").count(), 34);
        assert_eq!(xml.matches("<freejoint").count(), 1);
        let k = body.v_offset;
        assert!(xml.contains(&format!("kp=\"{}\"", 10.0 + k as f64)));
        // The servo's damping is the joint's (passive damping is off in these options).
        assert_eq!(xml.matches("damping=\"1\"").count(), 34);
        let oq = body.q_offset;
        let placed = body.parent_from_joint * joint_transform(&body.joint, &q[oq..oq + 1]);
        let line = format!(
            "<body name=\"{}\" pos=\"{}\" quat=\"{}\">",
            body_name(model, hinge),
            v3(placed.translation),
            quat(placed.rotation)
        );
        assert!(xml.contains(&line), "{line}");
        // Zero gains leave the servo out; bad lists are errors.
        let none = vec![Servo::default(); nv];
        let xml = export_with_servos(model, &q, &MjcfOptions::default(), &none).unwrap();
        assert_eq!(xml.matches("<position ").count(), 0);
        assert!(matches!(
            export_with_servos(model, &q, &MjcfOptions::default(), &servos[1..]),
            Err(MjcfError::BadServos { .. })
        ));
        let mut bad = servos.clone();
        bad[7].kv = f64::NAN;
        assert_eq!(
            export_with_servos(model, &q, &MjcfOptions::default(), &bad),
            Err(MjcfError::BadGain(7))
        );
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
