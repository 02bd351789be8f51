//! The table-tennis scenario: a character at the near end of a regulation table
//! ([`table`]), a paddle fixed to its right hand ([`paddle`]), a ball served from the far side
//! every [`TableTennisOptions::interval_s`] toward a seeded point within reach ([`ball`]), and
//! a swing built for each ball by the action editor ([`swing`]): the forehand or backhand
//! examples interpolated by the ball's height, time-warped so the hit comes when the ball is
//! predicted to be there, the IK offset taking the paddle's face to it, the face turned toward
//! the commanded third of the far half. The character plays upper body (the legs and the root
//! follow the clips; arms, trunk and head are simulated with their servos), so the paddle meets
//! the ball only as well as the simulated arm tracks its reference.
//!
//! Counting, per serve (the window from its launch to the next):
//! - a **hit** is a contact, reported by sim-core, between the ball and the paddle's shape
//!   (the ball touching the hand's own shape or any other body is not a hit);
//! - a **return** is a hit whose ball next touches the table top on the far half (the net
//!   touched on the way does not spoil it; anything else first, the floor or the near half,
//!   does);
//! - a return **in the commanded third** lands (that first touch) in the third of the far
//!   half's width that [`TableTennisOptions::aim`] names, as the player sees it;
//! - the **paddle miss** is the closest the ball's centre came to the paddle face's centre
//!   (the IK target point) before the ball touched the paddle or passed the player.
//!
//! The viewer drives it frame by frame: [`TableTennis::new`], [`TableTennis::step`],
//! [`TableTennis::run`] (its `world` holds every shape: floor, table, net, legs, the
//! character with its paddle, the ball), [`TableTennis::report`]. Two players sharing a volley
//! are [`volley::Volley`] (`new`, `step`, `duel().world()`, `report`).

pub mod ball;
pub mod footwork;
pub mod paddle;
pub mod rebound;
pub mod report;
pub mod swing;
pub mod table;
pub mod volley;

use glam::DVec3;
use mocap::{Clip, Skeleton};
use sim_core::{BodyId, ShapeKind};

use crate::clip_keys::ClipKeys;
use crate::rng::SplitMix64;
use crate::scenery::Scenery;
use crate::state_machine::{MachineBuilder, Play, StateId, Trigger};
use crate::track::{Mode, TrackOptions, TrackRun};
use ball::{Predictor, Sample, ServeRange};
use rebound::Rebound;
pub use report::{ServeRecord, TableTennisReport};
use swing::{Calibration, Swings};
use table::{NET_SHAPE, TOP_SHAPE, Table, Third};

pub use table::Third as Aim;

/// Settings of a table-tennis session.
#[derive(Clone, Debug, PartialEq)]
pub struct TableTennisOptions {
    /// Simulated time, s.
    pub seconds: f64,
    /// Seed of the serves.
    pub seed: u64,
    /// Simulation step, s.
    pub dt: f64,
    /// Where the returns are sent.
    pub aim: Third,
    /// Time between serves, s (a swing and its way back to ready take about 1.3 s).
    pub interval_s: f64,
    /// When the first serve leaves, s (the ready stance settles first).
    pub first_serve_s: f64,
    /// Where serves go.
    pub serves: ServeRange,
    /// World z of the table's near end line, m (the player stands at z = 0).
    pub table_near_z_m: f64,
    /// The reference swing is started this much early, s: the simulated arm lags its
    /// reference.
    pub lead_s: f64,
    /// Whether the player calibrates its swings from its own hits ([`swing::Calibration`]):
    /// off, every swing is planned for a paddle that follows its reference exactly.
    pub learn: bool,
    /// A swing example (its skeleton, which must have the shipped table-tennis skeleton's
    /// joints, the clip, and its paddle keys) that replaces the shipped forehands and
    /// backhands; `None` uses those.
    pub swing: Option<(Skeleton, Clip, ClipKeys)>,
}

impl Default for TableTennisOptions {
    /// 101 s (50 serves, one every 2 s from 1 s), seed 1, 1 ms, aimed at the centre; the
    /// table's near end 0.55 m in front of the player; meeting points 0.95–1.2 m high, 0.25–
    /// 0.5 m to the right (forehand) or 0–0.2 m to the left (backhand), 0.28–0.34 m in front.
    fn default() -> TableTennisOptions {
        TableTennisOptions {
            seconds: 101.0,
            seed: 1,
            dt: 1e-3,
            aim: Third::Centre,
            interval_s: 2.0,
            first_serve_s: 1.0,
            serves: ServeRange {
                forehand: (DVec3::new(-0.50, 0.98, 0.28), DVec3::new(-0.30, 1.18, 0.32)),
                backhand: (DVec3::new(0.02, 0.98, 0.26), DVec3::new(0.20, 1.18, 0.30)),
                speed_m_s: (3.5, 4.5),
                bounce_m: (0.45, 0.9),
                launch_behind_m: 0.2,
                launch_height_m: (0.85, 1.6),
            },
            table_near_z_m: 0.55,
            lead_s: 0.0,
            learn: true,
            swing: None,
        }
    }
}

/// Why a session could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum TableTennisError {
    /// An option out of range.
    #[error("{0}")]
    Options(String),
    /// The swings could not be set up.
    #[error(transparent)]
    Swing(#[from] swing::SwingError),
    /// The run could not be built.
    #[error(transparent)]
    Track(#[from] crate::track::TrackError),
    /// The machine could not be built.
    #[error(transparent)]
    Machine(#[from] crate::state_machine::MachineError),
    /// The ball predictor could not be built (a bug).
    #[error(transparent)]
    Predictor(#[from] ball::PredictorError),
}

/// A table-tennis player's run options at step `dt` (s) beside `table`: upper body simulated,
/// the ball as its prop, the table as scenery and the paddle held in the right hand; no gain
/// scheduler (the ball's touches are not blows). Shared by one player and the volley.
pub(crate) fn player_options(table: &Table, dt: f64) -> TrackOptions {
    let mut track = TrackOptions {
        mode: Mode::UpperBody,
        dt,
        props: vec![ball::prop()],
        scenery: Scenery {
            statics: table.shapes(),
            held: vec![paddle::held()],
            prop_surface: Some(ball::surface()),
        },
        ..TrackOptions::default()
    };
    track.reactions.scheduler = None;
    track
}

/// A table-tennis session in progress.
#[derive(Clone)]
pub struct TableTennis {
    run: TrackRun,
    options: TableTennisOptions,
    table: Table,
    swings: Swings,
    predictor: Predictor,
    rng: SplitMix64,
    ready: StateId,
    swing_state: StateId,
    /// The pending swing's curve and start time, s.
    pending: Option<(mocap::MotionCurve, f64)>,
    flight: Vec<Sample>,
    /// Every serve, the one in play last.
    log: Vec<ServeRecord>,
    /// Whether the ball touched the paddle in the last step.
    on_paddle: bool,
    /// The ball's velocity after the last step, m/s.
    ball_before: DVec3,
    /// Forehand's and backhand's calibration, learnt from the hits.
    calibration: [Calibration; 2],
    next_serve_s: f64,
    /// Model indices of the ball's, the paddle's, the table top's and the net's shapes.
    ball_shape: usize,
    paddle_shape: usize,
    top_shape: usize,
    net_shape: usize,
    ball_body: BodyId,
    swings_started: u32,
}

/// The swing machine's command.
const SWING: &str = "swing";
/// Each hit moves its side's calibration this share of the way to what it showed.
const LEARN_WEIGHT: f64 = 0.3;
/// Returns are aimed this far into the far half (0 at the net, 1 at the end line).
const AIM_DEPTH: f64 = 0.55;
/// A ball this far behind the player's root (world z, m) has passed it.
const PAST_Z_M: f64 = -0.3;

impl TableTennis {
    /// Sets the player up in its ready stance at the near end of the table.
    pub fn new(options: &TableTennisOptions) -> Result<TableTennis, TableTennisError> {
        let bad = |m: String| Err(TableTennisError::Options(m));
        if !(options.seconds.is_finite() && options.seconds >= 0.0) {
            return bad(format!(
                "the session's length must be a non-negative number of seconds, got {}",
                options.seconds
            ));
        }
        if !(options.interval_s.is_finite() && options.interval_s >= 1.0) {
            return bad(format!(
                "the time between serves must be at least 1 s, got {}",
                options.interval_s
            ));
        }
        if !(options.dt.is_finite() && options.dt > 0.0 && options.dt <= 2e-3) {
            return bad(format!(
                "the step must be positive and at most 2 ms (the ball's spring), got {}",
                options.dt
            ));
        }
        if !(options.lead_s.is_finite() && options.first_serve_s.is_finite()) {
            return bad("the lead and the first serve's time must be finite".into());
        }
        let table = Table {
            near_z_m: options.table_near_z_m,
        };
        let track = player_options(&table, options.dt);
        let statics = track.scenery.statics.clone();
        let custom = options.swing.as_ref().map(|(s, c, k)| (s, c, *k));
        let swings = Swings::new(&track.smoothing, custom)?;
        let mut run = TrackRun::new(&swings.skeleton, &swings.ready, track)?;
        let mut b = MachineBuilder::new();
        let ready = b.state("ready", run.fit_clip(&swings.ready)?, Play::Loop);
        let swing_state = b.state("swing", run.fit_clip(&swings.ready)?, Play::Once);
        b.transition(ready, swing_state, Trigger::Command(SWING.into()), 0.1);
        b.transition(swing_state, ready, Trigger::EndOfClip, 0.2);
        run.play(b.build(ready)?)?;
        let model = run.world.model();
        let ball_body = run.prop_body(0).unwrap_or(BodyId::WORLD);
        let ball_shape = model
            .shapes()
            .iter()
            .position(|s| s.body == ball_body)
            .unwrap_or(usize::MAX);
        let paddle_shape = run.held_shape(0).unwrap_or(usize::MAX);
        // The statics follow the ground plane (shape 0), in order.
        let (top_shape, net_shape) = (1 + TOP_SHAPE, 1 + NET_SHAPE);
        debug_assert!(matches!(
            model.shapes()[top_shape].kind,
            ShapeKind::Box { .. }
        ));
        let predictor = Predictor::new(&statics, TOP_SHAPE)?;
        Ok(TableTennis {
            run,
            table,
            swings,
            predictor,
            rng: SplitMix64::new(options.seed),
            ready,
            swing_state,
            pending: None,
            flight: Vec::new(),
            log: Vec::new(),
            on_paddle: false,
            ball_before: DVec3::ZERO,
            calibration: [Calibration::default(); 2],
            next_serve_s: options.first_serve_s,
            ball_shape,
            paddle_shape,
            top_shape,
            net_shape,
            ball_body,
            swings_started: 0,
            options: options.clone(),
        })
    }

    /// The player's run: its `world` holds every shape (for drawing) and the ball.
    pub fn run(&self) -> &TrackRun {
        &self.run
    }

    /// The player's run, mutable (the viewer's gains and pokes).
    pub fn run_mut(&mut self) -> &mut TrackRun {
        &mut self.run
    }

    /// The session's settings (its `dt` is the step a viewer's accumulator should use).
    pub fn options(&self) -> &TableTennisOptions {
        &self.options
    }

    /// The table.
    pub fn table(&self) -> &Table {
        &self.table
    }

    /// The ball's sim-core body.
    pub fn ball(&self) -> BodyId {
        self.ball_body
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.run.time()
    }

    /// Whether the session has run its length.
    pub fn finished(&self) -> bool {
        self.time() >= self.options.seconds - 0.5 * self.options.dt
    }

    /// One step: a serve launched when due, the swing started when due, the world stepped,
    /// the ball's contacts counted.
    pub fn step(&mut self) {
        let t = self.time();
        if t >= self.next_serve_s - 0.5 * self.options.dt
            && self.next_serve_s + self.options.interval_s <= self.options.seconds + 1e-9
        {
            self.pending = None;
            self.serve(t);
            self.next_serve_s += self.options.interval_s;
        }
        self.maybe_swing(t);
        self.run.step();
        self.watch_ball();
    }

    /// Launches a serve at time `t` and plans its swing.
    fn serve(&mut self, t: f64) {
        let forehand = self.rng.unit() < 0.5;
        let g = -self.run.world.model().gravity.y;
        let Some(serve) = ball::design(
            &mut self.rng,
            &self.table,
            &self.options.serves,
            forehand,
            g,
        ) else {
            return;
        };
        let dt = self.options.dt;
        self.predictor
            .predict(serve.from, serve.velocity, dt, 1.5, &mut self.flight);
        let [low, _] = self.swings.meets(forehand);
        let meet = ball::crossing(&self.flight, low.z).map(|s| Sample { t: t + s.t, ..s });
        let mut record = ServeRecord {
            launched_s: t,
            forehand,
            meet,
            swing_s: None,
            hit_s: None,
            return_velocity: None,
            landing: None,
            net: false,
            closest_m: f64::INFINITY,
            past: false,
            planned_paddle: None,
            swing_params: None,
            swing_due_s: None,
            at_hit: None,
        };
        if let Some(m) = meet {
            let lift = DVec3::Y * self.run.ground_offset();
            let aim = DVec3::new(
                self.options.aim.centre_x(),
                table::TOP_M + ball::RADIUS_M,
                self.table.net_z() + AIM_DEPTH * 0.5 * table::LENGTH_M,
            );
            let rebound = Rebound {
                restitution: ball::RESTITUTION,
                friction: ball::FRICTION,
                grip: ball::GRIP,
            };
            let side = usize::from(!forehand);
            if let Ok(swing) = self.swings.build(
                forehand,
                m.position - lift,
                m.velocity,
                aim - lift,
                &rebound,
                &self.calibration[side],
                g,
                f64::INFINITY,
            ) && let Ok(curve) = self.run.fit_clip(&swing.clip)
            {
                self.pending = Some((curve, m.t - swing.keys[1] - self.options.lead_s));
                record.planned_paddle = Some((swing.face, swing.paddle_velocity));
                record.swing_params = Some([swing.gamma, swing.alpha, swing.yaw_rad]);
                record.swing_due_s = self.pending.as_ref().map(|p| p.1);
            }
        }
        // A serve that cannot be launched is not counted.
        if self.run.launch(0, serve.from, serve.velocity).is_ok() {
            self.log.push(record);
        } else {
            self.pending = None;
        }
    }

    /// Starts the planned swing when its time has come and the player is ready.
    fn maybe_swing(&mut self, t: f64) {
        if !self.pending.as_ref().is_some_and(|(_, at)| t >= *at) {
            return;
        }
        let Some((curve, _)) = self.pending.take() else {
            return;
        };
        let Some(machine) = self.run.reference.machine_mut() else {
            return;
        };
        if machine.current() != self.ready || machine.in_transition() {
            return;
        }
        if machine.set_curve(self.swing_state, curve).is_ok() && machine.command(SWING) {
            self.swings_started += 1;
            if let Some(r) = self.log.last_mut() {
                r.swing_s = Some(t);
            }
        }
    }

    /// Counts the ball's contacts of the last step and the paddle's miss.
    fn watch_ball(&mut self) {
        let Some(rally) = self.log.last_mut() else {
            return;
        };
        let world = &self.run.world;
        let model = world.model();
        let ball = world.world_from_body(self.ball_body).translation;
        let shape = &model.shapes()[self.paddle_shape];
        let face = world.world_from_body(shape.body) * shape.body_from_shape;
        if rally.hit_s.is_none() && !rally.past {
            rally.closest_m = rally.closest_m.min((ball - face.translation).length());
            if ball.z < PAST_Z_M {
                rally.past = true;
            }
        }
        let t = world.state().t;
        let was_on_paddle = std::mem::take(&mut self.on_paddle);
        for c in world.contacts() {
            let pair = model.pairs()[c.key.pair as usize];
            let (a, b) = (pair.a as usize, pair.b as usize);
            let other = if a == self.ball_shape {
                b
            } else if b == self.ball_shape {
                a
            } else {
                continue;
            };
            if other == self.paddle_shape {
                self.on_paddle = true;
                if rally.hit_s.is_none() && rally.landing.is_none() {
                    rally.hit_s = Some(t);
                    let n = face.rotation * paddle::FOREHAND_NORMAL;
                    let n = if n.z >= 0.0 { n } else { -n };
                    let v_p = world.point_velocity(shape.body, face.translation);
                    rally.at_hit = Some((n, v_p, self.ball_before));
                    if let Some(planned) = rally.planned_paddle
                        && self.options.learn
                    {
                        let side = usize::from(!rally.forehand);
                        self.calibration[side].learn(planned, (n, v_p), LEARN_WEIGHT);
                    }
                }
            } else if rally.hit_s.is_some() && rally.landing.is_none() {
                if other == self.net_shape {
                    rally.net = true;
                } else if model.shapes()[other].body == BodyId::WORLD {
                    rally.landing = Some((c.point, other == self.top_shape));
                }
            }
        }
        let v_ball = world.point_velocity(self.ball_body, ball);
        if was_on_paddle && !self.on_paddle && rally.return_velocity.is_none() {
            rally.return_velocity = Some(v_ball);
        }
        self.ball_before = v_ball;
    }

    /// Every serve so far, the one in play last.
    pub fn serves(&self) -> &[ServeRecord] {
        &self.log
    }

    /// The report so far (the serve in play counts with what it has done).
    pub fn report(&self) -> TableTennisReport {
        let mut r = TableTennisReport::of_serves(&self.log, &self.table, self.options.aim);
        r.seconds = self.time();
        r.swings = self.swings_started;
        let m = self.run.metrics();
        r.health_resets = m.health_resets;
        r.non_finite = m.non_finite;
        r
    }
}

/// Runs a whole session.
pub fn table_tennis(options: &TableTennisOptions) -> Result<TableTennisReport, TableTennisError> {
    let mut session = TableTennis::new(options)?;
    while !session.finished() {
        session.step();
    }
    Ok(session.report())
}
