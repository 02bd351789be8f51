//! glTF: writer → reader round trips, the reader against a direct evaluation of a node
//! hierarchy with rest rotations, scale and non-joint ancestors, and malformed input.

use base64::Engine as _;
use glam::{DMat4, DQuat, DVec3};
use mocap::gltf::{ReadOptions, read, to_glb, to_gltf};
use mocap::{Channel, Clip, Joint, ParseErrorKind, Skeleton};
use serde_json::{Value, json};

/// FK agreement required of a round trip, metres (values travel as f32).
const ROUND_TRIP_M: f64 = 1e-6;

fn joint(name: &str, parent: Option<usize>, offset: DVec3) -> Joint {
    Joint {
        name: name.into(),
        parent,
        offset,
        channels: vec![Channel::Zrotation],
        end_site: None,
    }
}

/// A 9-joint tree with two branches; the root walks, joint 4 slides, all joints rotate.
fn synthetic() -> (Skeleton, Clip) {
    let joints = vec![
        joint("Hips", None, DVec3::new(0.0, 0.95, 0.0)),
        joint("Spine", Some(0), DVec3::new(0.0, 0.1, 0.0)),
        joint("Neck", Some(1), DVec3::new(0.0, 0.4, 0.02)),
        joint("Head", Some(2), DVec3::new(0.0, 0.12, 0.0)),
        joint("LeftArm", Some(1), DVec3::new(0.18, 0.35, 0.0)),
        joint("LeftForeArm", Some(4), DVec3::new(0.28, 0.0, 0.0)),
        joint("RightUpLeg", Some(0), DVec3::new(-0.1, -0.05, 0.0)),
        joint("RightLeg", Some(6), DVec3::new(0.0, -0.42, 0.0)),
        joint("RightFoot", Some(7), DVec3::new(0.0, -0.41, 0.05)),
    ];
    let skeleton = Skeleton {
        joints,
        source_unit_m: 1.0,
    };
    let mut clip = Clip::rest(&skeleton, 97, 1.0 / 60.0);
    for f in 0..clip.num_frames() {
        let t = f as f64 / 60.0;
        for j in 0..9 {
            let axis = DVec3::new(1.0 + j as f64, 0.5 - 0.3 * j as f64, 0.7).normalize();
            clip.rotations[f * 9 + j] =
                DQuat::from_axis_angle(axis, 1.3 * (2.0 * t + j as f64).sin() + 0.2 * j as f64);
        }
        clip.translations[f * 9] = DVec3::new(1.5 * t, 0.95 + 0.03 * (6.0 * t).sin(), -0.2 * t);
        clip.translations[f * 9 + 4] = DVec3::new(0.18, 0.35 + 0.02 * (4.0 * t).sin(), 0.0);
    }
    (skeleton, clip)
}

fn max_fk_difference(s1: &Skeleton, c1: &Clip, s2: &Skeleton, c2: &Clip) -> f64 {
    assert_eq!(c1.num_frames(), c2.num_frames());
    let mut worst = 0.0f64;
    for f in 0..c1.num_frames() {
        let (a, b) = (c1.world_positions(s1, f), c2.world_positions(s2, f));
        for (p, q) in a.iter().zip(&b) {
            worst = worst.max((*p - *q).length());
        }
    }
    worst
}

fn check_round_trip(bytes: &[u8], skeleton: &Skeleton, clip: &Clip) -> f64 {
    // The output passes the gltf crate's validation...
    let doc = gltf::Gltf::from_slice(bytes).expect("output re-parses and validates");
    assert_eq!(doc.animations().len(), 1);
    assert_eq!(doc.skins().len(), 1);
    // ...and our reader gives the same skeleton and motion.
    let back = read(bytes, &ReadOptions::default()).expect("reads back");
    assert_eq!(back.skeleton.len(), skeleton.len());
    for (a, b) in back.skeleton.joints.iter().zip(&skeleton.joints) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.parent, b.parent);
        assert!((a.offset - b.offset).length() < ROUND_TRIP_M);
    }
    assert_eq!(back.clip.num_frames(), clip.num_frames());
    assert_eq!(
        back.clip.frame_rate(),
        clip.frame_rate(),
        "60 Hz comes back exactly"
    );
    assert_eq!(back.key_times_s.len(), clip.num_frames());
    for i in 0..clip.rotations.len() {
        assert!(back.clip.rotations[i].angle_between(clip.rotations[i]) < 1e-5);
    }
    let d = max_fk_difference(&back.skeleton, &back.clip, skeleton, clip);
    assert!(d < ROUND_TRIP_M, "FK differs by {d} m");
    d
}

#[test]
fn gltf_round_trip_reproduces_forward_kinematics() {
    let (skeleton, clip) = synthetic();
    let text = to_gltf(&skeleton, &clip).unwrap();
    assert!(text.contains("\"version\": \"2.0\""));
    let d = check_round_trip(text.as_bytes(), &skeleton, &clip);
    println!(".gltf round trip: max FK difference {d:.3e} m");
}

#[test]
fn glb_round_trip_reproduces_forward_kinematics() {
    let (skeleton, clip) = synthetic();
    let glb = to_glb(&skeleton, &clip).unwrap();
    // Container: header, JSON chunk padded with spaces, BIN chunk padded with zeros.
    assert_eq!(&glb[0..4], b"glTF");
    assert_eq!(u32::from_le_bytes(glb[4..8].try_into().unwrap()), 2);
    assert_eq!(
        u32::from_le_bytes(glb[8..12].try_into().unwrap()) as usize,
        glb.len()
    );
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    assert_eq!(json_len % 4, 0);
    assert_eq!(&glb[16..20], b"JSON");
    let bin_at = 20 + json_len;
    assert_eq!(&glb[bin_at + 4..bin_at + 8], b"BIN\0");
    assert_eq!(glb.len() % 4, 0);
    let d = check_round_trip(&glb, &skeleton, &clip);
    println!(".glb round trip: max FK difference {d:.3e} m");
}

#[test]
fn written_json_is_spec_shaped() {
    let (skeleton, clip) = synthetic();
    let doc: Value = serde_json::from_str(&to_gltf(&skeleton, &clip).unwrap()).unwrap();
    let accessors = doc["accessors"].as_array().unwrap();
    // The time input has min/max (required for animation inputs) matching the clip.
    let input = doc["animations"][0]["samplers"][0]["input"]
        .as_u64()
        .unwrap() as usize;
    assert_eq!(accessors[input]["min"][0].as_f64(), Some(0.0));
    let max = accessors[input]["max"][0].as_f64().unwrap();
    assert!((max - clip.duration_s()).abs() < 1e-6);
    for view in doc["bufferViews"].as_array().unwrap() {
        assert_eq!(view["byteOffset"].as_u64().unwrap() % 4, 0);
    }
    // Rotation for every joint, translation for the root and the sliding arm.
    let channels = doc["animations"][0]["channels"].as_array().unwrap();
    let count = |path: &str| {
        channels
            .iter()
            .filter(|c| c["target"]["path"] == path)
            .count()
    };
    assert_eq!((count("rotation"), count("translation")), (9, 2));
    assert_eq!(doc["skins"][0]["joints"].as_array().unwrap().len(), 9);
}

/// Builds a glTF document with one embedded buffer from float accessors.
struct Builder {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    fn new() -> Builder {
        Builder {
            data: Vec::new(),
            views: Vec::new(),
            accessors: Vec::new(),
        }
    }
    fn floats(&mut self, values: &[f32], ty: &str) -> usize {
        let width = match ty {
            "SCALAR" => 1,
            "VEC3" => 3,
            _ => 4,
        };
        self.views.push(
            json!({"buffer": 0, "byteOffset": self.data.len(), "byteLength": values.len() * 4}),
        );
        self.data
            .extend(values.iter().flat_map(|v| v.to_le_bytes()));
        let mut acc = json!({"bufferView": self.views.len() - 1, "componentType": 5126,
                             "count": values.len() / width, "type": ty});
        if ty == "SCALAR" {
            let min = values.iter().copied().fold(f32::INFINITY, f32::min);
            let max = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            acc["min"] = json!([min]);
            acc["max"] = json!([max]);
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }
    fn finish(self, mut doc: Value) -> Value {
        doc["asset"] = json!({"version": "2.0"});
        doc["buffers"] = json!([{"byteLength": self.data.len(), "uri": format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.data))}]);
        doc["bufferViews"] = json!(self.views);
        doc["accessors"] = json!(self.accessors);
        doc
    }
}

fn q(axis: DVec3, deg: f64) -> DQuat {
    DQuat::from_axis_angle(axis.normalize(), deg.to_radians())
}
fn qa(r: DQuat) -> [f32; 4] {
    r.to_array().map(|x| x as f32)
}

/// Local node transforms of the hand-built file at time `t`, evaluated here independently of the
/// reader: (translation, rotation, scale) per node.
struct Hand {
    rest: Vec<(DVec3, DQuat, DVec3)>,
    spine_keys: [DQuat; 3],
    hips_keys: [DVec3; 3],
    helper_keys: [DQuat; 2],
    leg_keys: [DQuat; 3],
}

impl Hand {
    fn new() -> Hand {
        Hand {
            rest: vec![
                // 0 Armature (not a joint): Blender's Z-up to Y-up rotation and a cm scale.
                (
                    DVec3::new(0.5, 0.0, 0.0),
                    q(DVec3::X, -90.0),
                    DVec3::splat(0.01),
                ),
                // 1 hips
                (
                    DVec3::new(0.0, 0.0, 100.0),
                    q(DVec3::new(0.2, 1.0, 0.1), 30.0),
                    DVec3::ONE,
                ),
                // 2 spine
                (
                    DVec3::new(0.0, 20.0, 0.0),
                    q(DVec3::new(1.0, 0.0, 0.3), -20.0),
                    DVec3::ONE,
                ),
                // 3 head
                (DVec3::new(0.0, 30.0, 5.0), q(DVec3::Z, 10.0), DVec3::ONE),
                // 4 helper (not a joint), between hips and leg
                (DVec3::new(10.0, 0.0, 0.0), q(DVec3::Y, 45.0), DVec3::ONE),
                // 5 leg
                (DVec3::new(0.0, -40.0, 0.0), q(DVec3::X, 5.0), DVec3::ONE),
            ],
            spine_keys: [
                q(DVec3::new(1.0, 0.0, 0.3), -20.0),
                q(DVec3::X, 60.0),
                q(DVec3::new(1.0, 1.0, 0.0), 100.0),
            ],
            hips_keys: [
                DVec3::new(0.0, 0.0, 100.0),
                DVec3::new(5.0, 0.0, 98.0),
                DVec3::new(12.0, 3.0, 101.0),
            ],
            helper_keys: [q(DVec3::Y, 45.0), q(DVec3::Y, -45.0)],
            leg_keys: [q(DVec3::X, 5.0), q(DVec3::X, 70.0), q(DVec3::Z, -30.0)],
        }
    }

    fn file(&self) -> Vec<u8> {
        let mut b = Builder::new();
        let t3 = b.floats(&[0.0, 0.5, 1.0], "SCALAR");
        let t2 = b.floats(&[0.0, 1.0], "SCALAR");
        let spine = b.floats(
            &self
                .spine_keys
                .iter()
                .flat_map(|r| qa(*r))
                .collect::<Vec<_>>(),
            "VEC4",
        );
        let hips: Vec<f32> = self
            .hips_keys
            .iter()
            .flat_map(|v| v.to_array().map(|x| x as f32))
            .collect();
        let hips = b.floats(&hips, "VEC3");
        let helper = b.floats(
            &self
                .helper_keys
                .iter()
                .flat_map(|r| qa(*r))
                .collect::<Vec<_>>(),
            "VEC4",
        );
        // CUBICSPLINE: (in-tangent, value, out-tangent) per key, zero tangents.
        let leg: Vec<f32> = self
            .leg_keys
            .iter()
            .flat_map(|r| [[0.0f32; 4], qa(*r), [0.0; 4]])
            .flatten()
            .collect();
        let leg = b.floats(&leg, "VEC4");
        let scale = b.floats(&[1.0, 1.0, 1.0, 3.0, 3.0, 3.0], "VEC3");
        let nodes: Vec<Value> = self
            .rest
            .iter()
            .enumerate()
            .map(|(i, (t, r, s))| {
                let name = ["Armature", "hips", "spine", "head", "helper", "leg"][i];
                let mut n = json!({"name": name,
                    "translation": t.to_array(), "rotation": r.to_array(), "scale": s.to_array()});
                let children: &[usize] = match i {
                    0 => &[1],
                    1 => &[2, 4],
                    2 => &[3],
                    4 => &[5],
                    _ => &[],
                };
                if !children.is_empty() {
                    n["children"] = json!(children);
                }
                n
            })
            .collect();
        let doc = b.finish(json!({
            "scene": 0, "scenes": [{"nodes": [0]}], "nodes": nodes,
            "skins": [{"joints": [5, 3, 1, 2]}],
            "animations": [{"name": "hand", "samplers": [
                {"input": t3, "output": spine},
                {"input": t3, "output": hips, "interpolation": "STEP"},
                {"input": t2, "output": helper, "interpolation": "LINEAR"},
                {"input": t3, "output": leg, "interpolation": "CUBICSPLINE"},
                {"input": t2, "output": scale}],
              "channels": [
                {"sampler": 0, "target": {"node": 2, "path": "rotation"}},
                {"sampler": 1, "target": {"node": 1, "path": "translation"}},
                {"sampler": 2, "target": {"node": 4, "path": "rotation"}},
                {"sampler": 3, "target": {"node": 5, "path": "rotation"}},
                {"sampler": 4, "target": {"node": 3, "path": "scale"}}]}]
        }));
        serde_json::to_vec_pretty(&doc).unwrap()
    }

    /// World positions of nodes [leg, head, hips, spine] at `t` by multiplying node matrices.
    fn world_positions(&self, t: f64) -> Vec<(usize, DVec3)> {
        let mut local = self.rest.clone();
        let seg = |t: f64| {
            if t < 0.5 {
                (0, t / 0.5)
            } else {
                (1, ((t - 0.5) / 0.5).min(1.0))
            }
        };
        let (k, s) = seg(t);
        local[2].1 = self.spine_keys[k].slerp(self.spine_keys[k + 1], s);
        local[1].0 = if t >= 1.0 {
            self.hips_keys[2]
        } else {
            self.hips_keys[k]
        };
        local[4].1 = self.helper_keys[0].slerp(self.helper_keys[1], t);
        // Hermite with zero tangents: (2s³ − 3s² + 1) v_k + (3s² − 2s³) v_k+1, normalised.
        let (h0, h1) = (
            2.0 * s * s * s - 3.0 * s * s + 1.0,
            3.0 * s * s - 2.0 * s * s * s,
        );
        let a = glam::DVec4::from(self.leg_keys[k]);
        let mut b = glam::DVec4::from(self.leg_keys[k + 1]);
        if a.dot(b) < 0.0 {
            b = -b;
        }
        local[5].1 = DQuat::from_vec4((h0 * a + h1 * b).normalize());
        let m =
            |i: usize| DMat4::from_scale_rotation_translation(local[i].2, local[i].1, local[i].0);
        let hips = m(0) * m(1);
        let spine = hips * m(2);
        let head = spine * m(3);
        let leg = hips * m(4) * m(5);
        [(5, leg), (3, head), (1, hips), (2, spine)]
            .map(|(n, w)| (n, w.w_axis.truncate()))
            .to_vec()
    }
}

#[test]
fn forward_kinematics_matches_a_direct_evaluation_of_the_node_hierarchy() {
    let hand = Hand::new();
    let bytes = hand.file();
    for rate in [None, Some(10.0), Some(7.0)] {
        let anim = read(
            &bytes,
            &ReadOptions {
                frame_rate_hz: rate,
                ..ReadOptions::default()
            },
        )
        .unwrap();
        // Parents first: hips, spine, head, leg (depth-first), whatever the skin's order.
        let names: Vec<&str> = anim
            .skeleton
            .joints
            .iter()
            .map(|j| j.name.as_str())
            .collect();
        assert_eq!(names, ["hips", "spine", "head", "leg"]);
        assert_eq!(
            anim.skeleton.joints[3].parent,
            Some(0),
            "leg's joint parent skips the helper"
        );
        assert_eq!(anim.key_times_s, [0.0, 0.5, 1.0]);
        assert_eq!(anim.name.as_deref(), Some("hand"));
        let expected_frames = match rate {
            None => 3,
            Some(r) => (r as usize) + 1,
        };
        assert_eq!(anim.clip.num_frames(), expected_frames);
        // The rest pose of the skeleton is where the nodes' own transforms put the joints.
        let rest = anim.skeleton.rest_positions();
        assert!(
            (rest[0] - DVec3::new(0.5, 1.0, 0.0)).length() < 1e-6,
            "{:?}",
            rest[0]
        );
        for f in 0..anim.clip.num_frames() {
            let t = f as f64 * anim.clip.frame_time_s;
            let fk = anim.clip.world_positions(&anim.skeleton, f);
            for (node, p) in hand.world_positions(t) {
                let j = anim.nodes.iter().position(|&n| n == node).unwrap();
                assert!(
                    (fk[j] - p).length() < 1e-5,
                    "t = {t}, node {node}: {} vs {p}",
                    fk[j]
                );
            }
        }
    }
}

#[test]
fn rest_rotations_are_folded_so_the_rest_pose_has_identity_rotations() {
    // With the animation at its first key equal to the rest pose, frame 0 is the identity.
    let hand = Hand::new();
    let anim = read(&hand.file(), &ReadOptions::default()).unwrap();
    for j in 0..anim.skeleton.len() {
        let r = anim.clip.rotation(0, j);
        assert!(r.angle_between(DQuat::IDENTITY) < 1e-6, "joint {j}: {r:?}");
    }
}

/// Valid minimal file parts for the malformed-input table.
fn minimal() -> Value {
    let mut b = Builder::new();
    let t = b.floats(&[0.0, 1.0], "SCALAR");
    let r = b.floats(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.6, 0.8], "VEC4");
    b.finish(json!({
        "nodes": [{"children": [1]}, {"translation": [0.0, 1.0, 0.0]}],
        "skins": [{"joints": [0, 1]}],
        "animations": [{"samplers": [{"input": t, "output": r}],
                        "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}]}]
    }))
}

fn edit(f: impl FnOnce(&mut Value)) -> Vec<u8> {
    let mut v = minimal();
    f(&mut v);
    serde_json::to_vec(&v).unwrap()
}

#[test]
fn malformed_inputs_give_positioned_errors_and_never_panic() {
    assert!(
        read(&edit(|_| {}), &ReadOptions::default()).is_ok(),
        "the base case is valid"
    );
    let cases: Vec<(&str, Vec<u8>, usize, usize, &str)> = vec![
        ("empty", vec![], 1, 1, "end of file"),
        ("not JSON", b"hello".to_vec(), 1, 1, "invalid glTF JSON"),
        (
            "JSON syntax",
            b"{\n  \"asset\": {\"version\": \"2.0\"},\n  \"nodes\": [,]\n}".to_vec(),
            3,
            13,
            "invalid glTF JSON",
        ),
        (
            "missing asset",
            b"{\"nodes\": []}".to_vec(),
            1,
            13,
            "missing field `asset`",
        ),
        (
            "wrong type",
            b"{\"asset\": {\"version\": 2}}".to_vec(),
            1,
            23,
            "invalid glTF JSON",
        ),
        (
            "buffer too short",
            edit(|v| v["buffers"][0]["byteLength"] = json!(4096)),
            1,
            1,
            "byteLength is 4096",
        ),
        (
            "accessor out of range",
            edit(|v| v["accessors"][1]["count"] = json!(50)),
            1,
            1,
            "do not fit",
        ),
        (
            "accessor index",
            edit(|v| v["animations"][0]["samplers"][0]["input"] = json!(9)),
            1,
            1,
            "samplers[0].input",
        ),
        (
            "bad base64",
            edit(|v| v["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@@")),
            1,
            1,
            "bad base64",
        ),
        (
            "external buffer",
            edit(|v| v["buffers"][0]["uri"] = json!("data.bin")),
            1,
            1,
            "external buffer",
        ),
        (
            "no skin",
            edit(|v| {
                v.as_object_mut().unwrap().remove("skins");
            }),
            1,
            1,
            "no skin",
        ),
        (
            "no animation",
            edit(|v| {
                v.as_object_mut().unwrap().remove("animations");
            }),
            1,
            1,
            "no animation",
        ),
        (
            "only scale",
            edit(|v| v["animations"][0]["channels"][0]["target"]["path"] = json!("scale")),
            1,
            1,
            "no translation or rotation",
        ),
        (
            "output count",
            edit(|v| v["accessors"][1]["count"] = json!(1)),
            1,
            1,
            "expected 2 VEC4",
        ),
        (
            "cubic spline count",
            edit(|v| v["animations"][0]["samplers"][0]["interpolation"] = json!("CUBICSPLINE")),
            1,
            1,
            "expected 6 VEC4",
        ),
        (
            "cycle",
            edit(|v| v["nodes"][1]["children"] = json!([0])),
            1,
            1,
            "cycle",
        ),
        (
            "two parents",
            edit(|v| v["nodes"] = json!([{"children": [1]}, {}, {"children": [1]}])),
            1,
            1,
            "more than one node",
        ),
        (
            "duplicate joint",
            edit(|v| v["skins"][0]["joints"] = json!([0, 0])),
            1,
            1,
            "twice",
        ),
        (
            "bad GLB",
            b"glTF\x02\x00\x00\x00\xff\x00\x00\x00junk".to_vec(),
            1,
            1,
            "GLB",
        ),
    ];
    for (name, bytes, line, column, needle) in cases {
        let err = read(&bytes, &ReadOptions::default()).expect_err(name);
        let text = err.to_string();
        assert_eq!((err.line, err.column), (line, column), "{name}: {text}");
        assert!(text.contains(needle), "{name}: '{text}' lacks '{needle}'");
        assert!(matches!(
            err.kind,
            ParseErrorKind::Invalid(_) | ParseErrorKind::Unexpected { .. }
        ));
    }
    // Absurd key times or rates are refused instead of allocating without bound.
    let huge_rate = ReadOptions {
        frame_rate_hz: Some(1e9),
        ..ReadOptions::default()
    };
    let err = read(&edit(|_| {}), &huge_rate).unwrap_err();
    assert!(
        err.to_string().contains("too long") || err.to_string().contains("too much"),
        "{err}"
    );
    let wrong_skin = ReadOptions {
        skin: 3,
        ..ReadOptions::default()
    };
    let err = read(&edit(|_| {}), &wrong_skin).unwrap_err();
    assert!(err.to_string().contains("skin 3 requested"), "{err}");
}

#[test]
fn truncated_and_corrupted_files_do_not_panic() {
    let (skeleton, clip) = synthetic();
    let glb = to_glb(&skeleton, &clip).unwrap();
    let text = to_gltf(&skeleton, &clip).unwrap().into_bytes();
    let mut errors = 0;
    for bytes in [&glb, &text] {
        for cut in (0..bytes.len()).step_by(97) {
            errors += read(&bytes[..cut], &ReadOptions::default()).is_err() as usize;
        }
        let mut state = 12345u64;
        for _ in 0..300 {
            let mut b = bytes.clone();
            for _ in 0..4 {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                let at = (state >> 33) as usize % b.len();
                b[at] = (state >> 20) as u8;
            }
            let _ = read(&b, &ReadOptions::default());
        }
    }
    assert!(errors > 0, "truncations are reported as errors");
    // Digit swaps keep the JSON well-formed while changing indices, counts, offsets and enum
    // codes: the checks the gltf crate's validation does not make must catch them.
    let text = serde_json::to_vec(&minimal()).unwrap();
    let digits: Vec<usize> = (0..text.len())
        .filter(|&i| text[i].is_ascii_digit())
        .collect();
    let mut state = 99u64;
    let mut rejected = 0;
    for _ in 0..3000 {
        let mut b = text.clone();
        for _ in 0..2 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let at = digits[(state >> 33) as usize % digits.len()];
            b[at] = b'0' + ((state >> 13) % 10) as u8;
        }
        rejected += read(&b, &ReadOptions::default()).is_err() as usize;
    }
    assert!(rejected > 0);
}

#[test]
fn normalized_short_rotations_are_read_as_unit_quaternions() {
    // glTF allows rotation outputs as normalised SHORT: c / 32767. Key 1 is 90° about Z.
    let mut b = Builder::new();
    let t = b.floats(&[0.0, 1.0], "SCALAR");
    let s = (std::f64::consts::FRAC_1_SQRT_2 * 32767.0).round() as i16;
    let shorts: [i16; 8] = [0, 0, 0, 32767, 0, 0, s, s];
    b.views
        .push(json!({"buffer": 0, "byteOffset": b.data.len(), "byteLength": 16}));
    b.data.extend(shorts.iter().flat_map(|v| v.to_le_bytes()));
    b.accessors.push(
        json!({"bufferView": b.views.len() - 1, "componentType": 5122,
                            "normalized": true, "count": 2, "type": "VEC4"}),
    );
    let r = b.accessors.len() - 1;
    let doc = b.finish(json!({
        "nodes": [{"children": [1]}, {"translation": [0.0, 1.0, 0.0]}],
        "skins": [{"joints": [0, 1]}],
        "animations": [{"samplers": [{"input": t, "output": r}],
                        "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}]}]
    }));
    let anim = read(&serde_json::to_vec(&doc).unwrap(), &ReadOptions::default()).unwrap();
    let last = anim.clip.rotation(anim.clip.num_frames() - 1, 1);
    let expected = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
    assert!(last.angle_between(expected) < 1e-4, "{last:?}");
}

#[test]
fn load_resolves_external_buffers_beside_the_file() {
    // A .gltf whose buffer is a separate .bin file (with a space, percent-encoded in the URI).
    let mut b = Builder::new();
    let t = b.floats(&[0.0, 0.5, 1.0], "SCALAR");
    let r = b.floats(
        &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.6, 0.8, 0.0, 0.0, 0.0, 1.0],
        "VEC4",
    );
    let bin = b.data.clone();
    let mut doc = b.finish(json!({
        "nodes": [{"name": "root", "children": [1]}, {"name": "tip", "translation": [0.0, 1.0, 0.0]}],
        "skins": [{"joints": [0, 1]}],
        "animations": [{"samplers": [{"input": t, "output": r}],
                        "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}]}]
    }));
    doc["buffers"][0]["uri"] = json!("anim%20data.bin");
    let dir = std::env::temp_dir().join(format!("puppetry-gltf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("anim data.bin"), &bin).unwrap();
    let path = dir.join("walk.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let (skeleton, clip) = mocap::gltf::load(&path).unwrap();
    assert_eq!(skeleton.joints[1].name, "tip");
    assert_eq!(clip.num_frames(), 3);
    // Without the .bin the error names the file and the missing buffer.
    std::fs::remove_file(dir.join("anim data.bin")).unwrap();
    let err = mocap::gltf::load(&path).unwrap_err().to_string();
    assert!(
        err.contains("walk.gltf:1:1") && err.contains("anim data.bin"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn cubic_spline_tangents_are_scaled_by_the_key_spacing() {
    // glTF Appendix C: p(s) = (2s³−3s²+1) v0 + (s³−2s²+s) Δt b0 + (−2s³+3s²) v1 + (s³−s²) Δt a1.
    // Keys at 0 and 2 s with v0 = v1 = 0, out-tangent b0 = (1, 0, 0) m/s, in-tangent a1 = 0:
    // at t = 1 s (s = ½), x = (1/8)·2 = 0.25 m.
    let mut b = Builder::new();
    let t = b.floats(&[0.0, 2.0], "SCALAR");
    #[rustfmt::skip]
    let v = b.floats(&[
        0.0, 0.0, 0.0,  0.0, 1.0, 0.0,  1.0, 0.0, 0.0, // key 0: in, value, out
        0.0, 0.0, 0.0,  0.0, 1.0, 0.0,  0.0, 0.0, 0.0, // key 1
    ], "VEC3");
    let doc = b.finish(json!({
        "nodes": [{"children": [1]}, {"translation": [0.0, 1.0, 0.0]}],
        "skins": [{"joints": [0, 1]}],
        "animations": [{"samplers": [{"input": t, "output": v, "interpolation": "CUBICSPLINE"}],
                        "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}}]}]
    }));
    let options = ReadOptions {
        frame_rate_hz: Some(4.0),
        ..ReadOptions::default()
    };
    let anim = read(&serde_json::to_vec(&doc).unwrap(), &options).unwrap();
    assert_eq!(anim.clip.num_frames(), 9);
    let at_1s = anim.clip.translation(4, 1);
    assert!(
        (at_1s - DVec3::new(0.25, 1.0, 0.0)).length() < 1e-7,
        "{at_1s}"
    );
    assert!((anim.clip.translation(8, 1) - DVec3::Y).length() < 1e-7);
}

/// Found by `scripts/fuzz.sh` (target `gltf`): gltf-json 1.4's validation indexed `accessors`
/// with a primitive's POSITION attribute before checking it, and panicked on an index past the
/// end. The reader now checks it first and says which attribute is out of range.
#[test]
fn gltf_position_accessor_out_of_range_is_an_error_not_a_panic() {
    let doc = json!({
        "asset": { "version": "2.0" },
        "meshes": [ { "primitives": [ { "attributes": { "POSITION": 1 } } ] } ],
    });
    let bytes = serde_json::to_vec(&doc).unwrap_or_default();
    let e = read(&bytes, &ReadOptions::default()).expect_err("an out-of-range accessor");
    assert_eq!((e.line, e.column), (1, 1));
    assert_eq!(
        e.kind,
        ParseErrorKind::Invalid(
            "meshes[0].primitives[0].attributes.POSITION: expected an accessor index below 0, \
             found 1"
                .into()
        )
    );
}
