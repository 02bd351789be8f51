//! Marker sets: which body landmark each optical marker sits on.
//!
//! A marker set is a text file users edit (`assets/markersets/cmu.txt` for the Vicon / CMU
//! set): one marker per line,
//!
//! ```text
//! # name  part     x      y      z
//! LFHD    head     0.04   0.10   0.09
//! ```
//!
//! `part` is a body-part label as [`Part::from_label`] reads it (`pelvis`, `chest`, `head`,
//! `upper_arm.l`, `shin.r`, …): the marker rides on the first body of the character with that
//! part. `x y z` is the landmark in that body's frame, metres: body frames are world-aligned in
//! the skeleton's rest pose (Y up; Puppetry's own skeletons face +Z with their left on +X) and
//! start at the joint where the body begins. Offsets are a starting guess: calibration
//! ([`crate::marker_solve::MarkerSolver::calibrate`]) fits them to the data by least squares.
//! `#` starts a comment; blank lines are ignored.

use glam::DVec3;

use crate::anatomy::Part;

/// One marker of a set.
#[derive(Clone, Debug, PartialEq)]
pub struct MarkerDef {
    /// Marker name, matched against a file's labels with or without their subject prefix.
    pub name: String,
    /// The body part it is attached to.
    pub part: Part,
    /// Landmark in the body's frame, m.
    pub offset: DVec3,
}

/// A marker set: markers and their landmarks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MarkerSet {
    /// The markers, in file order.
    pub markers: Vec<MarkerDef>,
}

/// An error in a marker-set file: 1-based line and column, what was expected, what was found.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{line}:{column}: expected {expected}, found {found}")]
pub struct MarkerSetError {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub column: usize,
    /// What the format allows there.
    pub expected: String,
    /// What the file has there.
    pub found: String,
}

/// The Vicon / CMU marker set shipped in `assets/markersets/cmu.txt`.
pub const CMU_MARKER_SET: &str = include_str!("../../../assets/markersets/cmu.txt");

impl MarkerSet {
    /// Parses a marker-set file (see the module docs).
    pub fn parse(text: &str) -> Result<MarkerSet, MarkerSetError> {
        let mut markers: Vec<MarkerDef> = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("");
            // Tokens with their 1-based character columns.
            let mut tokens: Vec<(usize, &str)> = Vec::new();
            let mut start: Option<(usize, usize)> = None;
            for (k, (byte, c)) in line.char_indices().enumerate() {
                match (c.is_whitespace(), start) {
                    (false, None) => start = Some((byte, k + 1)),
                    (true, Some((b0, col))) => {
                        tokens.push((col, &line[b0..byte]));
                        start = None;
                    }
                    _ => {}
                }
            }
            if let Some((b0, col)) = start {
                tokens.push((col, &line[b0..]));
            }
            if tokens.is_empty() {
                continue;
            }
            let end = line.chars().count() + 1;
            let err = |k: usize, expected: &str| {
                let (column, found) = tokens
                    .get(k)
                    .map_or((end, "end of line".to_string()), |&(c, t)| {
                        (c, format!("'{t}'"))
                    });
                MarkerSetError {
                    line: i + 1,
                    column,
                    expected: expected.to_string(),
                    found,
                }
            };
            let name = tokens[0].1.to_string();
            if markers.iter().any(|m| m.name == name) {
                return Err(err(0, "a marker name not used before"));
            }
            let label = tokens.get(1).ok_or_else(|| err(1, "a body-part label"))?.1;
            let part = Part::from_label(label).ok_or_else(|| {
                err(
                    1,
                    "a body-part label (pelvis, spine, chest, neck, head, clavicle.l, upper_arm.l, \
                     forearm.l, hand.l, thigh.l, shin.l, foot.l or their .r forms)",
                )
            })?;
            let mut xyz = [0.0; 3];
            for (k, v) in xyz.iter_mut().enumerate() {
                let t = tokens.get(2 + k).ok_or_else(|| err(2 + k, "a number"))?.1;
                *v = t
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && x.abs() < 10.0)
                    .ok_or_else(|| err(2 + k, "a number of metres (|x| < 10)"))?;
            }
            if tokens.len() > 5 {
                return Err(err(5, "end of line"));
            }
            markers.push(MarkerDef {
                name,
                part,
                offset: DVec3::from_array(xyz),
            });
        }
        Ok(MarkerSet { markers })
    }

    /// The built-in Vicon / CMU set.
    pub fn cmu() -> MarkerSet {
        // The shipped file is tested to parse; an empty set here would be a build bug.
        MarkerSet::parse(CMU_MARKER_SET).unwrap_or_default()
    }

    /// Writes the set in its file format (offsets to 0.1 mm), for saving calibrated offsets.
    pub fn to_text(&self) -> String {
        let mut s = String::from("# name  part  x y z (m, in the body's rest frame)\n");
        for m in &self.markers {
            s.push_str(&format!(
                "{} {} {:.4} {:.4} {:.4}\n",
                m.name,
                part_label(m.part),
                m.offset.x,
                m.offset.y,
                m.offset.z
            ));
        }
        s
    }
}

/// The label [`Part::from_label`] reads back.
pub fn part_label(part: Part) -> String {
    use crate::anatomy::Side;
    let side = |s: Side| if s == Side::Left { "l" } else { "r" };
    match part {
        Part::Placeholder => "placeholder".into(),
        Part::Pelvis => "pelvis".into(),
        Part::Spine => "spine".into(),
        Part::Chest => "chest".into(),
        Part::Neck => "neck".into(),
        Part::Head => "head".into(),
        Part::Extremity => "extremity".into(),
        Part::Other => "other".into(),
        Part::Clavicle(s) => format!("clavicle.{}", side(s)),
        Part::UpperArm(s) => format!("upper_arm.{}", side(s)),
        Part::Forearm(s) => format!("forearm.{}", side(s)),
        Part::Hand(s) => format!("hand.{}", side(s)),
        Part::HipBone(s) => format!("hip_bone.{}", side(s)),
        Part::Thigh(s) => format!("thigh.{}", side(s)),
        Part::Shin(s) => format!("shin.{}", side(s)),
        Part::Foot(s) => format!("foot.{}", side(s)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anatomy::Side;

    #[test]
    fn shipped_cmu_set_parses_with_both_sides() {
        let set = MarkerSet::parse(CMU_MARKER_SET).expect("shipped file parses");
        assert_eq!(set.markers.len(), 41);
        let lknee = set.markers.iter().find(|m| m.name == "LKNE").expect("LKNE");
        assert_eq!(lknee.part, Part::Thigh(Side::Left));
        let rknee = set.markers.iter().find(|m| m.name == "RKNE").expect("RKNE");
        assert_eq!(
            rknee.offset.x, -lknee.offset.x,
            "right is the mirror of left"
        );
        // Writing and reading back keeps everything.
        let back = MarkerSet::parse(&set.to_text()).expect("own output parses");
        assert_eq!(back, set);
    }

    #[test]
    fn errors_give_line_column_expected_and_found() {
        let e = MarkerSet::parse("# set\nLFHD head 0.1 0.2\n").expect_err("short");
        assert_eq!((e.line, e.column), (2, 18), "just past the last character");
        assert_eq!(e.found, "end of line");
        let e = MarkerSet::parse("LFHD  elbow 0 0 0\n").expect_err("bad part");
        assert_eq!((e.line, e.column, e.found.as_str()), (1, 7, "'elbow'"));
        let e = MarkerSet::parse("LFHD head 0 x 0\n").expect_err("bad number");
        assert_eq!((e.line, e.column, e.found.as_str()), (1, 13, "'x'"));
        let e = MarkerSet::parse("A head 0 0 0\nA chest 0 0 0\n").expect_err("duplicate");
        assert_eq!((e.line, e.column), (2, 1));
        let e = MarkerSet::parse("A head 0 0 0 7\n").expect_err("extra");
        assert_eq!((e.line, e.column, e.found.as_str()), (1, 14, "'7'"));
    }
}
