//! Skinned meshes: the triangles of every mesh node bound to the chosen skin, with four joint
//! influences per vertex, ready for linear blend skinning on the GPU.
//! Specification: Khronos glTF 2.0, §3.7.2 (meshes, primitives, attributes), §3.7.3 (skinned
//! mesh attributes JOINTS_n / WEIGHTS_n), §3.7.3.2 (joint matrices) and §3.6 (accessors).

use ::gltf::json::Root;
use ::gltf::json::accessor::{ComponentType, Type};
use ::gltf::json::mesh::{Mode, Semantic};
use ::gltf::json::validation::Checked;
use glam::{DMat4, DVec3, Mat4, Vec3, Vec4};

use super::buffer::{Format, accessor_format, read_accessor, read_mat4_accessor};
use super::invalid;
use crate::{ParseError, ParseErrorKind};

/// Influences per vertex (one JOINTS/WEIGHTS set, a `vec4` in a shader).
const INFLUENCES: usize = 4;

/// A triangle mesh bound to a [`Skeleton`](crate::Skeleton), as [`read`](super::read) returns it
/// in [`GltfAnimation::mesh`](super::GltfAnimation::mesh).
///
/// Frame and units: metres, in the glTF file's bind space — the space the joint matrices
/// `joint_world · inverse_bind` map into the world (Y up, the frame of the skeleton and clip
/// returned beside it). For the usual file, whose inverse bind matrices invert the joints' world
/// transforms at bind time, that space is the world frame at bind time.
///
/// Skinning (glTF 2.0 §3.7.3.2, linear blend skinning, which [`SkinnedMesh::skin`] defines and
/// the viewer's shader follows): with `joint_world[j]` the world transform `world_from_joint` of
/// skeleton joint `j` (from [`Clip::world_matrices_into`](crate::Clip::world_matrices_into)),
///
/// ```text
/// skin_matrix[j] = joint_world[j] · inverse_bind[j]
/// p_world        = Σ_i weights[v][i] · skin_matrix[joints[v][i]] · positions[v]
/// ```
///
/// All vertex arrays have one element per vertex; `indices` holds three per triangle.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SkinnedMesh {
    /// Vertex positions, metres, in bind space.
    pub positions: Vec<[f32; 3]>,
    /// Unit vertex normals in bind space: the file's NORMAL attribute, or, for a primitive
    /// without one, the area-weighted average of the normals of the triangles using the vertex
    /// (`[0, 1, 0]` for a vertex of no triangle with area). To skin one, use the blended
    /// matrix's linear part (its inverse transpose under non-uniform scale) and renormalise:
    /// `inverse_bind` may carry the file's scale.
    pub normals: Vec<[f32; 3]>,
    /// The four joints influencing each vertex, as indices into the skeleton's joints (parents
    /// first, as [`GltfAnimation::skeleton`](super::GltfAnimation::skeleton)), not the glTF
    /// skin's `joints` array. Unused slots have weight 0.
    pub joints: Vec<[u16; 4]>,
    /// Weight of each of `joints`, each in [0, 1], summing to 1 for every vertex.
    pub weights: Vec<[f32; 4]>,
    /// Triangle list (glTF mode 4, TRIANGLES): three vertex indices per triangle,
    /// counter-clockwise front faces.
    pub indices: Vec<u32>,
    /// Per skeleton joint, the matrix taking bind-space points to the joint's frame, in the
    /// skeleton's convention (see the type's docs): the skin's inverse bind matrix composed
    /// with the joint's rest frame as the reader defines it; the identity composition when the
    /// skin has no `inverseBindMatrices`.
    pub inverse_bind: Vec<Mat4>,
}

impl SkinnedMesh {
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// `skin_matrix[j] = joint_world[j] · inverse_bind[j]` for every skeleton joint, into `out`
    /// (resized to the joint count). A joint missing from `joint_world` counts as the identity.
    pub fn skin_matrices(&self, joint_world: &[Mat4], out: &mut Vec<Mat4>) {
        debug_assert!(joint_world.len() >= self.inverse_bind.len());
        out.clear();
        out.extend(
            self.inverse_bind
                .iter()
                .enumerate()
                .map(|(j, ib)| joint_world.get(j).copied().unwrap_or(Mat4::IDENTITY) * *ib),
        );
    }

    /// Linear blend skinning on the CPU, the reference for the GPU shader: every vertex's world
    /// position, metres, into `out` (resized to the vertex count), with `joint_world[j]` the
    /// world transform `world_from_joint` of skeleton joint `j`. A joint index beyond
    /// `joint_world` counts as the identity (the reader never produces one).
    pub fn skin(&self, joint_world: &[Mat4], out: &mut Vec<[f32; 3]>) {
        let mut skin = Vec::with_capacity(self.inverse_bind.len());
        self.skin_matrices(joint_world, &mut skin);
        out.clear();
        out.extend(
            self.positions
                .iter()
                .zip(&self.joints)
                .zip(&self.weights)
                .map(|((p, joints), weights)| {
                    let p = Vec4::new(p[0], p[1], p[2], 1.0);
                    let mut q = Vec4::ZERO;
                    for (&j, &w) in joints.iter().zip(weights) {
                        if w != 0.0 {
                            let m = skin.get(usize::from(j)).unwrap_or(&Mat4::IDENTITY);
                            q += w * (*m * p);
                        }
                    }
                    q.truncate().to_array()
                }),
        );
    }
}

/// The mesh of every mesh node whose `skin` is `skin`, merged, and the primitives skipped (with
/// the reason). `joint_nodes` are the skeleton's joint nodes (parents first) and
/// `joint_from_rest_world[j]` is `J_j(rest)⁻¹ · G_j(rest)`: the skeleton joint's rest frame
/// inverted, times the node's rest world matrix, so that `J(t) · that · IBM = G(t) · IBM` at every
/// frame of the clip (the clip's `J(t)` differs from the node's `G(t)` by the fixed rest rotation
/// and scale). `None` when no triangles are bound to the skin.
pub(super) fn read_skinned_mesh(
    root: &Root,
    buffers: &[Vec<u8>],
    skin: usize,
    joint_nodes: &[usize],
    joint_from_rest_world: &[DMat4],
) -> Result<(Option<SkinnedMesh>, Vec<String>), ParseError> {
    let mut meshes: Vec<usize> = Vec::new();
    for node in &root.nodes {
        if node.skin.map(|s| s.value()) == Some(skin)
            && let Some(m) = node.mesh.map(|m| m.value())
            && !meshes.contains(&m)
        {
            // A mesh instanced by several nodes with the same skin lands in the same place
            // (a skinned node's own transform is ignored, §3.7.3.2), so it is read once.
            meshes.push(m);
        }
    }
    let mut skipped = Vec::new();
    if meshes.is_empty() {
        return Ok((None, skipped));
    }
    let inverse_bind =
        inverse_bind_matrices(root, buffers, skin, joint_nodes, joint_from_rest_world)?;
    // Skin joint k (the glTF JOINTS_n value) is skeleton joint skin_to_skeleton[k].
    let skin_nodes: Vec<usize> = root.skins[skin].joints.iter().map(|n| n.value()).collect();
    let skeleton_index: std::collections::HashMap<usize, usize> = joint_nodes
        .iter()
        .enumerate()
        .map(|(j, &n)| (n, j))
        .collect();
    let skin_to_skeleton: Vec<u16> = skin_nodes
        .iter()
        .map(|n| {
            let j = skeleton_index.get(n).copied().unwrap_or(0);
            u16::try_from(j).map_err(|_| {
                invalid(format!(
                    "skins[{skin}] has {} joints; at most 65536 can be skinned",
                    skin_nodes.len()
                ))
            })
        })
        .collect::<Result<_, _>>()?;

    let mut out = SkinnedMesh {
        inverse_bind,
        ..SkinnedMesh::default()
    };
    for m in meshes {
        let Some(mesh) = root.meshes.get(m) else {
            return Err(invalid(format!(
                "a node with skin {skin} refers to mesh {m}, which does not exist"
            )));
        };
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let here = format!("meshes[{m}].primitives[{p}]");
            match primitive.mode {
                Checked::Valid(Mode::Triangles) => {}
                Checked::Valid(mode) => {
                    skipped.push(format!(
                        "{here}: mode {} ({}) is not TRIANGLES (4); skipped",
                        mode.as_gl_enum(),
                        mode_name(mode)
                    ));
                    continue;
                }
                Checked::Invalid => return Err(invalid(format!("{here}.mode is not known"))),
            }
            if primitive.targets.as_ref().is_some_and(|t| !t.is_empty()) {
                skipped.push(format!(
                    "{here}: morph targets are ignored (the base shape is read)"
                ));
            }
            read_primitive(
                root,
                buffers,
                primitive,
                &here,
                &skin_to_skeleton,
                skin,
                &mut out,
            )?;
        }
    }
    if out.indices.is_empty() {
        return Ok((None, skipped));
    }
    Ok((Some(out), skipped))
}

fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Points => "POINTS",
        Mode::Lines => "LINES",
        Mode::LineLoop => "LINE_LOOP",
        Mode::LineStrip => "LINE_STRIP",
        Mode::Triangles => "TRIANGLES",
        Mode::TriangleStrip => "TRIANGLE_STRIP",
        Mode::TriangleFan => "TRIANGLE_FAN",
    }
}

/// Per skeleton joint, `joint_from_rest_world · IBM` (IBM the identity without an accessor).
fn inverse_bind_matrices(
    root: &Root,
    buffers: &[Vec<u8>],
    skin: usize,
    joint_nodes: &[usize],
    joint_from_rest_world: &[DMat4],
) -> Result<Vec<Mat4>, ParseError> {
    let skin_json = &root.skins[skin];
    let n = skin_json.joints.len();
    let ibm: Vec<DMat4> = match skin_json.inverse_bind_matrices {
        None => vec![DMat4::IDENTITY; n],
        Some(a) => {
            let what = format!("skins[{skin}].inverseBindMatrices");
            let a = a.value();
            let format = accessor_format(root, a, &what)?;
            if !(format.type_ == Type::Mat4 && format.component == ComponentType::F32) {
                return Err(invalid(format!(
                    "{what}: expected MAT4 of FLOAT, found {format}"
                )));
            }
            let values =
                read_mat4_accessor(root, a, buffers, &what).map_err(|e| prefix(e, &what))?;
            if values.len() / 16 < n {
                return Err(invalid(format!(
                    "{what}: expected at least {n} MAT4 elements (one per joint), found {}",
                    values.len() / 16
                )));
            }
            if values.iter().any(|v| !v.is_finite()) {
                return Err(invalid(format!("{what} has a non-finite value")));
            }
            values
                .chunks_exact(16)
                .take(n)
                .map(|c| {
                    let mut cols = [0.0; 16];
                    cols.copy_from_slice(c);
                    DMat4::from_cols_array(&cols)
                })
                .collect()
        }
    };
    let skin_index: std::collections::HashMap<usize, usize> = skin_json
        .joints
        .iter()
        .enumerate()
        .map(|(k, n)| (n.value(), k))
        .collect();
    joint_nodes
        .iter()
        .zip(joint_from_rest_world)
        .map(|(node, from_rest)| {
            let k = skin_index.get(node).copied().unwrap_or(0);
            let m = (*from_rest * ibm[k]).as_mat4();
            if m.is_finite() {
                Ok(m)
            } else {
                Err(invalid(format!(
                    "skins[{skin}]: the inverse bind matrix of node {node} is not finite in f32"
                )))
            }
        })
        .collect()
}

/// Puts `what: ` in front of an accessor error's message (accessor reads name the accessor, not
/// the attribute that refers to it).
fn prefix(e: ParseError, what: &str) -> ParseError {
    match e.kind {
        ParseErrorKind::Invalid(msg) if !msg.starts_with(what) => invalid(format!("{what}: {msg}")),
        kind => ParseError { kind, ..e },
    }
}

/// The accessor of attribute `semantic`, if the primitive has it.
fn attribute(primitive: &::gltf::json::mesh::Primitive, semantic: Semantic) -> Option<usize> {
    primitive
        .attributes
        .get(&Checked::Valid(semantic))
        .map(|a| a.value())
}

/// Reads attribute `name` of `here` as `count × dims` values after checking its format with
/// `allowed` (described as `expected` in the error).
#[allow(clippy::too_many_arguments)] // each is one fact about the attribute; a struct would only rename them
fn read_attribute(
    root: &Root,
    buffers: &[Vec<u8>],
    a: usize,
    what: &str,
    dims: usize,
    count: Option<usize>,
    allowed: &dyn Fn(Format) -> bool,
    expected: &str,
) -> Result<Vec<f64>, ParseError> {
    let format = accessor_format(root, a, what)?;
    if !allowed(format) {
        return Err(invalid(format!(
            "{what}: expected {expected}, found {format}"
        )));
    }
    let (values, _) = read_accessor(root, a, buffers, what).map_err(|e| prefix(e, what))?;
    if let Some(count) = count
        && values.len() != count * dims
    {
        return Err(invalid(format!(
            "{what}: expected {count} elements (as POSITION), found {}",
            values.len() / dims
        )));
    }
    if values.iter().any(|v| !v.is_finite()) {
        return Err(invalid(format!("{what} has a non-finite value")));
    }
    Ok(values)
}

/// Appends one TRIANGLES primitive to `out`.
fn read_primitive(
    root: &Root,
    buffers: &[Vec<u8>],
    primitive: &::gltf::json::mesh::Primitive,
    here: &str,
    skin_to_skeleton: &[u16],
    skin: usize,
    out: &mut SkinnedMesh,
) -> Result<(), ParseError> {
    let vec3_float = |f: Format| f.type_ == Type::Vec3 && f.component == ComponentType::F32;
    let what = format!("{here}.attributes.POSITION");
    let Some(a) = attribute(primitive, Semantic::Positions) else {
        return Err(invalid(format!(
            "{here}: expected a POSITION attribute, found none"
        )));
    };
    let positions = read_attribute(
        root,
        buffers,
        a,
        &what,
        3,
        None,
        &vec3_float,
        "VEC3 of FLOAT",
    )?;
    let n = positions.len() / 3;
    let base = out.positions.len();
    let total = base
        .checked_add(n)
        .filter(|&t| u32::try_from(t).is_ok())
        .ok_or_else(|| {
            invalid(format!(
                "{what}: more than 2^32 vertices in the skinned mesh"
            ))
        })?;
    debug_assert!(total >= base);

    let normals = match attribute(primitive, Semantic::Normals) {
        Some(a) => Some(read_attribute(
            root,
            buffers,
            a,
            &format!("{here}.attributes.NORMAL"),
            3,
            Some(n),
            &vec3_float,
            "VEC3 of FLOAT",
        )?),
        None => None,
    };

    // Every JOINTS_k / WEIGHTS_k set, k = 0, 1, …: (joint, weight) pairs per vertex.
    let mut influences: Vec<Vec<(u16, f64)>> = vec![Vec::with_capacity(INFLUENCES); n];
    let mut set = 0u32;
    while let Some(ja) = attribute(primitive, Semantic::Joints(set)) {
        let jwhat = format!("{here}.attributes.JOINTS_{set}");
        let wwhat = format!("{here}.attributes.WEIGHTS_{set}");
        let Some(wa) = attribute(primitive, Semantic::Weights(set)) else {
            return Err(invalid(format!(
                "{here}: expected WEIGHTS_{set} beside JOINTS_{set}, found none"
            )));
        };
        let joints = read_attribute(
            root,
            buffers,
            ja,
            &jwhat,
            INFLUENCES,
            Some(n),
            &|f| {
                f.type_ == Type::Vec4
                    && !f.normalized
                    && matches!(f.component, ComponentType::U8 | ComponentType::U16)
            },
            "VEC4 of UNSIGNED_BYTE or UNSIGNED_SHORT",
        )?;
        let weights = read_attribute(
            root,
            buffers,
            wa,
            &wwhat,
            INFLUENCES,
            Some(n),
            &|f| {
                f.type_ == Type::Vec4
                    && match f.component {
                        ComponentType::F32 => true,
                        ComponentType::U8 | ComponentType::U16 => f.normalized,
                        _ => false,
                    }
            },
            "VEC4 of FLOAT or of normalized UNSIGNED_BYTE or UNSIGNED_SHORT",
        )?;
        for (v, (js, ws)) in joints
            .chunks_exact(INFLUENCES)
            .zip(weights.chunks_exact(INFLUENCES))
            .enumerate()
        {
            for (&j, &w) in js.iter().zip(ws) {
                // j is an integer read from u8/u16, so the cast is exact.
                let k = j as usize;
                let Some(&joint) = skin_to_skeleton.get(k) else {
                    return Err(invalid(format!(
                        "{jwhat}: vertex {v} refers to joint {k}, but skins[{skin}] has {} joints",
                        skin_to_skeleton.len()
                    )));
                };
                if w < 0.0 {
                    return Err(invalid(format!(
                        "{wwhat}: vertex {v} has a negative weight {w}"
                    )));
                }
                influences[v].push((joint, w));
            }
        }
        set += 1;
    }
    if set == 0 {
        return Err(invalid(format!(
            "{here}: expected JOINTS_0 and WEIGHTS_0 (a skinned mesh needs them), found no JOINTS_0"
        )));
    }

    let indices: Vec<u32> = match primitive.indices {
        None => {
            if n % 3 != 0 {
                return Err(invalid(format!(
                    "{here}: expected a multiple of 3 vertices for TRIANGLES without indices, \
                     found {n}"
                )));
            }
            (0..n as u32).collect()
        }
        Some(a) => {
            let what = format!("{here}.indices");
            let values = read_attribute(
                root,
                buffers,
                a.value(),
                &what,
                1,
                None,
                &|f| {
                    f.type_ == Type::Scalar
                        && !f.normalized
                        && matches!(
                            f.component,
                            ComponentType::U8 | ComponentType::U16 | ComponentType::U32
                        )
                },
                "SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
            )?;
            if values.len() % 3 != 0 {
                return Err(invalid(format!(
                    "{what}: expected a multiple of 3 indices for TRIANGLES, found {}",
                    values.len()
                )));
            }
            let mut indices = Vec::with_capacity(values.len());
            for (i, &x) in values.iter().enumerate() {
                // x is an integer read from u8/u16/u32, so the cast is exact.
                let x = x as u32;
                if x as usize >= n {
                    return Err(invalid(format!(
                        "{what}: index {i} is {x}, expected one below the vertex count {n}"
                    )));
                }
                indices.push(x);
            }
            indices
        }
    };

    // Area-weighted normals: the cross product of two edges is twice the triangle's area along
    // its normal, so summing them weights each face by its area.
    let normals = normals.unwrap_or_else(|| {
        let mut sum = vec![DVec3::ZERO; n];
        let at = |i: u32| {
            let i = i as usize * 3;
            DVec3::new(positions[i], positions[i + 1], positions[i + 2])
        };
        for t in indices.chunks_exact(3) {
            let face = (at(t[1]) - at(t[0])).cross(at(t[2]) - at(t[0]));
            for &i in t {
                sum[i as usize] += face;
            }
        }
        sum.iter()
            .flat_map(|s| s.normalize_or(DVec3::Y).to_array())
            .collect()
    });

    out.positions.extend(
        positions
            .chunks_exact(3)
            .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32]),
    );
    out.normals.extend(normals.chunks_exact(3).map(|c| {
        Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32)
            .normalize_or(Vec3::Y)
            .to_array()
    }));
    for (v, mut inf) in influences.into_iter().enumerate() {
        if inf.len() > INFLUENCES {
            // More than one set: keep the four strongest (stable, so ties keep file order).
            inf.sort_by(|a, b| b.1.total_cmp(&a.1));
            inf.truncate(INFLUENCES);
        }
        let sum: f64 = inf.iter().map(|(_, w)| w).sum();
        if sum <= 0.0 {
            return Err(invalid(format!(
                "{here}.attributes.WEIGHTS_0: vertex {v} has weights summing to 0"
            )));
        }
        let mut joints = [0u16; INFLUENCES];
        let mut weights = [0f32; INFLUENCES];
        for (i, (j, w)) in inf.into_iter().enumerate() {
            joints[i] = j;
            weights[i] = (w / sum) as f32;
        }
        out.joints.push(joints);
        out.weights.push(weights);
    }
    let offset = base as u32; // checked above: base + n fits in u32
    out.indices.extend(indices.iter().map(|i| i + offset));
    Ok(())
}

#[cfg(test)]
mod tests {
    use base64::Engine as _;
    use glam::{DQuat, DVec4};
    use serde_json::{Value, json};

    use super::*;
    use crate::gltf::{ReadOptions, read};

    /// Skinned positions must match the glTF joint matrices to f32 precision, metres.
    const SKIN_M: f32 = 1e-5;

    /// The rest (and bind) world matrices of the synthetic rig: an armature turned 90° about Y
    /// and scaled 2×, a hip 1 unit up, a knee 1 unit above it with a 30° rest rotation about X.
    fn armature() -> DMat4 {
        DMat4::from_scale_rotation_translation(
            DVec3::splat(2.0),
            DQuat::from_rotation_y(90f64.to_radians()),
            DVec3::ZERO,
        )
    }
    fn knee_rest() -> DQuat {
        DQuat::from_rotation_x(30f64.to_radians())
    }
    fn hip_world() -> DMat4 {
        armature() * DMat4::from_translation(DVec3::Y)
    }
    fn knee_world(bend: DQuat) -> DMat4 {
        hip_world() * DMat4::from_rotation_translation(knee_rest() * bend, DVec3::Y)
    }
    /// At t = 1 s the knee turns a further 90° about its local Z.
    fn bend() -> DQuat {
        DQuat::from_rotation_z(90f64.to_radians())
    }

    /// A quad from the hip (world y = 2) to above the knee (world y = 4 → 5), with the skin's
    /// joints listed child first (`[knee, hip]`, the reverse of the skeleton's order), UNSIGNED_BYTE
    /// joints, normalised UNSIGNED_BYTE weights and UNSIGNED_BYTE indices.
    fn synthetic(edit: impl FnOnce(&mut Value)) -> Vec<u8> {
        let positions: [[f32; 3]; 4] = [
            [-0.5, 2.0, 0.0],
            [0.5, 2.0, 0.0],
            [-0.5, 5.0, 0.0],
            [0.5, 5.0, 0.0],
        ];
        // Skin joint 1 is the hip, 0 the knee. Vertex 2's weights (100, 100) sum to 200/255 and
        // are normalised to one half each.
        let joints: [[u8; 4]; 4] = [[1, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 1, 0, 0]];
        let weights: [[u8; 4]; 4] = [
            [255, 0, 0, 0],
            [255, 0, 0, 0],
            [100, 100, 0, 0],
            [255, 0, 0, 0],
        ];
        let indices: [u8; 6] = [0, 1, 3, 0, 3, 2];
        let ibm: Vec<f32> = [knee_world(DQuat::IDENTITY), hip_world()]
            .iter()
            .flat_map(|m| m.inverse().as_mat4().to_cols_array())
            .collect();
        let times = [0f32, 1.0];
        let rotations: Vec<f32> = [knee_rest(), knee_rest() * bend()]
            .iter()
            .flat_map(|q| q.as_quat().to_array())
            .collect();

        let mut data: Vec<u8> = Vec::new();
        let mut views = Vec::new();
        let mut view = |data: &mut Vec<u8>, bytes: Vec<u8>| {
            while !data.len().is_multiple_of(4) {
                data.push(0);
            }
            views.push(json!({"buffer": 0, "byteOffset": data.len(), "byteLength": bytes.len()}));
            data.extend(bytes);
            views.len() - 1
        };
        let floats = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        let vp = view(&mut data, floats(positions.as_flattened()));
        let vj = view(&mut data, joints.as_flattened().to_vec());
        let vw = view(&mut data, weights.as_flattened().to_vec());
        let vi = view(&mut data, indices.to_vec());
        let vm = view(&mut data, floats(&ibm));
        let vt = view(&mut data, floats(&times));
        let vr = view(&mut data, floats(&rotations));
        let mut doc = json!({
            "asset": {"version": "2.0"},
            "nodes": [
                {"mesh": 0, "skin": 0},
                {"children": [2], "rotation": DQuat::from_rotation_y(90f64.to_radians()).as_quat().to_array(),
                 "scale": [2.0, 2.0, 2.0]},
                {"name": "hip", "children": [3], "translation": [0.0, 1.0, 0.0]},
                {"name": "knee", "translation": [0.0, 1.0, 0.0], "rotation": knee_rest().as_quat().to_array()}
            ],
            "meshes": [{"primitives": [{
                "attributes": {"POSITION": 0, "JOINTS_0": 1, "WEIGHTS_0": 2},
                "indices": 3
            }]}],
            "skins": [{"joints": [3, 2], "inverseBindMatrices": 4}],
            "animations": [{"samplers": [{"input": 5, "output": 6}],
                            "channels": [{"sampler": 0, "target": {"node": 3, "path": "rotation"}}]}],
            "buffers": [{"byteLength": data.len(), "uri": format!(
                "data:application/octet-stream;base64,{}",
                base64::engine::general_purpose::STANDARD.encode(&data))}],
            "bufferViews": views,
            "accessors": [
                {"bufferView": vp, "componentType": 5126, "count": 4, "type": "VEC3",
                 "min": [-0.5, 2.0, 0.0], "max": [0.5, 5.0, 0.0]},
                {"bufferView": vj, "componentType": 5121, "count": 4, "type": "VEC4"},
                {"bufferView": vw, "componentType": 5121, "normalized": true, "count": 4, "type": "VEC4"},
                {"bufferView": vi, "componentType": 5121, "count": 6, "type": "SCALAR"},
                {"bufferView": vm, "componentType": 5126, "count": 2, "type": "MAT4"},
                {"bufferView": vt, "componentType": 5126, "count": 2, "type": "SCALAR",
                 "min": [0.0], "max": [1.0]},
                {"bufferView": vr, "componentType": 5126, "count": 2, "type": "VEC4"}
            ]
        });
        edit(&mut doc);
        serde_json::to_vec(&doc).unwrap_or_default()
    }

    /// Appends `item` to the JSON array `array`.
    fn push(array: &mut Value, item: Value) {
        if let Some(a) = array.as_array_mut() {
            a.push(item);
        }
    }

    /// Removes `key` from the JSON object `object`.
    fn remove(object: &mut Value, key: &str) {
        if let Some(o) = object.as_object_mut() {
            o.remove(key);
        }
    }

    fn read_mesh(bytes: &[u8]) -> Result<(SkinnedMesh, crate::gltf::GltfAnimation), ParseError> {
        let anim = read(bytes, &ReadOptions::default())?;
        let mesh = anim.mesh.clone().ok_or_else(|| invalid("no mesh"))?;
        Ok((mesh, anim))
    }

    /// The glTF definition (§3.7.3.2), evaluated directly from the node hierarchy: skin joint
    /// `k`'s matrix is `G_k(t) · IBM_k` with `IBM_k = G_k(bind)⁻¹`.
    fn gltf_skinned(p: [f32; 3], skin_joints: [usize; 2], w: [f64; 2], bend: DQuat) -> DVec3 {
        let g = [knee_world(bend), hip_world()];
        let ib = [knee_world(DQuat::IDENTITY).inverse(), hip_world().inverse()];
        let p = DVec4::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]), 1.0);
        let mut q = DVec4::ZERO;
        for (k, w) in skin_joints.iter().zip(w) {
            q += w * (g[*k] * ib[*k] * p);
        }
        q.truncate()
    }

    fn close(a: [f32; 3], b: DVec3) -> bool {
        (Vec3::from(a) - b.as_vec3()).length() < SKIN_M
    }

    #[test]
    fn synthetic_byte_joints_and_normalised_weights_skin_like_the_gltf_definition() {
        let (mesh, anim) = read_mesh(&synthetic(|_| {})).expect("the synthetic file reads");
        assert_eq!(anim.nodes, [2, 3], "skeleton: hip then knee");
        assert_eq!((mesh.vertex_count(), mesh.triangle_count()), (4, 2));
        assert_eq!(mesh.indices, [0, 1, 3, 0, 3, 2]);
        assert_eq!(mesh.inverse_bind.len(), 2);
        // Skin joint 1 (hip) is skeleton joint 0 and skin joint 0 (knee) is skeleton joint 1.
        assert_eq!(mesh.joints[0], [0, 1, 1, 1]);
        assert_eq!(mesh.weights[0], [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(mesh.joints[2], [1, 0, 1, 1]);
        assert_eq!(mesh.weights[2], [0.5, 0.5, 0.0, 0.0]);
        // No NORMAL: the quad lies in the bind-space XY plane, counter-clockwise about +Z.
        for n in &mesh.normals {
            assert!((Vec3::from(*n) - Vec3::Z).length() < 1e-6, "{n:?}");
        }
        assert!(anim.skipped_primitives.is_empty());

        let mut world = Vec::new();
        let mut skinned = Vec::new();
        // Frame 0 is the bind pose: skinning gives the bind positions back.
        anim.clip.world_matrices_into(&anim.skeleton, 0, &mut world);
        mesh.skin(&world, &mut skinned);
        for (s, p) in skinned.iter().zip(&mesh.positions) {
            assert!(close(*s, Vec3::from(*p).as_dvec3()), "{s:?} vs {p:?}");
        }
        // Frame 1 (t = 1 s): the knee is bent; each vertex lands where glTF's own joint
        // matrices put it, although the clip's joint frames drop the rest rotation and scale.
        anim.clip.world_matrices_into(&anim.skeleton, 1, &mut world);
        mesh.skin(&world, &mut skinned);
        let expected = [
            gltf_skinned(mesh.positions[0], [1, 0], [1.0, 0.0], bend()),
            gltf_skinned(mesh.positions[1], [1, 0], [1.0, 0.0], bend()),
            gltf_skinned(mesh.positions[2], [0, 1], [0.5, 0.5], bend()),
            gltf_skinned(mesh.positions[3], [0, 1], [1.0, 0.0], bend()),
        ];
        for (v, (s, e)) in skinned.iter().zip(expected).enumerate() {
            assert!(close(*s, e), "vertex {v}: {s:?} vs {e}");
        }
        // The knee-only vertex moved: the test is not vacuous.
        assert!(!close(skinned[3], Vec3::from(mesh.positions[3]).as_dvec3()));
    }

    #[test]
    fn primitives_of_every_skinned_node_merge_and_non_triangles_are_skipped() {
        let bytes = synthetic(|v| {
            let primitive = v["meshes"][0]["primitives"][0].clone();
            let mut lines = primitive.clone();
            lines["mode"] = json!(1);
            push(&mut v["meshes"], json!({"primitives": [primitive, lines]}));
            push(&mut v["nodes"], json!({"mesh": 1, "skin": 0}));
            v["scenes"] = json!([{"nodes": [0, 1, 4]}]);
        });
        let (mesh, anim) = read_mesh(&bytes).expect("reads");
        assert_eq!((mesh.vertex_count(), mesh.triangle_count()), (8, 4));
        assert_eq!(&mesh.indices[6..], [4, 5, 7, 4, 7, 6]);
        assert_eq!(
            anim.skipped_primitives,
            ["meshes[1].primitives[1]: mode 1 (LINES) is not TRIANGLES (4); skipped"]
        );
    }

    #[test]
    fn no_indices_gives_a_triangle_list_and_no_inverse_binds_gives_the_rest_frames() {
        let bytes = synthetic(|v| {
            for a in 0..3 {
                v["accessors"][a]["count"] = json!(3);
            }
            remove(&mut v["meshes"][0]["primitives"][0], "indices");
            remove(&mut v["skins"][0], "inverseBindMatrices");
        });
        let (mesh, anim) = read_mesh(&bytes).expect("reads");
        assert_eq!(mesh.indices, [0, 1, 2]);
        // IBM = identity: inverse_bind[j] = T(−P_j) · G_j(rest), here for the hip.
        let hip =
            (DMat4::from_translation(-anim.skeleton.joints[0].offset) * hip_world()).as_mat4();
        assert!(mesh.inverse_bind[0].abs_diff_eq(hip, 1e-6));
    }

    #[test]
    fn a_file_without_a_skinned_mesh_has_none() {
        let bytes = synthetic(|v| {
            remove(&mut v["nodes"][0], "skin");
        });
        let anim = read(&bytes, &ReadOptions::default()).expect("reads");
        assert_eq!(anim.mesh, None);
    }

    #[test]
    fn bad_meshes_give_errors_naming_the_json_path() {
        let at = "meshes[0].primitives[0]";
        let cases: Vec<(&str, Vec<u8>, String)> = vec![
            (
                "joint beyond the skin",
                synthetic(|v| v["skins"][0]["joints"] = json!([3])),
                // The hip is not a joint any more, so skin joint 1 does not exist.
                format!(
                    "{at}.attributes.JOINTS_0: vertex 0 refers to joint 1, but skins[0] has 1 joints"
                ),
            ),
            (
                "weights count",
                synthetic(|v| v["accessors"][2]["count"] = json!(3)),
                format!("{at}.attributes.WEIGHTS_0: expected 4 elements (as POSITION), found 3"),
            ),
            (
                "normal count",
                synthetic(|v| {
                    v["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(7);
                    let normals = json!({"bufferView": 0, "componentType": 5126, "count": 3,
                                         "type": "VEC3"});
                    push(&mut v["accessors"], normals);
                }),
                format!("{at}.attributes.NORMAL: expected 4 elements (as POSITION), found 3"),
            ),
            (
                "accessor index",
                synthetic(|v| {
                    v["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = json!(99)
                }),
                format!("invalid glTF: {at}.attributes[\"JOINTS_0\"]: Index out of bounds"),
            ),
            (
                "truncated joints",
                synthetic(|v| v["bufferViews"][1]["byteLength"] = json!(15)),
                format!(
                    "{at}.attributes.JOINTS_0: accessors[1]: 4 elements of 4 bytes (stride 4, \
                     offset 0) do not fit in bufferViews[1] of 15 bytes"
                ),
            ),
            (
                "truncated buffer",
                synthetic(|v| {
                    let uri = v["buffers"][0]["uri"]
                        .as_str()
                        .unwrap_or_default()
                        .to_string();
                    v["buffers"][0]["uri"] = json!(&uri[..uri.len() - 8]);
                }),
                String::from("buffers[0]: byteLength is 256 but the data has 252 bytes"),
            ),
            (
                "index beyond the vertices",
                // The weights' bytes as indices: the first is 255.
                synthetic(|v| v["accessors"][3]["bufferView"] = json!(2)),
                format!("{at}.indices: index 0 is 255, expected one below the vertex count 4"),
            ),
            (
                "joints as floats",
                synthetic(|v| v["accessors"][1]["componentType"] = json!(5126)),
                format!(
                    "{at}.attributes.JOINTS_0: expected VEC4 of UNSIGNED_BYTE or \
                     UNSIGNED_SHORT, found VEC4 of FLOAT"
                ),
            ),
            (
                "weights summing to zero",
                // Bytes 8..12 of the positions are vertex 0's z = 0.0: four zero weights.
                synthetic(|v| {
                    v["accessors"][2]["bufferView"] = json!(0);
                    v["accessors"][2]["byteOffset"] = json!(8);
                }),
                format!("{at}.attributes.WEIGHTS_0: vertex 0 has weights summing to 0"),
            ),
            (
                "weights not normalised",
                synthetic(|v| v["accessors"][2]["normalized"] = json!(false)),
                format!(
                    "{at}.attributes.WEIGHTS_0: expected VEC4 of FLOAT or of normalized \
                     UNSIGNED_BYTE or UNSIGNED_SHORT, found VEC4 of UNSIGNED_BYTE"
                ),
            ),
            (
                "indices not triangles",
                synthetic(|v| v["accessors"][3]["count"] = json!(5)),
                format!("{at}.indices: expected a multiple of 3 indices for TRIANGLES, found 5"),
            ),
            (
                "no weights",
                synthetic(|v| {
                    remove(
                        &mut v["meshes"][0]["primitives"][0]["attributes"],
                        "WEIGHTS_0",
                    );
                }),
                format!("{at}: expected WEIGHTS_0 beside JOINTS_0, found none"),
            ),
            (
                "too few inverse binds",
                synthetic(|v| v["accessors"][4]["count"] = json!(1)),
                "skins[0].inverseBindMatrices: expected at least 2 MAT4 elements (one per \
                 joint), found 1"
                    .to_string(),
            ),
            (
                "inverse binds as vectors",
                synthetic(|v| v["accessors"][4]["type"] = json!("VEC4")),
                "skins[0].inverseBindMatrices: expected MAT4 of FLOAT, found VEC4 of FLOAT"
                    .to_string(),
            ),
        ];
        for (name, bytes, message) in cases {
            let e = read(&bytes, &ReadOptions::default()).expect_err(name);
            assert_eq!((e.line, e.column), (1, 1), "{name}");
            assert_eq!(e.kind, ParseErrorKind::Invalid(message), "{name}");
        }
    }
}
