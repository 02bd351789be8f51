//! glTF 2.0 reader: one skin and one animation become a [`Skeleton`] and a resampled [`Clip`].
//! Specification: Khronos glTF 2.0, §3.5 (nodes and hierarchy), §3.6 (accessors, buffers),
//! §3.7 (skins), §3.11 and Appendix C (animation samplers and interpolation).

use std::path::Path;

use glam::{DMat4, DQuat, DVec3};

use super::buffer::load_buffers;
use super::invalid;
use super::mesh::{SkinnedMesh, read_skinned_mesh};
use super::nodes::{Hierarchy, NodePose};
use super::sampler::{Values, read_tracks};
use crate::{Channel, Clip, Joint, LoadError, ParseError, ParseErrorKind, Skeleton};

/// Frame rate used when the animation's keys are not uniformly spaced, Hz.
pub const DEFAULT_FRAME_RATE_HZ: f64 = 30.0;

/// Frames above which an animation is rejected as implausible (about 23 hours at 120 Hz): guards
/// against garbage key times making the reader allocate without bound.
const MAX_FRAMES: usize = 10_000_000;

/// Joint samples (frames × joints) above which the resampled clip is rejected: 5e7 samples are
/// about 2.8 GB of clip, or 1.8 hours of a 65-joint rig at 120 Hz.
const MAX_SAMPLES: usize = 50_000_000;

/// What to read from a glTF file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReadOptions {
    /// Frame rate of the resampled clip, Hz. `None`: the animation's own key rate when all its
    /// keys lie on one uniform grid (within 0.1 % of the spacing; rounded to a whole number of Hz
    /// when within 1e-4 of one), else [`DEFAULT_FRAME_RATE_HZ`].
    pub frame_rate_hz: Option<f64>,
    /// Index of the skin whose joints become the skeleton.
    pub skin: usize,
    /// Index of the animation to sample.
    pub animation: usize,
}

impl Default for ReadOptions {
    /// Skin 0, animation 0, the key rate when uniform.
    fn default() -> ReadOptions {
        ReadOptions {
            frame_rate_hz: None,
            skin: 0,
            animation: 0,
        }
    }
}

/// A skin and one of its animations, as read from a glTF file.
#[derive(Clone, Debug, PartialEq)]
pub struct GltfAnimation {
    /// The skin's joints, parents first (depth-first from the skin's top joints).
    pub skeleton: Skeleton,
    /// The animation sampled at `clip.frame_time_s`, starting at `start_time_s`.
    pub clip: Clip,
    /// The animation's name, if the file gives one.
    pub name: Option<String>,
    /// Time of the animation's first key, seconds (frame 0 of `clip` is at this time).
    pub start_time_s: f64,
    /// Every distinct key time of the animation's translation and rotation channels, seconds,
    /// ascending.
    pub key_times_s: Vec<f64>,
    /// For each skeleton joint, the index of the glTF node it came from.
    pub nodes: Vec<usize>,
    /// The triangles of every mesh node bound to the skin, merged; `None` when no node with
    /// this skin has a TRIANGLES primitive (a skeleton-only file, or one written by
    /// [`to_gltf`](super::to_gltf), whose bone mesh is LINES).
    pub mesh: Option<SkinnedMesh>,
    /// Primitives of the skin's mesh nodes that were left out of `mesh` (or read in part: morph
    /// targets are ignored), each with its glTF path and the reason (`meshes[0].primitives[1]: mode 1 (LINES) is not TRIANGLES (4); skipped`).
    pub skipped_primitives: Vec<String>,
}

/// Reads the skin and animation chosen by `options` from a `.gltf` (JSON) or `.glb` (binary)
/// file's bytes. Buffers must be embedded (`data:` URIs or the GLB binary chunk); use [`load`]
/// for files with external buffers.
///
/// What is read (glTF is metres and Y up, as Puppetry; nothing is converted):
/// - Skeleton: the skin's joints, parents first; a joint's parent is its nearest ancestor node
///   that is also a joint of the skin. Names are node names (`node<i>` when absent). Rest offsets
///   are the joints' rest world positions relative to their parent joint, from the nodes' own
///   transforms (translation, rotation and scale, or matrix) including non-joint ancestors such as
///   an armature node. Each joint's `channels` list position channels for roots and joints with
///   animated translation, then `Zrotation Xrotation Yrotation` (what a BVH writer would emit).
/// - Rest rotations are folded into the clip: glTF rest rotations are arbitrary, whereas a
///   [`Skeleton`]'s rest frames are aligned with the world. Joint `j`'s frame in the clip is
///   `O_j(t) = W_j(t) · W_j(rest)⁻¹`, with `W` the node's world rotation, so `O_j` is the
///   identity at rest and the clip's local rotation is `O_parent⁻¹ · O_j`. Local translations are
///   `O_parent⁻¹ · (P_j − P_parent)` with `P` the node's world position, so
///   [`Clip::world_positions`] reproduces the glTF joints' world positions at every frame.
/// - Animation: translation and rotation channels of any node (joints or their ancestors), with
///   LINEAR (slerp for rotations), STEP and CUBICSPLINE interpolation; before the first key and
///   after the last a channel holds its end value. Scale channels and morph weights are ignored
///   (static node scales still place the joints). The clip starts at the first key.
/// - Mesh ([`GltfAnimation::mesh`]): every TRIANGLES primitive of every mesh node whose `skin`
///   is `options.skin`, merged (other modes are listed in `skipped_primitives`). Positions and
///   normals stay in the file's bind space (metres); joint indices are remapped from the skin's
///   `joints` order to the skeleton's; each inverse bind matrix is composed with the joint's
///   rest frame, `inverse_bind[j] = T(−P_j(rest)) · G_j(rest) · IBM_j` with `G` the node's world
///   matrix, so that `J_j(t) · inverse_bind[j] = G_j(t) · IBM_j` (the glTF joint matrix) for the
///   clip's joint frames `J_j(t) = T(P_j(t)) · R(O_j(t))`. That is exact when node scales are
///   uniform, as the clip itself assumes.
///
/// Errors: malformed JSON gives the JSON's 1-based line and column (inside the JSON chunk for a
/// GLB); every other problem (GLB container, schema validation, buffers, accessors, hierarchy,
/// a missing skin or animation, a skinned primitive's attributes) is reported at line 1, column 1 with the glTF path of the
/// offending object in the message.
pub fn read(bytes: &[u8], options: &ReadOptions) -> Result<GltfAnimation, ParseError> {
    read_with(bytes, options, &|uri| {
        Err(format!(
            "external buffer '{uri}' cannot be resolved when reading from memory"
        ))
    })
}

/// Loads skin 0 and animation 0 of a `.gltf` or `.glb` file (see [`read`]), resolving external
/// buffer files relative to the file's folder.
pub fn load(path: impl AsRef<Path>) -> Result<(Skeleton, Clip), LoadError> {
    let anim = load_with(path, &ReadOptions::default())?;
    Ok((anim.skeleton, anim.clip))
}

/// Loads the skin and animation chosen by `options` (see [`read`]), resolving external buffer
/// files relative to the file's folder.
pub fn load_with(
    path: impl AsRef<Path>,
    options: &ReadOptions,
) -> Result<GltfAnimation, LoadError> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    read_with(&bytes, options, &|uri| {
        if uri.contains("://") {
            return Err(format!("buffer URI '{uri}' is not a local file"));
        }
        let file = dir.join(percent_decode(uri));
        std::fs::read(&file).map_err(|e| format!("buffer file '{}': {e}", file.display()))
    })
    .map_err(|source| LoadError::Parse {
        path: path.to_path_buf(),
        source,
    })
}

/// gltf-json 1.4's validation indexes `accessors` with a primitive's POSITION attribute before
/// checking the index (a panic on `"POSITION": 1` with no accessors; found by fuzzing), so that
/// index is checked here first.
fn check_position_accessors(root: &::gltf::json::Root) -> Result<(), ParseError> {
    use ::gltf::json::validation::Checked;
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = Checked::Valid(::gltf::json::mesh::Semantic::Positions);
            if let Some(index) = primitive.attributes.get(&position)
                && index.value() >= root.accessors.len()
            {
                return Err(invalid(format!(
                    "meshes[{m}].primitives[{p}].attributes.POSITION: expected an accessor index \
                     below {}, found {}",
                    root.accessors.len(),
                    index.value()
                )));
            }
        }
    }
    Ok(())
}

/// The gltf crate's own validation (what `Gltf::from_slice` runs).
fn validate(root: &::gltf::json::Root) -> Result<(), ParseError> {
    use ::gltf::json::validation::Validate;
    let mut errors = Vec::new();
    root.validate(root, ::gltf::json::Path::new, &mut |path, error| {
        errors.push((path(), error))
    });
    if errors.is_empty() {
        Ok(())
    } else {
        Err(map_gltf_error(::gltf::Error::Validation(errors)))
    }
}

fn map_gltf_error(e: ::gltf::Error) -> ParseError {
    match e {
        ::gltf::Error::Deserialize(e) => {
            // serde_json appends " at line L column C"; the position goes in the fields instead.
            let text = e.to_string();
            let msg = text.split(" at line ").next().unwrap_or(&text).to_string();
            ParseError {
                line: e.line().max(1),
                column: e.column().max(1),
                kind: ParseErrorKind::Invalid(format!("invalid glTF JSON: {msg}")),
            }
        }
        ::gltf::Error::Validation(errors) => {
            let list: Vec<String> = errors
                .iter()
                .take(5)
                .map(|(path, err)| format!("{path}: {err}"))
                .collect();
            let more = errors.len().saturating_sub(5);
            let tail = if more > 0 {
                format!(" (and {more} more)")
            } else {
                String::new()
            };
            invalid(format!("invalid glTF: {}{tail}", list.join("; ")))
        }
        ::gltf::Error::Binary(e) => invalid(format!("invalid GLB container: {e}")),
        other => invalid(format!("invalid glTF: {other}")),
    }
}

fn read_with(
    bytes: &[u8],
    options: &ReadOptions,
    external: &dyn Fn(&str) -> Result<Vec<u8>, String>,
) -> Result<GltfAnimation, ParseError> {
    if bytes.is_empty() {
        return Err(ParseError::unexpected(
            1,
            1,
            "a glTF JSON object or GLB header",
            "end of file",
        ));
    }
    // The gltf crate parses JSON and GLB and validates most indices; what it leaves unchecked
    // (animation targets, enum strings) is checked here, reading the raw JSON model only.
    let gltf = ::gltf::Gltf::from_slice_without_validation(bytes).map_err(map_gltf_error)?;
    let root = gltf.as_json();
    check_position_accessors(root)?;
    validate(root)?;
    let buffers = load_buffers(root, gltf.blob.as_deref(), external)?;
    let hierarchy = Hierarchy::new(root)?;

    let skin = root.skins.get(options.skin).ok_or_else(|| {
        invalid(match root.skins.len() {
            0 => "the file has no skin (no skeleton to read)".to_string(),
            n => format!("skin {} requested but the file has {n}", options.skin),
        })
    })?;
    let skin_nodes: Vec<usize> = skin.joints.iter().map(|n| n.value()).collect();
    if skin_nodes.is_empty() {
        return Err(invalid(format!("skins[{}] has no joints", options.skin)));
    }
    let (order, parents) = hierarchy.joint_order(&skin_nodes, options.skin)?;

    let animation = root.animations.get(options.animation).ok_or_else(|| {
        invalid(match root.animations.len() {
            0 => "the file has no animation".to_string(),
            n => format!(
                "animation {} requested but the file has {n}",
                options.animation
            ),
        })
    })?;
    let tracks = read_tracks(root, animation, options.animation, &buffers)?;
    if tracks.is_empty() {
        return Err(invalid(format!(
            "animations[{}] has no translation or rotation channel",
            options.animation
        )));
    }

    let mut key_times: Vec<f64> = tracks
        .iter()
        .flat_map(|t| t.times.iter().copied())
        .collect();
    key_times.sort_by(f64::total_cmp);
    key_times.dedup();
    let (t0, t1) = match (key_times.first(), key_times.last()) {
        (Some(&a), Some(&b)) => (a, b),
        _ => return Err(invalid("the animation has no keys")),
    };
    let rate = match options.frame_rate_hz {
        Some(r) if r.is_finite() && r > 0.0 => r,
        Some(r) => {
            return Err(invalid(format!(
                "frame rate {r} Hz is not a positive number"
            )));
        }
        None => uniform_key_rate(&key_times).unwrap_or(DEFAULT_FRAME_RATE_HZ),
    };
    let span = (t1 - t0) * rate + 1e-6;
    if !(span.is_finite() && span < MAX_FRAMES as f64) {
        return Err(invalid(format!(
            "animation of {:.3} s is too long to sample",
            t1 - t0
        )));
    }
    let frames = span.floor() as usize + 1;
    if frames.saturating_mul(order.len()) > MAX_SAMPLES {
        return Err(invalid(format!(
            "{frames} frames of {} joints is too much to sample; choose a lower frame rate",
            order.len()
        )));
    }

    // Rest world rotations of the joint nodes (the frames the clip's rotations are relative to).
    let mut pose = NodePose::rest(root);
    hierarchy.world(&mut pose);
    let rest_rot: Vec<DQuat> = order.iter().map(|&n| pose.world_rot[n]).collect();
    let rest_pos: Vec<DVec3> = order.iter().map(|&n| pose.world_pos[n]).collect();

    let animated_translation: Vec<bool> = order
        .iter()
        .map(|&n| {
            tracks
                .iter()
                .any(|t| t.node == n && matches!(t.values, Values::Translation(_)))
        })
        .collect();
    let joints: Vec<Joint> = order
        .iter()
        .enumerate()
        .map(|(j, &n)| {
            let parent = parents[j];
            let offset = rest_pos[j] - parent.map_or(DVec3::ZERO, |p| rest_pos[p]);
            let mut channels = Vec::with_capacity(6);
            if parent.is_none() || animated_translation[j] {
                channels.extend([Channel::Xposition, Channel::Yposition, Channel::Zposition]);
            }
            channels.extend([Channel::Zrotation, Channel::Xrotation, Channel::Yrotation]);
            let name = root.nodes[n]
                .name
                .clone()
                .unwrap_or_else(|| format!("node{n}"));
            Joint {
                name,
                parent,
                offset,
                channels,
                end_site: None,
            }
        })
        .collect();
    let skeleton = Skeleton {
        joints,
        source_unit_m: 1.0,
    };
    skeleton
        .validate()
        .map_err(|e| invalid(format!("skins[{}]: {e}", options.skin)))?;
    // The clip's joint frame at rest is T(P_rest) (rotations folded away), the node's is the
    // rest world matrix G(rest); the mesh's inverse bind matrices absorb the difference.
    let joint_from_rest_world: Vec<DMat4> = order
        .iter()
        .zip(&rest_pos)
        .map(|(&n, &p)| DMat4::from_translation(-p) * pose.world_mat[n])
        .collect();
    let (mesh, skipped_primitives) =
        read_skinned_mesh(root, &buffers, options.skin, &order, &joint_from_rest_world)?;

    let nj = order.len();
    let mut clip = Clip {
        frame_time_s: 1.0 / rate,
        num_joints: nj,
        rotations: Vec::with_capacity(frames * nj),
        translations: Vec::with_capacity(frames * nj),
    };
    let mut frame_rot = vec![DQuat::IDENTITY; nj];
    for f in 0..frames {
        let t = (t0 + f as f64 / rate).min(t1);
        pose.reset(root);
        for track in &tracks {
            track.apply(t, &mut pose);
        }
        hierarchy.world(&mut pose);
        for (j, &n) in order.iter().enumerate() {
            // O_j = W_j(t) · W_j(rest)⁻¹; local rotation O_parent⁻¹ O_j, local translation
            // O_parent⁻¹ (P_j − P_parent).
            let o = (pose.world_rot[n] * rest_rot[j].conjugate()).normalize();
            frame_rot[j] = o;
            let (rot, tr) = match parents[j] {
                Some(p) => {
                    let inv = frame_rot[p].conjugate();
                    (
                        (inv * o).normalize(),
                        inv * (pose.world_pos[n] - pose.world_pos[order[p]]),
                    )
                }
                None => (o, pose.world_pos[n]),
            };
            if !(rot.is_finite() && tr.is_finite()) {
                return Err(invalid(format!(
                    "node {n} has a non-finite transform at t = {t} s"
                )));
            }
            clip.rotations.push(rot);
            clip.translations.push(tr);
        }
    }

    Ok(GltfAnimation {
        skeleton,
        clip,
        name: animation.name.clone(),
        start_time_s: t0,
        key_times_s: key_times,
        nodes: order,
        mesh,
        skipped_primitives,
    })
}

/// The key rate when the sorted distinct `times` lie on one uniform grid, Hz.
fn uniform_key_rate(times: &[f64]) -> Option<f64> {
    let (&first, &last) = (times.first()?, times.last()?);
    if times.len() < 2 || last <= first {
        return None;
    }
    let dt = (last - first) / (times.len() - 1) as f64;
    // Key times are f32 in the file: allow 0.1 % of the spacing plus a few f32 ulps of the time.
    let tol = 1e-3 * dt + 4.0 * f64::from(f32::EPSILON) * last.abs().max(first.abs());
    let uniform = times.windows(2).all(|w| ((w[1] - w[0]) - dt).abs() <= tol);
    if !uniform {
        return None;
    }
    let rate = 1.0 / dt;
    let whole = rate.round();
    Some(if (rate - whole).abs() <= 1e-4 * rate {
        whole
    } else {
        rate
    })
}

/// Decodes `%XX` escapes in a relative URI (glTF URIs are RFC 3986).
fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if bytes[i] == b'%'
            && i + 2 < bytes.len()
            && let (Some(hi), Some(lo)) = (hex(bytes[i + 1]), hex(bytes[i + 2]))
        {
            out.push((hi * 16 + lo) as u8);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}
