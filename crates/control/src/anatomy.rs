//! Body-part labels for the joints of any mocap skeleton.
//!
//! Names differ between exporters and even contradict each other: `LeftShoulder` is the clavicle
//! in Mixamo and SFU files but the upper arm in CMU's cgspeed BVH (where the clavicle is
//! `LeftCollar`); `LeftHip` is the thigh in cgspeed and the hip joint bone in others. So the
//! labeller reads structure first and names second:
//!
//! 1. The pelvis is the first joint below the root that branches (placeholder roots such as
//!    Bandai's `joint_Root` sit above it).
//! 2. Of the pelvis's child chains, the one holding the most joints is the spine; two others are
//!    the legs. Up the spine, the first joint with three or more children is the chest; of its
//!    children the neck is the one named like a neck or head (else the one with the fewest joints
//!    that is not an arm), the other two are the arms.
//! 3. Along each limb chain the two consecutive bones of greatest total length are the upper and
//!    lower limb (thigh and shin, upper arm and forearm): bone lengths do not depend on the pose,
//!    so this works on skeletons whose rest pose is not upright. Bones before them are a clavicle
//!    (arms) or a hip bone (legs, merged into the pelvis); the joint after them is the hand or
//!    foot, and everything below it belongs to it.
//! 4. Left and right come from names (`Left…`, `l…`, `…_L`, `…Left…`); failing that, the first
//!    chain listed is taken as left.
//!
//! When the structure is not humanoid (fewer than two legs or no chest), every joint is labelled
//! [`Part::Other`] and the character is built bone by bone. An override table can force a label
//! for any joint by name ([`Overrides`]).

use std::collections::HashMap;

use mocap::Skeleton;

/// Side of a paired body part.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    /// The character's left.
    Left,
    /// The character's right.
    Right,
}

/// What a skeleton joint (and the bone that starts at it) is in the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Part {
    /// A joint above the pelvis that carries no body (a placeholder root); its motion is folded
    /// into the pelvis.
    Placeholder,
    /// The pelvis (the simulated root).
    Pelvis,
    /// A spine segment between the pelvis and the chest.
    Spine,
    /// The chest, where the neck and arms attach.
    Chest,
    /// A neck segment.
    Neck,
    /// The head (and everything above it).
    Head,
    /// A clavicle / shoulder-girdle bone.
    Clavicle(Side),
    /// Upper arm.
    UpperArm(Side),
    /// Forearm.
    Forearm(Side),
    /// Hand (with the wrist bone and the fingers merged in).
    Hand(Side),
    /// A bone between the pelvis and the thigh (CMU `lhipjoint`); merged into the pelvis.
    HipBone(Side),
    /// Thigh.
    Thigh(Side),
    /// Shank.
    Shin(Side),
    /// Foot (with the toes merged in).
    Foot(Side),
    /// Below a hand or foot: fingers, thumbs, toes, end bones. Merged into that hand or foot.
    Extremity,
    /// A joint of a skeleton that is not recognised as humanoid, or of an extra branch.
    Other,
}

impl Part {
    /// Body group used for per-group gain multipliers.
    pub fn group(self) -> Group {
        match self {
            Part::Placeholder | Part::Pelvis | Part::Spine | Part::Chest | Part::Other => {
                Group::Trunk
            }
            Part::Neck | Part::Head => Group::Head,
            Part::Clavicle(_) | Part::UpperArm(_) | Part::Forearm(_) | Part::Hand(_) => Group::Arms,
            Part::HipBone(_) | Part::Thigh(_) | Part::Shin(_) | Part::Foot(_) => Group::Legs,
            Part::Extremity => Group::Arms,
        }
    }

    /// The side of a paired part.
    pub fn side(self) -> Option<Side> {
        match self {
            Part::Clavicle(s)
            | Part::UpperArm(s)
            | Part::Forearm(s)
            | Part::Hand(s)
            | Part::HipBone(s)
            | Part::Thigh(s)
            | Part::Shin(s)
            | Part::Foot(s) => Some(s),
            _ => None,
        }
    }

    /// Parses a label as written in an override file (`pelvis`, `thigh.l`, `hand.r`, …).
    pub fn from_label(label: &str) -> Option<Part> {
        let label = label.trim().to_ascii_lowercase();
        let (base, side) = match label.rsplit_once('.') {
            Some((b, "l")) => (b.to_string(), Some(Side::Left)),
            Some((b, "r")) => (b.to_string(), Some(Side::Right)),
            _ => (label.clone(), None),
        };
        let part = match (base.as_str(), side) {
            ("placeholder", None) => Part::Placeholder,
            ("pelvis", None) => Part::Pelvis,
            ("spine", None) => Part::Spine,
            ("chest", None) => Part::Chest,
            ("neck", None) => Part::Neck,
            ("head", None) => Part::Head,
            ("extremity", None) => Part::Extremity,
            ("other", None) => Part::Other,
            ("clavicle", Some(s)) => Part::Clavicle(s),
            ("upper_arm", Some(s)) => Part::UpperArm(s),
            ("forearm", Some(s)) => Part::Forearm(s),
            ("hand", Some(s)) => Part::Hand(s),
            ("hip_bone", Some(s)) => Part::HipBone(s),
            ("thigh", Some(s)) => Part::Thigh(s),
            ("shin", Some(s)) => Part::Shin(s),
            ("foot", Some(s)) => Part::Foot(s),
            _ => return None,
        };
        Some(part)
    }
}

/// Groups of bodies that share a gain multiplier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Group {
    /// Pelvis, spine, chest.
    Trunk,
    /// Neck and head.
    Head,
    /// Clavicles, arms, hands.
    Arms,
    /// Legs and feet.
    Legs,
}

/// Labels forced by name, overriding what the labeller finds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Joint name → label.
    pub parts: HashMap<String, Part>,
}

/// An error in an override file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{line}:{column}: {message}")]
pub struct OverrideError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column.
    pub column: usize,
    /// What was expected and found.
    pub message: String,
}

impl Overrides {
    /// Parses an override file: one `joint name = label` per line (`#` starts a comment), labels
    /// as [`Part::from_label`] reads them, e.g. `mixamorig:LeftArm = upper_arm.l`.
    pub fn parse(text: &str) -> Result<Overrides, OverrideError> {
        let mut parts = HashMap::new();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("");
            if line.trim().is_empty() {
                continue;
            }
            let Some((name, label)) = line.split_once('=') else {
                let column = line.len() - line.trim_start().len() + 1;
                return Err(OverrideError {
                    line: i + 1,
                    column,
                    message: format!("expected 'joint name = label', found '{}'", line.trim()),
                });
            };
            let Some(part) = Part::from_label(label) else {
                let column = name.len() + 2 + (label.len() - label.trim_start().len());
                return Err(OverrideError {
                    line: i + 1,
                    column,
                    message: format!(
                        "expected a body-part label (pelvis, spine, chest, neck, head, \
                         clavicle.l, upper_arm.l, forearm.l, hand.l, hip_bone.l, thigh.l, \
                         shin.l, foot.l, their .r forms, extremity, other), found '{}'",
                        label.trim()
                    ),
                });
            };
            parts.insert(name.trim().to_string(), part);
        }
        Ok(Overrides { parts })
    }
}

/// Labels every joint of `skeleton` (see the module docs for how).
pub fn label_joints(skeleton: &Skeleton, overrides: &Overrides) -> Vec<Part> {
    let mut parts = humanoid_labels(skeleton).unwrap_or_else(|| vec![Part::Other; skeleton.len()]);
    for (i, joint) in skeleton.joints.iter().enumerate() {
        if let Some(&p) = overrides.parts.get(&joint.name) {
            parts[i] = p;
        }
    }
    parts
}

fn children(skeleton: &Skeleton) -> Vec<Vec<usize>> {
    let mut out = vec![Vec::new(); skeleton.len()];
    for (i, j) in skeleton.joints.iter().enumerate() {
        if let Some(p) = j.parent {
            out[p].push(i);
        }
    }
    out
}

fn subtree_size(children: &[Vec<usize>], j: usize) -> usize {
    1 + children[j]
        .iter()
        .map(|&c| subtree_size(children, c))
        .sum::<usize>()
}

/// Lower-case name without an exporter namespace (`mixamorig:LeftArm` → `leftarm`).
fn plain_name(name: &str) -> String {
    name.rsplit(':').next().unwrap_or(name).to_ascii_lowercase()
}

/// The side a name says, if any.
fn side_from_name(name: &str) -> Option<Side> {
    let n = plain_name(name);
    let has = |s: &str| n.contains(s);
    if has("left") || n.ends_with("_l") || n.ends_with(".l") || n.starts_with("l_") {
        return Some(Side::Left);
    }
    if has("right") || n.ends_with("_r") || n.ends_with(".r") || n.starts_with("r_") {
        return Some(Side::Right);
    }
    // CMU / GAMES-105 style: a lone lower-case `l` or `r` prefix before a capital or a word
    // (`lfemur`, `lHip`, `LHipJoint`, `rTorso_Clavicle`).
    let raw = name.rsplit(':').next().unwrap_or(name);
    let mut chars = raw.chars();
    match (chars.next(), chars.next()) {
        (Some('l' | 'L'), Some(c)) if c.is_uppercase() || raw.len() > 3 && n.starts_with('l') => {
            looks_like_side_prefix(&n[1..]).then_some(Side::Left)
        }
        (Some('r' | 'R'), Some(c)) if c.is_uppercase() || raw.len() > 3 && n.starts_with('r') => {
            looks_like_side_prefix(&n[1..]).then_some(Side::Right)
        }
        _ => None,
    }
}

/// True when what follows a one-letter `l`/`r` prefix is a limb word, so `lowerback` or
/// `radius` are not read as sides.
fn looks_like_side_prefix(rest: &str) -> bool {
    const WORDS: &[&str] = &[
        "hip", "femur", "tibia", "foot", "toe", "knee", "ankle", "clavicle", "humerus", "radius",
        "wrist", "hand", "finger", "thumb", "shoulder", "elbow", "torso", "collar", "arm", "leg",
        "upleg", "forearm",
    ];
    WORDS.iter().any(|w| rest.starts_with(w))
}

/// The chain from `start` down, following at each joint the child with the largest subtree,
/// stopping at a leaf.
fn main_chain(children: &[Vec<usize>], start: usize) -> Vec<usize> {
    let mut chain = vec![start];
    let mut j = start;
    while let Some(&next) = children[j]
        .iter()
        .max_by_key(|&&c| subtree_size(children, c))
    {
        chain.push(next);
        j = next;
    }
    chain
}

/// Length of the bone starting at `chain[i]`: the offset of the next joint in the chain, or the
/// end site for the last.
fn bone_length(skeleton: &Skeleton, chain: &[usize], i: usize) -> f64 {
    match chain.get(i + 1) {
        Some(&next) => skeleton.joints[next].offset.length(),
        None => skeleton.joints[chain[i]]
            .end_site
            .map_or(0.0, |e| e.length()),
    }
}

/// Index in `chain` of the upper limb bone: the start of the two consecutive bones of greatest
/// total length, among bones that have a next bone to pair with.
fn upper_limb_index(skeleton: &Skeleton, chain: &[usize]) -> Option<usize> {
    if chain.len() < 3 {
        return None;
    }
    (0..chain.len() - 2).max_by(|&a, &b| {
        let la = bone_length(skeleton, chain, a) + bone_length(skeleton, chain, a + 1);
        let lb = bone_length(skeleton, chain, b) + bone_length(skeleton, chain, b + 1);
        la.total_cmp(&lb)
    })
}

fn mark_subtree(children: &[Vec<usize>], j: usize, part: Part, parts: &mut [Part]) {
    parts[j] = part;
    for &c in &children[j] {
        mark_subtree(children, c, part, parts);
    }
}

fn humanoid_labels(skeleton: &Skeleton) -> Option<Vec<Part>> {
    let ch = children(skeleton);
    let root = skeleton.joints.iter().position(|j| j.parent.is_none())?;
    let mut parts = vec![Part::Other; skeleton.len()];

    // 1. Pelvis: first branching joint from the root.
    let mut pelvis = root;
    while ch[pelvis].len() == 1 {
        parts[pelvis] = Part::Placeholder;
        pelvis = ch[pelvis][0];
    }
    if ch[pelvis].len() < 3 {
        return None;
    }
    parts[pelvis] = Part::Pelvis;

    // 2. Spine: the child subtree with the most joints. Legs: the two largest of the rest.
    let mut by_size: Vec<usize> = ch[pelvis].clone();
    by_size.sort_by_key(|&c| std::cmp::Reverse(subtree_size(&ch, c)));
    let spine_start = by_size[0];
    let legs = [by_size[1], by_size[2]];

    let mut chest = None;
    let mut j = spine_start;
    loop {
        if ch[j].len() >= 3 {
            chest = Some(j);
            break;
        }
        parts[j] = Part::Spine;
        match ch[j].iter().max_by_key(|&&c| subtree_size(&ch, c)) {
            Some(&next) => j = next,
            None => break,
        }
    }
    let chest = chest?;
    parts[chest] = Part::Chest;

    // Neck branch among the chest's children.
    let named_neck = |c: usize| {
        let n = plain_name(&skeleton.joints[c].name);
        n.contains("neck") || n.contains("head")
    };
    let neck_start = ch[chest]
        .iter()
        .copied()
        .find(|&c| named_neck(c))
        .or_else(|| {
            // The branch without a side in its name, else the smallest branch.
            ch[chest]
                .iter()
                .copied()
                .find(|&c| side_from_name(&skeleton.joints[c].name).is_none())
        })
        .or_else(|| {
            ch[chest]
                .iter()
                .copied()
                .min_by_key(|&c| subtree_size(&ch, c))
        })?;
    let mut arms: Vec<usize> = ch[chest]
        .iter()
        .copied()
        .filter(|&c| c != neck_start)
        .collect();
    arms.sort_by_key(|&c| std::cmp::Reverse(subtree_size(&ch, c)));
    if arms.len() < 2 {
        return None;
    }
    // Extra branches of the chest beyond two arms stay `Other`.
    let arms = [arms[0], arms[1]];

    // Head chain: neck segments up to the joint named head (or the last of the chain).
    let neck_chain = main_chain(&ch, neck_start);
    let head_at = neck_chain
        .iter()
        .position(|&c| plain_name(&skeleton.joints[c].name).contains("head"))
        .unwrap_or(neck_chain.len() - 1);
    for &c in &neck_chain[..head_at] {
        parts[c] = Part::Neck;
    }
    mark_subtree(&ch, neck_chain[head_at], Part::Head, &mut parts);

    // 3./4. Limbs.
    let sides = assign_sides(skeleton, arms);
    for (&start, side) in arms.iter().zip(sides) {
        label_limb(skeleton, &ch, start, side, true, &mut parts)?;
    }
    let sides = assign_sides(skeleton, legs);
    for (&start, side) in legs.iter().zip(sides) {
        label_limb(skeleton, &ch, start, side, false, &mut parts)?;
    }
    Some(parts)
}

/// Sides of a pair of limb chains: from the names found along each chain, else in listed order.
fn assign_sides(skeleton: &Skeleton, starts: [usize; 2]) -> [Side; 2] {
    let chain_side = |start: usize| {
        let mut j = start;
        loop {
            if let Some(s) = side_from_name(&skeleton.joints[j].name) {
                return Some(s);
            }
            // Walk down the first child; sides are usually named at every level.
            match skeleton.children(j).next() {
                Some(c) => j = c,
                None => return None,
            }
        }
    };
    match (chain_side(starts[0]), chain_side(starts[1])) {
        (Some(a), Some(b)) if a != b => [a, b],
        (Some(Side::Left), _) | (_, Some(Side::Right)) => [Side::Left, Side::Right],
        (Some(Side::Right), _) | (_, Some(Side::Left)) => [Side::Right, Side::Left],
        _ => {
            if starts[0] < starts[1] {
                [Side::Left, Side::Right]
            } else {
                [Side::Right, Side::Left]
            }
        }
    }
}

fn label_limb(
    skeleton: &Skeleton,
    ch: &[Vec<usize>],
    start: usize,
    side: Side,
    arm: bool,
    parts: &mut [Part],
) -> Option<()> {
    let chain = main_chain(ch, start);
    let upper = upper_limb_index(skeleton, &chain)?;
    for &c in &chain[..upper] {
        parts[c] = if arm {
            Part::Clavicle(side)
        } else {
            Part::HipBone(side)
        };
    }
    let (upper_part, lower_part, end_part) = if arm {
        (Part::UpperArm(side), Part::Forearm(side), Part::Hand(side))
    } else {
        (Part::Thigh(side), Part::Shin(side), Part::Foot(side))
    };
    parts[chain[upper]] = upper_part;
    parts[chain[upper + 1]] = lower_part;
    // Side branches off the upper or lower limb (rare) belong to that bone.
    for &k in &[upper, upper + 1] {
        for &c in &ch[chain[k]] {
            if Some(&c) != chain.get(k + 1) {
                mark_subtree(ch, c, Part::Extremity, parts);
            }
        }
    }
    if let Some(&end) = chain.get(upper + 2) {
        mark_subtree(ch, end, Part::Extremity, parts);
        parts[end] = end_part;
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn skeleton(rows: &[(&str, &str, [f64; 3])]) -> Skeleton {
        crate::test_skeletons::from_rows(rows, 1)
    }

    fn cgspeed() -> Skeleton {
        // CMU cgspeed names: LeftShoulder is the upper arm, LeftCollar the clavicle.
        skeleton(&[
            ("Hips", "", [0.0, 0.9, 0.0]),
            ("LHipJoint", "Hips", [0.08, -0.05, 0.0]),
            ("LeftHip", "LHipJoint", [0.02, -0.05, 0.0]),
            ("LeftKnee", "LeftHip", [0.0, -0.42, 0.0]),
            ("LeftAnkle", "LeftKnee", [0.0, -0.41, 0.0]),
            ("LeftToe", "LeftAnkle", [0.0, -0.05, 0.12]),
            ("RHipJoint", "Hips", [-0.08, -0.05, 0.0]),
            ("RightHip", "RHipJoint", [-0.02, -0.05, 0.0]),
            ("RightKnee", "RightHip", [0.0, -0.42, 0.0]),
            ("RightAnkle", "RightKnee", [0.0, -0.41, 0.0]),
            ("RightToe", "RightAnkle", [0.0, -0.05, 0.12]),
            ("lowerback", "Hips", [0.0, 0.1, 0.0]),
            ("Chest", "lowerback", [0.0, 0.12, 0.0]),
            ("Chest2", "Chest", [0.0, 0.12, 0.0]),
            ("lowerneck", "Chest2", [0.0, 0.12, 0.0]),
            ("Neck", "lowerneck", [0.0, 0.06, 0.0]),
            ("Head", "Neck", [0.0, 0.08, 0.0]),
            ("LeftCollar", "Chest2", [0.03, 0.1, 0.0]),
            ("LeftShoulder", "LeftCollar", [0.15, 0.0, 0.0]),
            ("LeftElbow", "LeftShoulder", [0.28, 0.0, 0.0]),
            ("LeftWrist", "LeftElbow", [0.25, 0.0, 0.0]),
            ("lhand", "LeftWrist", [0.02, 0.0, 0.0]),
            ("LFingers", "lhand", [0.06, 0.0, 0.0]),
            ("LThumb", "lhand", [0.02, 0.0, 0.02]),
            ("RightCollar", "Chest2", [-0.03, 0.1, 0.0]),
            ("RightShoulder", "RightCollar", [-0.15, 0.0, 0.0]),
            ("RightElbow", "RightShoulder", [-0.28, 0.0, 0.0]),
            ("RightWrist", "RightElbow", [-0.25, 0.0, 0.0]),
            ("rhand", "RightWrist", [-0.02, 0.0, 0.0]),
            ("RFingers", "rhand", [-0.06, 0.0, 0.0]),
            ("RThumb", "rhand", [-0.02, 0.0, 0.02]),
        ])
    }

    fn part_of(s: &Skeleton, parts: &[Part], name: &str) -> Part {
        parts[s.find(name).expect("joint exists")]
    }

    #[test]
    fn cgspeed_shoulder_is_the_upper_arm_and_collar_the_clavicle() {
        let s = cgspeed();
        let p = label_joints(&s, &Overrides::default());
        use Side::*;
        assert_eq!(part_of(&s, &p, "Hips"), Part::Pelvis);
        assert_eq!(part_of(&s, &p, "LHipJoint"), Part::HipBone(Left));
        assert_eq!(part_of(&s, &p, "LeftHip"), Part::Thigh(Left));
        assert_eq!(part_of(&s, &p, "LeftKnee"), Part::Shin(Left));
        assert_eq!(part_of(&s, &p, "LeftAnkle"), Part::Foot(Left));
        assert_eq!(part_of(&s, &p, "LeftToe"), Part::Extremity);
        assert_eq!(part_of(&s, &p, "RightKnee"), Part::Shin(Right));
        assert_eq!(part_of(&s, &p, "lowerback"), Part::Spine);
        assert_eq!(part_of(&s, &p, "Chest"), Part::Spine);
        assert_eq!(part_of(&s, &p, "Chest2"), Part::Chest);
        assert_eq!(part_of(&s, &p, "lowerneck"), Part::Neck);
        assert_eq!(part_of(&s, &p, "Head"), Part::Head);
        assert_eq!(part_of(&s, &p, "LeftCollar"), Part::Clavicle(Left));
        assert_eq!(part_of(&s, &p, "LeftShoulder"), Part::UpperArm(Left));
        assert_eq!(part_of(&s, &p, "LeftElbow"), Part::Forearm(Left));
        assert_eq!(part_of(&s, &p, "LeftWrist"), Part::Hand(Left));
        assert_eq!(part_of(&s, &p, "LFingers"), Part::Extremity);
        assert_eq!(part_of(&s, &p, "RightShoulder"), Part::UpperArm(Right));
    }

    #[test]
    fn placeholder_root_above_the_pelvis_is_skipped() {
        let mut rows = vec![("joint_Root", "", [0.0, 0.0, 0.0])];
        let s = cgspeed();
        let mut owned: Vec<(String, String, [f64; 3])> = s
            .joints
            .iter()
            .map(|j| {
                let parent = j
                    .parent
                    .map_or("joint_Root".to_string(), |p| s.joints[p].name.clone());
                (j.name.clone(), parent, j.offset.to_array())
            })
            .collect();
        owned[0].2 = [0.0, 0.9, 0.0];
        let borrowed: Vec<(&str, &str, [f64; 3])> = owned
            .iter()
            .map(|(a, b, o)| (a.as_str(), b.as_str(), *o))
            .collect();
        rows.extend(borrowed);
        let s2 = skeleton(&rows);
        let p = label_joints(&s2, &Overrides::default());
        assert_eq!(p[0], Part::Placeholder);
        assert_eq!(part_of(&s2, &p, "Hips"), Part::Pelvis);
        assert_eq!(part_of(&s2, &p, "LeftWrist"), Part::Hand(Side::Left));
    }

    #[test]
    fn unnamed_skeleton_falls_back_to_structure_and_order() {
        let s = cgspeed();
        let mut anon = s.clone();
        for (i, j) in anon.joints.iter_mut().enumerate() {
            j.name = format!("j{i}");
        }
        let p = label_joints(&anon, &Overrides::default());
        let named = label_joints(&s, &Overrides::default());
        // Structure alone finds the same parts; sides follow listing order (left listed first).
        assert_eq!(p, named);
    }

    #[test]
    fn non_humanoid_is_all_other_and_overrides_win() {
        let s = skeleton(&[("a", "", [0.0; 3]), ("b", "a", [0.0, 1.0, 0.0])]);
        assert_eq!(
            label_joints(&s, &Overrides::default()),
            vec![Part::Other, Part::Other]
        );
        let o = Overrides::parse("# force\n a = pelvis \nb=head\n").expect("valid overrides");
        assert_eq!(label_joints(&s, &o), vec![Part::Pelvis, Part::Head]);
    }

    #[test]
    fn override_errors_give_line_and_column() {
        let e = Overrides::parse("a = pelvis\n  nothing here\n").expect_err("no '='");
        assert_eq!((e.line, e.column), (2, 3));
        let e = Overrides::parse("a = pelvis\nb = wing.l\n").expect_err("bad label");
        assert_eq!((e.line, e.column), (2, 5));
        assert!(e.message.contains("found 'wing.l'"), "{}", e.message);
    }

    #[test]
    fn side_prefixes_do_not_misread_lowerback() {
        assert_eq!(side_from_name("lowerback"), None);
        assert_eq!(side_from_name("lfemur"), Some(Side::Left));
        assert_eq!(side_from_name("rTorso_Clavicle"), Some(Side::Right));
        assert_eq!(side_from_name("mixamorig:LeftArm"), Some(Side::Left));
        assert_eq!(side_from_name("UpperLeg_R"), Some(Side::Right));
        assert_eq!(side_from_name("LHipJoint"), Some(Side::Left));
        assert_eq!(side_from_name("radius"), None);
    }
}
