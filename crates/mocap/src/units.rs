//! Length units of mocap files and their detection from the size of the rest pose.

use glam::DVec3;

/// Metres per inch.
pub const INCH_M: f64 = 0.0254;

/// Metres per CMU Acclaim unit: the CMU ASF files say `length 0.45`, so one file unit is
/// 1/0.45 inch (about 5.64 cm). Hahne's cgspeed BVH conversions keep this unit.
pub const CMU_UNIT_M: f64 = INCH_M / 0.45;

/// The units [`detect_unit_m`] chooses from, metres per file unit: metres, centimetres,
/// millimetres, inches and CMU units.
pub const CANDIDATE_UNITS_M: [f64; 5] = [1.0, 0.01, 0.001, INCH_M, CMU_UNIT_M];

/// The height, in metres, that detection aims for.
pub const PLAUSIBLE_HEIGHT_M: f64 = 1.7;

/// Size of a rest pose in file units: the largest side of the bounding box of the joints and end
/// sites below the roots (a root often sits at an arbitrary place, such as the floor origin with
/// a large offset to the hips). The largest side is used rather than the vertical one because
/// some exporters lay the rest pose along X.
pub fn rest_extent(points: &[DVec3]) -> f64 {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for &p in points {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    if points.is_empty() {
        0.0
    } else {
        (hi - lo).max_element()
    }
}

/// Metres per file unit for a skeleton whose rest pose measures `extent` file units: the
/// candidate in [`CANDIDATE_UNITS_M`] that makes it closest (in ratio) to
/// [`PLAUSIBLE_HEIGHT_M`]. A degenerate (zero or non-finite) extent gives metres.
pub fn detect_unit_m(extent: f64) -> f64 {
    if !(extent.is_finite() && extent > 0.0) {
        return 1.0;
    }
    let score = |u: f64| (extent * u / PLAUSIBLE_HEIGHT_M).ln().abs();
    CANDIDATE_UNITS_M
        .into_iter()
        .fold(1.0, |best, u| if score(u) < score(best) { u } else { best })
}

/// Standing height of a skeleton's rest pose, metres: from the lowest to the highest joint or end
/// site along Y (the up axis). A rest pose laid along another axis gives its thickness instead.
pub fn rest_height_m(skeleton: &crate::Skeleton) -> f64 {
    let rest = skeleton.rest_positions();
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (j, p) in skeleton.joints.iter().zip(&rest) {
        let tip = j.end_site.map(|e| *p + e);
        for y in std::iter::once(p.y).chain(tip.map(|t| t.y)) {
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    if hi >= lo { hi - lo } else { 0.0 }
}

/// A short name for a unit given in metres per unit (`"cm"`, `"CMU (1/0.45 in)"`), or the number.
pub fn unit_name(unit_m: f64) -> String {
    let near = |u: f64| (unit_m / u - 1.0).abs() < 1e-9;
    if near(1.0) {
        "m".into()
    } else if near(0.01) {
        "cm".into()
    } else if near(0.001) {
        "mm".into()
    } else if near(INCH_M) {
        "in".into()
    } else if near(CMU_UNIT_M) {
        "CMU (1/0.45 in)".into()
    } else {
        format!("{unit_m} m")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detection_picks_the_plausible_human_height() {
        assert_eq!(detect_unit_m(1.75), 1.0);
        assert_eq!(detect_unit_m(172.0), 0.01);
        assert_eq!(detect_unit_m(1690.0), 0.001);
        assert_eq!(detect_unit_m(68.0), INCH_M);
        assert_eq!(detect_unit_m(31.0), CMU_UNIT_M);
        assert_eq!(detect_unit_m(0.0), 1.0);
    }
}
