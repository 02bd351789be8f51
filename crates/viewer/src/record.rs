//! Recording a session and replaying it exactly.
//!
//! A recording keeps a copy of the run where it began and, per simulation step, what the
//! person did to the run before it: the options when they changed (every slider and switch of
//! the panels edits `TrackOptions`), pushes (the push preset and each step of a drag's pull on
//! the character), a drag's force on a prop, balls launched, limbs switched between mocap and
//! physics. The library steps deterministically, so replaying the inputs on the copy repeats
//! the session bit for bit; each recorded step keeps the world's state hash, and the replay
//! checks it step by step.

use control::reactions::Push;
use control::track::{TrackOptions, TrackRun};
use glam::DVec3;
use sim_core::BodyId;

/// One thing done to the run before a step.
#[derive(Clone, Debug, PartialEq)]
pub enum Input {
    /// The options from this step on.
    Options(Box<TrackOptions>),
    /// A push ([`TrackRun::push`]).
    Push(Push),
    /// A force on a body of the world for one step (a prop being dragged), N, at a world
    /// point, m.
    Force {
        /// The body.
        body: BodyId,
        /// The point, world frame.
        point: DVec3,
        /// The force, world frame.
        force: DVec3,
    },
    /// A prop launched ([`TrackRun::launch`]).
    Launch {
        /// The prop.
        prop: usize,
        /// Where, world, m.
        position: DVec3,
        /// Its velocity, m/s.
        velocity: DVec3,
    },
    /// A body's subtree switched ([`TrackRun::set_dynamic`]).
    Dynamic {
        /// The plan body.
        body: usize,
        /// Simulated (true) or played from the mocap.
        on: bool,
    },
}

impl Input {
    /// Does it to `run`; false where the run refused it (it did not when it was recorded).
    pub fn apply(&self, run: &mut TrackRun) -> bool {
        match self {
            Input::Options(o) => {
                run.options = (**o).clone();
                true
            }
            Input::Push(p) => run.push(*p).is_ok(),
            Input::Force { body, point, force } => {
                run.world.apply_force(*body, *point, *force).is_ok()
            }
            Input::Launch {
                prop,
                position,
                velocity,
            } => run.launch(*prop, *position, *velocity).is_ok(),
            Input::Dynamic { body, on } => run.set_dynamic(*body, *on),
        }
    }
}

/// A recorded session.
#[derive(Clone)]
pub struct Recording {
    /// The run as it was when the recording began.
    pub start: TrackRun,
    /// Per step: the inputs before it.
    pub steps: Vec<Vec<Input>>,
    /// Per step: the world's state hash after it.
    pub hashes: Vec<u64>,
    /// The options last recorded (to record only changes).
    options: TrackOptions,
}

impl Recording {
    /// A recording beginning at `run`.
    pub fn new(run: &TrackRun) -> Recording {
        Recording {
            start: run.clone(),
            steps: Vec::new(),
            hashes: Vec::new(),
            options: run.options.clone(),
        }
    }

    /// Records the step about to be taken on `run` with `inputs` (done to it since the last
    /// step); the options are compared with the last recorded and kept when they changed.
    pub fn before_step(&mut self, run: &TrackRun, mut inputs: Vec<Input>) {
        if run.options != self.options {
            self.options = run.options.clone();
            inputs.insert(0, Input::Options(Box::new(self.options.clone())));
        }
        self.steps.push(inputs);
    }

    /// Records the state after the step.
    pub fn after_step(&mut self, run: &TrackRun) {
        self.hashes.push(run.world.state_hash());
    }

    /// Number of steps recorded.
    pub fn len(&self) -> usize {
        self.hashes.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.hashes.is_empty()
    }
}

/// A recording being replayed.
#[derive(Clone)]
pub struct Replay {
    /// The recording.
    pub recording: Recording,
    /// The next step to replay.
    pub next: usize,
    /// Whether every replayed step so far gave the recorded state hash.
    pub exact: bool,
    /// The options in force (user edits during a replay do not reach the run).
    options: TrackOptions,
}

impl Replay {
    /// A replay of `recording` from its start; the run to replay on is a copy of its start.
    pub fn new(recording: Recording) -> (Replay, TrackRun) {
        let run = recording.start.clone();
        let options = run.options.clone();
        (
            Replay {
                recording,
                next: 0,
                exact: true,
                options,
            },
            run,
        )
    }

    /// Whether every step has been replayed.
    pub fn finished(&self) -> bool {
        self.next >= self.recording.len()
    }

    /// Replays the next step on `run`: its inputs, the step, the hash check. Returns false
    /// once finished.
    pub fn step(&mut self, run: &mut TrackRun) -> bool {
        let Some(inputs) = self.recording.steps.get(self.next) else {
            return false;
        };
        run.options = self.options.clone();
        for input in inputs {
            if let Input::Options(o) = input {
                self.options = (**o).clone();
            }
            self.exact &= input.apply(run);
        }
        run.step();
        self.exact &= run.world.state_hash() == self.recording.hashes[self.next];
        self.next += 1;
        true
    }
}
