//! Actions edited on the fly from a small library of examples: one or two annotated clips
//! ([`crate::clip_keys`]) are time-warped so their key times line up, interpolated with a
//! weight γ, sped up or slowed down by α around the hit, and corrected by IK so the effector
//! reaches a target at the hit.
//!
//! Time. Each example `i` has key times `0 ≤ sᵢ < hᵢ < eᵢ ≤ Dᵢ` (start, hit, end, duration).
//! The blended keys are `K = (1 − γ) K₀ + γ K₁`; canonical time `τ` maps to example time
//! `tᵢ(τ)` piecewise linearly through `0, s, h, e, D` → `0, sᵢ, hᵢ, eᵢ, Dᵢ`, so both
//! examples start, hit and end together. Speed: the action part `[s, e]` is scaled by `α⁻¹`
//! about the hit (`α > 1` is faster); the rest before the start and after the end keep their
//! length, so the action's keys are `s' = s`, `h' = s + (h − s)/α`, `e' = h' + (e − h)/α`.
//!
//! Pose. At output time `u`, each joint is `slerp(θ₀(t₀), θ₁(t₁), γ)` (translations lerped).
//! IK: at the hit the blended pose `θ_a(h')` is solved for the effector's arm reaching the
//! target (two-bone, [`crate::ik`]), giving offsets `Δ = θ_a(h')⁻¹ θ_ik`, and every frame gets
//! `θ(u) = θ_a(u) · exp(w(u) Δ)` with `w` a smootherstep window rising from 0 at `s'` to 1 at
//! `h'` and falling back to 0 at `e'`: the clip is untouched outside the action and exact at
//! the hit. With [`ActionParams::effector_yaw_rad`], the hand is first turned about the world
//! vertical at the hit (a paddle's face aimed), and the IK then carries the turned hand to the
//! target; the hand's offset is blended in and out like the arm's.
//!
//! Coordinates: the target is in the examples' own world frame (where the clips are authored;
//! a [`crate::state_machine::StateMachine`] re-anchors the clip, and the target with it, and a
//! tracking run raises it by its ground offset).

use glam::DVec3;
use mocap::{Clip, CurveError, MotionCurve, Pose, Skeleton};

use crate::clip_keys::{ClipKeys, Effector};
use crate::ik::{
    IkReport, Swivel, TwoBoneChain, apply_offsets, offsets, solve_two_bone, turn_in_world,
};

/// One annotated example: its fitted motion and its key times.
#[derive(Clone, Debug)]
pub struct Example {
    /// The motion.
    pub curve: MotionCurve,
    /// Its key times and effector.
    pub keys: ClipKeys,
}

impl Example {
    /// An example from a clip and its keys (the curve fitted with `options`); the keys are
    /// checked against the clip's duration.
    pub fn fit(
        clip: &Clip,
        keys: ClipKeys,
        options: &mocap::CurveOptions,
    ) -> Result<Example, ActionError> {
        keys.check_duration(clip.duration_s())
            .map_err(|e| ActionError::Keys(e.to_string()))?;
        Ok(Example {
            curve: MotionCurve::fit(clip, options)?,
            keys,
        })
    }
}

/// What is asked of an action.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionParams {
    /// Where the effector must be at the hit, in the examples' world frame, m; `None` plays the
    /// examples' own path.
    pub target: Option<DVec3>,
    /// Weight of the second example, `0 ≤ γ ≤ 1` (ignored with one example).
    pub gamma: f64,
    /// Speed: the action part runs `α` times as fast (`α > 0`; 1 keeps it).
    pub alpha: f64,
    /// Where the elbow goes.
    pub swivel: Swivel,
    /// With a target: the effector's joint (the hand) turned about the world vertical by this
    /// angle at the hit before the IK solve, rad (positive turns +Z toward +X); a paddle's
    /// face is aimed so. 0 keeps the examples' hand.
    pub effector_yaw_rad: f64,
}

impl Default for ActionParams {
    fn default() -> ActionParams {
        ActionParams {
            target: None,
            gamma: 0.0,
            alpha: 1.0,
            swivel: Swivel::Keep,
            effector_yaw_rad: 0.0,
        }
    }
}

/// Why an action could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ActionError {
    /// Not one or two examples.
    #[error("an action takes one or two examples, got {0}")]
    ExampleCount(usize),
    /// The examples disagree on joints or effector.
    #[error("the examples differ: {0}")]
    Mismatch(String),
    /// Keys that do not fit their clip.
    #[error("keys: {0}")]
    Keys(String),
    /// γ, α or the target out of range.
    #[error("{what} must be {expected}, got {found}")]
    BadParam {
        /// Which parameter.
        what: &'static str,
        /// Its range, in words.
        expected: &'static str,
        /// The value given.
        found: String,
    },
    /// The skeleton has no arm for the effector.
    #[error("the skeleton has no {0} arm chain for the effector")]
    NoArm(&'static str),
    /// A clip could not be fitted.
    #[error(transparent)]
    Curve(#[from] CurveError),
    /// Resampling at a frame rate that is not positive and finite.
    #[error("frame rate must be a positive number of frames per second, got {0}")]
    BadRate(f64),
}

/// An action built from examples: evaluate it at any time, or sample it into a clip.
#[derive(Clone, Debug)]
pub struct Action {
    examples: Vec<Example>,
    params: ActionParams,
    /// Blended key times `[0, s, h, e, D]` (canonical time).
    canonical: [f64; 5],
    /// Output key times `[0, s', h', e', D']`.
    output: [f64; 5],
    /// The IK offsets at the hit, per joint (rad); empty without a target.
    delta: Vec<DVec3>,
    /// The IK solve at the hit (`None` without a target).
    ik: Option<IkReport>,
    scratch: [Pose; 2],
}

/// Piecewise linear map through knots `from` → `to` (both non-decreasing), clamped.
fn warp(x: f64, from: &[f64; 5], to: &[f64; 5]) -> f64 {
    if x <= from[0] {
        return to[0];
    }
    for k in 0..4 {
        if x <= from[k + 1] {
            let span = from[k + 1] - from[k];
            let u = if span > 0.0 {
                (x - from[k]) / span
            } else {
                1.0
            };
            return to[k] + u * (to[k + 1] - to[k]);
        }
    }
    to[4]
}

fn smootherstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (u * (6.0 * u - 15.0) + 10.0)
}

impl Action {
    /// Builds the action of `examples` (one or two, same joints and effector) on `skeleton`.
    pub fn new(
        skeleton: &Skeleton,
        examples: Vec<Example>,
        params: ActionParams,
    ) -> Result<Action, ActionError> {
        if examples.is_empty() || examples.len() > 2 {
            return Err(ActionError::ExampleCount(examples.len()));
        }
        let bad = |what, expected, found: String| ActionError::BadParam {
            what,
            expected,
            found,
        };
        if !(params.gamma.is_finite() && (0.0..=1.0).contains(&params.gamma)) {
            return Err(bad("γ", "within [0, 1]", params.gamma.to_string()));
        }
        if !(params.alpha.is_finite() && params.alpha > 0.0) {
            return Err(bad("α", "a positive number", params.alpha.to_string()));
        }
        if let Some(t) = params.target
            && !t.is_finite()
        {
            return Err(bad("the target", "a finite point", t.to_string()));
        }
        if !params.effector_yaw_rad.is_finite() {
            return Err(bad(
                "the effector's yaw",
                "a finite angle",
                params.effector_yaw_rad.to_string(),
            ));
        }
        let joints = skeleton.len();
        for (i, e) in examples.iter().enumerate() {
            if e.curve.num_joints() != joints {
                return Err(ActionError::Mismatch(format!(
                    "example {i} has {} joints, the skeleton {joints}",
                    e.curve.num_joints()
                )));
            }
            if e.keys.effector != examples[0].keys.effector || e.keys.tip != examples[0].keys.tip {
                return Err(ActionError::Mismatch(format!(
                    "example {i} uses {} (tip {:?}), example 0 {} (tip {:?})",
                    e.keys.effector.label(),
                    e.keys.tip,
                    examples[0].keys.effector.label(),
                    examples[0].keys.tip
                )));
            }
            if e.keys.end_s > e.curve.duration_s() + 1e-6 {
                return Err(ActionError::Keys(format!(
                    "example {i} ends at {} s, after its clip ({} s)",
                    e.keys.end_s,
                    e.curve.duration_s()
                )));
            }
        }
        let knots = |e: &Example| {
            let k = e.keys;
            [0.0, k.start_s, k.hit_s, k.end_s, e.curve.duration_s()]
        };
        let g = if examples.len() == 2 {
            params.gamma
        } else {
            0.0
        };
        let k0 = knots(&examples[0]);
        let k1 = examples.get(1).map_or(k0, knots);
        let canonical: [f64; 5] = std::array::from_fn(|k| (1.0 - g) * k0[k] + g * k1[k]);
        let [_, s, h, e, d] = canonical;
        let a = params.alpha;
        let h_out = s + (h - s) / a;
        let e_out = h_out + (e - h) / a;
        let output = [0.0, s, h_out, e_out, e_out + (d - e)];
        let pose = Pose::new(joints);
        let mut action = Action {
            examples,
            params,
            canonical,
            output,
            delta: Vec::new(),
            ik: None,
            scratch: [pose.clone(), pose],
        };
        if let Some(target) = params.target {
            let keys = action.examples[0].keys;
            let mut chain = TwoBoneChain::arm(skeleton, keys.effector.side())
                .ok_or(ActionError::NoArm(keys.effector.label()))?;
            match (keys.effector, keys.tip) {
                (_, Some(tip)) => chain.tip = tip,
                (Effector::Paddle(_), None) => {
                    return Err(ActionError::Keys(
                        "a paddle effector needs the keys' tip (the paddle's face)".into(),
                    ));
                }
                (Effector::Hand(_), None) => {}
            }
            let mut at_hit = Pose::new(joints);
            action.blended_into(h_out, &mut at_hit);
            let mut solved = at_hit.rotations.clone();
            if params.effector_yaw_rad != 0.0 {
                turn_in_world(
                    skeleton,
                    &mut solved,
                    &at_hit.translations,
                    chain.end,
                    glam::DQuat::from_rotation_y(params.effector_yaw_rad),
                );
            }
            let report = solve_two_bone(
                skeleton,
                &chain,
                &mut solved,
                &at_hit.translations,
                target,
                params.swivel,
            );
            offsets(&at_hit.rotations, &solved, &mut action.delta);
            action.ik = Some(report);
        }
        Ok(action)
    }

    /// The action's key times `[start, hit, end]` in output time, s.
    pub fn keys(&self) -> [f64; 3] {
        [self.output[1], self.output[2], self.output[3]]
    }

    /// The action's duration, s.
    pub fn duration_s(&self) -> f64 {
        self.output[4]
    }

    /// The IK solve at the hit (`None` without a target): how far the effector is from the
    /// target there, and whether it was within reach.
    pub fn ik_report(&self) -> Option<IkReport> {
        self.ik
    }

    /// The time in example `i` shown at output time `u`, s (the warp; `None` for no such
    /// example).
    pub fn example_time(&self, i: usize, u: f64) -> Option<f64> {
        let e = self.examples.get(i)?;
        let k = e.keys;
        let knots = [0.0, k.start_s, k.hit_s, k.end_s, e.curve.duration_s()];
        let tau = warp(u, &self.output, &self.canonical);
        Some(warp(tau, &self.canonical, &knots))
    }

    /// The IK offsets' weight at output time `u`: 0 outside the action, 1 at the hit.
    pub fn offset_weight(&self, u: f64) -> f64 {
        let [_, s, h, e, _] = self.output;
        if u <= h {
            smootherstep((u - s) / (h - s).max(1e-9))
        } else {
            smootherstep((e - u) / (e - h).max(1e-9))
        }
    }

    /// The examples' blended pose at output time `u` (no IK), rotations and translations only.
    fn blended_into(&mut self, u: f64, out: &mut Pose) {
        let t0 = self.example_time(0, u).unwrap_or(0.0);
        let t1 = self.example_time(1, u);
        let [a, b] = &mut self.scratch;
        self.examples[0].curve.evaluate_into(t0, a);
        match t1 {
            Some(t1) if self.examples.len() == 2 => {
                self.examples[1].curve.evaluate_into(t1, b);
                let g = self.params.gamma;
                for j in 0..out.len() {
                    out.rotations[j] = a.rotations[j].slerp(b.rotations[j], g).normalize();
                    out.translations[j] = a.translations[j].lerp(b.translations[j], g);
                }
            }
            _ => {
                out.rotations.copy_from_slice(&a.rotations);
                out.translations.copy_from_slice(&a.translations);
            }
        }
    }

    /// The action's pose at output time `u` (rotations and translations of `pose`; its
    /// velocities are left as they were: fit the sampled clip for smooth derivatives).
    pub fn pose_into(&mut self, u: f64, pose: &mut Pose) {
        let n = self.scratch[0].len();
        if pose.len() != n || pose.translations.len() != n {
            *pose = Pose::new(n);
        }
        self.blended_into(u, pose);
        if !self.delta.is_empty() {
            let w = self.offset_weight(u);
            apply_offsets(&mut pose.rotations, &self.delta, w);
        }
    }

    /// The action sampled at `frame_rate_hz` into a clip from 0 to its duration, with its keys
    /// (effector of the examples, output key times), ready to fit and play.
    pub fn to_clip(&mut self, frame_rate_hz: f64) -> Result<(Clip, ClipKeys), ActionError> {
        if !(frame_rate_hz.is_finite() && frame_rate_hz > 0.0) {
            return Err(ActionError::BadRate(frame_rate_hz));
        }
        let n = self.scratch[0].len();
        let dt = 1.0 / frame_rate_hz;
        let frames = (self.duration_s() * frame_rate_hz).round() as usize + 1;
        let mut clip = Clip {
            frame_time_s: dt,
            num_joints: n,
            rotations: Vec::with_capacity(frames * n),
            translations: Vec::with_capacity(frames * n),
        };
        let mut pose = Pose::new(n);
        for f in 0..frames {
            self.pose_into(f as f64 * dt, &mut pose);
            clip.rotations.extend_from_slice(&pose.rotations);
            clip.translations.extend_from_slice(&pose.translations);
        }
        let [s, h, e] = self.keys();
        let end = e.min(clip.duration_s());
        let first = self.examples[0].keys;
        let keys = ClipKeys::new(first.effector, s, h, end)
            .and_then(|k| match first.tip {
                Some(tip) => k.with_tip(tip),
                None => Some(k),
            })
            .ok_or_else(|| {
                ActionError::Keys(format!("the output keys {s}, {h}, {end} are not ordered"))
            })?;
        Ok((clip, keys))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anatomy::Side;
    use crate::ik::world_pose;
    use mocap::CurveOptions;

    const JAB_BVH: &str = include_str!("../../../assets/clips/jab.bvh");
    const JAB_KEYS: &str = include_str!("../../../assets/clips/jab.keys");

    /// Exact fits, so poses can be compared with the clip's.
    fn exact() -> CurveOptions {
        CurveOptions {
            rotation_smoothing: 0.0,
            translation_smoothing: 0.0,
        }
    }

    fn jab() -> (Skeleton, Clip, Example) {
        let anim = mocap::parse_bvh(JAB_BVH, &mocap::BvhOptions::default()).expect("jab");
        let keys = ClipKeys::parse(JAB_KEYS).expect("keys");
        let ex = Example::fit(&anim.clip, keys, &exact()).expect("fits");
        (anim.skeleton, anim.clip, ex)
    }

    fn fist(s: &Skeleton, side: Side, pose: &Pose) -> DVec3 {
        let c = TwoBoneChain::arm(s, side).expect("arm");
        let (mut p, mut o) = (Vec::new(), Vec::new());
        world_pose(s, &pose.rotations, &pose.translations, &mut p, &mut o);
        p[c.end] + o[c.end] * c.tip
    }

    /// Largest joint rotation between two poses, rad (by atan2: `acos` of a dot product near
    /// 1 is off by 1e-8 for equal rotations).
    fn max_angle(a: &Pose, b: &Pose) -> f64 {
        a.rotations
            .iter()
            .zip(&b.rotations)
            .map(|(x, y)| {
                let d = x.inverse() * *y;
                2.0 * d.xyz().length().atan2(d.w.abs())
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn one_example_without_target_at_alpha_1_is_the_example() {
        let (s, _, ex) = jab();
        let curve = ex.curve.clone();
        let mut a = Action::new(&s, vec![ex], ActionParams::default()).expect("builds");
        assert!(a.ik_report().is_none());
        assert!((a.duration_s() - curve.duration_s()).abs() < 1e-12);
        let mut p = Pose::new(s.len());
        for k in 0..50 {
            let u = k as f64 * 0.02;
            a.pose_into(u, &mut p);
            assert!(max_angle(&p, &curve.evaluate(u)) < 1e-9, "u {u}");
        }
    }

    #[test]
    fn the_fist_reaches_the_target_at_the_hit_and_the_clip_is_untouched_outside_the_action() {
        let (s, _, ex) = jab();
        let curve = ex.curve.clone();
        let keys = ex.keys;
        let hit = fist(&s, Side::Left, &curve.evaluate(keys.hit_s));
        for shift in [
            DVec3::new(0.05, 0.10, -0.08),
            DVec3::new(-0.15, -0.20, -0.10),
            DVec3::new(0.10, 0.25, -0.20),
        ] {
            let params = ActionParams {
                target: Some(hit + shift),
                ..ActionParams::default()
            };
            let mut a = Action::new(&s, vec![ex.clone()], params).expect("builds");
            let rep = a.ik_report().expect("solved");
            assert!(rep.reachable && rep.error_m < 1e-3, "{rep:?}");
            let [st, h, e] = a.keys();
            let mut p = Pose::new(s.len());
            a.pose_into(h, &mut p);
            assert!((fist(&s, Side::Left, &p) - (hit + shift)).length() < 1e-3);
            assert_eq!(a.offset_weight(h), 1.0);
            for u in [0.0, 0.5 * st, st, e, e + 0.1, a.duration_s()] {
                a.pose_into(u, &mut p);
                assert!(max_angle(&p, &curve.evaluate(u)) < 1e-9, "u {u}");
            }
            // In between, the offset fades in and out smoothly: the fist path has no step.
            let mut last = None;
            for k in 0..=200 {
                let u = st + (e - st) * k as f64 / 200.0;
                a.pose_into(u, &mut p);
                let f = fist(&s, Side::Left, &p);
                if let Some(l) = last {
                    let d: DVec3 = f - l;
                    assert!(d.length() < 0.03, "fist jumps {} m at {u}", d.length());
                }
                last = Some(f);
            }
        }
        // Out of reach: the arm points at it, as far as it goes.
        let params = ActionParams {
            target: Some(hit + DVec3::new(0.0, 0.0, 1.0)),
            ..ActionParams::default()
        };
        let a = Action::new(&s, vec![ex], params).expect("builds");
        let rep = a.ik_report().expect("solved");
        assert!(!rep.reachable && rep.error_m.is_finite() && rep.error_m < 1.0);
    }

    #[test]
    fn alpha_scales_the_action_about_the_hit() {
        let (s, _, ex) = jab();
        let k = ex.keys;
        let mut slow = Action::new(&s, vec![ex.clone()], ActionParams::default()).expect("a");
        for alpha in [2.0, 0.5] {
            let params = ActionParams {
                alpha,
                ..ActionParams::default()
            };
            let mut a = Action::new(&s, vec![ex.clone()], params).expect("builds");
            let [st, h, e] = a.keys();
            assert!((st - k.start_s).abs() < 1e-12);
            assert!((h - (k.start_s + (k.hit_s - k.start_s) / alpha)).abs() < 1e-12);
            assert!((e - (h + (k.end_s - k.hit_s) / alpha)).abs() < 1e-12);
            let (mut p, mut q) = (Pose::new(s.len()), Pose::new(s.len()));
            for i in 0..=20 {
                let u = st + (e - st) * i as f64 / 20.0;
                // Output time u shows what the unscaled action shows at the scaled time.
                let t = if u <= h {
                    k.hit_s - (h - u) * alpha
                } else {
                    k.hit_s + (u - h) * alpha
                };
                a.pose_into(u, &mut p);
                slow.pose_into(t, &mut q);
                assert!(max_angle(&p, &q) < 1e-9, "α {alpha} u {u}");
            }
        }
    }

    /// The jab retimed: hit at 0.45 s and end at 0.80 s, a 1.1 s clip (a second example).
    fn retimed(skeleton: &Skeleton, ex: &Example) -> Example {
        let k = ex.keys;
        let new = [0.0, k.start_s, 0.45, 0.80, 1.1];
        let old = [0.0, k.start_s, k.hit_s, k.end_s, ex.curve.duration_s()];
        let rate = 120.0;
        let frames = (1.1 * rate) as usize + 1;
        let mut clip = Clip::rest(skeleton, frames, 1.0 / rate);
        let n = skeleton.len();
        for f in 0..frames {
            let p = ex.curve.evaluate(warp(f as f64 / rate, &new, &old));
            clip.rotations[f * n..(f + 1) * n].copy_from_slice(&p.rotations);
            clip.translations[f * n..(f + 1) * n].copy_from_slice(&p.translations);
        }
        let keys = ClipKeys::new(k.effector, k.start_s, 0.45, 0.80).expect("ordered");
        Example::fit(&clip, keys, &exact()).expect("fits")
    }

    #[test]
    fn gamma_blends_examples_time_warped_so_their_keys_line_up() {
        let (s, _, ex) = jab();
        let other = retimed(&s, &ex);
        let (k0, k1) = (ex.keys, other.keys);
        let mut p = Pose::new(s.len());
        for gamma in [0.0, 0.3, 0.5, 1.0] {
            let params = ActionParams {
                gamma,
                ..ActionParams::default()
            };
            let mut a = Action::new(&s, vec![ex.clone(), other.clone()], params).expect("a");
            let [st, h, e] = a.keys();
            assert!((h - ((1.0 - gamma) * k0.hit_s + gamma * k1.hit_s)).abs() < 1e-12);
            for (i, k) in [(0, k0), (1, k1)] {
                let at = |u| a.example_time(i, u).expect("example");
                assert!((at(st) - k.start_s).abs() < 1e-12);
                assert!((at(h) - k.hit_s).abs() < 1e-12);
                assert!((at(e) - k.end_s).abs() < 1e-12);
            }
            // Both examples are the same punch retimed: lined up, every blend is that punch at
            // the hit (unaligned, half of one at its hit and half of the other mid-reach).
            a.pose_into(h, &mut p);
            assert!(
                max_angle(&p, &ex.curve.evaluate(k0.hit_s)) < 2e-3,
                "γ {gamma}"
            );
        }
        // Without the warp the same blend is far off at the hit: the test has teeth.
        let h = 0.5 * (k0.hit_s + k1.hit_s);
        let (a0, a1) = (ex.curve.evaluate(h), other.curve.evaluate(h));
        let mut naive = a0.clone();
        for j in 0..s.len() {
            naive.rotations[j] = a0.rotations[j].slerp(a1.rotations[j], 0.5);
        }
        assert!(max_angle(&naive, &ex.curve.evaluate(k0.hit_s)) > 0.1);
        let params = ActionParams {
            gamma: 1.0,
            ..ActionParams::default()
        };
        let mut a = Action::new(&s, vec![ex.clone(), other.clone()], params).expect("a");
        for u in [0.1, 0.3, 0.6, 1.0] {
            a.pose_into(u, &mut p);
            assert!(max_angle(&p, &other.curve.evaluate(u)) < 1e-9, "u {u}");
        }
    }

    #[test]
    fn the_sampled_clip_plays_the_action_with_its_keys() {
        let (s, clip, ex) = jab();
        let hit = fist(&s, Side::Left, &ex.curve.evaluate(ex.keys.hit_s));
        let target = hit + DVec3::new(0.0, 0.12, -0.05);
        let params = ActionParams {
            target: Some(target),
            alpha: 1.25,
            ..ActionParams::default()
        };
        let mut a = Action::new(&s, vec![ex], params).expect("builds");
        let (out, keys) = a.to_clip(120.0).expect("samples");
        assert_eq!(out.num_joints, clip.num_joints);
        assert!(keys.check_duration(out.duration_s()).is_ok());
        assert_eq!(keys.times(), a.keys());
        let curve = MotionCurve::fit(&out, &exact()).expect("fits");
        let f = fist(&s, Side::Left, &curve.evaluate(keys.hit_s));
        assert!((f - target).length() < 2e-3, "{}", (f - target).length());
        assert!(a.to_clip(0.0).is_err() && a.to_clip(f64::NAN).is_err());
    }

    #[test]
    fn a_paddle_s_face_reaches_the_target() {
        let (s, _, mut ex) = jab();
        // A paddle held in the left hand, its face 0.3 m beyond the hand joint.
        let tip = DVec3::new(0.3, 0.0, 0.05);
        ex.keys = ClipKeys::new(Effector::Paddle(Side::Left), 0.12, 0.32, 0.65)
            .and_then(|k| k.with_tip(tip))
            .expect("keys");
        let chain = TwoBoneChain::arm(&s, Side::Left).expect("arm");
        let face = |p: &Pose| {
            let (mut pos, mut ori) = (Vec::new(), Vec::new());
            world_pose(&s, &p.rotations, &p.translations, &mut pos, &mut ori);
            pos[chain.end] + ori[chain.end] * tip
        };
        let target = face(&ex.curve.evaluate(0.32)) + DVec3::new(0.05, 0.1, -0.25);
        let params = ActionParams {
            target: Some(target),
            ..ActionParams::default()
        };
        let mut a = Action::new(&s, vec![ex], params).expect("builds");
        assert!(a.ik_report().is_some_and(|r| r.error_m < 1e-3));
        let mut p = Pose::new(s.len());
        a.pose_into(a.keys()[1], &mut p);
        assert!((face(&p) - target).length() < 1e-3);
    }

    #[test]
    fn bad_requests_are_errors() {
        let (s, clip, ex) = jab();
        let p = ActionParams::default();
        assert!(matches!(
            Action::new(&s, vec![], p),
            Err(ActionError::ExampleCount(0))
        ));
        assert!(matches!(
            Action::new(&s, vec![ex.clone(), ex.clone(), ex.clone()], p),
            Err(ActionError::ExampleCount(3))
        ));
        let mut right = ex.clone();
        right.keys = ClipKeys::new(Effector::Hand(Side::Right), 0.1, 0.3, 0.6).expect("keys");
        assert!(matches!(
            Action::new(&s, vec![ex.clone(), right], p),
            Err(ActionError::Mismatch(_))
        ));
        for bad in [
            ActionParams { gamma: 1.5, ..p },
            ActionParams {
                gamma: f64::NAN,
                ..p
            },
            ActionParams { alpha: 0.0, ..p },
            ActionParams {
                alpha: f64::INFINITY,
                ..p
            },
            ActionParams {
                target: Some(DVec3::NAN),
                ..p
            },
        ] {
            assert!(matches!(
                Action::new(&s, vec![ex.clone()], bad),
                Err(ActionError::BadParam { .. })
            ));
        }
        let mut paddle = ex.clone();
        paddle.keys = ClipKeys::new(Effector::Paddle(Side::Left), 0.1, 0.3, 0.6).expect("keys");
        let aimed = ActionParams {
            target: Some(DVec3::ONE),
            ..p
        };
        assert!(matches!(
            Action::new(&s, vec![paddle], aimed),
            Err(ActionError::Keys(_))
        ));
        let long = ClipKeys::new(Effector::Hand(Side::Left), 0.1, 0.3, 5.0).expect("keys");
        assert!(Example::fit(&clip, long, &exact()).is_err());
    }
}
