//! ASF/AMC reading and conversion, checked against the Acclaim transforms written out by hand.

use glam::{DMat3, DQuat, DVec3};
use mocap::units::CMU_UNIT_M;
use mocap::{
    AcclaimOptions, AngleUnit, BvhOptions, BvhWriteOptions, Dof, EulerOrder, parse_amc, parse_asf,
    parse_bvh, rotation_angle_between, write_bvh,
};

use crate::{SMALL_AMC, SMALL_ASF, replace_line};

fn rx(d: f64) -> DMat3 {
    DMat3::from_rotation_x(d.to_radians())
}
fn ry(d: f64) -> DMat3 {
    DMat3::from_rotation_y(d.to_radians())
}
fn rz(d: f64) -> DMat3 {
    DMat3::from_rotation_z(d.to_radians())
}

#[test]
fn asf_fields_are_read() {
    let asf = parse_asf(SMALL_ASF.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(asf.name, "test");
    assert_eq!(
        (asf.units.length, asf.units.angle),
        (0.45, AngleUnit::Degrees)
    );
    assert_eq!(
        asf.root.order,
        [Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz]
    );
    assert_eq!(asf.root.axis, EulerOrder::XYZ);
    let f = &asf.bones[0];
    assert_eq!((f.id, f.name.as_str(), f.length), (Some(1), "lfemur", 7.0));
    assert_eq!(
        (f.axis, f.axis_order),
        (DVec3::new(0.0, 0.0, 20.0), EulerOrder::XYZ)
    );
    assert_eq!(f.dof, [Dof::Rx, Dof::Ry, Dof::Rz]);
    assert_eq!(f.limits, [(-160.0, 20.0), (-70.0, 70.0), (-60.0, 70.0)]);
    assert_eq!((f.parent, asf.bones[1].parent), (None, Some(0)));
    assert_eq!(asf.unit_m(&AcclaimOptions::default()), CMU_UNIT_M);
}

/// World positions by the Acclaim formulas: `R_b = R_parent · C_b · M_b · C_b⁻¹`, bone end
/// `= start + R_b · direction · length`.
#[test]
fn conversion_matches_the_acclaim_transforms() {
    let asf = parse_asf(SMALL_ASF.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    let amc = parse_amc(SMALL_AMC, &asf).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((amc.first_frame, amc.num_frames, amc.width), (1, 2, 10));
    let a = asf.to_animation(&amc, &AcclaimOptions::default());
    let u = CMU_UNIT_M;
    let names: Vec<&str> = a.skeleton.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["root", "lfemur", "ltibia"]);

    let c = rz(20.0); // axis 0 0 20 XYZ: Rz(20) · Ry(0) · Rx(0)
    let r_root = rz(6.0) * ry(5.0) * rx(4.0);
    let r_femur = r_root * c * (rz(3.0) * ry(2.0) * rx(1.0)) * c.transpose();
    let r_tibia = r_femur * c * rx(4.0) * c.transpose();
    let root = DVec3::new(1.0, 2.0, 3.0) * u;
    let bone = DVec3::new(0.0, -7.0, 0.0) * u;
    let knee = root + r_femur * bone;
    let ankle = knee + r_tibia * bone;

    let p = a.clip.world_positions(&a.skeleton, 0);
    assert!((p[0] - root).length() < 1e-15);
    assert!(
        (p[1] - root).length() < 1e-15,
        "the femur starts at the root"
    );
    assert!((p[2] - knee).length() < 1e-15);
    let mut pos = Vec::new();
    let mut rot = Vec::new();
    a.clip.world_pose_into(&a.skeleton, 0, &mut pos, &mut rot);
    let tip = pos[2] + rot[2] * a.skeleton.joints[2].end_site.unwrap_or_default();
    assert!((tip - ankle).length() < 1e-15, "{tip} vs {ankle}");
    assert!(rotation_angle_between(rot[2], DQuat::from_mat3(&r_tibia)) < 1e-14);
    assert!(a.skeleton.joints[2].end_site.is_some() && a.skeleton.joints[1].end_site.is_none());
    assert_eq!(a.skeleton.channel_count(), 12);
}

#[test]
fn bones_missing_from_a_frame_keep_their_values() {
    let asf = parse_asf(SMALL_ASF.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    let text = String::from_utf8_lossy(SMALL_AMC).into_owned();
    let text = replace_line(&replace_line(&text, 11, None), 10, Some("lfemur 9 9 9"));
    let amc = parse_amc(text.as_bytes(), &asf).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        amc.values[10..],
        [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 9.0, 9.0, 9.0, 4.0]
    );
}

#[test]
fn radians_and_the_frame_time_are_honoured() {
    let asf_text = SMALL_ASF
        .replace("angle deg", "angle rad")
        .replace("axis 0 0 20 XYZ", "axis 0 0 0.5 XYZ");
    let asf = parse_asf(asf_text.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    let amc_text = b"# radians, no keyword\n1\nroot 0 0 0 0 0 0\nlfemur 0.1 0 0\nltibia 0.2\n";
    let amc = parse_amc(amc_text, &asf).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(amc.angle, AngleUnit::Radians);
    let options = AcclaimOptions {
        frame_time_s: 0.01,
        ..AcclaimOptions::default()
    };
    let a = asf.to_animation(&amc, &options);
    assert_eq!(a.clip.frame_time_s, 0.01);
    let c = DQuat::from_rotation_z(0.5);
    let want = c * DQuat::from_rotation_x(0.2) * c.inverse();
    assert!(rotation_angle_between(a.clip.rotation(0, 2), want) < 1e-15);
}

#[test]
fn asf_amc_converted_to_bvh_has_the_same_kinematics() {
    let asf = parse_asf(SMALL_ASF.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    let amc = parse_amc(SMALL_AMC, &asf).unwrap_or_else(|e| panic!("{e}"));
    let a = asf.to_animation(&amc, &AcclaimOptions::default());
    let text = write_bvh(&a.skeleton, &a.clip, &BvhWriteOptions::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let b = parse_bvh(&text, &BvhOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        b.skeleton.source_unit_m, CMU_UNIT_M,
        "detected from the written rest pose"
    );
    for f in 0..2 {
        let p = a.clip.world_positions(&a.skeleton, f);
        let q = b.clip.world_positions(&b.skeleton, f);
        for (x, y) in p.iter().zip(&q) {
            assert!((*x - *y).length() < 1e-12);
        }
    }
}

/// A bone axis in ZYX order and a root with rotations first in `order` and axis ZXY: the dof and
/// axis orders must be applied as written (first listed applied first, fixed axes).
#[test]
fn axis_and_dof_orders_other_than_xyz_are_applied_as_written() {
    let asf_text = SMALL_ASF
        .replace("order TX TY TZ RX RY RZ", "order RZ RX RY TX TY TZ")
        .replace("axis XYZ", "axis ZXY")
        .replace(
            "axis 0 0 20 XYZ\n    dof rx ry rz",
            "axis 10 -30 20 ZYX\n    dof rz rx ry",
        );
    let asf = parse_asf(asf_text.as_bytes()).unwrap_or_else(|e| panic!("{e}"));
    let amc_text = b"1\nroot 6 4 5 1 2 3\nlfemur 3 1 2\nltibia 0\n";
    let amc = parse_amc(amc_text, &asf).unwrap_or_else(|e| panic!("{e}"));
    let a = asf.to_animation(&amc, &AcclaimOptions::default());
    // Root: values rz=6, rx=4, ry=5 applied Z, then X, then Y in fixed axes: Ry · Rx · Rz.
    let root = DQuat::from_mat3(&(ry(5.0) * rx(4.0) * rz(6.0)));
    assert!(rotation_angle_between(a.clip.rotation(0, 0), root) < 1e-14);
    assert!((a.clip.translation(0, 0) - DVec3::new(1.0, 2.0, 3.0) * CMU_UNIT_M).length() < 1e-15);
    // Femur: C from axis 10 -30 20 applied Z, Y, X: Rx(10) · Ry(-30) · Rz(20); M from dofs
    // rz=3, rx=1, ry=2 applied in that order: Ry(2) · Rx(1) · Rz(3).
    let c = rx(10.0) * ry(-30.0) * rz(20.0);
    let m = ry(2.0) * rx(1.0) * rz(3.0);
    let femur = DQuat::from_mat3(&(c * m * c.transpose()));
    assert!(rotation_angle_between(a.clip.rotation(0, 1), femur) < 1e-14);
    // The root's BVH channels follow its axis order: ZXY applied first-to-last is Ry · Rx · Rz.
    let names: Vec<&str> = a.skeleton.joints[0]
        .channels
        .iter()
        .map(|c| c.name())
        .collect();
    assert_eq!(names[3..], ["Yrotation", "Xrotation", "Zrotation"]);
}
