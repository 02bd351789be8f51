//! Footwork for the volley: a swing's root slides across so the ball comes where the side's
//! examples meet it. The character plays upper body, so the root and the legs follow the clip
//! kinematically: the feet glide, they do not step.

/// The farthest a player moves across for one ball, m.
pub const MAX_SHIFT_M: f64 = 0.35;
/// A ball this close to where the examples meet it needs no footwork, m.
pub const SHIFT_DEAD_M: f64 = 0.05;
/// The footwork is over this long before the hit, s.
pub const FOOTWORK_LEAD_S: f64 = 0.08;

/// The footwork of a swing: its root slides `shift` m along the clip's X (the player's left)
/// from the clip's start until `FOOTWORK_LEAD_S` before its hit at `hit_s`, along a
/// smoothstep, and stays there. The machine re-anchors each clip where the last one left the
/// root, so the player stays where it went. The legs and the root follow the clip
/// kinematically (upper-body mode): the feet glide, they do not step.
pub fn step_across(clip: &mut mocap::Clip, skeleton: &mocap::Skeleton, shift: f64, hit_s: f64) {
    if shift == 0.0 {
        return;
    }
    let n = clip.num_joints;
    let end = (hit_s - FOOTWORK_LEAD_S).max(clip.frame_time_s);
    for f in 0..clip.num_frames() {
        let u = (f as f64 * clip.frame_time_s / end).clamp(0.0, 1.0);
        let w = u * u * (3.0 - 2.0 * u);
        for (j, joint) in skeleton.joints.iter().enumerate().take(n) {
            if joint.parent.is_none() {
                clip.translations[f * n + j].x += w * shift;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_root_slides_by_the_shift_before_the_hit_and_stays() {
        let anim = crate::crowd::default_animation();
        let mut clip = anim.clip.clone();
        let hit = 0.5;
        step_across(&mut clip, &anim.skeleton, 0.3, hit);
        let n = clip.num_joints;
        let dx = |f: usize| clip.translations[f * n].x - anim.clip.translations[f * n].x;
        assert!(dx(0).abs() < 1e-12);
        let at_hit = ((hit - FOOTWORK_LEAD_S) / clip.frame_time_s).ceil() as usize;
        assert!((dx(at_hit) - 0.3).abs() < 1e-9, "{}", dx(at_hit));
        assert!((dx(clip.num_frames() - 1) - 0.3).abs() < 1e-12);
    }
}
