//! What the 3D view shows, as plain data: the camera's matrices and one instance of a unit mesh
//! per drawn piece of a collision shape (a capsule is a cylinder and two spheres). Built on the
//! CPU from [`World`]s each frame and handed to the GPU renderer ([`super::Renderer3d`]), so it
//! can be checked without a GPU.

use std::sync::Arc;

use glam::{DVec3, Mat4, Vec3, Vec4};
use mocap::gltf::SkinnedMesh;
use sim_core::{BodyId, ShapeKind, Transform, World};

use crate::Camera;

/// The unit meshes instances are drawn with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mesh {
    /// A sphere of radius 1 at the origin.
    Sphere,
    /// An open cylinder of radius 1 along Y from −1 to 1.
    Cylinder,
    /// A cube from −1 to 1 on each axis.
    Cube,
}

/// Every mesh, in the order the renderer stores their instances.
pub const MESHES: [Mesh; 3] = [Mesh::Sphere, Mesh::Cylinder, Mesh::Cube];

/// One drawn mesh: `world_from_mesh` applied after scaling the unit mesh by `scale`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instance {
    /// Which unit mesh.
    pub mesh: Mesh,
    /// Rigid placement, world frame, m.
    pub world_from_mesh: Transform,
    /// Scale along the mesh's axes before the placement (radius, half length, half extents), m.
    pub scale: Vec3,
    /// Linear RGBA colour (alpha below 1 for the ghost).
    pub color: Vec4,
}

impl Instance {
    /// The instance's vertex data as the shader reads it: rotation columns with the
    /// translation in their `w`, the scale, the colour (20 floats).
    pub fn gpu_words(&self) -> [f32; 20] {
        let r = glam::DMat3::from_quat(self.world_from_mesh.rotation).as_mat3();
        let t = self.world_from_mesh.translation.as_vec3();
        let mut w = [0.0; 20];
        w[0..4].copy_from_slice(&r.x_axis.extend(t.x).to_array());
        w[4..8].copy_from_slice(&r.y_axis.extend(t.y).to_array());
        w[8..12].copy_from_slice(&r.z_axis.extend(t.z).to_array());
        w[12..16].copy_from_slice(&self.scale.extend(0.0).to_array());
        w[16..20].copy_from_slice(&self.color.to_array());
        w
    }
}

/// The linear colour of the character's bodies (a warm skin tone, varied per body so limbs
/// stand apart).
pub fn body_color(body: BodyId) -> Vec4 {
    let shade = 0.7 + 0.3 * (body.0 as f32 * 0.37).sin().abs();
    Vec4::new(0.6 * shade, 0.28 * shade, 0.12 * shade, 1.0)
}

/// Linear colour of the selected body.
pub const SELECTED_COLOR: Vec4 = Vec4::new(0.19, 0.64, 1.0, 1.0);
/// Linear colour of static geometry other than the ground (tables, obstacles).
pub const STATIC_COLOR: Vec4 = Vec4::new(0.05, 0.22, 0.12, 1.0);
/// Linear colour and opacity of the reference ghost.
pub const GHOST_COLOR: Vec4 = Vec4::new(0.15, 0.45, 1.0, 0.18);

/// Most joints a skinned mesh may have (the shader's uniform array of skin matrices).
pub const MAX_SKIN_JOINTS: usize = 255;
/// Linear colour of a skinned mesh.
pub const SKIN_COLOR: Vec4 = Vec4::new(0.55, 0.3, 0.17, 1.0);

/// A skinned mesh posed for one frame: deformed on the GPU by linear blend skinning.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinDraw {
    /// The mesh (uploaded once; a new `Arc` uploads again).
    pub mesh: Arc<SkinnedMesh>,
    /// One skin matrix per skeleton joint, `joint_world · inverse_bind`, world frame, m (at
    /// most [`MAX_SKIN_JOINTS`]; see [`SkinnedMesh::skin_matrices`]).
    pub matrices: Vec<Mat4>,
    /// Linear RGBA colour.
    pub color: Vec4,
}

/// A frame of the 3D view.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene3d {
    /// World to clip space of the camera (wgpu's 0..1 depth).
    pub view_proj: Mat4,
    /// Eye position, world, m.
    pub eye: Vec3,
    /// Where the light's shadow map is centred, world, m.
    pub focus: Vec3,
    /// Opaque instances.
    pub opaque: Vec<Instance>,
    /// Translucent instances (the ghost), drawn after the opaque ones without depth writes.
    pub ghost: Vec<Instance>,
    /// A skinned mesh drawn with the opaque layer.
    pub skin: Option<SkinDraw>,
}

/// Closest and farthest distances drawn, m.
pub const NEAR_FAR_M: (f32, f32) = (0.05, 100.0);
/// Unit direction toward the light (from above, in front and to the side).
pub const LIGHT_DIR: Vec3 = Vec3::new(0.35, 0.85, 0.4);
/// Half size of the square the shadow map covers around the focus, m.
pub const SHADOW_HALF_EXTENT_M: f32 = 4.0;

impl Scene3d {
    /// An empty frame seen by `camera` on a view `aspect` (width / height) wide.
    pub fn new(camera: &Camera, aspect: f32) -> Scene3d {
        let eye = camera.eye().as_vec3();
        let view = Mat4::look_at_rh(eye, camera.target.as_vec3(), Vec3::Y);
        let proj = Mat4::perspective_rh(
            camera.fov_y as f32,
            aspect.max(1e-3),
            NEAR_FAR_M.0,
            NEAR_FAR_M.1,
        );
        Scene3d {
            view_proj: proj * view,
            eye,
            focus: camera.target.as_vec3() * Vec3::new(1.0, 0.0, 1.0),
            opaque: Vec::new(),
            ghost: Vec::new(),
            skin: None,
        }
    }

    /// World to clip space of the light: an orthographic box around the focus.
    pub fn light_view_proj(&self) -> Mat4 {
        let l = LIGHT_DIR.normalize();
        let view = Mat4::look_at_rh(self.focus + l * 10.0, self.focus, Vec3::Y);
        let e = SHADOW_HALF_EXTENT_M;
        Mat4::orthographic_rh(-e, e, -e, e, 0.1, 25.0) * view
    }

    /// Adds the shapes of `world`'s moving bodies (and its static shapes but the ground plane)
    /// to the opaque layer, `selected` highlighted.
    pub fn add_world(&mut self, world: &World, selected: Option<BodyId>) {
        self.add_world_except(world, selected, 0..0);
    }

    /// [`Scene3d::add_world`] without the shapes of bodies `skip` (sim-core indices: a
    /// character drawn as a skinned mesh instead).
    pub fn add_world_except(
        &mut self,
        world: &World,
        selected: Option<BodyId>,
        skip: std::ops::Range<usize>,
    ) {
        for s in world.model().shapes() {
            if skip.contains(&(s.body.0 as usize)) {
                continue;
            }
            let color = if s.body == BodyId::WORLD {
                STATIC_COLOR
            } else if selected == Some(s.body) {
                SELECTED_COLOR
            } else {
                body_color(s.body)
            };
            let at = world.world_from_body(s.body) * s.body_from_shape;
            push_shape(&mut self.opaque, &s.kind, &at, color);
        }
    }

    /// Adds the shapes of `world`'s bodies `bodies` (sim-core indices: a character's, posed at
    /// its reference) to the ghost layer.
    pub fn add_ghost(&mut self, world: &World, bodies: std::ops::Range<usize>) {
        for s in world.model().shapes() {
            if s.body == BodyId::WORLD || !bodies.contains(&(s.body.0 as usize)) {
                continue;
            }
            let at = world.world_from_body(s.body) * s.body_from_shape;
            push_shape(&mut self.ghost, &s.kind, &at, GHOST_COLOR);
        }
    }
}

/// The instances of one shape placed at `at`; none for a plane (the renderer draws the ground).
fn push_shape(out: &mut Vec<Instance>, kind: &ShapeKind, at: &Transform, color: Vec4) {
    let instance = |mesh, world_from_mesh, scale| Instance {
        mesh,
        world_from_mesh,
        scale,
        color,
    };
    match *kind {
        ShapeKind::Sphere { radius } => {
            out.push(instance(Mesh::Sphere, *at, Vec3::splat(radius as f32)));
        }
        ShapeKind::Capsule {
            radius,
            half_length,
        } => {
            let r = radius as f32;
            out.push(instance(
                Mesh::Cylinder,
                *at,
                Vec3::new(r, half_length as f32, r),
            ));
            for end in [-1.0, 1.0] {
                let cap = Transform {
                    translation: at.transform_point(DVec3::Y * half_length * end),
                    rotation: at.rotation,
                };
                out.push(instance(Mesh::Sphere, cap, Vec3::splat(r)));
            }
        }
        ShapeKind::Box { half_extents } => {
            out.push(instance(Mesh::Cube, *at, half_extents.as_vec3()));
        }
        ShapeKind::Plane => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_capsule_is_a_cylinder_and_two_end_spheres() {
        let mut out = Vec::new();
        let at = Transform {
            translation: DVec3::new(1.0, 2.0, 3.0),
            rotation: glam::DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2),
        };
        let kind = ShapeKind::Capsule {
            radius: 0.1,
            half_length: 0.3,
        };
        push_shape(&mut out, &kind, &at, Vec4::ONE);
        assert_eq!(out.len(), 3);
        assert_eq!(out[0].mesh, Mesh::Cylinder);
        assert_eq!(out[0].scale, Vec3::new(0.1, 0.3, 0.1));
        // Rotated a quarter turn about Z, the local Y axis points along −X.
        let ends: Vec<DVec3> = out[1..]
            .iter()
            .map(|i| i.world_from_mesh.translation)
            .collect();
        assert!(
            ends[0].distance(DVec3::new(1.3, 2.0, 3.0)) < 1e-12,
            "{ends:?}"
        );
        assert!(
            ends[1].distance(DVec3::new(0.7, 2.0, 3.0)) < 1e-12,
            "{ends:?}"
        );
    }

    #[test]
    fn the_view_projection_agrees_with_the_painter_camera() {
        // The GPU view and the egui overlays (and picking) must see the same picture.
        let camera = Camera {
            yaw: -0.7,
            pitch: 0.3,
            ..Camera::default()
        };
        let rect = eframe::egui::Rect::from_min_size(
            eframe::egui::pos2(0.0, 0.0),
            eframe::egui::vec2(800.0, 500.0),
        );
        let scene = Scene3d::new(&camera, 800.0 / 500.0);
        let p = DVec3::new(0.4, 1.3, -0.2);
        let (screen, _) = camera.project(p, rect).expect("in front");
        let clip = scene.view_proj * p.as_vec3().extend(1.0);
        let ndc = clip.truncate() / clip.w;
        let x = (ndc.x * 0.5 + 0.5) * 800.0;
        let y = (0.5 - ndc.y * 0.5) * 500.0;
        assert!((x - screen.x).abs() < 0.01 && (y - screen.y).abs() < 0.01);
        assert!((0.0..1.0).contains(&ndc.z));
    }

    #[test]
    fn the_ghost_layer_is_translucent_and_skips_static_shapes() {
        let world = sim_core::scenes::ragdoll(1.0).expect("builds").world();
        let mut scene = Scene3d::new(&Camera::default(), 1.5);
        scene.add_ghost(&world, 0..world.model().body_count());
        scene.add_world(&world, None);
        assert!(!scene.ghost.is_empty());
        assert!(scene.ghost.iter().all(|i| i.color.w < 1.0));
        assert!(scene.opaque.iter().all(|i| i.color.w == 1.0));
        assert_eq!(scene.ghost.len(), scene.opaque.len());
        let before = scene.ghost.len();
        scene.add_ghost(&world, 2..3);
        // Only body 2's shapes: one instance each, three for a capsule.
        let model = world.model();
        let shapes = model.shapes().iter().filter(|s| s.body.0 == 2).count();
        let added = scene.ghost.len() - before;
        assert!(
            shapes > 0 && (shapes..=3 * shapes).contains(&added),
            "{added} for {shapes}"
        );
    }
}
