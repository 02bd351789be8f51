//! Reacting to contact: pushes, props, impact detection, the gain scheduler, losing balance and
//! the events a run reports ("beyond ragdolls that play dead").
//!
//! - **Pushes** ([`Push`]): a force on a point of a body for a while (the SIMBICON test is
//!   350 N for 0.2 s on the torso).
//! - **Props** ([`PropDef`]): free balls in the character's world, colliding with its bodies
//!   through sim-core's penalty contact; parked far away until launched at a point with a
//!   velocity, and parked again when removed.
//! - **Impacts** ([`ImpactParams`]): per body, the contact impulse of the last `window_s`
//!   (an exponentially weighted sum of `|F| dt` over the body's contacts with props, and with
//!   the ground for bodies other than the feet, plus pushes); an impact event when it crosses
//!   `threshold_ns`, re-armed when it falls below half of it.
//! - **Gain scheduler** ([`SchedulerParams`]): an impact of impulse `J` at body `b` drops the
//!   gains of a body `k` links away from `b` by `d_k = (1 − min_gain) · min(1, (J /
//!   full_drop_ns) · falloff^k)` (deepened while the impulse of the same impact keeps
//!   growing): a hit harder than `full_drop_ns` spreads the full drop further along the tree,
//!   so a blow to the head rocks the trunk while a tap only softens the neck. Each gain then
//!   returns to full over `recovery_s` along a chosen
//!   [`Curve`]; overlapping impacts keep the larger drop. Legs are left at full gain unless
//!   `legs` is set, so the stance survives the hit.
//! - **Losing balance** ([`LoseBalanceParams`]): when the COM stays more than `margin_m` outside
//!   the support polygon (or the character has no support and its COM falls faster than
//!   `fall_speed_m_s`) for `window_s`, the run cuts its assists and the balance term, lowers
//!   the servos' stiffness toward `limp_gain` of it over `limp_s` (the damping stays, so the
//!   body comes to rest), and reports it; once the pelvis is down it reports the fall.
//!   A lost run stays limp, unless it has a get-up clip
//!   ([`crate::track::TrackRun::set_get_up`]): then it plays it from where it lies,
//!   kinematically, and stands again with its controllers back.
//! - **Events** ([`Event`]): impact, lose balance, fallen, recovered, got up, limbs switched
//!   on touch, as a list per step ([`crate::track::TrackRun::events`]).

use glam::DVec3;
use sim_core::{BodyId, World};

use crate::Character;
use crate::anatomy::Group;

/// A force on a point of a body for a while.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Push {
    /// The body (plan index of the character).
    pub body: usize,
    /// The point, in the body's frame, m.
    pub point: DVec3,
    /// The force, world frame, N.
    pub force: DVec3,
    /// When it starts, s (simulated time).
    pub start_s: f64,
    /// How long it lasts, s.
    pub duration_s: f64,
}

impl Push {
    /// Whether the push acts at time `t`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.start_s && t < self.start_s + self.duration_s
    }
}

/// A prop: a free ball in the character's world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PropDef {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Radius, m.
    pub radius_m: f64,
}

/// Where parked props wait: far from the character, resting on the ground, m.
pub const PARK_X_M: f64 = 1000.0;

/// Impact detection parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactParams {
    /// Time constant of the impulse window, s.
    pub window_s: f64,
    /// Impulse over the window that makes an impact, N·s.
    pub threshold_ns: f64,
}

impl Default for ImpactParams {
    /// A 50 ms window; 1.5 N·s (a 1 kg ball stopped from 1.5 m/s, or a 150 N shove for 10 ms).
    fn default() -> ImpactParams {
        ImpactParams {
            window_s: 0.05,
            threshold_ns: 1.5,
        }
    }
}

/// How a scheduled gain returns to full.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Curve {
    /// Straight back over the recovery time.
    Linear,
    /// `1 − e^(−5u)` (95 % back at three fifths of the time), exactly full at the end.
    Exponential,
    /// `3u² − 2u³`: slow, fast, slow.
    Smoothstep,
}

impl Curve {
    /// How far back the gain is at `u` of the recovery time (0 at the hit, 1 at the end).
    pub fn at(self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        match self {
            Curve::Linear => u,
            Curve::Exponential => {
                if u >= 1.0 {
                    1.0
                } else {
                    (1.0 - (-5.0 * u).exp()) / (1.0 - (-5.0f64).exp())
                }
            }
            Curve::Smoothstep => u * u * (3.0 - 2.0 * u),
        }
    }
}

/// Gain scheduler parameters, edited live by the viewer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SchedulerParams {
    /// Lowest gain left on a hit body, as a fraction of its tracking gain.
    pub min_gain: f64,
    /// Impulse that drops the hit body's gain all the way to `min_gain`, N·s; a body `k`
    /// links away needs `full_drop_ns / falloff^k`.
    pub full_drop_ns: f64,
    /// Share of the impulse's effect passed on per link away from the hit body.
    pub falloff: f64,
    /// Time for a dropped gain to return to full, s.
    pub recovery_s: f64,
    /// How it returns.
    pub curve: Curve,
    /// Whether the legs are scheduled too (off: they keep their gains, so the stance holds).
    pub legs: bool,
}

impl Default for SchedulerParams {
    /// Down to 5 % on a hit of 2 N·s (a 1 kg ball at 2 m/s), 0.7 of that effect per link,
    /// back in 0.6 s along a smoothstep; legs left alone. A 1 kg ball at 8 m/s on the head
    /// spreads the drop down the neck and the spine, so the trunk gives: it tilts more than
    /// twice as far as with the scheduler off
    /// (`puppetry scenario impact --mass 1 --speed 8 --target head [--scheduler off]`).
    fn default() -> SchedulerParams {
        SchedulerParams {
            min_gain: 0.05,
            full_drop_ns: 2.0,
            falloff: 0.7,
            recovery_s: 0.6,
            curve: Curve::Smoothstep,
            legs: false,
        }
    }
}

impl SchedulerParams {
    /// A guarded body: the full drop takes 8 N·s and halves per link, so a punch softens the
    /// body it lands on and its neighbours while the trunk keeps its pose (the boxers'
    /// setting, [`crate::boxing::BoxingOptions`]). Minimum gain, recovery and curve as
    /// [`SchedulerParams::default`].
    pub fn guarded() -> SchedulerParams {
        SchedulerParams {
            full_drop_ns: 8.0,
            falloff: 0.5,
            ..SchedulerParams::default()
        }
    }
}

/// When a character counts as having lost its balance, and what then.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoseBalanceParams {
    /// The COM this far outside the support polygon is beyond recovery, m.
    pub margin_m: f64,
    /// Without any support, a COM falling faster than this is beyond recovery, m/s.
    pub fall_speed_m_s: f64,
    /// How long the condition must hold, s.
    pub window_s: f64,
    /// Stiffness fraction the body goes limp to (the damping is kept).
    pub limp_gain: f64,
    /// Time over which the gains drop to `limp_gain`, s.
    pub limp_s: f64,
}

impl Default for LoseBalanceParams {
    /// 25 cm outside the support for 0.2 s (or falling at 0.8 m/s with no support); limp to
    /// 5 % of the stiffness over 0.3 s. At 10 % a 1500 N push from the right, which throws
    /// the body over, could land it on its feet, and it stood there for a second before it
    /// fell again (`BENCHMARKS.md`).
    fn default() -> LoseBalanceParams {
        LoseBalanceParams {
            margin_m: 0.25,
            fall_speed_m_s: 0.8,
            window_s: 0.2,
            limp_gain: 0.05,
            limp_s: 0.3,
        }
    }
}

/// Reaction parameters of a run (all on by default but the scheduler).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ReactionParams {
    /// Impact detection.
    pub impacts: ImpactParams,
    /// The gain scheduler; `None` leaves the gains alone on impacts.
    pub scheduler: Option<SchedulerParams>,
    /// Losing balance; `None` never gives up.
    pub lose_balance: Option<LoseBalanceParams>,
}

/// Something that happened in a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// A body was hit.
    Impact {
        /// Simulated time, s.
        t: f64,
        /// The body hit (plan index).
        body: usize,
        /// Where (world frame, m): the impulse-weighted contact point, or the push point.
        point: DVec3,
        /// Impulse over the window, N·s.
        impulse_ns: f64,
        /// The other party: a sim-core body (a prop, the ground), or `None` for a push.
        other: Option<BodyId>,
    },
    /// The character is beyond recovery: assists cut, gains going limp.
    LoseBalance {
        /// Simulated time, s.
        t: f64,
    },
    /// The character is down.
    Fallen {
        /// Simulated time, s.
        t: f64,
    },
    /// Every scheduled gain is back to full after impacts (never after losing the balance).
    Recovered {
        /// Simulated time, s.
        t: f64,
    },
    /// The health check tripped after a step and the character was reset to the reference
    /// ([`crate::track::TrackOptions::health`]).
    HealthReset {
        /// Simulated time (after the step), s.
        t: f64,
        /// What was wrong.
        issue: sim_core::HealthIssue,
        /// Whether the reset switched the servos from explicit to stable PD.
        stable_pd: bool,
    },
    /// A limb played from the mocap until touched ([`crate::track::TrackRun::kinematic_until_touched`])
    /// was touched and is simulated from now on.
    LimbDynamic {
        /// Simulated time (after the step), s.
        t: f64,
        /// The limb's root (plan index).
        body: usize,
    },
    /// Such a limb has settled (untouched for its settling time) and blends back onto the
    /// mocap.
    LimbKinematic {
        /// Simulated time (after the step), s.
        t: f64,
        /// The limb's root (plan index).
        body: usize,
    },
    /// A fallen character played its get-up clip and stands again
    /// ([`crate::track::TrackRun::set_get_up`]).
    GotUp {
        /// Simulated time, s.
        t: f64,
    },
    /// A prop broke the health check (non-finite, or far too fast) and was parked.
    PropParked {
        /// Simulated time (after the step), s.
        t: f64,
        /// Which prop.
        prop: usize,
        /// What was wrong.
        issue: sim_core::HealthIssue,
    },
}

impl Event {
    /// A short name: `impact`, `lose_balance`, `fallen`, `recovered`, `health_reset`,
    /// `limb_dynamic`, `limb_kinematic`, `got_up`, `prop_parked`.
    pub fn name(&self) -> &'static str {
        match self {
            Event::Impact { .. } => "impact",
            Event::LoseBalance { .. } => "lose_balance",
            Event::Fallen { .. } => "fallen",
            Event::Recovered { .. } => "recovered",
            Event::HealthReset { .. } => "health_reset",
            Event::LimbDynamic { .. } => "limb_dynamic",
            Event::LimbKinematic { .. } => "limb_kinematic",
            Event::GotUp { .. } => "got_up",
            Event::PropParked { .. } => "prop_parked",
        }
    }

    /// When it happened, s.
    pub fn time(&self) -> f64 {
        match *self {
            Event::Impact { t, .. }
            | Event::LoseBalance { t }
            | Event::Fallen { t }
            | Event::Recovered { t }
            | Event::HealthReset { t, .. }
            | Event::LimbDynamic { t, .. }
            | Event::LimbKinematic { t, .. }
            | Event::GotUp { t }
            | Event::PropParked { t, .. } => t,
        }
    }
}

/// Per-body impulse windows and the scheduler's drops (sized once).
#[derive(Clone, Debug)]
pub struct Reactions {
    /// Per body: impulse over the window, N·s.
    pub impulse: Vec<f64>,
    /// Per body: the scheduler's gain multiplier of the last step (1 = full).
    pub scale: Vec<f64>,
    /// Whether the character has lost its balance (it stays so).
    pub lost: bool,
    /// When it lost it, s.
    pub lost_at: Option<f64>,
    /// Whether the fall has been reported.
    pub fallen: bool,
    armed: Vec<bool>,
    /// Per body: (drop at the start of its recovery, time since).
    drop: Vec<(f64, f64)>,
    /// Per body: impulse-weighted contact point sum and the other party of the largest touch.
    point: Vec<DVec3>,
    other: Vec<Option<BodyId>>,
    /// Tree distance between plan bodies (links), row-major.
    links: Vec<u8>,
    beyond_s: f64,
    recovering: bool,
}

impl Reactions {
    /// Reactions for `character`.
    pub fn new(character: &Character) -> Reactions {
        let n = character.body_count();
        // Tree distances by walking both bodies up to their common ancestor.
        let depth = |mut b: usize| {
            let mut d = 0;
            while let Some(p) = character.plan.bodies[b].parent {
                b = p;
                d += 1;
            }
            d
        };
        let depths: Vec<usize> = (0..n).map(depth).collect();
        let mut links = vec![0u8; n * n];
        for a in 0..n {
            for b in 0..n {
                let (mut x, mut y, mut d) = (a, b, 0usize);
                while x != y {
                    if depths[x] >= depths[y] {
                        x = character.plan.bodies[x].parent.unwrap_or(x);
                    } else {
                        y = character.plan.bodies[y].parent.unwrap_or(y);
                    }
                    d += 1;
                    if d > 2 * n {
                        break;
                    }
                }
                links[a * n + b] = d.min(255) as u8;
            }
        }
        Reactions {
            impulse: vec![0.0; n],
            scale: vec![1.0; n],
            lost: false,
            lost_at: None,
            fallen: false,
            armed: vec![true; n],
            drop: vec![(0.0, f64::INFINITY); n],
            point: vec![DVec3::ZERO; n],
            other: vec![None; n],
            links,
            beyond_s: 0.0,
            recovering: false,
        }
    }

    /// Accumulates this step's contact and push impulses, emits impact events into `events`,
    /// and advances the scheduler. `world` holds the last step's contacts; `pushes` are the
    /// pushes that act in this step; `feet` are the plan indices of the feet (their ground
    /// contacts are standing, not impacts).
    #[allow(clippy::too_many_arguments)]
    pub fn update_impacts(
        &mut self,
        world: &World,
        character: &Character,
        pushes: &[Push],
        feet: [Option<usize>; 2],
        params: &ReactionParams,
        t: f64,
        dt: f64,
        events: &mut Vec<Event>,
    ) {
        let n = character.body_count();
        let keep = if params.impacts.window_s > 0.0 {
            (-dt / params.impacts.window_s).exp()
        } else {
            0.0
        };
        for b in 0..n {
            self.impulse[b] *= keep;
            self.point[b] *= keep;
        }
        let is_foot = |b: usize| feet.contains(&Some(b));
        for c in world.contacts() {
            for (body, other) in [(c.body_a, c.body_b), (c.body_b, c.body_a)] {
                let Some(b) = character.plan_index(body) else {
                    continue;
                };
                if character.plan_index(other).is_some() {
                    continue; // self-contact
                }
                if other == BodyId::WORLD && is_foot(b) {
                    continue;
                }
                let j = c.force.length() * dt;
                self.impulse[b] += j;
                self.point[b] += j * c.point;
                self.other[b] = Some(other);
            }
        }
        for p in pushes.iter().filter(|p| p.active(t) && p.body < n) {
            let j = p.force.length() * dt;
            let x = world.world_from_body(character.body_id(p.body));
            self.impulse[p.body] += j;
            self.point[p.body] += j * x.transform_point(p.point);
            self.other[p.body] = None;
        }
        for b in 0..n {
            let j = self.impulse[b];
            if self.armed[b] && j > params.impacts.threshold_ns {
                self.armed[b] = false;
                events.push(Event::Impact {
                    t,
                    body: b,
                    point: self.point[b] / j.max(1e-12),
                    impulse_ns: j,
                    other: self.other[b],
                });
                if let Some(s) = &params.scheduler {
                    self.schedule(character, b, j, s);
                }
            } else if !self.armed[b] && j < 0.5 * params.impacts.threshold_ns {
                self.armed[b] = true;
            } else if !self.armed[b]
                && let Some(s) = &params.scheduler
            {
                // The impulse of an impact still building up (a ball being stopped) deepens
                // its drop.
                self.schedule(character, b, j, s);
            }
        }
        // Recovery of the scheduled drops.
        let mut any = false;
        for b in 0..n {
            let (d0, since) = &mut self.drop[b];
            *since += dt;
            let (recovery, curve) = params
                .scheduler
                .map_or((0.0, Curve::Linear), |s| (s.recovery_s, s.curve));
            let back = if recovery > 0.0 {
                curve.at(*since / recovery)
            } else {
                1.0
            };
            let drop = *d0 * (1.0 - back);
            any |= drop > 1e-6;
            self.scale[b] = 1.0 - drop;
        }
        // A character that lost its balance does not recover (it falls and stays down), so
        // its gains coming back report nothing.
        if self.recovering && !any && !self.lost {
            events.push(Event::Recovered { t });
        }
        self.recovering = any;
    }

    /// Drops the gains around body `b` for an impact of impulse `j` (N·s).
    fn schedule(&mut self, character: &Character, b: usize, j: f64, s: &SchedulerParams) {
        let n = character.body_count();
        let depth = 1.0 - s.min_gain.clamp(0.0, 1.0);
        let strength = j / s.full_drop_ns.max(1e-9);
        for k in 0..n {
            if !s.legs && character.plan.bodies[k].part.group() == Group::Legs {
                continue;
            }
            let links = i32::from(self.links[b * n + k]);
            let dk = depth * (strength * s.falloff.clamp(0.0, 1.0).powi(links)).min(1.0);
            // The current drop of body k, to keep the larger of the two.
            let (d0, since) = self.drop[k];
            let now = d0 * (1.0 - s.curve.at(since / s.recovery_s.max(1e-9)));
            if dk > now {
                self.drop[k] = (dk, 0.0);
            }
        }
    }

    /// Checks whether the character is beyond recovery from its COM `margin` to the support
    /// polygon (m; −∞ without contacts) and its COM velocity, or because it is already `down`
    /// (a fall seen before the COM test tripped: a hard push topples faster than the
    /// window); on losing it, emits the event. Returns the stiffness multiplier of going limp
    /// (1 until lost).
    #[allow(clippy::too_many_arguments)]
    pub fn update_balance(
        &mut self,
        params: &LoseBalanceParams,
        margin: f64,
        com_velocity: DVec3,
        down: bool,
        t: f64,
        dt: f64,
        events: &mut Vec<Event>,
    ) -> f64 {
        if !self.lost {
            let unsupported = margin == f64::NEG_INFINITY;
            let beyond = if unsupported {
                com_velocity.y < -params.fall_speed_m_s
            } else {
                margin < -params.margin_m
            };
            self.beyond_s = if beyond { self.beyond_s + dt } else { 0.0 };
            if self.beyond_s >= params.window_s || down {
                self.lost = true;
                self.lost_at = Some(t);
                events.push(Event::LoseBalance { t });
            }
        }
        match self.lost_at {
            Some(t0) => {
                let u = if params.limp_s > 0.0 {
                    ((t - t0) / params.limp_s).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                1.0 - u * (1.0 - params.limp_gain.clamp(0.0, 1.0))
            }
            None => 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_start_at_zero_end_at_one_and_rise() {
        for c in [Curve::Linear, Curve::Exponential, Curve::Smoothstep] {
            assert_eq!(c.at(0.0), 0.0, "{c:?}");
            assert!((c.at(1.0) - 1.0).abs() < 1e-12, "{c:?}");
            assert_eq!(c.at(2.0), c.at(1.0));
            let mut last = 0.0;
            for i in 1..=10 {
                let v = c.at(f64::from(i) / 10.0);
                assert!(v >= last, "{c:?}");
                last = v;
            }
        }
        assert!(Curve::Exponential.at(0.6) > 0.94);
        assert!((Curve::Smoothstep.at(0.5) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn a_push_acts_only_during_its_window() {
        let p = Push {
            body: 0,
            point: DVec3::ZERO,
            force: DVec3::X,
            start_s: 2.0,
            duration_s: 0.2,
        };
        assert!(!p.active(1.999) && p.active(2.0) && p.active(2.199) && !p.active(2.2));
    }
}
