//! Swings: the shipped table-tennis clips (`assets/clips/tt_*.bvh` with their `.keys`, authored
//! by `scripts/author_clips.py`), and the swing built for one ball ([`crate::action`]): the
//! two examples of the side (forehand or backhand, meeting the ball low and high) interpolated
//! with γ by the ball's height, the IK offset taking the paddle's face centre to where the ball
//! will be at the hit, and the paddle's face turned about the vertical so the return goes
//! toward the commanded third.
//!
//! The face's aim uses the impulse of a light ball on a heavy paddle along the face's normal
//! `n`: `v_out = v_in + (1 + e)·((v_p − v_in)·n)·n`, with the ball's predicted velocity `v_in`
//! and the reference paddle's velocity `v_p` at the hit; the yaw of `n` is solved (bisection)
//! so the horizontal direction of `v_out` points at the target, then the hand is turned
//! ([`ActionParams::effector_yaw_rad`]) and the action rebuilt until the reference face has
//! that yaw. The simulated paddle lags the reference and friction turns the ball a little:
//! what the return does is measured, not assumed.

use glam::{DQuat, DVec3};
use mocap::{BvhOptions, Clip, CurveOptions, Pose, Skeleton};

use crate::action::{Action, ActionError, ActionParams, Example};
use crate::clip_keys::ClipKeys;
use crate::ik::world_pose;
use crate::table_tennis::paddle;

/// The shipped ready stance.
const READY_BVH: &str = include_str!("../../../../assets/clips/tt_ready.bvh");
/// The shipped swings: clip and keys, forehand low and high, backhand low and high.
const SWINGS: [(&str, &str, &str); 4] = [
    (
        "tt_forehand_low",
        include_str!("../../../../assets/clips/tt_forehand_low.bvh"),
        include_str!("../../../../assets/clips/tt_forehand_low.keys"),
    ),
    (
        "tt_forehand_high",
        include_str!("../../../../assets/clips/tt_forehand_high.bvh"),
        include_str!("../../../../assets/clips/tt_forehand_high.keys"),
    ),
    (
        "tt_backhand_low",
        include_str!("../../../../assets/clips/tt_backhand_low.bvh"),
        include_str!("../../../../assets/clips/tt_backhand_low.keys"),
    ),
    (
        "tt_backhand_high",
        include_str!("../../../../assets/clips/tt_backhand_high.bvh"),
        include_str!("../../../../assets/clips/tt_backhand_high.keys"),
    ),
];

/// Why the swings could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SwingError {
    /// A shipped clip did not load (a bug).
    #[error("shipped table-tennis clip {0}")]
    Asset(String),
    /// A given example is not on the shipped skeleton or has no paddle keys.
    #[error("swing example: {0}")]
    Example(String),
    /// An action could not be built.
    #[error(transparent)]
    Action(#[from] ActionError),
}

/// One example swing and where its paddle meets the ball.
#[derive(Clone, Debug)]
struct Shot {
    example: Example,
    /// The face centre at the hit, clip frame, m.
    meet: DVec3,
}

/// The ready stance and the swings on the shipped skeleton.
#[derive(Clone, Debug)]
pub struct Swings {
    /// The skeleton of every clip.
    pub skeleton: Skeleton,
    /// The ready stance (looping).
    pub ready: Clip,
    /// The clips' frame rate, Hz.
    rate: f64,
    /// The examples of each side: a low and a high one (interpolated by height), or a single
    /// user-given one.
    forehand: Vec<Shot>,
    backhand: Vec<Shot>,
}

/// The swing built for one ball.
#[derive(Clone, Debug)]
pub struct Swing {
    /// The edited clip, from the ready pose back to it.
    pub clip: Clip,
    /// Its key times `[start, hit, end]`, s from the clip's start.
    pub keys: [f64; 3],
    /// The weight of the high example (0 for a single one).
    pub gamma: f64,
    /// The hand's turn about the vertical, rad.
    pub yaw_rad: f64,
    /// How far the reference face centre is from the target at the hit, m.
    pub ik_error_m: f64,
}

/// Where the examples' paddle is at output time `u` of `action`: face centre (clip frame, m)
/// and the hitting face's normal.
fn paddle_at(
    action: &mut Action,
    skeleton: &Skeleton,
    hand: usize,
    u: f64,
    pose: &mut Pose,
) -> (DVec3, DVec3) {
    action.pose_into(u, pose);
    let (mut p, mut o) = (Vec::new(), Vec::new());
    world_pose(
        skeleton,
        &pose.rotations,
        &pose.translations,
        &mut p,
        &mut o,
    );
    let normal = o[hand] * paddle::FOREHAND_NORMAL;
    // The hitting face is the one looking toward the far end (+Z).
    let normal = if normal.z >= 0.0 { normal } else { -normal };
    (p[hand] + o[hand] * paddle::TIP, normal)
}

fn yaw(v: DVec3) -> f64 {
    v.x.atan2(v.z)
}

/// The yaw of the face normal (`n_ref` turned about +Y) that sends a ball arriving at `v_in`
/// off a paddle moving at `v_p` toward the horizontal direction `goal_yaw` (rad), with the
/// restitution `e` (see the module docs).
fn face_yaw(v_in: DVec3, v_p: DVec3, n_ref: DVec3, goal_yaw: f64, e: f64) -> f64 {
    let base = yaw(n_ref);
    let out = |psi: f64| {
        let n = DQuat::from_rotation_y(psi - base) * n_ref;
        let push = ((v_p - v_in).dot(n)).max(0.0);
        yaw(v_in + (1.0 + e) * push * n) - goal_yaw
    };
    let (mut lo, mut hi) = (base - 1.2, base + 1.2);
    if out(lo).signum() == out(hi).signum() {
        return goal_yaw;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if out(mid).signum() == out(lo).signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

impl Swings {
    /// The shipped clips, fitted with `smoothing`; with `custom`, that example (a clip on the
    /// shipped skeleton and its paddle keys) replaces both sides' examples.
    pub fn new(
        smoothing: &CurveOptions,
        custom: Option<(&Clip, ClipKeys)>,
    ) -> Result<Swings, SwingError> {
        let options = BvhOptions::default();
        let ready = mocap::parse_bvh(READY_BVH, &options)
            .map_err(|e| SwingError::Asset(format!("tt_ready: {e}")))?;
        let skeleton = ready.skeleton;
        let rate = 1.0 / ready.clip.frame_time_s.max(1e-3);
        let hand = crate::ik::TwoBoneChain::arm(&skeleton, crate::anatomy::Side::Right)
            .ok_or_else(|| SwingError::Asset("no right arm".into()))?
            .end;
        let shot = |clip: &Clip, keys: ClipKeys| -> Result<Shot, SwingError> {
            if clip.num_joints != skeleton.len() {
                return Err(SwingError::Example(format!(
                    "the clip has {} joints, the table-tennis skeleton {}",
                    clip.num_joints,
                    skeleton.len()
                )));
            }
            if keys.effector != crate::clip_keys::Effector::Paddle(crate::anatomy::Side::Right) {
                return Err(SwingError::Example(format!(
                    "the keys' effector is {}, the paddle is in the right hand (paddle.r)",
                    keys.effector.label()
                )));
            }
            let example = Example::fit(clip, keys, smoothing)?;
            let mut action =
                Action::new(&skeleton, vec![example.clone()], ActionParams::default())?;
            let mut pose = Pose::new(skeleton.len());
            let hit = action.keys()[1];
            let (meet, _) = paddle_at(&mut action, &skeleton, hand, hit, &mut pose);
            Ok(Shot { example, meet })
        };
        let (forehand, backhand) = match custom {
            Some((clip, keys)) => {
                let one = shot(clip, keys)?;
                (vec![one.clone()], vec![one])
            }
            None => {
                let mut shots = Vec::with_capacity(4);
                for (name, bvh, keys) in SWINGS {
                    let anim = mocap::parse_bvh(bvh, &options)
                        .map_err(|e| SwingError::Asset(format!("{name}: {e}")))?;
                    let keys = ClipKeys::parse(keys)
                        .map_err(|e| SwingError::Asset(format!("{name}.keys: {e}")))?;
                    shots.push(shot(&anim.clip, keys)?);
                }
                let backhand = shots.split_off(2);
                (shots, backhand)
            }
        };
        Ok(Swings {
            skeleton,
            ready: ready.clip,
            rate,
            forehand,
            backhand,
        })
    }

    /// Where the side's examples meet the ball (clip frame, m): low and high (the same for a
    /// single example).
    pub fn meets(&self, forehand: bool) -> [DVec3; 2] {
        let shots = self.side(forehand);
        let low = shots.first().map_or(DVec3::ZERO, |s| s.meet);
        [low, shots.last().map_or(low, |s| s.meet)]
    }

    fn side(&self, forehand: bool) -> &[Shot] {
        if forehand {
            &self.forehand
        } else {
            &self.backhand
        }
    }

    /// The swing that puts the paddle's face centre on `target` (clip frame, m) at its hit,
    /// its face turned to send a ball arriving at `ball_velocity` (m/s) toward the horizontal
    /// point `aim` (clip frame, m), bouncing off the paddle with the restitution `e`.
    pub fn build(
        &self,
        forehand: bool,
        target: DVec3,
        ball_velocity: DVec3,
        aim: DVec3,
        e: f64,
    ) -> Result<Swing, SwingError> {
        let shots = self.side(forehand);
        let [low, high] = self.meets(forehand);
        let span = high.y - low.y;
        let gamma = if shots.len() == 2 && span.abs() > 1e-6 {
            ((target.y - low.y) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let examples: Vec<Example> = shots.iter().map(|s| s.example.clone()).collect();
        let hand = crate::ik::TwoBoneChain::arm(&self.skeleton, crate::anatomy::Side::Right)
            .map(|c| c.end)
            .ok_or(ActionError::NoArm("paddle.r"))?;
        let mut params = ActionParams {
            target: Some(target),
            gamma,
            ..ActionParams::default()
        };
        let mut pose = Pose::new(self.skeleton.len());
        let goal = yaw((aim - target) * DVec3::new(1.0, 0.0, 1.0));
        let mut action = Action::new(&self.skeleton, examples.clone(), params)?;
        // Two corrections: the IK that carries the turned hand to the target turns it a little
        // more.
        for _ in 0..3 {
            let hit = action.keys()[1];
            let (_, n) = paddle_at(&mut action, &self.skeleton, hand, hit, &mut pose);
            let h = 0.005;
            let (before, _) = paddle_at(&mut action, &self.skeleton, hand, hit - h, &mut pose);
            let (after, _) = paddle_at(&mut action, &self.skeleton, hand, hit + h, &mut pose);
            let v_p = (after - before) / (2.0 * h);
            let want = face_yaw(ball_velocity, v_p, n, goal, e);
            params.effector_yaw_rad += want - yaw(n);
            action = Action::new(&self.skeleton, examples.clone(), params)?;
        }
        let ik_error_m = action.ik_report().map_or(f64::INFINITY, |r| r.error_m);
        let (clip, _) = action.to_clip(self.rate)?;
        Ok(Swing {
            clip,
            keys: action.keys(),
            gamma,
            yaw_rad: params.effector_yaw_rad,
            ik_error_m,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_flat_face_square_to_a_ball_sends_it_straight_back_and_turned_turns_it() {
        let v_in = DVec3::new(0.0, 0.0, -4.0);
        let v_p = DVec3::new(0.0, 0.0, 3.0);
        let psi = face_yaw(v_in, v_p, DVec3::Z, 0.0, 0.9);
        assert!(psi.abs() < 1e-6, "{psi}");
        // Aimed 0.2 rad to the left: the face turns less, since the ball keeps its speed
        // along the face; the impulse along the turned normal sends it at 0.2 rad.
        let psi = face_yaw(v_in, v_p, DVec3::Z, 0.2, 0.9);
        assert!(0.0 < psi && psi < 0.2, "{psi}");
        let n = DQuat::from_rotation_y(psi) * DVec3::Z;
        let out = v_in + 1.9 * (v_p - v_in).dot(n) * n;
        assert!((yaw(out) - 0.2).abs() < 1e-6, "{}", yaw(out));
    }

    #[test]
    fn the_shipped_swings_load_and_their_examples_meet_low_and_high() {
        let swings = Swings::new(&CurveOptions::default(), None).expect("shipped clips");
        for forehand in [true, false] {
            let [low, high] = swings.meets(forehand);
            assert!(high.y > low.y + 0.1, "{low} {high}");
        }
        let [fl, _] = swings.meets(true);
        let [bl, _] = swings.meets(false);
        // The forehand meets the ball to the player's right (−X), the backhand in front left.
        assert!(fl.x < bl.x, "{fl} {bl}");
    }
}
