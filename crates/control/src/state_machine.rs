//! A state machine over clips for continuous play: each state plays a clip (looping or once),
//! transitions fire on events (a timer, the end of the clip, a command, an impact, losing
//! balance), and each transition blends from the old clip to the new one over a chosen window.
//!
//! The blend is a slerp per joint (and a lerp of translations) with weight `s(u)`, the quintic
//! smootherstep `6u⁵ − 15u⁴ + 10u³` of `u = (t − t₀)/window`: `s`, `ṡ` and `s̈` are 0 at the
//! start and 1, 0, 0 at the end, so the reference's pose, velocity and acceleration are
//! continuous where a blend begins and ends. The new clip is re-anchored when its transition
//! fires: its root's heading (yaw about Y) and horizontal position at its start are matched to
//! the old clip's at that instant; a looping clip is re-anchored the same way at each cycle, so
//! a clip that travels keeps travelling. The root's horizontal path is blended by velocity:
//! `ṗ = (1 − s) v_a + s v_b`, so the root never moves faster than one of the clips moves it
//! (a lerp of positions adds `ṡ (p_b − p_a)`, which makes a walk blended into a stand step
//! back). By parts, `p = (1 − s) p_a + s p_b + ∫ ṡ (p_a − p_b) dt`; the integral is tabulated
//! when the transition fires ([`ROOT_KNOTS`] knots, corrected trapezoid, cubic Hermite between
//! knots) and the new clip is shifted by its total, so it carries on from where the blend ends. Inside a blend, velocities and accelerations are central
//! differences of the blended pose over [`BLEND_FD_S`]; outside, they are the clip curve's own.
//!
//! Time is the simulation's: [`StateMachine::advance`] fires the transitions due up to `t`
//! (timers and clip ends at their exact times, commands and events when they arrive), and
//! [`StateMachine::evaluate_into`] writes the pose at `t` in [`mocap::Pose`] form, as
//! [`MotionCurve::evaluate_into`] does, so [`crate::reference::Reference`] can play either. No
//! call allocates once built.

use glam::{DQuat, DVec3};
use mocap::{MotionCurve, Pose};

use crate::reactions::Event;

/// A state of a machine (an index into its states).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StateId(pub u32);

impl StateId {
    /// The index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// How a state plays its clip.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Play {
    /// From the start, over and over (re-anchored at each cycle), wrapping from the last frame
    /// to the first: for periodic clips. A clip that is not periodic loops smoothly as a
    /// [`Play::Once`] state with a transition to itself on [`Trigger::EndOfClip`], which blends
    /// its end into its start.
    Loop,
    /// Once, then its last pose held still.
    Once,
}

/// What fires a transition.
#[derive(Clone, Debug, PartialEq)]
pub enum Trigger {
    /// This long after the state was entered, s.
    Timer(f64),
    /// The end of the state's clip (of its first cycle when it loops): the blend starts its
    /// window before the end, so it is over when the clip is.
    EndOfClip,
    /// [`StateMachine::command`] with this name.
    Command(String),
    /// An impact on the character ([`Event::Impact`]).
    Impact,
    /// The character losing balance ([`Event::LoseBalance`]).
    LoseBalance,
}

/// A transition between two states.
#[derive(Clone, Debug, PartialEq)]
pub struct TransitionDef {
    /// The state it leaves.
    pub from: StateId,
    /// The state it enters.
    pub to: StateId,
    /// What fires it.
    pub trigger: Trigger,
    /// Blend window, s (0 cuts).
    pub blend_s: f64,
}

/// Why a machine could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MachineError {
    /// No state was added.
    #[error("a state machine needs at least one state")]
    NoStates,
    /// A state's clip has another joint count than the first state's.
    #[error("state '{state}' has {found} joints, the first state {expected}")]
    Joints {
        /// The state.
        state: String,
        /// Joints of the first state's clip.
        expected: usize,
        /// Joints of this one.
        found: usize,
    },
    /// A transition names a state that does not exist.
    #[error("transition {index} names state {state}, but there are {states} states")]
    UnknownState {
        /// The transition's index, in the order added.
        index: usize,
        /// The index it names.
        state: usize,
        /// How many states there are.
        states: usize,
    },
    /// A state's clip cannot be replaced while it plays ([`StateMachine::set_curve`]).
    #[error("state '{0}' is playing; its clip can be replaced once it is left")]
    Playing(String),
    /// A state asked for (the initial one, or one whose clip is replaced) does not exist.
    #[error("there is no state {state}: there are {states} states")]
    NoSuchState {
        /// The index given.
        state: usize,
        /// How many states there are.
        states: usize,
    },
    /// A blend window or timer that is negative or not finite.
    #[error("transition {index}: {what} must be a finite number of seconds ≥ 0, got {value}")]
    BadTime {
        /// The transition's index.
        index: usize,
        /// `"the blend window"` or `"the timer"`.
        what: &'static str,
        /// The value.
        value: f64,
    },
}

/// Step of the central differences that give velocities and accelerations inside a blend, s.
/// The blended pose is C² and the clip curves are cubic, so the truncation error is about
/// `h²/6` of the third derivative (below 10⁻⁶ rad/s for mocap); the rounding error of the
/// second difference, about `10⁻¹⁶/h²`, stays below 10⁻⁷ rad/s².
pub const BLEND_FD_S: f64 = 1e-4;

/// Knots of the table of the root's path correction over a blend window (see the module docs).
pub const ROOT_KNOTS: usize = 64;

/// Most transitions fired by one [`StateMachine::advance`] (a cycle of zero-length states
/// would otherwise never end).
const MAX_FIRES_PER_ADVANCE: usize = 64;

/// Most commands and events waiting at once; later ones are dropped.
const MAX_PENDING: usize = 16;

/// A rigid motion about the vertical: a yaw and a horizontal shift (root re-anchoring).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Anchor {
    yaw: DQuat,
    shift: DVec3,
}

impl Anchor {
    const IDENTITY: Anchor = Anchor {
        yaw: DQuat::IDENTITY,
        shift: DVec3::ZERO,
    };

    /// The root's heading and horizontal position as an anchor.
    fn of_root(rotation: DQuat, position: DVec3) -> Anchor {
        let mut forward = rotation * DVec3::Z;
        forward.y = 0.0;
        if forward.length_squared() < 1e-12 {
            // The root's Z is vertical: head by its X instead.
            let x = rotation * DVec3::X;
            forward = DVec3::new(-x.z, 0.0, x.x);
        }
        let yaw = DQuat::from_rotation_y(crate::support::heading(forward));
        Anchor {
            yaw,
            shift: DVec3::new(position.x, 0.0, position.z),
        }
    }

    /// `self ∘ other`.
    fn then(self, other: Anchor) -> Anchor {
        Anchor {
            yaw: (self.yaw * other.yaw).normalize(),
            shift: self.yaw * other.shift + self.shift,
        }
    }

    fn inverse(self) -> Anchor {
        let yaw = self.yaw.inverse();
        Anchor {
            yaw,
            shift: -(yaw * self.shift),
        }
    }

    /// `self ∘ self ∘ …` (`k` times).
    fn pow(self, mut k: u64) -> Anchor {
        let (mut out, mut base) = (Anchor::IDENTITY, self);
        while k > 0 {
            if k & 1 == 1 {
                out = out.then(base);
            }
            base = base.then(base);
            k >>= 1;
        }
        out
    }

    /// Moves the root joint (joint 0) of `pose` by the anchor.
    fn apply(self, pose: &mut Pose) {
        if pose.is_empty() {
            return;
        }
        let r = self.yaw;
        pose.rotations[0] = (r * pose.rotations[0]).normalize();
        pose.translations[0] = r * pose.translations[0] + self.shift;
        pose.angular_velocities[0] = r * pose.angular_velocities[0];
        pose.angular_accelerations[0] = r * pose.angular_accelerations[0];
        pose.linear_velocities[0] = r * pose.linear_velocities[0];
        pose.linear_accelerations[0] = r * pose.linear_accelerations[0];
    }
}

#[derive(Clone, Debug)]
struct State {
    name: String,
    curve: MotionCurve,
    play: Play,
    /// Looping: the anchor from one cycle's start to the next's (the clip's travel per cycle).
    cycle: Anchor,
}

/// One state being played: which, since when, and anchored where.
#[derive(Clone, Copy, Debug)]
struct Segment {
    state: StateId,
    start_t: f64,
    anchor: Anchor,
}

#[derive(Clone, Copy, Debug)]
struct Blend {
    from: Segment,
    start_t: f64,
    window_s: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Pending {
    /// A command: the index of a transition it fires (of the state current when it came).
    Command {
        transition: usize,
        t: f64,
    },
    Impact {
        t: f64,
    },
    LoseBalance {
        t: f64,
    },
}

/// The correction `I(t) = ∫ ṡ (p_a − p_b) dt` of the root's horizontal path over the running
/// blend, tabulated at [`ROOT_KNOTS`] + 1 knots.
#[derive(Clone, Debug)]
struct RootPath {
    /// Per knot: `I` (m) and its rate `ṡ (p_a − p_b)` (m/s), horizontal.
    table: [[DVec3; 2]; ROOT_KNOTS + 1],
    /// `I` at the end of the blend, m (the shift given to the new clip).
    total: DVec3,
}

impl RootPath {
    const ZERO: RootPath = RootPath {
        table: [[DVec3::ZERO; 2]; ROOT_KNOTS + 1],
        total: DVec3::ZERO,
    };

    /// `I` at `u ∈ [0, 1]` of a blend of `window` seconds.
    fn at(&self, u: f64, window: f64) -> DVec3 {
        let x = (u.clamp(0.0, 1.0) * ROOT_KNOTS as f64).min(ROOT_KNOTS as f64);
        let k = (x.floor() as usize).min(ROOT_KNOTS - 1);
        let th = x - k as f64;
        let h = window / ROOT_KNOTS as f64;
        let ([i0, f0], [i1, f1]) = (self.table[k], self.table[k + 1]);
        let (th2, th3) = (th * th, th * th * th);
        (2.0 * th3 - 3.0 * th2 + 1.0) * i0
            + (th3 - 2.0 * th2 + th) * h * f0
            + (3.0 * th2 - 2.0 * th3) * i1
            + (th3 - th2) * h * f1
    }
}

/// The horizontal part of `v`.
fn horizontal(v: DVec3) -> DVec3 {
    DVec3::new(v.x, 0.0, v.z)
}

/// Builds a [`StateMachine`]: states, then transitions between them.
#[derive(Clone, Debug, Default)]
pub struct MachineBuilder {
    states: Vec<State>,
    transitions: Vec<TransitionDef>,
}

/// Looping: the anchor from one cycle's start to the next's (the clip's travel per cycle).
fn cycle_anchor(curve: &MotionCurve, play: Play) -> Anchor {
    if play != Play::Loop {
        return Anchor::IDENTITY;
    }
    let (a, b) = (curve.evaluate(0.0), curve.evaluate(curve.duration_s()));
    match (a.rotations.first(), b.rotations.first()) {
        (Some(&ra), Some(&rb)) => Anchor::of_root(rb, b.translations[0])
            .then(Anchor::of_root(ra, a.translations[0]).inverse()),
        _ => Anchor::IDENTITY,
    }
}

impl MachineBuilder {
    /// An empty machine.
    pub fn new() -> MachineBuilder {
        MachineBuilder::default()
    }

    /// Adds a state playing `curve`.
    pub fn state(&mut self, name: &str, curve: MotionCurve, play: Play) -> StateId {
        let cycle = cycle_anchor(&curve, play);
        self.states.push(State {
            name: name.to_string(),
            curve,
            play,
            cycle,
        });
        StateId((self.states.len() - 1) as u32)
    }

    /// Adds a transition from `from` to `to` on `trigger`, blending over `blend_s` seconds.
    pub fn transition(&mut self, from: StateId, to: StateId, trigger: Trigger, blend_s: f64) {
        self.transitions.push(TransitionDef {
            from,
            to,
            trigger,
            blend_s,
        });
    }

    /// The machine, starting in `initial` at time 0 (see [`StateMachine::restart`]).
    pub fn build(self, initial: StateId) -> Result<StateMachine, MachineError> {
        let first = self.states.first().ok_or(MachineError::NoStates)?;
        let joints = first.curve.num_joints();
        if let Some(s) = self.states.iter().find(|s| s.curve.num_joints() != joints) {
            return Err(MachineError::Joints {
                state: s.name.clone(),
                expected: joints,
                found: s.curve.num_joints(),
            });
        }
        let n = self.states.len();
        let unknown = |index: usize, state: StateId| MachineError::UnknownState {
            index,
            state: state.index(),
            states: n,
        };
        if initial.index() >= n {
            return Err(MachineError::NoSuchState {
                state: initial.index(),
                states: n,
            });
        }
        for (index, tr) in self.transitions.iter().enumerate() {
            for s in [tr.from, tr.to] {
                if s.index() >= n {
                    return Err(unknown(index, s));
                }
            }
            let bad = |what, value: f64| MachineError::BadTime { index, what, value };
            if !(tr.blend_s.is_finite() && tr.blend_s >= 0.0) {
                return Err(bad("the blend window", tr.blend_s));
            }
            if let Trigger::Timer(s) = tr.trigger
                && !(s.is_finite() && s >= 0.0)
            {
                return Err(bad("the timer", s));
            }
        }
        let pose = Pose::new(joints);
        Ok(StateMachine {
            states: self.states,
            transitions: self.transitions,
            current: Segment {
                state: initial,
                start_t: 0.0,
                anchor: Anchor::IDENTITY,
            },
            blend: None,
            pending: Vec::with_capacity(MAX_PENDING),
            last_t: 0.0,
            ground_offset: 0.0,
            fired: 0,
            root_path: Box::new(RootPath::ZERO),
            scratch: [pose.clone(), pose.clone(), pose.clone(), pose],
        })
    }
}

/// Clips chained by transitions (see the module docs). Build one with [`MachineBuilder`].
#[derive(Clone, Debug)]
pub struct StateMachine {
    states: Vec<State>,
    transitions: Vec<TransitionDef>,
    current: Segment,
    blend: Option<Blend>,
    pending: Vec<Pending>,
    last_t: f64,
    ground_offset: f64,
    fired: u64,
    /// The root path correction of the running blend.
    root_path: Box<RootPath>,
    /// Two clips' poses, and the blended pose before and after `t` for the differences.
    scratch: [Pose; 4],
}

/// Quintic smootherstep on `[0, 1]`, clamped outside.
fn smootherstep(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (u * (6.0 * u - 15.0) + 10.0)
}

impl StateMachine {
    /// Joints per pose.
    pub fn num_joints(&self) -> usize {
        self.scratch[0].len()
    }

    /// The state being played (the one blended into during a transition).
    pub fn current(&self) -> StateId {
        self.current.state
    }

    /// The name of state `id` (empty for an id of another machine).
    pub fn state_name(&self, id: StateId) -> &str {
        self.states.get(id.index()).map_or("", |s| s.name.as_str())
    }

    /// The state called `name`.
    pub fn find(&self, name: &str) -> Option<StateId> {
        self.states
            .iter()
            .position(|s| s.name == name)
            .map(|i| StateId(i as u32))
    }

    /// When the current state was entered (its transition fired), s.
    pub fn entered_at(&self) -> f64 {
        self.current.start_t
    }

    /// Whether a transition's blend is running at the last advanced time.
    pub fn in_transition(&self) -> bool {
        self.blend
            .is_some_and(|b| self.last_t < b.start_t + b.window_s)
    }

    /// Transitions fired so far.
    pub fn transitions_fired(&self) -> u64 {
        self.fired
    }

    /// The transitions, in the order added.
    pub fn transitions(&self) -> &[TransitionDef] {
        &self.transitions
    }

    /// Replaces the clip of `state` (an action edited on the fly, [`crate::action`]): takes
    /// effect the next time the state is entered. Refused for the state being played or
    /// blended from, an unknown state, or a clip with another joint count.
    pub fn set_curve(&mut self, state: StateId, curve: MotionCurve) -> Result<(), MachineError> {
        let n = self.states.len();
        let Some(s) = self.states.get(state.index()) else {
            return Err(MachineError::NoSuchState {
                state: state.index(),
                states: n,
            });
        };
        if curve.num_joints() != self.num_joints() {
            return Err(MachineError::Joints {
                state: s.name.clone(),
                expected: self.num_joints(),
                found: curve.num_joints(),
            });
        }
        let blending_from = self.blend.is_some_and(|b| b.from.state == state);
        if self.current.state == state || blending_from {
            return Err(MachineError::Playing(s.name.clone()));
        }
        let play = s.play;
        self.states[state.index()].cycle = cycle_anchor(&curve, play);
        self.states[state.index()].curve = curve;
        Ok(())
    }

    /// Raises every clip's root by `y` metres (a tracking run's ground offset).
    pub fn set_ground_offset(&mut self, y: f64) {
        if y.is_finite() {
            self.ground_offset = y;
        }
    }

    /// Starts over in state `initial` at time `t`, anchored as its clip is, nothing pending.
    pub fn restart(&mut self, initial: StateId, t: f64) {
        let state = if initial.index() < self.states.len() {
            initial
        } else {
            self.current.state
        };
        let t = if t.is_finite() { t } else { 0.0 };
        self.current = Segment {
            state,
            start_t: t,
            anchor: Anchor::IDENTITY,
        };
        self.blend = None;
        self.pending.clear();
        self.last_t = t;
    }

    /// [`StateMachine::restart`], with the clip's root at its start turned and moved on the
    /// ground to the heading and horizontal position of a root at `rotation`, `position`
    /// (the clip's frame, before the ground offset): a clip started where a character lies.
    pub fn restart_at_root(&mut self, initial: StateId, t: f64, rotation: DQuat, position: DVec3) {
        self.restart(initial, t);
        let start = &mut self.scratch[1];
        self.states[self.current.state.index()]
            .curve
            .evaluate_into(0.0, start);
        if !start.is_empty() && rotation.is_finite() && position.is_finite() {
            self.current.anchor = Anchor::of_root(rotation, position)
                .then(Anchor::of_root(start.rotations[0], start.translations[0]).inverse());
        }
    }

    /// Asks for the transition of the current state whose trigger is `Command(name)`; it fires
    /// at the next [`StateMachine::advance`] (after the running blend, if any). Returns false,
    /// and does nothing, when the current state has no such transition or too many requests
    /// wait.
    pub fn command(&mut self, name: &str) -> bool {
        let found = self.transitions.iter().position(|tr| {
            tr.from == self.current.state && matches!(&tr.trigger, Trigger::Command(c) if c == name)
        });
        match found {
            Some(transition) if self.pending.len() < MAX_PENDING => {
                self.pending.push(Pending::Command {
                    transition,
                    t: self.last_t,
                });
                true
            }
            _ => false,
        }
    }

    /// Passes a tracking run's events (impacts, losing balance) to the transitions waiting for
    /// them; events the current state has no transition for are ignored.
    pub fn notify(&mut self, events: &[Event]) {
        for e in events {
            let (trigger, pending) = match *e {
                Event::Impact { t, .. } => (Trigger::Impact, Pending::Impact { t }),
                Event::LoseBalance { t } => (Trigger::LoseBalance, Pending::LoseBalance { t }),
                _ => continue,
            };
            let wanted = self
                .transitions
                .iter()
                .any(|tr| tr.from == self.current.state && tr.trigger == trigger);
            if wanted && self.pending.len() < MAX_PENDING && !self.pending.contains(&pending) {
                self.pending.push(pending);
            }
        }
    }

    /// Fires the transitions due by time `t`, in time order. Time going backwards (a replay)
    /// fires nothing.
    pub fn advance(&mut self, t: f64) {
        if !t.is_finite() || t < self.last_t {
            return;
        }
        for _ in 0..MAX_FIRES_PER_ADVANCE {
            let Some((index, at, pending)) = self.next_due(t) else {
                break;
            };
            if let Some(p) = pending {
                self.pending.remove(p);
            }
            self.fire(index, at);
        }
        self.last_t = t;
        if self.blend.is_some_and(|b| t >= b.start_t + b.window_s) {
            self.blend = None;
        }
    }

    /// The earliest transition due by `t`: (index, when, the pending entry it uses).
    fn next_due(&self, t: f64) -> Option<(usize, f64, Option<usize>)> {
        let seg = self.current;
        let free_from = self
            .blend
            .map_or(f64::NEG_INFINITY, |b| b.start_t + b.window_s);
        let state = &self.states[seg.state.index()];
        let mut best: Option<(usize, f64, Option<usize>)> = None;
        for (i, tr) in self.transitions.iter().enumerate() {
            if tr.from != seg.state {
                continue;
            }
            // The first waiting request that fires this transition, and when it came.
            let waiting = |fires: &dyn Fn(&Pending) -> bool| {
                self.pending
                    .iter()
                    .enumerate()
                    .find(|(_, p)| fires(p))
                    .map(|(k, p)| match *p {
                        Pending::Command { t, .. }
                        | Pending::Impact { t }
                        | Pending::LoseBalance { t } => (t, Some(k)),
                    })
            };
            let due = match &tr.trigger {
                Trigger::Timer(s) => Some((seg.start_t + s, None)),
                Trigger::EndOfClip => Some((
                    seg.start_t + (state.curve.duration_s() - tr.blend_s).max(0.0),
                    None,
                )),
                Trigger::Command(_) => waiting(
                    &|p| matches!(p, Pending::Command { transition, .. } if *transition == i),
                ),
                Trigger::Impact => waiting(&|p| matches!(p, Pending::Impact { .. })),
                Trigger::LoseBalance => waiting(&|p| matches!(p, Pending::LoseBalance { .. })),
            };
            let Some((at, pending)) = due else {
                continue;
            };
            let at = at.max(free_from).max(seg.start_t);
            if at <= t && best.is_none_or(|(_, b, _)| at < b) {
                best = Some((i, at, pending));
            }
        }
        best
    }

    fn fire(&mut self, index: usize, at: f64) {
        let tr = &self.transitions[index];
        let (to, window) = (tr.to, tr.blend_s);
        // Anchor the new clip's start on where the old one's root is now.
        let [old, new, ..] = &mut self.scratch;
        Self::segment_pose(&self.states, self.current, at, 0.0, old);
        self.states[to.index()].curve.evaluate_into(0.0, new);
        let anchor = if old.is_empty() {
            Anchor::IDENTITY
        } else {
            Anchor::of_root(old.rotations[0], old.translations[0])
                .then(Anchor::of_root(new.rotations[0], new.translations[0]).inverse())
        };
        let from = self.current;
        self.current = Segment {
            state: to,
            start_t: at,
            anchor,
        };
        self.blend = (window > 0.0).then_some(Blend {
            from,
            start_t: at,
            window_s: window,
        });
        if window > 0.0 {
            self.tabulate_root_path(from, at, window);
            self.current.anchor.shift += self.root_path.total;
        }
        self.fired += 1;
        // Requests for the old state's transitions are stale now.
        let transitions = &self.transitions;
        self.pending.retain(|p| match *p {
            Pending::Command { transition, .. } => transitions[transition].from == to,
            Pending::Impact { .. } => transitions
                .iter()
                .any(|tr| tr.from == to && tr.trigger == Trigger::Impact),
            Pending::LoseBalance { .. } => transitions
                .iter()
                .any(|tr| tr.from == to && tr.trigger == Trigger::LoseBalance),
        });
    }

    /// Tabulates `I(t) = ∫ ṡ (p_a − p_b) dt` over a blend from `from` to the current segment
    /// starting at `t0`: the corrected trapezoid rule `I += h/2 (f₀ + f₁) + h²/12 (f₀' − f₁')`
    /// with `f = ṡ (p_a − p_b)` and `f' = s̈ (p_a − p_b) + ṡ (v_a − v_b)`.
    fn tabulate_root_path(&mut self, from: Segment, t0: f64, window: f64) {
        let [a, b, ..] = &mut self.scratch;
        let h = window / ROOT_KNOTS as f64;
        let mut integral = DVec3::ZERO;
        let mut last = (DVec3::ZERO, DVec3::ZERO);
        for k in 0..=ROOT_KNOTS {
            let u = k as f64 / ROOT_KNOTS as f64;
            let tau = t0 + k as f64 * h;
            Self::segment_pose(&self.states, from, tau, 0.0, a);
            Self::segment_pose(&self.states, self.current, tau, 0.0, b);
            let (d, dv) = match (a.translations.first(), b.translations.first()) {
                (Some(&pa), Some(&pb)) => (
                    horizontal(pa - pb),
                    horizontal(a.linear_velocities[0] - b.linear_velocities[0]),
                ),
                _ => (DVec3::ZERO, DVec3::ZERO),
            };
            // Derivatives of the smootherstep in time.
            let sd = 30.0 * u * u * (u - 1.0) * (u - 1.0) / window;
            let sdd = 60.0 * u * (u - 1.0) * (2.0 * u - 1.0) / (window * window);
            let (f, fd) = (sd * d, sdd * d + sd * dv);
            if k > 0 {
                integral += 0.5 * h * (last.0 + f) + h * h / 12.0 * (last.1 - fd);
            }
            self.root_path.table[k] = [integral, f];
            last = (f, fd);
        }
        self.root_path.total = integral;
    }

    /// The pose of one segment at time `t` (anchored, grounded, without the ground offset
    /// when `ground` is 0).
    fn segment_pose(states: &[State], seg: Segment, t: f64, ground: f64, out: &mut Pose) {
        let state = &states[seg.state.index()];
        let duration = state.curve.duration_s();
        let local = t - seg.start_t;
        let (local, anchor) = match state.play {
            Play::Loop if duration > 1e-9 && local > duration => {
                let k = (local / duration).floor();
                let k = if k.is_finite() { k.min(1e15) as u64 } else { 0 };
                let local = (local - k as f64 * duration).clamp(0.0, duration);
                (local, seg.anchor.then(state.cycle.pow(k)))
            }
            _ => (local, seg.anchor),
        };
        state.curve.evaluate_into(local, out);
        anchor.apply(out);
        if let Some(root) = out.translations.first_mut() {
            root.y += ground;
        }
    }

    /// Writes the pose, velocities and accelerations at `t` into `pose` (resized to
    /// [`StateMachine::num_joints`] when it differs), as [`MotionCurve::evaluate_into`] does.
    /// Call [`StateMachine::advance`] first so the transitions due have fired.
    pub fn evaluate_into(&mut self, t: f64, pose: &mut Pose) {
        let n = self.num_joints();
        if pose.len() != n || pose.translations.len() != n {
            *pose = Pose::new(n);
        }
        let t = if t.is_finite() { t } else { self.last_t };
        let blend = self
            .blend
            .filter(|b| t > b.start_t - BLEND_FD_S && t < b.start_t + b.window_s + BLEND_FD_S);
        let Some(blend) = blend else {
            Self::segment_pose(&self.states, self.current, t, self.ground_offset, pose);
            return;
        };
        let h = BLEND_FD_S;
        let cur = self.current;
        let g = self.ground_offset;
        let [a, b, plus, minus] = &mut self.scratch;
        let path = &self.root_path;
        blend_into(&self.states, path, blend, cur, g, t - h, a, b, minus);
        blend_into(&self.states, path, blend, cur, g, t, a, b, pose);
        blend_into(&self.states, path, blend, cur, g, t + h, a, b, plus);
        for j in 0..n {
            let (q0, qp, qm) = (pose.rotations[j], plus.rotations[j], minus.rotations[j]);
            // Parent-frame rates: q(t+h) ≈ exp(h ω) q(t).
            let wp = rotation_vector(qp * q0.inverse()) / h;
            let wm = rotation_vector(q0 * qm.inverse()) / h;
            pose.angular_velocities[j] = 0.5 * (wp + wm);
            pose.angular_accelerations[j] = (wp - wm) / h;
            let (p0, pp, pm) = (
                pose.translations[j],
                plus.translations[j],
                minus.translations[j],
            );
            pose.linear_velocities[j] = (pp - pm) / (2.0 * h);
            pose.linear_accelerations[j] = (pp - 2.0 * p0 + pm) / (h * h);
        }
    }
}

/// The blended pose at `t` from `blend.from` to `current`, without derivatives; `a` and `b` are
/// scratch for the two clips' poses, `path` the root path correction of the blend.
#[allow(clippy::too_many_arguments)]
fn blend_into(
    states: &[State],
    path: &RootPath,
    blend: Blend,
    current: Segment,
    ground: f64,
    t: f64,
    a: &mut Pose,
    b: &mut Pose,
    out: &mut Pose,
) {
    let u = (t - blend.start_t) / blend.window_s;
    let s = smootherstep(u);
    StateMachine::segment_pose(states, blend.from, t, ground, a);
    StateMachine::segment_pose(states, current, t, ground, b);
    for j in 0..out.len() {
        out.rotations[j] = a.rotations[j].slerp(b.rotations[j], s).normalize();
        out.translations[j] = a.translations[j].lerp(b.translations[j], s);
    }
    // The root's horizontal path by velocity: the new clip is already shifted by the total
    // correction, which the blend takes back in proportion to s.
    if let Some(root) = out.translations.first_mut() {
        *root += path.at(u, blend.window_s) - s * path.total;
    }
}

/// The rotation vector of `q` the short way round, rad.
fn rotation_vector(q: DQuat) -> DVec3 {
    let q = if q.w < 0.0 { -q } else { q };
    let v = q.to_scaled_axis();
    if v.is_finite() { v } else { DVec3::ZERO }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_skeletons::from_rows;
    use mocap::{Clip, CurveOptions};

    fn asset(text: &str) -> MotionCurve {
        let anim = mocap::parse_bvh(text, &mocap::BvhOptions::default()).expect("asset parses");
        MotionCurve::fit(&anim.clip, &CurveOptions::default()).expect("fits")
    }

    struct Boxing {
        machine: StateMachine,
        idle: StateId,
        guard: StateId,
        jab: StateId,
        cross: StateId,
        curves: Vec<MotionCurve>,
    }

    /// idle ⇄ guard on commands, guard → jab / cross on commands and back at their ends.
    fn boxing() -> Boxing {
        let curves = vec![
            asset(include_str!("../../../assets/idle.bvh")),
            asset(include_str!("../../../assets/clips/guard.bvh")),
            asset(include_str!("../../../assets/clips/jab.bvh")),
            asset(include_str!("../../../assets/clips/cross.bvh")),
        ];
        let mut b = MachineBuilder::new();
        let idle = b.state("idle", curves[0].clone(), Play::Loop);
        let guard = b.state("guard", curves[1].clone(), Play::Loop);
        let jab = b.state("jab", curves[2].clone(), Play::Once);
        let cross = b.state("cross", curves[3].clone(), Play::Once);
        b.transition(idle, guard, Trigger::Command("fight".into()), 0.5);
        b.transition(guard, idle, Trigger::Command("rest".into()), 0.5);
        b.transition(guard, jab, Trigger::Command("jab".into()), 0.1);
        b.transition(guard, cross, Trigger::Command("cross".into()), 0.1);
        b.transition(jab, guard, Trigger::EndOfClip, 0.2);
        b.transition(cross, guard, Trigger::EndOfClip, 0.2);
        Boxing {
            machine: b.build(idle).expect("builds"),
            idle,
            guard,
            jab,
            cross,
            curves,
        }
    }

    #[test]
    fn bad_machines_are_errors() {
        assert_eq!(
            MachineBuilder::new().build(StateId(0)).err(),
            Some(MachineError::NoStates)
        );
        let idle = asset(include_str!("../../../assets/idle.bvh"));
        let s = from_rows(&[("Hips", "", [0.0, 1.0, 0.0])], 1);
        let one =
            MotionCurve::fit(&Clip::rest(&s, 3, 0.1), &CurveOptions::default()).expect("fits");
        let mut b = MachineBuilder::new();
        let a = b.state("a", idle.clone(), Play::Loop);
        b.state("b", one, Play::Once);
        assert!(matches!(
            b.build(a),
            Err(MachineError::Joints { found: 1, .. })
        ));
        let mut b = MachineBuilder::new();
        let a = b.state("a", idle.clone(), Play::Loop);
        b.transition(a, StateId(3), Trigger::EndOfClip, 0.1);
        assert!(matches!(
            b.build(a),
            Err(MachineError::UnknownState { state: 3, .. })
        ));
        for (trigger, blend) in [
            (Trigger::EndOfClip, -0.1),
            (Trigger::EndOfClip, f64::NAN),
            (Trigger::Timer(f64::INFINITY), 0.1),
        ] {
            let mut b = MachineBuilder::new();
            let a = b.state("a", idle.clone(), Play::Loop);
            b.transition(a, a, trigger, blend);
            assert!(matches!(b.build(a), Err(MachineError::BadTime { .. })));
        }
        let mut b = MachineBuilder::new();
        b.state("a", idle, Play::Loop);
        assert_eq!(
            b.build(StateId(1)).err(),
            Some(MachineError::NoSuchState {
                state: 1,
                states: 1
            })
        );
    }

    #[test]
    fn commands_timers_and_clip_ends_fire_at_their_times() {
        let mut bx = boxing();
        let m = &mut bx.machine;
        let mut pose = Pose::new(m.num_joints());
        let dt = 1e-3;
        let mut t = 0.0;
        let mut step = |m: &mut StateMachine, until: f64| {
            while t < until - 1e-9 {
                t += dt;
                m.advance(t);
                m.evaluate_into(t, &mut pose);
            }
        };
        step(m, 1.0);
        assert!(!m.command("jab"), "idle has no jab");
        assert!(m.command("fight"));
        step(m, 1.1);
        assert_eq!(m.current(), bx.guard);
        assert!((m.entered_at() - 1.0).abs() < 1e-9, "{}", m.entered_at());
        assert!(m.in_transition());
        // A command during the blend waits for it to end (1.5 s).
        assert!(m.command("jab"));
        step(m, 1.499);
        assert_eq!(m.current(), bx.guard);
        step(m, 1.5015);
        assert_eq!(m.current(), bx.jab);
        assert!((m.entered_at() - 1.5).abs() < 1e-9);
        // The jab blends back over its last 0.2 s.
        let back = 1.5 + bx.curves[2].duration_s() - 0.2;
        step(m, back + 0.01);
        assert_eq!(m.current(), bx.guard);
        assert!((m.entered_at() - back).abs() < 1e-9, "{}", m.entered_at());
        assert_eq!(m.transitions_fired(), 3);
        assert!(m.command("cross"));
        step(m, 2.6);
        assert_eq!(m.current(), bx.cross);
        assert_eq!(m.state_name(m.current()), "cross");
        assert_eq!(m.find("idle"), Some(bx.idle));

        // Timers count from entering the state.
        let mut b = MachineBuilder::new();
        let a = b.state("a", bx.curves[0].clone(), Play::Loop);
        let c = b.state("c", bx.curves[1].clone(), Play::Loop);
        b.transition(a, c, Trigger::Timer(0.75), 0.1);
        b.transition(c, a, Trigger::Timer(0.5), 0.0);
        let mut m = b.build(a).expect("builds");
        m.advance(0.7);
        assert_eq!(m.current(), a);
        // One long advance fires both, in order, at their exact times.
        m.advance(1.3);
        assert_eq!(m.current(), a);
        assert!((m.entered_at() - 1.25).abs() < 1e-12);
        assert_eq!(m.transitions_fired(), 2);
    }

    #[test]
    fn impacts_and_losing_balance_fire_their_transitions() {
        let bx = boxing();
        let mut b = MachineBuilder::new();
        let guard = b.state("guard", bx.curves[1].clone(), Play::Loop);
        let hit = b.state("hit", bx.curves[0].clone(), Play::Once);
        let down = b.state("down", bx.curves[0].clone(), Play::Once);
        b.transition(guard, hit, Trigger::Impact, 0.05);
        b.transition(hit, down, Trigger::LoseBalance, 0.2);
        let mut m = b.build(guard).expect("builds");
        m.advance(0.5);
        m.notify(&[Event::Fallen { t: 0.5 }, Event::LoseBalance { t: 0.5 }]);
        m.advance(0.6);
        assert_eq!(m.current(), guard, "no transition of guard waits for those");
        m.notify(&[Event::Impact {
            t: 0.6,
            body: 3,
            point: DVec3::ZERO,
            impulse_ns: 5.0,
            other: None,
        }]);
        m.advance(0.601);
        assert_eq!(m.current(), hit);
        assert!((m.entered_at() - 0.6).abs() < 1e-12);
        m.notify(&[Event::LoseBalance { t: 0.7 }]);
        m.advance(0.8);
        assert_eq!(m.current(), down);
        // Time going back fires nothing and does not panic; NaN neither.
        m.advance(0.1);
        m.advance(f64::NAN);
        let mut pose = Pose::new(m.num_joints());
        m.evaluate_into(f64::NAN, &mut pose);
        assert!(pose.rotations.iter().all(|q| q.is_finite()));
    }

    #[test]
    fn a_state_s_clip_is_replaced_only_when_it_is_not_playing() {
        let mut bx = boxing();
        let m = &mut bx.machine;
        let cross = bx.curves[3].clone();
        assert!(matches!(
            m.set_curve(bx.idle, cross.clone()),
            Err(MachineError::Playing(_))
        ));
        m.set_curve(bx.jab, cross.clone())
            .expect("jab is not playing");
        let s = from_rows(&[("Hips", "", [0.0, 1.0, 0.0])], 1);
        let one =
            MotionCurve::fit(&Clip::rest(&s, 3, 0.1), &CurveOptions::default()).expect("fits");
        assert!(matches!(
            m.set_curve(bx.jab, one),
            Err(MachineError::Joints { .. })
        ));
        assert!(m.set_curve(StateId(9), cross.clone()).is_err());
        // The jab state now plays the cross.
        m.advance(0.1);
        assert!(m.command("fight"));
        m.advance(1.0);
        assert!(m.command("jab"));
        m.advance(1.0 + 1e-3);
        assert_eq!(m.current(), bx.jab);
        let mut p = Pose::new(m.num_joints());
        m.advance(1.4);
        m.evaluate_into(1.4, &mut p);
        let want = cross.evaluate(0.4);
        for j in 1..p.len() {
            assert!(
                p.rotations[j].angle_between(want.rotations[j]) < 1e-6,
                "joint {j}"
            );
        }
        // Blended from: refused too.
        m.advance(1.0 + cross.duration_s() - 0.1);
        assert_eq!(m.current(), bx.guard);
        assert!(m.set_curve(bx.jab, cross).is_err());
    }

    /// Largest joint angular speed and largest change of it in one step of `dt`, over `poses`.
    fn speeds(poses: &[Pose]) -> (f64, f64) {
        let mut top: f64 = 0.0;
        let mut jump: f64 = 0.0;
        for (k, p) in poses.iter().enumerate() {
            for j in 0..p.len() {
                top = top.max(p.angular_velocities[j].length());
                if k > 0 {
                    let d = p.angular_velocities[j] - poses[k - 1].angular_velocities[j];
                    jump = jump.max(d.length());
                }
            }
        }
        (top, jump)
    }

    #[test]
    fn transitions_keep_the_reference_velocity_continuous_and_within_the_clips() {
        let mut bx = boxing();
        let dt = 1e-3;
        // The clips' own: every clip alone, sampled at the same step.
        let (mut clip_top, mut clip_jump) = (0.0f64, 0.0f64);
        for c in &bx.curves {
            let poses: Vec<Pose> = (0..=(c.duration_s() / dt) as usize)
                .map(|k| c.evaluate(k as f64 * dt))
                .collect();
            let (top, jump) = speeds(&poses);
            clip_top = clip_top.max(top);
            clip_jump = clip_jump.max(jump);
        }
        // idle → guard → jab → guard → cross → guard → idle.
        let script = [(0.5, "fight"), (1.6, "jab"), (2.8, "cross"), (4.2, "rest")];
        let m = &mut bx.machine;
        let mut poses = Vec::new();
        let mut next = 0;
        let n = (6.0 / dt) as usize;
        for k in 0..=n {
            let t = k as f64 * dt;
            if next < script.len() && t >= script[next].0 {
                assert!(m.command(script[next].1), "{}", script[next].1);
                next += 1;
            }
            m.advance(t);
            let mut p = Pose::new(m.num_joints());
            m.evaluate_into(t, &mut p);
            poses.push(p);
        }
        assert_eq!(m.transitions_fired(), 6);
        assert_eq!(m.current(), bx.idle);
        let (top, jump) = speeds(&poses);
        assert!(
            top <= clip_top,
            "peak {top:.2} rad/s, the clips' {clip_top:.2}"
        );
        // The largest step change is inside a punch, played as the clip is (2 % for the
        // blends' central differences).
        eprintln!(
            "peak {top:.3} rad/s (clips {clip_top:.3}), step change {jump:.4} (clips {clip_jump:.4})"
        );
        assert!(
            jump <= 1.02 * clip_jump,
            "step change {jump:.4} rad/s, the clips' {clip_jump:.4}"
        );
        // The velocities are those of the poses (central differences over two steps), blends
        // included, and so are the root's.
        for k in 1..n {
            let (a, p, b) = (&poses[k - 1], &poses[k], &poses[k + 1]);
            for j in 0..p.len() {
                let w = rotation_vector(b.rotations[j] * a.rotations[j].inverse()) / (2.0 * dt);
                let err = (w - p.angular_velocities[j]).length();
                assert!(
                    err < 0.02 * (1.0 + w.length()),
                    "t {} joint {j}: {w} vs {}",
                    k as f64 * dt,
                    p.angular_velocities[j]
                );
            }
            let v = (b.translations[0] - a.translations[0]) / (2.0 * dt);
            assert!(
                (v - p.linear_velocities[0]).length() < 1e-3,
                "root at {}",
                k as f64 * dt
            );
        }
        let _ = (bx.jab, bx.cross);
    }

    /// A one-bone skeleton whose root walks along +Z at 1 m/s for 1 s (looping), and another
    /// standing still at (5, 1, 5) facing +X.
    fn walker_and_stander() -> (MotionCurve, MotionCurve) {
        let s = from_rows(
            &[
                ("Hips", "", [0.0, 1.0, 0.0]),
                ("Chest", "Hips", [0.0, 0.4, 0.0]),
            ],
            1,
        );
        let frames = 61;
        let mut walk = Clip::rest(&s, frames, 1.0 / 60.0);
        let mut stand = Clip::rest(&s, frames, 1.0 / 60.0);
        for f in 0..frames {
            let t = f as f64 / 60.0;
            walk.translations[f * 2] = DVec3::new(0.0, 1.0, t);
            stand.translations[f * 2] = DVec3::new(5.0, 1.0, 5.0);
            stand.rotations[f * 2] = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2);
        }
        let o = CurveOptions {
            rotation_smoothing: 0.0,
            translation_smoothing: 0.0,
        };
        (
            MotionCurve::fit(&walk, &o).expect("fits"),
            MotionCurve::fit(&stand, &o).expect("fits"),
        )
    }

    #[test]
    fn loops_travel_on_and_transitions_match_root_heading_and_position() {
        let (walk, stand) = walker_and_stander();
        let mut b = MachineBuilder::new();
        let w = b.state("walk", walk, Play::Loop);
        let s = b.state("stand", stand, Play::Once);
        b.transition(w, s, Trigger::Timer(2.5), 0.3);
        let mut m = b.build(w).expect("builds");
        m.set_ground_offset(0.1);
        let mut pose = Pose::new(2);
        let mut last_z = f64::NAN;
        for k in 0..2400 {
            let t = k as f64 * 1e-3;
            m.advance(t);
            m.evaluate_into(t, &mut pose);
            let z = pose.translations[0].z;
            // Across the wraps at 1 s and 2 s the root keeps walking.
            assert!((z - t).abs() < 1e-6, "t {t}: z {z}");
            assert!(
                (pose.linear_velocities[0].z - 1.0).abs() < 1e-3
                    || t < 0.02
                    || t > 0.98 && t < 1.02
            );
            assert!((pose.translations[0].y - 1.1).abs() < 1e-9, "ground offset");
            if k > 0 {
                assert!((z - last_z).abs() < 2e-3);
            }
            last_z = z;
        }
        // Over the blend (2.5–2.8 s) the root slows from the walk's 1 m/s to a stop, never
        // stepping back (a lerp of positions would: the stander is anchored at 2.5 m while the
        // walker walks on); it comes to rest ∫ (1 − s) dt = 0.15 m on, facing the walker's way
        // (+Z), not at (5, 1, 5) facing +X.
        let mut last_v = f64::INFINITY;
        for k in 0..=300 {
            let t = 2.5 + k as f64 * 1e-3;
            m.advance(t);
            m.evaluate_into(t, &mut pose);
            let v = pose.linear_velocities[0];
            assert!(
                v.z >= -1e-5 && v.z <= 1.0 + 1e-5 && v.x.abs() < 1e-6,
                "t {t}: {v}"
            );
            assert!(v.z <= last_v + 1e-5, "t {t}: the root speeds up");
            last_v = v.z;
        }
        m.advance(3.0);
        assert_eq!(m.current(), s);
        m.evaluate_into(3.0, &mut pose);
        let root = pose.translations[0];
        assert!(
            (root - DVec3::new(0.0, 1.1, 2.65)).length() < 1e-6,
            "{root}"
        );
        assert!(pose.linear_velocities[0].length() < 1e-9);
        let facing = pose.rotations[0] * DVec3::Z;
        assert!(facing.dot(DVec3::Z) > 1.0 - 1e-9, "{facing}");
    }
}
