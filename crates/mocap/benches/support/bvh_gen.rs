//! The generated BVH file of the parse benchmark, shared with `examples/bvh_parse.rs` (which
//! runs one parse under callgrind).

use std::fmt::Write as _;

/// Joints of the generated skeleton: (name, parent index, offset in cm).
pub const JOINTS: &[(&str, Option<usize>, [f64; 3])] = &[
    ("Hips", None, [0.0, 95.0, 0.0]),
    ("LHipJoint", Some(0), [0.0, 0.0, 0.0]),
    ("LeftUpLeg", Some(1), [8.0, -6.0, 2.0]),
    ("LeftLeg", Some(2), [0.0, -42.0, 0.0]),
    ("LeftFoot", Some(3), [0.0, -41.0, 0.0]),
    ("LeftToeBase", Some(4), [0.0, -5.0, 12.0]),
    ("RHipJoint", Some(0), [0.0, 0.0, 0.0]),
    ("RightUpLeg", Some(6), [-8.0, -6.0, 2.0]),
    ("RightLeg", Some(7), [0.0, -42.0, 0.0]),
    ("RightFoot", Some(8), [0.0, -41.0, 0.0]),
    ("RightToeBase", Some(9), [0.0, -5.0, 12.0]),
    ("LowerBack", Some(0), [0.0, 0.0, 0.0]),
    ("Spine", Some(11), [0.0, 12.0, 0.0]),
    ("Spine1", Some(12), [0.0, 12.0, 0.0]),
    ("Neck", Some(13), [0.0, 14.0, 0.0]),
    ("Neck1", Some(14), [0.0, 5.0, 0.0]),
    ("Head", Some(15), [0.0, 6.0, 0.0]),
    ("LeftShoulder", Some(13), [3.0, 10.0, 0.0]),
    ("LeftArm", Some(17), [14.0, 0.0, 0.0]),
    ("LeftForeArm", Some(18), [28.0, 0.0, 0.0]),
    ("LeftHand", Some(19), [25.0, 0.0, 0.0]),
    ("LeftFingerBase", Some(20), [4.0, 0.0, 0.0]),
    ("LeftHandIndex1", Some(21), [3.0, 0.0, 0.0]),
    ("LThumb", Some(20), [2.0, 0.0, 2.0]),
    ("RightShoulder", Some(13), [-3.0, 10.0, 0.0]),
    ("RightArm", Some(24), [-14.0, 0.0, 0.0]),
    ("RightForeArm", Some(25), [-28.0, 0.0, 0.0]),
    ("RightHand", Some(26), [-25.0, 0.0, 0.0]),
    ("RightFingerBase", Some(27), [-4.0, 0.0, 0.0]),
    ("RightHandIndex1", Some(28), [-3.0, 0.0, 0.0]),
    ("RThumb", Some(27), [-2.0, 0.0, 2.0]),
];

/// A BVH file of at least `target_bytes`: the skeleton above and random angles printed with six
/// decimals (root positions within ±100 cm, angles within ±180°), one frame per line.
pub fn generate(target_bytes: usize) -> String {
    let mut s = String::from("HIERARCHY\n");
    fn write_joint(s: &mut String, j: usize, depth: usize) {
        let (name, parent, o) = JOINTS[j];
        let ind = "\t".repeat(depth);
        let kw = if parent.is_none() { "ROOT" } else { "JOINT" };
        let _ = writeln!(
            s,
            "{ind}{kw} {name}\n{ind}{{\n{ind}\tOFFSET {} {} {}",
            o[0], o[1], o[2]
        );
        if parent.is_none() {
            let _ = writeln!(
                s,
                "{ind}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"
            );
        } else {
            let _ = writeln!(s, "{ind}\tCHANNELS 3 Zrotation Xrotation Yrotation");
        }
        let children: Vec<usize> = (0..JOINTS.len())
            .filter(|&c| JOINTS[c].1 == Some(j))
            .collect();
        if children.is_empty() {
            let _ = writeln!(
                s,
                "{ind}\tEnd Site\n{ind}\t{{\n{ind}\t\tOFFSET 0 5 0\n{ind}\t}}"
            );
        }
        for c in children {
            write_joint(s, c, depth + 1);
        }
        let _ = writeln!(s, "{ind}}}");
    }
    write_joint(&mut s, 0, 0);
    let channels = 3 + 3 * JOINTS.len();
    let mut x: u64 = 0x2545_f491_4f6c_dd1d;
    let mut motion = String::with_capacity(target_bytes + 4096);
    let mut frames = 0;
    while motion.len() < target_bytes {
        for c in 0..channels {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x >> 11) as f64 / (1u64 << 53) as f64;
            let v = if c < 3 {
                (u - 0.5) * 200.0
            } else {
                (u - 0.5) * 360.0
            };
            if c > 0 {
                motion.push(' ');
            }
            let _ = write!(motion, "{v:.6}");
        }
        motion.push('\n');
        frames += 1;
    }
    let _ = write!(s, "MOTION\nFrames: {frames}\nFrame Time: 0.0083333\n");
    s.push_str(&motion);
    s
}
