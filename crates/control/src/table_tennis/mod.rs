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
//! character with its paddle, the ball), [`TableTennis::report`].

pub mod ball;
pub mod paddle;
pub mod swing;
pub mod table;

use glam::DVec3;
use mocap::Clip;
use sim_core::{BodyId, ShapeKind};

use crate::clip_keys::ClipKeys;
use crate::rng::SplitMix64;
use crate::scenery::Scenery;
use crate::state_machine::{MachineBuilder, Play, StateId, Trigger};
use crate::track::{Mode, TrackOptions, TrackRun};
use ball::{Predictor, Sample, ServeRange};
use swing::Swings;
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
    /// A swing example (a clip on the shipped table-tennis skeleton with its paddle keys) that
    /// replaces the shipped forehands and backhands; `None` uses those.
    pub swing: Option<(Clip, ClipKeys)>,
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

/// What a session did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TableTennisReport {
    /// Simulated time, s.
    pub seconds: f64,
    /// Serves launched.
    pub serves: u32,
    /// Swings started (a serve whose flight could not be planned gets none).
    pub swings: u32,
    /// Serves the paddle touched.
    pub hits: u32,
    /// Hits that landed on the far half.
    pub returns: u32,
    /// Returns that landed in the commanded third.
    pub in_aimed_third: u32,
    /// Returns per third where they landed: left, centre, right.
    pub landed: [u32; 3],
    /// Hits that touched the net on the way.
    pub net_touches: u32,
    /// Mean over serves of the closest approach of the ball's centre to the paddle face's
    /// centre, m (`None` before the first serve ends).
    pub mean_paddle_miss_m: Option<f64>,
    /// Mean over hits of the hit's time minus the planned one, s (negative: early).
    pub mean_hit_timing_s: Option<f64>,
    /// Health resets of the character.
    pub health_resets: u32,
    /// Whether any state became NaN.
    pub non_finite: bool,
}

impl TableTennisReport {
    /// Share of the returns that landed in the commanded third (`None` without returns).
    pub fn aimed_share(&self) -> Option<f64> {
        (self.returns > 0).then(|| f64::from(self.in_aimed_third) / f64::from(self.returns))
    }
}

/// One serve being played.
#[derive(Clone, Copy, Debug)]
struct Rally {
    /// The predicted meeting (world time, position and velocity), when there is one.
    meet: Option<Sample>,
    /// The swing's start, s, until it is started.
    swing_at: Option<f64>,
    hit_at: Option<f64>,
    /// The ball's first touch after the hit: where, and whether it was the table top.
    landing: Option<(DVec3, bool)>,
    net: bool,
    closest_m: f64,
    /// Whether the ball has passed the player (behind the paddle's reach) before any hit.
    past: bool,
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
    /// The pending swing's curve, set on the machine when it starts.
    pending: Option<mocap::MotionCurve>,
    flight: Vec<Sample>,
    rally: Option<Rally>,
    next_serve_s: f64,
    /// Model indices of the ball's, the paddle's, the table top's and the net's shapes.
    ball_shape: usize,
    paddle_shape: usize,
    top_shape: usize,
    net_shape: usize,
    ball_body: BodyId,
    report: TableTennisReport,
    misses: Vec<f64>,
    timings: Vec<f64>,
}

/// The swing machine's command.
const SWING: &str = "swing";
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
        let statics = table.shapes();
        let mut track = TrackOptions {
            mode: Mode::UpperBody,
            dt: options.dt,
            props: vec![ball::prop()],
            scenery: Scenery {
                statics: statics.clone(),
                held: vec![paddle::held()],
                prop_surface: Some(ball::surface()),
            },
            ..TrackOptions::default()
        };
        // The ball's touches are not blows: no impacts from it.
        track.reactions.scheduler = None;
        let custom = options.swing.as_ref().map(|(c, k)| (c, *k));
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
            rally: None,
            next_serve_s: options.first_serve_s,
            ball_shape,
            paddle_shape,
            top_shape,
            net_shape,
            ball_body,
            report: TableTennisReport::default(),
            misses: Vec::new(),
            timings: Vec::new(),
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
            self.close_rally();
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
        if self.run.launch(0, serve.from, serve.velocity).is_err() {
            return;
        }
        self.report.serves += 1;
        let dt = self.options.dt;
        self.predictor
            .predict(serve.from, serve.velocity, dt, 1.5, &mut self.flight);
        let [low, _] = self.swings.meets(forehand);
        let meet = ball::crossing(&self.flight, low.z).map(|s| Sample { t: t + s.t, ..s });
        let mut rally = Rally {
            meet,
            swing_at: None,
            hit_at: None,
            landing: None,
            net: false,
            closest_m: f64::INFINITY,
            past: false,
        };
        if let Some(m) = meet {
            let lift = DVec3::Y * self.run.ground_offset();
            let aim = DVec3::new(
                self.options.aim.centre_x(),
                table::TOP_M,
                self.table.net_z() + 0.5 * table::LENGTH_M * 0.6,
            );
            if let Ok(swing) = self.swings.build(
                forehand,
                m.position - lift,
                m.velocity,
                aim - lift,
                ball::RESTITUTION,
            ) && let Ok(curve) = self.run.fit_clip(&swing.clip)
            {
                rally.swing_at = Some(m.t - swing.keys[1] - self.options.lead_s);
                self.pending = Some(curve);
            }
        }
        self.rally = Some(rally);
    }

    /// Starts the planned swing when its time has come and the player is ready.
    fn maybe_swing(&mut self, t: f64) {
        let Some(rally) = self.rally.as_mut() else {
            return;
        };
        let Some(at) = rally.swing_at else {
            return;
        };
        if t < at {
            return;
        }
        rally.swing_at = None;
        let Some(curve) = self.pending.take() else {
            return;
        };
        let Some(machine) = self.run.reference.machine_mut() else {
            return;
        };
        if machine.current() != self.ready || machine.in_transition() {
            return;
        }
        if machine.set_curve(self.swing_state, curve).is_ok() && machine.command(SWING) {
            self.report.swings += 1;
        }
    }

    /// Counts the ball's contacts of the last step and the paddle's miss.
    fn watch_ball(&mut self) {
        let Some(rally) = self.rally.as_mut() else {
            return;
        };
        let world = &self.run.world;
        let model = world.model();
        let ball = world.world_from_body(self.ball_body).translation;
        if rally.hit_at.is_none() && !rally.past {
            let shape = &model.shapes()[self.paddle_shape];
            let face = world.world_from_body(shape.body) * shape.body_from_shape;
            rally.closest_m = rally.closest_m.min((ball - face.translation).length());
            if ball.z < PAST_Z_M {
                rally.past = true;
            }
        }
        let t = world.state().t;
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
                if rally.hit_at.is_none() && rally.landing.is_none() {
                    rally.hit_at = Some(t);
                }
            } else if rally.hit_at.is_some() && rally.landing.is_none() {
                if other == self.net_shape {
                    rally.net = true;
                } else if model.shapes()[other].body == BodyId::WORLD {
                    rally.landing = Some((c.point, other == self.top_shape));
                }
            }
        }
    }

    /// Adds the serve being played to the report.
    fn close_rally(&mut self) {
        self.pending = None;
        if let Some(r) = self.rally.take() {
            tally(
                &r,
                &self.table,
                self.options.aim,
                &mut self.report,
                &mut self.misses,
                &mut self.timings,
            );
        }
    }

    /// The report so far (the serve in play counts once it is over or the session ends).
    pub fn report(&self) -> TableTennisReport {
        let mut s = self.clone_light();
        s.close_rally();
        let mut r = s.report;
        r.seconds = self.time();
        let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
        r.mean_paddle_miss_m = mean(&s.misses);
        r.mean_hit_timing_s = mean(&s.timings);
        let m = self.run.metrics();
        r.health_resets = m.health_resets;
        r.non_finite = m.non_finite;
        r
    }

    /// The counting state alone (no world), for closing the rally in play in a report.
    fn clone_light(&self) -> Counts {
        Counts {
            rally: self.rally,
            report: self.report.clone(),
            misses: self.misses.clone(),
            timings: self.timings.clone(),
            table: self.table,
            aim: self.options.aim,
        }
    }
}

/// What [`TableTennis::report`] needs to close the rally in play without touching the session.
struct Counts {
    rally: Option<Rally>,
    report: TableTennisReport,
    misses: Vec<f64>,
    timings: Vec<f64>,
    table: Table,
    aim: Third,
}

impl Counts {
    fn close_rally(&mut self) {
        let Some(r) = self.rally.take() else {
            return;
        };
        tally(
            &r,
            &self.table,
            self.aim,
            &mut self.report,
            &mut self.misses,
            &mut self.timings,
        );
    }
}

/// Adds one finished rally to the counts.
fn tally(
    r: &Rally,
    table: &Table,
    aim: Third,
    report: &mut TableTennisReport,
    misses: &mut Vec<f64>,
    timings: &mut Vec<f64>,
) {
    if r.closest_m.is_finite() {
        misses.push(r.closest_m);
    }
    let Some(hit) = r.hit_at else {
        return;
    };
    report.hits += 1;
    if let Some(m) = r.meet {
        timings.push(hit - m.t);
    }
    if r.net {
        report.net_touches += 1;
    }
    if let Some((p, true)) = r.landing
        && table.on_far_half(p)
    {
        report.returns += 1;
        let third = Third::of_x(p.x);
        if third == aim {
            report.in_aimed_third += 1;
        }
        let k = match third {
            Third::Left => 0,
            Third::Centre => 1,
            Third::Right => 2,
        };
        report.landed[k] += 1;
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
