//! Repairs of captured motion that would make no sense to a physical character.
//!
//! Optical solvers sometimes flip a joint by half a turn between two frames (CMU 05_05: the
//! right femur turns 179.7° in one 120 Hz frame, its Euler angles leaving their ASF limits and
//! coming back wrapped). No joint moves that fast: such a step, followed by a servo or played
//! kinematically, swings the limb at hundreds of rad/s. [`limit_rotation_speed`] spreads every
//! step that is faster than a given angular speed over as many frames as that speed needs.

use glam::DQuat;

use crate::Clip;

/// Angular speed no human joint reaches, rad/s, used by default to tell glitches from motion.
/// Fast throws reach about 50 rad/s at the shoulder (internal rotation); 60 leaves margin.
pub const MAX_JOINT_SPEED_RAD_S: f64 = 60.0;

/// One repaired step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedRepair {
    /// The joint.
    pub joint: usize,
    /// The first frame after the step.
    pub frame: usize,
    /// The rotation across the step, degrees.
    pub angle_deg: f64,
    /// Frames rewritten around it.
    pub frames: usize,
}

/// Replaces every rotation step of a joint faster than `max_rad_s` by a slerp ramp centred on
/// the step, long enough to stay at or below that speed, and returns the repairs made. Joints
/// and frames without such steps are untouched.
pub fn limit_rotation_speed(clip: &mut Clip, max_rad_s: f64) -> Vec<SpeedRepair> {
    let mut repairs = Vec::new();
    let frames = clip.num_frames();
    let nj = clip.num_joints;
    let positive = |x: f64| x > 0.0 && x.is_finite();
    if frames < 3 || !positive(max_rad_s) || !positive(clip.frame_time_s) {
        return repairs;
    }
    let max_step = max_rad_s * clip.frame_time_s;
    for j in 0..nj {
        let mut f = 1;
        while f < frames {
            let a = clip.rotations[(f - 1) * nj + j];
            let b = clip.rotations[f * nj + j];
            let angle = a.angle_between(b);
            if angle <= max_step {
                f += 1;
                continue;
            }
            // Ramp over n steps; keep the frames before `start` and from `end` on.
            let n = (angle / max_step).ceil() as usize;
            let start = f.saturating_sub(n.div_ceil(2)).max(1) - 1;
            let end = (start + n + 1).min(frames - 1);
            let (qa, qb) = (clip.rotations[start * nj + j], clip.rotations[end * nj + j]);
            let qb = if qa.dot(qb) < 0.0 { -qb } else { qb };
            for k in start + 1..end {
                let s = (k - start) as f64 / (end - start) as f64;
                clip.rotations[k * nj + j] = slerp(qa, qb, s);
            }
            repairs.push(SpeedRepair {
                joint: j,
                frame: f,
                angle_deg: angle.to_degrees(),
                frames: end - start - 1,
            });
            f = end + 1;
        }
    }
    repairs
}

fn slerp(a: DQuat, b: DQuat, s: f64) -> DQuat {
    a.slerp(b, s).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn clip_with_step(frames: usize, step_at: usize, angle: f64) -> Clip {
        let mut c = Clip {
            frame_time_s: 1.0 / 120.0,
            num_joints: 1,
            rotations: Vec::new(),
            translations: vec![DVec3::ZERO; frames],
        };
        for f in 0..frames {
            let slow = 0.001 * f as f64;
            let jump = if f >= step_at { angle } else { 0.0 };
            c.rotations.push(DQuat::from_rotation_x(slow + jump));
        }
        c
    }

    #[test]
    fn a_half_turn_in_one_frame_is_spread_below_the_speed_limit() {
        let mut c = clip_with_step(200, 100, 3.1);
        let repairs = limit_rotation_speed(&mut c, MAX_JOINT_SPEED_RAD_S);
        assert_eq!(repairs.len(), 1, "{repairs:?}");
        assert_eq!(repairs[0].frame, 100);
        let max_step = MAX_JOINT_SPEED_RAD_S * c.frame_time_s;
        for f in 1..200 {
            let d = c.rotations[f - 1].angle_between(c.rotations[f]);
            assert!(d <= max_step + 1e-9, "frame {f}: {d}");
        }
        // Frames away from the step are untouched.
        assert!(c.rotations[10].angle_between(DQuat::from_rotation_x(0.01)) < 1e-12);
        assert!(c.rotations[190].angle_between(DQuat::from_rotation_x(0.19 + 3.1)) < 1e-12);
    }

    #[test]
    fn smooth_motion_is_left_alone() {
        let mut c = clip_with_step(100, 1000, 0.0);
        let before = c.clone();
        assert!(limit_rotation_speed(&mut c, MAX_JOINT_SPEED_RAD_S).is_empty());
        assert_eq!(c, before);
    }
}
