//! glTF 2.0 writer: a [`Skeleton`] and [`Clip`] as nodes, a skin and one animation.
//! Specification: Khronos glTF 2.0, §3.6 (buffers, alignment), §3.7 (skins), §3.11 (animations),
//! §4.4 (GLB container).

use std::path::{Path, PathBuf};

use base64::Engine as _;
use glam::{DMat4, DVec3};
use serde_json::{Value, json};

use crate::{Clip, Skeleton};

/// Why a glTF file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The clip's joint count is not the skeleton's, or its arrays are not frames × joints.
    #[error("the clip has {clip} joints per frame but the skeleton has {skeleton}")]
    Mismatch {
        /// Joints in the skeleton.
        skeleton: usize,
        /// Joints per frame in the clip.
        clip: usize,
    },
    /// Nothing to write: no joints or no frames, or a frame time that is not positive.
    #[error("the clip is empty or its frame time is not a positive number")]
    Empty,
    /// More joints than a 16-bit `JOINTS_0` attribute can index, or data past 4 GiB.
    #[error("too large for glTF: {0}")]
    TooLarge(String),
    /// A rotation, translation or offset is not finite.
    #[error("frame {frame}, joint {joint} is not finite")]
    NonFinite {
        /// Frame index (0 for a skeleton offset).
        frame: usize,
        /// Joint index.
        joint: usize,
    },
    /// The path's extension is neither `.gltf` nor `.glb`.
    #[error("{}: expected a .gltf or .glb file name", path.display())]
    Extension {
        /// The path.
        path: PathBuf,
    },
    /// Writing the file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// A glTF 2.0 JSON document (`.gltf`) with the binary data embedded as a base64 `data:` URI.
/// See [`to_glb`] for what the file holds.
pub fn to_gltf(skeleton: &Skeleton, clip: &Clip) -> Result<String, WriteError> {
    let (mut doc, bin) = document(skeleton, clip)?;
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bin)
    );
    doc["buffers"] = json!([{ "byteLength": bin.len(), "uri": uri }]);
    Ok(pretty(&doc))
}

/// A binary glTF 2.0 file (`.glb`): the JSON chunk padded with spaces and the BIN chunk with
/// zeros to 4-byte multiples.
///
/// Content: one node per joint, named as the joint, with the joint's rest offset as its
/// translation and no rest rotation (a [`Skeleton`]'s rest frames are aligned with the world),
/// children as in the skeleton; a skin over all joints with inverse bind matrices (the inverse of
/// each joint's rest world transform) and a mesh of lines from each joint to its children (or
/// points, for a skeleton of one joint) bound one vertex per joint, so importers such as Blender
/// and three.js build an armature; one animation, "clip", with LINEAR samplers sharing one time
/// input (`frame · frame_time_s`, from 0): a rotation channel (x, y, z, w, normalised) for every
/// joint, and a translation channel for every root and every joint whose translation differs
/// from its rest offset in any frame. Values are `f32`, as glTF requires.
pub fn to_glb(skeleton: &Skeleton, clip: &Clip) -> Result<Vec<u8>, WriteError> {
    let (mut doc, bin) = document(skeleton, clip)?;
    doc["buffers"] = json!([{ "byteLength": bin.len() }]);
    let mut json_chunk = serde_json::to_vec(&doc).unwrap_or_default();
    while json_chunk.len() % 4 != 0 {
        json_chunk.push(b' ');
    }
    let mut bin_chunk = bin;
    while bin_chunk.len() % 4 != 0 {
        bin_chunk.push(0);
    }
    let total = 12 + 8 + json_chunk.len() + 8 + bin_chunk.len();
    let total_u32 =
        u32::try_from(total).map_err(|_| WriteError::TooLarge(format!("{total} bytes")))?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total_u32.to_le_bytes());
    // Chunk lengths are below `total`, which fits in u32.
    out.extend_from_slice(&(json_chunk.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes()); // "JSON"
    out.extend_from_slice(&json_chunk);
    out.extend_from_slice(&(bin_chunk.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x004E_4942u32.to_le_bytes()); // "BIN\0"
    out.extend_from_slice(&bin_chunk);
    Ok(out)
}

/// Writes `.gltf` or `.glb` (by the extension of `path`, case-insensitive) to a temporary file
/// beside `path` and renames it into place, so an existing file is never left half-written.
pub fn save(path: impl AsRef<Path>, skeleton: &Skeleton, clip: &Clip) -> Result<(), WriteError> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = match ext.as_deref() {
        Some("gltf") => to_gltf(skeleton, clip)?.into_bytes(),
        Some("glb") => to_glb(skeleton, clip)?,
        _ => {
            return Err(WriteError::Extension {
                path: path.to_path_buf(),
            });
        }
    };
    crate::write_atomically(path, &bytes).map_err(|e| match e {
        crate::SaveError::Io { path, source } => WriteError::Io { path, source },
        crate::SaveError::Write { path, message } => WriteError::Io {
            path,
            source: std::io::Error::other(message),
        },
    })
}

fn pretty(doc: &Value) -> String {
    let mut s = serde_json::to_string_pretty(doc).unwrap_or_default();
    s.push('\n');
    s
}

/// Appends little-endian `f32`s or `u32`s to the binary buffer, one accessor's worth per
/// bufferView; every element is 4-byte aligned because every component is 4 bytes (or, for
/// `JOINTS_0`, a 4 × u16 element of 8 bytes).
struct Bin {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    /// Adds a bufferView holding `bytes` and an accessor over it; returns the accessor index.
    fn push(&mut self, bytes: Vec<u8>, accessor: Value, target: Option<u32>) -> usize {
        debug_assert_eq!(self.data.len() % 4, 0);
        let mut view =
            json!({ "buffer": 0, "byteOffset": self.data.len(), "byteLength": bytes.len() });
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        self.data.extend_from_slice(&bytes);
        let mut accessor = accessor;
        accessor["bufferView"] = json!(self.views.len());
        self.views.push(view);
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    fn floats(&mut self, values: &[f32], ty: &str, target: Option<u32>, bounds: bool) -> usize {
        let width = match ty {
            "SCALAR" => 1,
            "VEC3" => 3,
            "VEC4" => 4,
            _ => 16,
        };
        let mut accessor = json!({
            "componentType": 5126, "count": values.len() / width, "type": ty,
        });
        if bounds {
            let mut min = vec![f32::INFINITY; width];
            let mut max = vec![f32::NEG_INFINITY; width];
            for chunk in values.chunks_exact(width) {
                for (i, &v) in chunk.iter().enumerate() {
                    min[i] = min[i].min(v);
                    max[i] = max[i].max(v);
                }
            }
            accessor["min"] = json!(min);
            accessor["max"] = json!(max);
        }
        let bytes = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.push(bytes, accessor, target)
    }
}

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// The glTF JSON (without `buffers`) and the binary buffer.
fn document(skeleton: &Skeleton, clip: &Clip) -> Result<(Value, Vec<u8>), WriteError> {
    let nj = skeleton.len();
    let nf = clip.num_frames();
    if clip.num_joints != nj
        || clip.rotations.len() != nf * nj
        || clip.translations.len() != nf * nj
    {
        return Err(WriteError::Mismatch {
            skeleton: nj,
            clip: clip.num_joints,
        });
    }
    if nj == 0 || nf == 0 || !(clip.frame_time_s.is_finite() && clip.frame_time_s > 0.0) {
        return Err(WriteError::Empty);
    }
    if nj >= usize::from(u16::MAX) {
        return Err(WriteError::TooLarge(format!("{nj} joints (at most 65534)")));
    }
    for (j, joint) in skeleton.joints.iter().enumerate() {
        if !joint.offset.is_finite() || joint.parent.is_some_and(|p| p >= j) {
            return Err(WriteError::NonFinite { frame: 0, joint: j });
        }
    }
    for (i, (q, t)) in clip.rotations.iter().zip(&clip.translations).enumerate() {
        if !(q.is_finite() && t.is_finite()) || q.length_squared() < 1e-12 {
            return Err(WriteError::NonFinite {
                frame: i / nj,
                joint: i % nj,
            });
        }
    }

    let rest = skeleton.rest_positions();
    let mut bin = Bin {
        data: Vec::new(),
        views: Vec::new(),
        accessors: Vec::new(),
    };

    // Skin: inverse bind matrices undo each joint's rest world transform (a pure translation,
    // since rest frames are aligned with the world), column-major.
    let ibm: Vec<f32> = rest
        .iter()
        .flat_map(|p| {
            DMat4::from_translation(-*p)
                .to_cols_array()
                .map(|x| x as f32)
        })
        .collect();
    let ibm_accessor = bin.floats(&ibm, "MAT4", None, false);

    // Mesh: one vertex per joint at its rest position, bound to that joint alone.
    let positions: Vec<f32> = rest
        .iter()
        .flat_map(|p| [p.x as f32, p.y as f32, p.z as f32])
        .collect();
    let position_accessor = bin.floats(&positions, "VEC3", Some(ARRAY_BUFFER), true);
    let joint_ids: Vec<u8> = (0..nj as u16)
        .flat_map(|j| [j, 0, 0, 0])
        .flat_map(u16::to_le_bytes)
        .collect();
    let joints_accessor = bin.push(
        joint_ids,
        json!({ "componentType": 5123, "count": nj, "type": "VEC4" }),
        Some(ARRAY_BUFFER),
    );
    let weights: Vec<f32> = (0..nj).flat_map(|_| [1.0, 0.0, 0.0, 0.0]).collect();
    let weights_accessor = bin.floats(&weights, "VEC4", Some(ARRAY_BUFFER), false);
    let bones: Vec<u32> = skeleton
        .joints
        .iter()
        .enumerate()
        .filter_map(|(j, joint)| joint.parent.map(|p| [p as u32, j as u32]))
        .flatten()
        .collect();
    let mut primitive = json!({
        "attributes": { "POSITION": position_accessor, "JOINTS_0": joints_accessor,
                        "WEIGHTS_0": weights_accessor },
        "mode": if bones.is_empty() { 0 } else { 1 }, // POINTS or LINES
    });
    if !bones.is_empty() {
        let bytes = bones.iter().flat_map(|v| v.to_le_bytes()).collect();
        let count = bones.len();
        let indices = bin.push(
            bytes,
            json!({ "componentType": 5125, "count": count, "type": "SCALAR" }),
            Some(ELEMENT_ARRAY_BUFFER),
        );
        primitive["indices"] = json!(indices);
    }

    // Animation: one shared time input, then a rotation output per joint and a translation
    // output for the roots and every joint that moves away from its rest offset.
    let times: Vec<f32> = (0..nf)
        .map(|f| (f as f64 * clip.frame_time_s) as f32)
        .collect();
    let time_accessor = bin.floats(&times, "SCALAR", None, true);
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    for (j, joint) in skeleton.joints.iter().enumerate() {
        let moves =
            joint.parent.is_none() || (0..nf).any(|f| clip.translation(f, j) != joint.offset);
        if moves {
            let values: Vec<f32> = (0..nf)
                .flat_map(|f| clip.translation(f, j).to_array().map(|x| x as f32))
                .collect();
            let output = bin.floats(&values, "VEC3", None, false);
            channels.push(json!({ "sampler": samplers.len(),
                                  "target": { "node": j, "path": "translation" } }));
            samplers.push(json!({ "input": time_accessor, "output": output,
                                  "interpolation": "LINEAR" }));
        }
        let values: Vec<f32> = (0..nf)
            .flat_map(|f| clip.rotation(f, j).normalize().to_array().map(|x| x as f32))
            .collect();
        let output = bin.floats(&values, "VEC4", None, false);
        channels.push(json!({ "sampler": samplers.len(),
                              "target": { "node": j, "path": "rotation" } }));
        samplers
            .push(json!({ "input": time_accessor, "output": output, "interpolation": "LINEAR" }));
    }
    if u32::try_from(bin.data.len()).is_err() {
        return Err(WriteError::TooLarge(format!(
            "{} bytes of binary data",
            bin.data.len()
        )));
    }

    let mut nodes: Vec<Value> = skeleton
        .joints
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let mut node = json!({ "name": joint.name, "translation": vec3(joint.offset) });
            let children: Vec<usize> = skeleton.children(j).collect();
            if !children.is_empty() {
                node["children"] = json!(children);
            }
            node
        })
        .collect();
    // The skinned mesh sits at the scene root: a skinned mesh's own transform is ignored.
    nodes.push(json!({ "name": "skeleton_mesh", "mesh": 0, "skin": 0 }));
    let roots: Vec<usize> = (0..nj)
        .filter(|&j| skeleton.joints[j].parent.is_none())
        .collect();
    let mut scene_nodes = roots.clone();
    scene_nodes.push(nj);
    let mut skin =
        json!({ "joints": (0..nj).collect::<Vec<_>>(), "inverseBindMatrices": ibm_accessor });
    if roots.len() == 1 {
        skin["skeleton"] = json!(roots[0]);
    }

    let doc = json!({
        "asset": { "version": "2.0", "generator": concat!("Puppetry mocap ", env!("CARGO_PKG_VERSION")) },
        "scene": 0,
        "scenes": [{ "nodes": scene_nodes }],
        "nodes": nodes,
        "skins": [skin],
        "meshes": [{ "name": "skeleton", "primitives": [primitive] }],
        "animations": [{ "name": "clip", "samplers": samplers, "channels": channels }],
        "bufferViews": bin.views,
        "accessors": bin.accessors,
    });
    Ok((doc, bin.data))
}

fn vec3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}
