//! glTF 2.0 reader: one skin and one animation become a [`Skeleton`] and a resampled [`Clip`].
//! Specification: Khronos glTF 2.0, §3.5 (nodes and hierarchy), §3.6 (accessors, buffers),
//! §3.7 (skins), §3.11 and Appendix C (animation samplers and interpolation).

use std::path::Path;

use base64::Engine as _;
use glam::{DMat4, DQuat, DVec3, DVec4};

use ::gltf::json::Root;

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
///
/// Errors: malformed JSON gives the JSON's 1-based line and column (inside the JSON chunk for a
/// GLB); every other problem (GLB container, schema validation, buffers, accessors, hierarchy,
/// a missing skin or animation) is reported at line 1, column 1 with the glTF path of the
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

/// An error at line 1, column 1 (glTF problems other than JSON syntax have no better position).
fn invalid(msg: impl Into<String>) -> ParseError {
    ParseError {
        line: 1,
        column: 1,
        kind: ParseErrorKind::Invalid(msg.into()),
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
    let gltf = ::gltf::Gltf::from_slice(bytes).map_err(map_gltf_error)?;
    let root = gltf.as_json();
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

/// The bytes of every buffer, checked against its declared `byteLength`.
fn load_buffers(
    root: &Root,
    blob: Option<&[u8]>,
    external: &dyn Fn(&str) -> Result<Vec<u8>, String>,
) -> Result<Vec<Vec<u8>>, ParseError> {
    let mut out = Vec::with_capacity(root.buffers.len());
    for (i, buffer) in root.buffers.iter().enumerate() {
        let data = match buffer.uri.as_deref() {
            None => blob.map(<[u8]>::to_vec).ok_or_else(|| {
                invalid(format!(
                    "buffers[{i}] refers to the GLB binary chunk, which is missing"
                ))
            })?,
            Some(uri) if uri.starts_with("data:") => {
                let (_, payload) = uri.split_once(";base64,").ok_or_else(|| {
                    invalid(format!("buffers[{i}].uri is a data URI without ';base64,'"))
                })?;
                base64::engine::general_purpose::STANDARD
                    .decode(payload.trim_end())
                    .map_err(|e| invalid(format!("buffers[{i}].uri: bad base64: {e}")))?
            }
            Some(uri) => external(uri).map_err(|e| invalid(format!("buffers[{i}]: {e}")))?,
        };
        let declared = buffer.byte_length.0;
        if (data.len() as u64) < declared {
            return Err(invalid(format!(
                "buffers[{i}]: byteLength is {declared} but the data has {} bytes",
                data.len()
            )));
        }
        out.push(data);
    }
    Ok(out)
}

/// Element `i` of a top-level glTF array, or an error naming the referring field.
fn get<'a, T>(items: &'a [T], i: usize, what: &str) -> Result<&'a T, ParseError> {
    items
        .get(i)
        .ok_or_else(|| invalid(format!("{what} refers to index {i}, which does not exist")))
}

/// A `u64` byte count or offset from the file as `usize`.
fn size(v: u64, what: &str) -> Result<usize, ParseError> {
    usize::try_from(v).map_err(|_| invalid(format!("{what} = {v} is too large")))
}

/// The elements of accessor `a` as `f64`s, `count × components` of them: floats as stored,
/// normalised integers mapped to [−1, 1] or [0, 1] (glTF §3.11, "animation samplers"), other
/// integers as their values.
fn read_accessor(
    root: &Root,
    a: usize,
    buffers: &[Vec<u8>],
    what: &str,
) -> Result<(Vec<f64>, usize), ParseError> {
    use ::gltf::json::accessor::{ComponentType, GenericComponentType, Type};
    use ::gltf::json::validation::Checked;
    let accessor = get(&root.accessors, a, what)?;
    let dims = match accessor.type_ {
        Checked::Valid(Type::Scalar) => 1,
        Checked::Valid(Type::Vec2) => 2,
        Checked::Valid(Type::Vec3) => 3,
        Checked::Valid(Type::Vec4) => 4,
        _ => return Err(invalid(format!("accessors[{a}]: type not expected here"))),
    };
    let Checked::Valid(GenericComponentType(ct)) = accessor.component_type else {
        return Err(invalid(format!("accessors[{a}]: unknown componentType")));
    };
    if accessor.sparse.is_some() {
        return Err(invalid(format!(
            "accessors[{a}]: sparse accessors are not supported"
        )));
    }
    let count = size(accessor.count.0, &format!("accessors[{a}].count"))?;
    let Some(view_index) = accessor.buffer_view else {
        // No buffer view: all zeros (glTF §3.6.2.3).
        if count > MAX_FRAMES {
            return Err(invalid(format!(
                "accessors[{a}]: count {count} is implausibly large"
            )));
        }
        return Ok((vec![0.0; count * dims], dims));
    };
    let v = view_index.value();
    let view = get(&root.buffer_views, v, &format!("accessors[{a}].bufferView"))?;
    let data = get(
        buffers,
        view.buffer.value(),
        &format!("bufferViews[{v}].buffer"),
    )?;
    let comp = match ct {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    };
    let elem = comp * dims;
    let stride = view.byte_stride.map_or(elem, |s| s.0);
    let view_offset = size(view.byte_offset.map_or(0, |o| o.0), "byteOffset")?;
    let view_len = size(view.byte_length.0, "byteLength")?;
    let offset = size(accessor.byte_offset.map_or(0, |o| o.0), "byteOffset")?;
    let view_bytes = view_offset
        .checked_add(view_len)
        .and_then(|end| data.get(view_offset..end))
        .ok_or_else(|| invalid(format!("bufferViews[{v}] lies outside its buffer")))?;
    let needed = match count {
        0 => Some(0),
        n => (n - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(elem)),
    }
    .and_then(|x| x.checked_add(offset));
    if needed.is_none_or(|n| n > view_bytes.len()) || stride < elem {
        return Err(invalid(format!(
            "accessors[{a}]: {count} elements of {elem} bytes (stride {stride}, offset {offset}) \
             do not fit in bufferViews[{v}] of {} bytes",
            view_bytes.len()
        )));
    }
    let normalized = accessor.normalized;
    let mut out = Vec::with_capacity(count * dims);
    for i in 0..count {
        let base = offset + i * stride;
        for c in 0..dims {
            let at = base + c * comp;
            let b = &view_bytes[at..at + comp];
            let x = match ct {
                ComponentType::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                ComponentType::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
                ComponentType::I8 if normalized => (f64::from(b[0] as i8) / 127.0).max(-1.0),
                ComponentType::U8 if normalized => f64::from(b[0]) / 255.0,
                ComponentType::I16 if normalized => {
                    (f64::from(i16::from_le_bytes([b[0], b[1]])) / 32767.0).max(-1.0)
                }
                ComponentType::U16 if normalized => {
                    f64::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0
                }
                ComponentType::I8 => f64::from(b[0] as i8),
                ComponentType::U8 => f64::from(b[0]),
                ComponentType::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
                ComponentType::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            };
            out.push(x);
        }
    }
    Ok((out, dims))
}

/// Node parents and a parents-first visiting order of every node.
struct Hierarchy {
    parent: Vec<Option<usize>>,
    /// Every node, each after its parent.
    order: Vec<usize>,
}

impl Hierarchy {
    fn new(root: &Root) -> Result<Hierarchy, ParseError> {
        let n = root.nodes.len();
        let mut parent = vec![None; n];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, node) in root.nodes.iter().enumerate() {
            for child in node.children.iter().flatten() {
                let c = child.value();
                if c >= n {
                    return Err(invalid(format!(
                        "nodes[{i}].children refers to missing node {c}"
                    )));
                }
                if c == i || parent[c].is_some() {
                    return Err(invalid(format!(
                        "nodes[{c}] is a child of more than one node (or of itself)"
                    )));
                }
                parent[c] = Some(i);
                children[i].push(c);
            }
        }
        // Depth-first from the roots; a node never reached is on a cycle.
        let mut order = Vec::with_capacity(n);
        let mut stack: Vec<usize> = (0..n).rev().filter(|&i| parent[i].is_none()).collect();
        while let Some(i) = stack.pop() {
            order.push(i);
            stack.extend(children[i].iter().rev().copied());
        }
        if order.len() != n {
            return Err(invalid("the node hierarchy has a cycle"));
        }
        Ok(Hierarchy { parent, order })
    }

    /// The skin's joints in depth-first order and each one's parent joint (index into that
    /// order): a joint's parent is its nearest ancestor node that is a joint of the skin.
    #[allow(clippy::type_complexity)] // (order, parents) is clearer as a pair than as a struct.
    fn joint_order(
        &self,
        skin_nodes: &[usize],
        skin: usize,
    ) -> Result<(Vec<usize>, Vec<Option<usize>>), ParseError> {
        let n = self.parent.len();
        let mut slot = vec![None; n];
        for (k, &node) in skin_nodes.iter().enumerate() {
            let Some(entry) = slot.get_mut(node) else {
                return Err(invalid(format!(
                    "skins[{skin}].joints refers to missing node {node}"
                )));
            };
            if entry.replace(k).is_some() {
                return Err(invalid(format!(
                    "skins[{skin}].joints lists node {node} twice"
                )));
            }
        }
        // self.order is depth-first over all nodes, so its joints are parents-first too.
        let order: Vec<usize> = self
            .order
            .iter()
            .copied()
            .filter(|&i| slot[i].is_some())
            .collect();
        let mut index_of = vec![usize::MAX; n];
        for (j, &node) in order.iter().enumerate() {
            index_of[node] = j;
        }
        let parents = order
            .iter()
            .map(|&node| {
                let mut up = self.parent[node];
                while let Some(p) = up {
                    if slot[p].is_some() {
                        return Some(index_of[p]);
                    }
                    up = self.parent[p];
                }
                None
            })
            .collect();
        Ok((order, parents))
    }

    /// World transforms of every node from the local ones in `pose`.
    fn world(&self, pose: &mut NodePose) {
        for &i in &self.order {
            let local = DMat4::from_scale_rotation_translation(
                pose.scale[i],
                pose.rotation[i],
                pose.translation[i],
            );
            let (m, r) = match self.parent[i] {
                Some(p) => (
                    pose.world_mat[p] * local,
                    pose.world_rot[p] * pose.rotation[i],
                ),
                None => (local, pose.rotation[i]),
            };
            pose.world_mat[i] = m;
            pose.world_rot[i] = r.normalize();
            pose.world_pos[i] = m.w_axis.truncate();
        }
    }
}

/// Local and world transforms of every node at one instant.
struct NodePose {
    translation: Vec<DVec3>,
    rotation: Vec<DQuat>,
    scale: Vec<DVec3>,
    world_mat: Vec<DMat4>,
    /// World rotation without scale: the product of the node rotations down the chain.
    world_rot: Vec<DQuat>,
    world_pos: Vec<DVec3>,
}

impl NodePose {
    fn rest(root: &Root) -> NodePose {
        let n = root.nodes.len();
        let mut pose = NodePose {
            translation: vec![DVec3::ZERO; n],
            rotation: vec![DQuat::IDENTITY; n],
            scale: vec![DVec3::ONE; n],
            world_mat: vec![DMat4::IDENTITY; n],
            world_rot: vec![DQuat::IDENTITY; n],
            world_pos: vec![DVec3::ZERO; n],
        };
        pose.reset(root);
        pose
    }

    /// Back to the nodes' own (rest) transforms.
    fn reset(&mut self, root: &Root) {
        for (i, node) in root.nodes.iter().enumerate() {
            let (t, r, s) = match node.matrix {
                Some(m) => {
                    let m = DMat4::from_cols_array(&m.map(f64::from));
                    let (s, r, t) = m.to_scale_rotation_translation();
                    (t, r, s)
                }
                None => (
                    node.translation
                        .map_or(DVec3::ZERO, |t| DVec3::from(t.map(f64::from))),
                    node.rotation.map_or(DQuat::IDENTITY, |r| {
                        DQuat::from_vec4(DVec4::from(r.0.map(f64::from)))
                    }),
                    node.scale
                        .map_or(DVec3::ONE, |s| DVec3::from(s.map(f64::from))),
                ),
            };
            self.translation[i] = t;
            let unit = r.is_finite() && r.length() > 1e-6;
            self.rotation[i] = if unit { r.normalize() } else { DQuat::IDENTITY };
            self.scale[i] = s;
        }
    }
}

/// How a sampler interpolates between keys.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Interpolation {
    Linear,
    Step,
    /// Hermite with in-tangent, value, out-tangent per key.
    CubicSpline,
}

/// Output values of one channel (three per key for CUBICSPLINE: in-tangent, value, out-tangent).
enum Values {
    Translation(Vec<DVec3>),
    Rotation(Vec<DVec4>),
}

/// One translation or rotation channel with its sampler's data.
struct Track {
    node: usize,
    times: Vec<f64>,
    interpolation: Interpolation,
    values: Values,
}

fn read_tracks(
    root: &Root,
    animation: &::gltf::json::Animation,
    index: usize,
    buffers: &[Vec<u8>],
) -> Result<Vec<Track>, ParseError> {
    use ::gltf::json::animation::{Interpolation as Interp, Property};
    use ::gltf::json::validation::Checked;
    let mut tracks = Vec::new();
    for (c, channel) in animation.channels.iter().enumerate() {
        let here = format!("animations[{index}].channels[{c}]");
        let property = match channel.target.path {
            Checked::Valid(p) => p,
            Checked::Invalid => return Err(invalid(format!("{here}.target.path is not known"))),
        };
        if !matches!(property, Property::Translation | Property::Rotation) {
            continue; // scale and morph weights are not part of a Clip
        }
        let node = channel.target.node.value();
        get(&root.nodes, node, &format!("{here}.target.node"))?;
        let s = channel.sampler.value();
        let sampler = get(&animation.samplers, s, &format!("{here}.sampler"))?;
        let where_ = format!("animations[{index}].samplers[{s}]");
        let interpolation = match sampler.interpolation {
            Checked::Valid(Interp::Linear) => Interpolation::Linear,
            Checked::Valid(Interp::Step) => Interpolation::Step,
            Checked::Valid(Interp::CubicSpline) => Interpolation::CubicSpline,
            Checked::Invalid => {
                return Err(invalid(format!("{where_}.interpolation is not known")));
            }
        };
        let input = sampler.input.value();
        let (times, dims) = read_accessor(root, input, buffers, &format!("{where_}.input"))?;
        if dims != 1 {
            return Err(invalid(format!("{where_}.input is not a SCALAR accessor")));
        }
        if times.is_empty() {
            return Err(invalid(format!("{where_}.input has no keys")));
        }
        if times.iter().any(|t| !t.is_finite()) || times.windows(2).any(|w| w[1] < w[0]) {
            return Err(invalid(format!(
                "{where_}.input: key times are not finite and increasing"
            )));
        }
        let output = sampler.output.value();
        let (raw, dims) = read_accessor(root, output, buffers, &format!("{where_}.output"))?;
        let per_key = if interpolation == Interpolation::CubicSpline {
            3
        } else {
            1
        };
        let want = if property == Property::Translation {
            3
        } else {
            4
        };
        if dims != want || raw.len() != times.len() * per_key * want {
            return Err(invalid(format!(
                "{where_}.output: expected {} VEC{want} values for {} keys, found {} VEC{dims}",
                times.len() * per_key,
                times.len(),
                raw.len() / dims.max(1)
            )));
        }
        if raw.iter().any(|v| !v.is_finite()) {
            return Err(invalid(format!("{where_}.output has a non-finite value")));
        }
        let values = if want == 3 {
            Values::Translation(
                raw.chunks_exact(3)
                    .map(|c| DVec3::new(c[0], c[1], c[2]))
                    .collect(),
            )
        } else {
            Values::Rotation(
                raw.chunks_exact(4)
                    .map(|c| DVec4::new(c[0], c[1], c[2], c[3]))
                    .collect(),
            )
        };
        tracks.push(Track {
            node,
            times,
            interpolation,
            values,
        });
    }
    Ok(tracks)
}

impl Track {
    /// Writes this channel's value at `t` into the node's local transform.
    fn apply(&self, t: f64, pose: &mut NodePose) {
        let n = self.times.len();
        // Key k with times[k] ≤ t < times[k+1]; held at the ends.
        let k = self
            .times
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(n - 1);
        let (k1, s, dt) = if k + 1 < n && t > self.times[k] {
            let dt = self.times[k + 1] - self.times[k];
            let s = if dt > 0.0 {
                ((t - self.times[k]) / dt).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (k + 1, s, dt)
        } else {
            (k, 0.0, 0.0)
        };
        let cubic = self.interpolation == Interpolation::CubicSpline;
        let value_at = |i: usize| if cubic { 3 * i + 1 } else { i };
        // Hermite basis (glTF Appendix C): p = h00 v_k + h10 dt b_k + h01 v_k+1 + h11 dt a_k+1.
        let (s2, s3) = (s * s, s * s * s);
        let h = [
            2.0 * s3 - 3.0 * s2 + 1.0,
            (s3 - 2.0 * s2 + s) * dt,
            3.0 * s2 - 2.0 * s3,
            (s3 - s2) * dt,
        ];
        match &self.values {
            Values::Translation(v) => {
                pose.translation[self.node] = match self.interpolation {
                    Interpolation::Step => v[k],
                    Interpolation::Linear => v[k].lerp(v[k1], s),
                    Interpolation::CubicSpline => {
                        h[0] * v[value_at(k)]
                            + h[1] * v[3 * k + 2]
                            + h[2] * v[value_at(k1)]
                            + h[3] * v[3 * k1]
                    }
                };
            }
            Values::Rotation(v) => {
                let quat = |p: DVec4| DQuat::from_vec4(p.normalize_or(DVec4::W));
                pose.rotation[self.node] = match self.interpolation {
                    Interpolation::Step => quat(v[k]),
                    Interpolation::Linear => quat(v[k]).slerp(quat(v[k1]), s).normalize(),
                    Interpolation::CubicSpline => quat(
                        h[0] * v[value_at(k)]
                            + h[1] * v[3 * k + 2]
                            + h[2] * v[value_at(k1)]
                            + h[3] * v[3 * k1],
                    ),
                };
            }
        }
    }
}
