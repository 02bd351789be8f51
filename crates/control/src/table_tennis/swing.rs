//! Swings: the shipped table-tennis clips (`assets/clips/tt_*.bvh` with their `.keys`, authored
//! by `scripts/author_clips.py`), and the swing built for one ball ([`crate::action`]): the
//! two examples of the side (forehand or backhand, meeting the ball low and high) interpolated
//! with γ by the ball's height, the IK offset taking the paddle's face centre to where the ball
//! will be at the hit, and the paddle's face turned about the vertical so the return goes
//! toward the commanded third.
//!
//! The aim uses the [`rebound`] model with the ball's predicted velocity and the reference
//! paddle's velocity and face at the hit: it gives the face's heading and a speed scale; the
//! hand is turned ([`ActionParams::effector_yaw_rad`]), the swing sped up or slowed down
//! (α, [`ActionParams::alpha`]) and the action rebuilt, three times, so the reference's
//! face and speed settle where the model wants them. The simulated paddle does not follow its
//! reference exactly (the forehand's comes through faster): a [`Calibration`] learnt from the
//! player's own hits (the simulated paddle against the planned one) corrects the model's
//! paddle. What the return does is measured, not assumed.

use glam::DVec3;
use mocap::{BvhOptions, Clip, CurveOptions, Pose, Skeleton};

use crate::action::{Action, ActionError, ActionParams, Example};
use crate::clip_keys::ClipKeys;
use crate::ik::world_pose;
use crate::support::wrap_angle;
use crate::table_tennis::paddle;
use crate::table_tennis::rebound::{self, Rebound, heading};

/// The slowest and fastest a swing is played (α): beyond, the examples' timing would be
/// stretched past what the arm's servos follow.
const ALPHA_MIN: f64 = 0.5;
const ALPHA_MAX: f64 = 1.6;
/// A wind-up shorter than this past the action's start is played at the fastest α, s.
const WIND_UP_MIN_S: f64 = 0.05;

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

/// How the simulated paddle has met the ball compared with its reference, learnt from the
/// player's own hits: the swing is planned for the paddle it will get.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// Simulated over reference face-centre speed at the hit.
    pub speed: f64,
    /// Simulated minus reference face heading at the hit, rad.
    pub heading_rad: f64,
}

impl Default for Calibration {
    /// The paddle as its reference.
    fn default() -> Calibration {
        Calibration {
            speed: 1.0,
            heading_rad: 0.0,
        }
    }
}

impl Calibration {
    /// Moves the calibration toward one hit's observation by `weight` (0–1): the reference's
    /// and the simulated face normal and face-centre velocity.
    pub fn learn(&mut self, planned: (DVec3, DVec3), simulated: (DVec3, DVec3), weight: f64) {
        let (pn, pv) = planned;
        let (n, v) = simulated;
        let speed = v.length() / pv.length().max(1e-6);
        let turn = wrap_angle(heading(n) - heading(pn));
        if speed.is_finite() && turn.is_finite() {
            self.speed += weight * (speed - self.speed);
            self.heading_rad += weight * (turn - self.heading_rad);
        }
    }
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
    /// The speed-up of the swing (α).
    pub alpha: f64,
    /// The hand's turn about the vertical, rad.
    pub yaw_rad: f64,
    /// How far the reference face centre is from the target at the hit, m.
    pub ik_error_m: f64,
    /// The reference's hitting-face normal at the hit.
    pub face: DVec3,
    /// The reference face centre's velocity at the hit, m/s.
    pub paddle_velocity: DVec3,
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

impl Swings {
    /// The shipped clips, fitted with `smoothing`; with `custom`, that example (a clip on
    /// `custom`'s skeleton, which must have the shipped one's joints, and its paddle keys)
    /// replaces both sides' examples.
    pub fn new(
        smoothing: &CurveOptions,
        custom: Option<(&Skeleton, &Clip, ClipKeys)>,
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
            Some((theirs, clip, keys)) => {
                crate::clip_library::same_joints(&skeleton, theirs).map_err(|m| {
                    SwingError::Example(format!("not on the table-tennis skeleton: {m}"))
                })?;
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
    /// its face turned and its speed scaled (α) so that, by the `rebound` model, a ball
    /// arriving at `ball_velocity` (m/s) lands with its centre on `aim` (clip frame, m); `g`
    /// is gravity (m/s², positive). The swing takes at most `wind_up_s` from its start to its
    /// hit (α is held fast enough; `f64::INFINITY` for no limit).
    pub fn build(
        &self,
        forehand: bool,
        target: DVec3,
        ball_velocity: DVec3,
        aim: DVec3,
        rebound: &Rebound,
        calibration: &Calibration,
        g: f64,
        wind_up_s: f64,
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
        let mut action = Action::new(&self.skeleton, examples.clone(), params)?;
        // α such that the hit, `s + (h − s)/α` after the start, comes within the wind-up.
        let [s, h, _] = action.keys();
        let alpha_min = if wind_up_s - s > WIND_UP_MIN_S {
            ALPHA_MIN.max((h - s) / (wind_up_s - s)).min(ALPHA_MAX)
        } else {
            ALPHA_MAX
        };
        // Corrections: the IK that carries the turned hand to the target turns it a little
        // more, and α changes the paddle's speed only roughly in proportion.
        for _ in 0..3 {
            let hit = action.keys()[1];
            let (_, n) = paddle_at(&mut action, &self.skeleton, hand, hit, &mut pose);
            let h = 0.005;
            let (before, _) = paddle_at(&mut action, &self.skeleton, hand, hit - h, &mut pose);
            let (after, _) = paddle_at(&mut action, &self.skeleton, hand, hit + h, &mut pose);
            // The paddle the arm will give, by the calibration.
            let v_p = calibration.speed * (after - before) / (2.0 * h);
            let n = glam::DQuat::from_rotation_y(calibration.heading_rad) * n;
            let (psi, scale) = rebound::aim(
                rebound,
                ball_velocity,
                v_p,
                n,
                target,
                aim,
                g,
                (alpha_min / params.alpha, ALPHA_MAX / params.alpha),
            );
            params.effector_yaw_rad += psi - heading(n);
            params.alpha *= scale;
            action = Action::new(&self.skeleton, examples.clone(), params)?;
        }
        let hit = action.keys()[1];
        let (_, face) = paddle_at(&mut action, &self.skeleton, hand, hit, &mut pose);
        let h = 0.005;
        let (before, _) = paddle_at(&mut action, &self.skeleton, hand, hit - h, &mut pose);
        let (after, _) = paddle_at(&mut action, &self.skeleton, hand, hit + h, &mut pose);
        let ik_error_m = action.ik_report().map_or(f64::INFINITY, |r| r.error_m);
        let (clip, _) = action.to_clip(self.rate)?;
        Ok(Swing {
            clip,
            keys: action.keys(),
            gamma,
            alpha: params.alpha,
            yaw_rad: params.effector_yaw_rad,
            ik_error_m,
            face,
            paddle_velocity: (after - before) / (2.0 * h),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
