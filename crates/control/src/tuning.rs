//! The ranges of the live-tunable parameters: one table shared by the viewer's sliders and the
//! stress harness ([`crate::stress`]), which draws its settings from the same ranges a person
//! can reach.

/// A slider's range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// A logarithmic slider's smallest positive value (below it the slider jumps to `min`);
    /// `None` for a linear slider.
    pub smallest_positive: Option<f64>,
}

impl Range {
    const fn linear(min: f64, max: f64) -> Range {
        Range {
            min,
            max,
            smallest_positive: None,
        }
    }

    const fn log(min: f64, smallest_positive: f64, max: f64) -> Range {
        Range {
            min,
            max,
            smallest_positive: Some(smallest_positive),
        }
    }

    /// The value at slider position `u` in [0, 1] (clamped): linear, or logarithmic from the
    /// smallest positive value to `max` with `u = 0` giving `min`.
    pub fn at(&self, u: f64) -> f64 {
        let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
        match self.smallest_positive {
            None => self.min + u * (self.max - self.min),
            Some(_) if u == 0.0 => self.min,
            Some(lo) => (lo.ln() + u * (self.max.ln() - lo.ln())).exp(),
        }
    }

    /// The range as an inclusive Rust range, for sliders.
    pub fn inclusive(&self) -> std::ops::RangeInclusive<f64> {
        self.min..=self.max
    }
}

/// Tracking stiffness per unit inertia `k'`, 1/s² (the default is 5685).
pub const STIFFNESS: Range = Range::log(0.0, 10.0, 20_000.0);
/// Tracking damping per unit inertia `b'`, 1/s (the default is 151).
pub const DAMPING: Range = Range::log(0.0, 1.0, 500.0);
/// The hand of God's force cap, N.
pub const HAND_OF_GOD_CAP_N: Range = Range::linear(0.0, 1000.0);
/// The swing-foot clearance's height, m (the CLI takes the same range).
pub const CLEARANCE_M: Range = Range::linear(0.0, 0.2);
/// The gain scheduler's floor (the gain left at a full drop).
pub const SCHEDULER_MIN_GAIN: Range = Range::linear(0.0, 1.0);
/// The gain scheduler's falloff along the chain.
pub const SCHEDULER_FALLOFF: Range = Range::linear(0.0, 1.0);
/// The gain scheduler's recovery time, s.
pub const SCHEDULER_RECOVERY_S: Range = Range::linear(0.05, 3.0);
/// Stiffness of the viewer's drag spring ([`crate::grab`]), N/m (the default is 2000).
pub const GRAB_STIFFNESS_N_M: Range = Range::log(0.0, 10.0, 20_000.0);
/// Speed of a ball the viewer throws, m/s.
pub const BALL_SPEED_M_S: Range = Range::linear(1.0, 25.0);
/// Force cap of the viewer's drag spring, N (the default is 3000).
pub const GRAB_CAP_N: Range = Range::linear(0.0, 3000.0);
/// Playback speed of the viewer (wall time to simulated time; not a physics parameter).
pub const TIME_SCALE: Range = Range::log(0.05, 0.05, 2.0);
/// A body group's multiplier of the tracking gains ([`crate::tracking::GroupGains`]).
pub const GROUP_GAIN: Range = Range::linear(0.0, 2.0);
/// The simulation step, s (the default is 1 ms; the explicit servos switch to stable PD where
/// they would be unstable).
pub const TIMESTEP_S: Range = Range::log(0.000_25, 0.000_25, 1.0 / 120.0);
/// The balance servo's natural frequency, Hz (the default is 1.5).
pub const BALANCE_FREQUENCY_HZ: Range = Range::linear(0.2, 5.0);
/// The balance servo's damping ratio (the default is 1).
pub const BALANCE_DAMPING_RATIO: Range = Range::linear(0.1, 2.0);
/// The balance force cap, N (the default is 350).
pub const BALANCE_MAX_FORCE_N: Range = Range::linear(0.0, 1000.0);
/// Foot glue stiffness per sole corner, N/m (the default is 20 000).
pub const GLUE_STIFFNESS_N_M: Range = Range::log(0.0, 100.0, 100_000.0);
/// Foot glue damping per sole corner, N·s/m (the default is 150).
pub const GLUE_DAMPING_NS_M: Range = Range::log(0.0, 1.0, 1000.0);
/// Semi-implicit damping of a foot glued flat, N·s/m (the default is 20 000).
pub const GLUE_HOLD_DAMPING_NS_M: Range = Range::log(0.0, 100.0, 200_000.0);
/// Net glue force that releases a foot, N (the default is 2 500).
pub const GLUE_CAP_N: Range = Range::linear(0.0, 5000.0);
/// Marker spring stiffness per unit mass, 1/s² (the default is (2π·10)²).
pub const MARKER_STIFFNESS: Range = Range::log(0.0, 1.0, 20_000.0);
/// Marker spring damping per unit mass, 1/s (the default is 2·2π·10).
pub const MARKER_DAMPING: Range = Range::log(0.0, 0.1, 500.0);
/// Impulse over the detection window that makes an impact, N·s.
pub const IMPACT_THRESHOLD_NS: Range = Range::log(0.0, 0.01, 20.0);
/// Impulse of a full gain drop in the scheduler, N·s (the default is 2).
pub const SCHEDULER_FULL_DROP_NS: Range = Range::log(0.0, 0.01, 50.0);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_map_onto_the_ranges() {
        assert_eq!(STIFFNESS.at(0.0), 0.0);
        assert!((STIFFNESS.at(1.0) - 20_000.0).abs() < 1e-6);
        // Halfway along a logarithmic slider: the geometric mean of its positive ends.
        assert!((STIFFNESS.at(0.5) - (10.0f64 * 20_000.0).sqrt()).abs() < 1e-6);
        assert_eq!(SCHEDULER_RECOVERY_S.at(0.5), 0.05 + 0.5 * 2.95);
        assert_eq!(HAND_OF_GOD_CAP_N.at(f64::NAN), 0.0);
        assert_eq!(DAMPING.at(7.0), DAMPING.at(1.0));
        assert_eq!(TIME_SCALE.inclusive(), 0.05..=2.0);
    }
}
