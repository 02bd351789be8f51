//! The dance scenario: a dance clip tracked full body with balance, its metrics and a trace of
//! the normalised centre of mass ([`crate::com_target`]: `s` across the feet, `p` along them)
//! of the mocap estimate and of the simulation. The project's own phrase (`assets/dance.bvh`,
//! built in: weight shifts on the beat, arm waves, the feet planted) or any clip.

use mocap::{Animation, Clip, Skeleton};

use crate::balance::BalanceParams;
use crate::glue::GlueParams;
use crate::hand_of_god::HandOfGodParams;
use crate::track::{Mode, TrackError, TrackMetrics, TrackOptions, TrackRun};

/// The shipped dance phrase.
pub const DANCE_BVH: &str = include_str!("../../../assets/dance.bvh");

/// The project's dance phrase, 8 s on the idle skeleton.
pub fn dance_phrase() -> Animation {
    // The file ships with the crate and is parsed by the tests: it cannot fail.
    match mocap::parse_bvh(DANCE_BVH, &mocap::BvhOptions::default()) {
        Ok(anim) => anim,
        Err(e) => unreachable!("assets/dance.bvh is valid: {e}"),
    }
}

/// Settings of a dance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DanceOptions {
    /// Simulated seconds (`None`: the clip's length).
    pub seconds: Option<f64>,
    /// Simulation step, s.
    pub dt: f64,
    /// The virtual-actuator balance term.
    pub balance: bool,
    /// The foot glue assist (`None`: no glue); dances want [`GlueParams::weld`].
    pub glue: Option<GlueParams>,
    /// The hand of God assist.
    pub hand_of_god: bool,
    /// Trace samples per second.
    pub trace_hz: f64,
}

impl Default for DanceOptions {
    /// The clip's length at 1 ms, balance on, no assists, a trace at 20 Hz.
    fn default() -> DanceOptions {
        DanceOptions {
            seconds: None,
            dt: 1e-3,
            balance: true,
            glue: None,
            hand_of_god: false,
            trace_hz: 20.0,
        }
    }
}

/// One sample of the trace: time and the normalised COM `(s, p)` of the mocap estimate and of
/// the simulation (`None` without support, or where the feet give no frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComSample {
    /// Simulated time, s.
    pub t: f64,
    /// The mocap's normalised COM.
    pub reference: Option<glam::DVec2>,
    /// The simulation's.
    pub simulated: Option<glam::DVec2>,
    /// Signed distance of the simulated COM inside the support polygon, m (NaN without one).
    pub support_margin_m: f64,
}

/// What a dance did.
#[derive(Clone, Debug, PartialEq)]
pub struct DanceReport {
    /// The tracking metrics.
    pub metrics: TrackMetrics,
    /// The normalised COM trace.
    pub trace: Vec<ComSample>,
}

/// Tracks `clip` on `skeleton` full body with `options`.
pub fn dance(
    skeleton: &Skeleton,
    clip: &Clip,
    options: &DanceOptions,
) -> Result<DanceReport, TrackError> {
    let track = TrackOptions {
        mode: Mode::Full,
        dt: options.dt,
        balance: options.balance.then(BalanceParams::default),
        glue: options.glue,
        hand_of_god: options.hand_of_god.then(HandOfGodParams::default),
        ..TrackOptions::default()
    };
    let mut run = TrackRun::new(skeleton, clip, track)?;
    let seconds = options
        .seconds
        .filter(|s| s.is_finite() && *s >= 0.0)
        .unwrap_or_else(|| run.reference.duration_s());
    let every = if options.trace_hz > 0.0 && options.trace_hz.is_finite() {
        (1.0 / (options.trace_hz * options.dt)).round().max(1.0) as u64
    } else {
        u64::MAX
    };
    let steps = (seconds / options.dt).round() as u64;
    let mut trace = Vec::new();
    for i in 0..steps {
        run.step();
        if i % every == 0 {
            let r = run.last_step();
            trace.push(ComSample {
                t: r.t,
                reference: r.com_reference,
                simulated: r.com_simulated,
                support_margin_m: r.support_margin,
            });
        }
    }
    Ok(DanceReport {
        metrics: run.metrics(),
        trace,
    })
}
