//! Two characters in one world (a sparring pair): each is a [`TrackRun`] with its own
//! reference, controllers and metrics, seated in the same model ([`TrackRun::seated`]) so their
//! bodies touch through sim-core's contact (different trees always collide; within a character,
//! self-collision is as the character's params say). A step runs both runs' controls on the
//! shared world, steps it once, then runs both health checks.
//!
//! Each run's balance, COM, impacts and health see only its own character
//! ([`crate::Character::bodies`]); a contact with the other character counts as an impact on
//! the body touched, like a prop's.

use glam::{DQuat, DVec3};
use mocap::{Clip, Skeleton};
use sim_core::World;

use crate::Character;
use crate::track::{Companion, TrackError, TrackOptions, TrackRun, sole_directions};

/// One side of a duel: the character's skeleton, the clip it starts on and its options.
#[derive(Clone, Debug)]
pub struct Corner {
    /// The character's skeleton.
    pub skeleton: Skeleton,
    /// The clip the run is built from (placed where the character stands, see [`place_clip`]).
    pub clip: Clip,
    /// Its tracking options (props and scenery as the other corner's: they are the shared
    /// world's).
    pub options: TrackOptions,
}

/// Why a duel could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum DuelError {
    /// A run could not be built.
    #[error(transparent)]
    Track(#[from] TrackError),
    /// A character could not be built.
    #[error(transparent)]
    Character(#[from] crate::CharacterError),
    /// The corners step at different rates.
    #[error("both characters must step at the same dt, got {0} s and {1} s")]
    Steps(f64, f64),
    /// The corners disagree on the world's props or scenery.
    #[error("both corners of a duel must have the same props and scenery")]
    Props,
}

/// Two tracking runs stepping one world.
#[derive(Clone)]
pub struct Duel {
    world: World,
    runs: [TrackRun; 2],
}

impl Duel {
    /// Builds both characters in one world, each posed at its clip's first frame.
    pub fn new(a: &Corner, b: &Corner) -> Result<Duel, DuelError> {
        if a.options.dt != b.options.dt {
            return Err(DuelError::Steps(a.options.dt, b.options.dt));
        }
        // One world: both seats must build the same props and scenery.
        if a.options.props != b.options.props || a.options.scenery != b.options.scenery {
            return Err(DuelError::Props);
        }
        // Each character's soles from its own clip up front, so both seats build the same
        // model (a run fills in only its own character's).
        let soled = |c: &Corner| -> Result<crate::CharacterParams, DuelError> {
            let mut params = c.options.character.clone();
            if params.plan.sole_up.iter().all(Option::is_none) {
                let (model, character) = Character::standalone(&c.skeleton, &params)?;
                let mut ghost = World::new(model);
                params.plan.sole_up = sole_directions(&character, &mut ghost, &c.clip);
            }
            Ok(params)
        };
        let params = [soled(a)?, soled(b)?];
        let corners = [a, b];
        let seat = |i: usize| -> Result<TrackRun, DuelError> {
            let other = corners[1 - i];
            let mut options = corners[i].options.clone();
            options.character = params[i].clone();
            let companion = Companion {
                skeleton: other.skeleton.clone(),
                params: params[1 - i].clone(),
            };
            Ok(TrackRun::seated(
                &corners[i].skeleton,
                &corners[i].clip,
                options,
                &[companion],
                i,
            )?)
        };
        let runs = [seat(0)?, seat(1)?];
        // The shared world: each character's coordinates from its own run.
        let mut world = runs[0].world.clone();
        let mut state = world.state().clone();
        for run in &runs {
            let model = run.world.model();
            for b in 0..run.character.body_count() {
                let body = model.body(run.character.body_id(b));
                let (q, v) = (body.q_offset, body.v_offset);
                state.q[q..q + body.nq()].copy_from_slice(&run.world.state().q[q..q + body.nq()]);
                state.v[v..v + body.nv()].copy_from_slice(&run.world.state().v[v..v + body.nv()]);
            }
        }
        state.anchors.clear();
        // The state is the model's own (both runs were built on the same model).
        let ok = world.set_state(state);
        debug_assert!(ok.is_ok());
        Ok(Duel { world, runs })
    }

    /// Advances both characters one step of their `dt`.
    pub fn step(&mut self) {
        for run in &mut self.runs {
            std::mem::swap(&mut self.world, &mut run.world);
            run.apply_controls();
            std::mem::swap(&mut self.world, &mut run.world);
        }
        let dt = self.runs[0].options.dt;
        self.world.step(dt);
        for run in &mut self.runs {
            std::mem::swap(&mut self.world, &mut run.world);
            run.after_step();
            std::mem::swap(&mut self.world, &mut run.world);
        }
    }

    /// The shared world (both characters), for rendering and queries.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.world.state().t
    }

    /// Character `i`'s run (0 or 1, clamped): its character, reference, events and metrics.
    /// Its own `world` field is a stand-in between steps: read [`Duel::world`].
    pub fn run(&self, i: usize) -> &TrackRun {
        &self.runs[i.min(1)]
    }

    /// Launches prop `i` from `position` (m) with `velocity` (m/s), world frame
    /// ([`TrackRun::launch`]).
    pub fn launch(
        &mut self,
        i: usize,
        position: DVec3,
        velocity: DVec3,
    ) -> Result<(), crate::track::ReactionError> {
        std::mem::swap(&mut self.world, &mut self.runs[0].world);
        let r = self.runs[0].launch(i, position, velocity);
        std::mem::swap(&mut self.world, &mut self.runs[0].world);
        r
    }

    /// Character `i`'s state machine, when it plays one ([`Duel::play`]).
    pub fn machine_mut(&mut self, i: usize) -> Option<&mut crate::state_machine::StateMachine> {
        self.runs[i.min(1)].reference.machine_mut()
    }

    /// Makes character `i` follow `machine` ([`TrackRun::play`]).
    pub fn play(
        &mut self,
        i: usize,
        machine: crate::state_machine::StateMachine,
    ) -> Result<(), TrackError> {
        self.runs[i.min(1)].play(machine)
    }
}

/// `clip` moved rigidly on the ground: every root joint turned by `yaw` (rad, about +Y) and
/// then shifted by `offset` (m, horizontal; any y is ignored), so a character authored at the
/// origin stands elsewhere, facing elsewhere.
pub fn place_clip(clip: &Clip, skeleton: &Skeleton, yaw: f64, offset: DVec3) -> Clip {
    let turn = DQuat::from_rotation_y(yaw);
    let shift = DVec3::new(offset.x, 0.0, offset.z);
    let mut out = clip.clone();
    let n = clip.num_joints;
    for (j, joint) in skeleton.joints.iter().enumerate().take(n) {
        if joint.parent.is_some() {
            continue;
        }
        for f in 0..clip.num_frames() {
            let k = f * n + j;
            out.rotations[k] = turn * clip.rotations[k];
            out.translations[k] = turn * clip.translations[k] + shift;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crowd::{default_animation, full_stack_options};

    #[test]
    fn a_placed_clip_turns_and_shifts_the_root_only() {
        let anim = default_animation();
        let at = DVec3::new(1.0, 5.0, -2.0);
        let placed = place_clip(&anim.clip, &anim.skeleton, std::f64::consts::FRAC_PI_2, at);
        let n = anim.clip.num_joints;
        for f in [0, anim.clip.num_frames() - 1] {
            let (p, q) = (anim.clip.translations[f * n], placed.translations[f * n]);
            // A quarter turn about +Y takes +Z to +X; the height is kept.
            let expect = DVec3::new(p.z, p.y, -p.x) + DVec3::new(1.0, 0.0, -2.0);
            assert!((q - expect).length() < 1e-12, "{q} vs {expect}");
            for j in 1..n {
                assert_eq!(placed.rotations[f * n + j], anim.clip.rotations[f * n + j]);
                assert_eq!(
                    placed.translations[f * n + j],
                    anim.clip.translations[f * n + j]
                );
            }
        }
    }

    #[test]
    fn two_characters_far_apart_in_a_duel_step_as_two_runs_of_their_own() {
        let anim = default_animation();
        let corner = |x: f64| Corner {
            skeleton: anim.skeleton.clone(),
            clip: place_clip(&anim.clip, &anim.skeleton, 0.0, DVec3::new(x, 0.0, 0.0)),
            options: full_stack_options(1e-3),
        };
        let corners = [corner(0.0), corner(10.0)];
        let mut duel = Duel::new(&corners[0], &corners[1]).expect("a duel");
        let mut alone: Vec<TrackRun> = corners
            .iter()
            .map(|c| TrackRun::new(&c.skeleton, &c.clip, c.options.clone()).expect("a run"))
            .collect();
        for _ in 0..1000 {
            duel.step();
            alone.iter_mut().for_each(TrackRun::step);
        }
        for (i, run) in alone.iter().enumerate() {
            let d = duel.run(i);
            for b in 0..run.character.body_count() {
                let a = run
                    .world
                    .world_from_body(run.character.body_id(b))
                    .translation;
                let s = duel
                    .world()
                    .world_from_body(d.character.body_id(b))
                    .translation;
                assert!((a - s).length() < 1e-6, "boxer {i} body {b}: {a} vs {s}");
            }
            assert_eq!(d.metrics().fell, run.metrics().fell);
        }
        assert!(!duel.run(0).metrics().fell && !duel.run(1).metrics().fell);
    }

    #[test]
    fn mismatched_steps_and_props_are_refused_and_shared_ones_kept() {
        let anim = default_animation();
        let corner = |dt: f64| Corner {
            skeleton: anim.skeleton.clone(),
            clip: anim.clip.clone(),
            options: full_stack_options(dt),
        };
        assert!(matches!(
            Duel::new(&corner(1e-3), &corner(2e-3)),
            Err(DuelError::Steps(..))
        ));
        let mut with_ball = corner(1e-3);
        with_ball.options.props = vec![crate::reactions::PropDef {
            mass_kg: 1.0,
            radius_m: 0.1,
        }];
        assert!(matches!(
            Duel::new(&with_ball, &corner(1e-3)),
            Err(DuelError::Props)
        ));
        // The same ball in both corners is the shared world's.
        let mut duel = Duel::new(&with_ball, &with_ball).expect("one ball, shared");
        let at = DVec3::new(5.0, 1.0, 0.0);
        duel.launch(0, at, DVec3::ZERO).expect("launches");
        let ball = duel.run(0).prop_body(0).expect("a ball");
        assert!((duel.world().world_from_body(ball).translation - at).length() < 1e-12);
    }
}
