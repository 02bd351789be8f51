//! COM shift: balance by moving the stance legs' targets, for servos too stiff to be pushed.
//!
//! With stance gains ([`crate::stance_gains`]) a stance leg's servo holds the body above it
//! with a stiffness of `k'·I_body` (hundreds of kN·m/rad at the ankle). The balance term's
//! torques ([`crate::balance`]) then only deflect the joints by `τ/k`, a fraction of a
//! millimetre at the COM: the servos, not the torques, decide where the body is. So the
//! balance also moves the servos' targets, the way a person shifts their weight: the COM error
//! `e = c̄ − c` (horizontal) is integrated into a COM shift `s`,
//!
//! `ṡ = k_i e`, `|s + k_p e| ≤ max_shift_m`,
//!
//! and every stance leg's targets are offset by the joint motion `Δq` that, with its foot held,
//! moves the COM by `d = s + k_p e` without turning the pelvis: the damped least-squares
//! solution of
//!
//! `J_ω Δq = 0`, `J_xz Δq = −d`,
//!
//! where `J_ω` is the world angular part of the foot's Jacobian over the leg's joints and `J_xz`
//! the horizontal rows of the point Jacobian of the foot at the COM (the pelvis moves by minus
//! the foot's motion relative to it, see [`crate::balance`]). Both legs get the same pelvis
//! motion, so in double stance they agree. The offsets reach the servos on the next step
//! through [`crate::tracking::Tracker::target_offset`]. The shift integrates only in double
//! stance (standing, shifting weight); in single stance or flight, where the mocap's own
//! motion carries the COM beyond the support, it decays.

use glam::DVec3;
use sim_core::{BodyId, World, jacobian::for_each_twist_column};

use crate::Character;
use crate::support::Support;

/// Parameters of the COM shift.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComShiftParams {
    /// Integral gain on the COM error, 1/s.
    pub integral_per_s: f64,
    /// Proportional share of the COM error added to the shift (dimensionless).
    pub proportional: f64,
    /// Largest COM shift, m.
    pub max_shift_m: f64,
    /// Damping of the least-squares solve, m (of COM motion per unit joint motion).
    pub damping_m: f64,
    /// Rate at which the shift decays without a stance foot, 1/s.
    pub decay_per_s: f64,
}

impl Default for ComShiftParams {
    /// The shift closes a steady COM error with a 0.5 s time constant, adds a fifth of the
    /// error at once, and stays within 8 cm.
    fn default() -> ComShiftParams {
        ComShiftParams {
            integral_per_s: 2.0,
            proportional: 0.2,
            max_shift_m: 0.08,
            damping_m: 0.05,
            decay_per_s: 4.0,
        }
    }
}

/// Rows of the least-squares system: pelvis rotation (3) and horizontal COM motion (2).
const ROWS: usize = 5;

/// The COM shift's state and scratch space (sized once; [`ComShift::update`] allocates
/// nothing).
#[derive(Clone, Debug)]
pub struct ComShift {
    /// The integrated COM shift, world frame (horizontal), m.
    pub shift: DVec3,
    /// The COM motion asked of the stance legs in the last step, m.
    pub commanded: DVec3,
    /// Joint target offsets on the stance legs; a leg's rows are the foot's angular velocity
    /// and the horizontal velocity of the COM point moving with the foot.
    legs: LegOffsets<ROWS>,
}

impl ComShift {
    /// A COM shift for `character` in worlds of `world`'s model.
    pub fn new(world: &World, character: &Character) -> ComShift {
        ComShift {
            shift: DVec3::ZERO,
            commanded: DVec3::ZERO,
            legs: LegOffsets::new(world, character),
        }
    }

    /// Joint target offsets of the last update (`nv`).
    pub fn offset(&self) -> &[f64] {
        self.legs.offset()
    }

    /// Integrates the COM error `error` (m, horizontal components used) over the step `dt`
    /// and recomputes the stance legs' target offsets at the current pose, for the feet in
    /// stance in `support`.
    pub fn update(
        &mut self,
        world: &World,
        support: &Support,
        params: &ComShiftParams,
        error: DVec3,
        dt: f64,
    ) {
        let e = DVec3::new(error.x, 0.0, error.z);
        // Shift the weight while standing on both feet; in single stance or flight (a step,
        // a kick) the motion is dynamic and the shift fades.
        let stance = support.stance[0] && support.stance[1];
        if !e.is_finite() || !stance {
            self.shift *= (1.0 - params.decay_per_s * dt).clamp(0.0, 1.0);
        } else {
            self.shift += params.integral_per_s * dt * e;
        }
        let max = params.max_shift_m.max(0.0);
        self.shift = self.shift.clamp_length_max(max);
        let p = if e.is_finite() {
            params.proportional * e
        } else {
            DVec3::ZERO
        };
        self.commanded = (self.shift + p).clamp_length_max(max);
        self.legs.clear();
        if !stance || self.commanded == DVec3::ZERO {
            return;
        }
        let com = support.bodies.com(world);
        let b = [0.0, 0.0, 0.0, -self.commanded.x, -self.commanded.z];
        for side in 0..2 {
            let (Some(foot), true) = (support.feet[side], support.stance[side]) else {
                continue;
            };
            self.legs.add(
                world,
                (foot, com),
                |w, p| [w.x, w.y, w.z, p.x, p.z],
                b,
                params.damping_m,
            );
        }
    }
}

/// Joint target offsets on a character's legs, each leg's from a damped least-squares solve
/// (sized once; nothing allocates after [`LegOffsets::new`]). The COM shift, the stabilizer
/// ([`crate::stabilizer`]) and the swing-foot clearance ([`crate::clearance`]) each keep one;
/// `R` is the number of rows a solve has.
#[derive(Clone, Debug)]
pub(crate) struct LegOffsets<const R: usize> {
    /// Joint target offsets (`nv`, velocity coordinates): nonzero on the legs only.
    offset: Vec<f64>,
    /// The character's root body (the legs end below it).
    root: BodyId,
    /// Scratch for one leg: each of its columns' velocity index and its rows.
    columns: Vec<usize>,
    rows: Vec<[f64; R]>,
}

impl<const R: usize> LegOffsets<R> {
    /// Zero offsets for `character` in worlds of `world`'s model.
    pub(crate) fn new(world: &World, character: &Character) -> LegOffsets<R> {
        let nv = world.model().nv();
        LegOffsets {
            offset: vec![0.0; nv],
            root: character.body_id(0),
            columns: Vec::with_capacity(nv),
            rows: Vec::with_capacity(nv),
        }
    }

    /// The offsets (`nv`).
    pub(crate) fn offset(&self) -> &[f64] {
        &self.offset
    }

    /// The offsets, to change in place (`nv`).
    pub(crate) fn offset_mut(&mut self) -> &mut [f64] {
        &mut self.offset
    }

    /// Zeroes the offsets.
    pub(crate) fn clear(&mut self) {
        self.offset.iter_mut().for_each(|x| *x = 0.0);
        // A clone copies lengths, not capacities: make sure the scratch never grows mid-run.
        // (`reserve` counts from the length, and a solve leaves its columns behind.)
        let nv = self.offset.len();
        self.columns.reserve(nv.saturating_sub(self.columns.len()));
        self.rows.reserve(nv.saturating_sub(self.rows.len()));
    }

    /// Adds a leg's joint motion for a wish: over the degrees of freedom from `foot` up to
    /// (not including) the root, each column is `row(w, p)` of the foot's angular velocity
    /// `w` and the point `at`'s velocity `p` per unit joint rate (world frame, relative to the
    /// root), and the joint motion whose rows come closest to `b`
    /// ([`damped_least_squares`] with `damping`) is added to the offsets. `false` when the
    /// solve fails (nothing is added).
    pub(crate) fn add(
        &mut self,
        world: &World,
        (foot, at): (BodyId, DVec3),
        row: impl Fn(DVec3, DVec3) -> [f64; R],
        b: [f64; R],
        damping: f64,
    ) -> bool {
        let (columns, rows) = (&mut self.columns, &mut self.rows);
        columns.clear();
        rows.clear();
        let (model, ws) = (world.model(), world.workspace());
        for_each_twist_column(model, ws, foot, self.root, at, |c, w, p| {
            columns.push(c);
            rows.push(row(w, p));
        });
        let Some(y) = damped_least_squares(rows, b, damping) else {
            return false;
        };
        for (&k, r) in columns.iter().zip(rows.iter()) {
            self.offset[k] += (0..R).map(|i| r[i] * y[i]).sum::<f64>();
        }
        true
    }
}

/// Damped least squares over the columns of a matrix: with `A` the `R × n` matrix whose
/// columns are `columns`, the `y` of `(A Aᵀ + λ² I) y = b` with `λ = damping`, so that
/// `Δq = Aᵀ y` is the smallest joint motion with `A Δq ≈ b`; `None` when the system is not
/// positive definite (or not finite).
pub(crate) fn damped_least_squares<const R: usize>(
    columns: &[[f64; R]],
    b: [f64; R],
    damping: f64,
) -> Option<[f64; R]> {
    let mut m = [[0.0; R]; R];
    for col in columns {
        for i in 0..R {
            for k in 0..=i {
                m[i][k] += col[i] * col[k];
            }
        }
    }
    for i in 0..R {
        m[i][i] += damping * damping;
        for k in 0..i {
            m[k][i] = m[i][k];
        }
    }
    solve_spd(m, b)
}

/// Solves the symmetric positive definite system `m x = b` by Cholesky; `None` if it is not
/// positive definite (or not finite).
fn solve_spd<const ROWS: usize>(m: [[f64; ROWS]; ROWS], b: [f64; ROWS]) -> Option<[f64; ROWS]> {
    let mut l = [[0.0; ROWS]; ROWS];
    for i in 0..ROWS {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = m[i][i] - s;
                if !(d > 0.0 && d.is_finite()) {
                    return None;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (m[i][j] - s) / l[j][j];
            }
        }
    }
    let mut y = [0.0; ROWS];
    for i in 0..ROWS {
        y[i] = (b[i] - (0..i).map(|k| l[i][k] * y[k]).sum::<f64>()) / l[i][i];
    }
    let mut x = [0.0; ROWS];
    for i in (0..ROWS).rev() {
        x[i] = (y[i] - (i + 1..ROWS).map(|k| l[k][i] * x[k]).sum::<f64>()) / l[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::balance::BalanceParams;
    use crate::hand_of_god::HandOfGodParams;
    use crate::test_skeletons::idle_run;
    use crate::track::{Mode, TrackOptions};

    #[test]
    fn the_shift_takes_over_from_the_hand_of_god_on_a_standing_clip() {
        let assist = |shift: Option<ComShiftParams>| {
            let mut run = idle_run(TrackOptions {
                mode: Mode::Full,
                // The shift alone: the stabilizer, which also moves the stance legs'
                // targets, is off.
                balance: Some(BalanceParams {
                    shift,
                    stabilizer: None,
                    ..BalanceParams::default()
                }),
                // Ungated: the whole force the COM error asks for, which the shift lowers.
                hand_of_god: Some(HandOfGodParams {
                    gate: None,
                    ..HandOfGodParams::default()
                }),
                ..TrackOptions::default()
            });
            run.run_for(Some(5.0), |_| {});
            let m = run.metrics();
            let moved = run
                .balance
                .as_ref()
                .map_or(0.0, |b| b.shift.commanded.length());
            eprintln!(
                "shift {}: fell {:?}, hand of God mean {:.1} N, joint RMS {:.2}°, shift {moved:.4} m",
                shift.is_some(),
                m.fall_time_s,
                m.assist_mean_n,
                m.joint_rms_deg
            );
            assert!(!m.fell && !m.non_finite, "{m:?}");
            (m.assist_mean_n, moved)
        };
        let (without, none) = assist(None);
        let (with, moved) = assist(Some(ComShiftParams::default()));
        assert_eq!(none, 0.0);
        assert!(moved > 0.0 && moved <= ComShiftParams::default().max_shift_m);
        assert!(
            with < 0.7 * without,
            "{with} N with the shift vs {without} N without"
        );
    }

    #[test]
    fn cholesky_solves_a_small_spd_system() {
        let mut m = [[0.0; ROWS]; ROWS];
        for (i, row) in m.iter_mut().enumerate() {
            for (k, x) in row.iter_mut().enumerate() {
                *x = if i == k { 4.0 + i as f64 } else { 0.5 };
            }
        }
        let x_true = [1.0, -2.0, 0.5, 3.0, -1.0];
        let mut b = [0.0; ROWS];
        for i in 0..ROWS {
            b[i] = (0..ROWS).map(|k| m[i][k] * x_true[k]).sum();
        }
        let x = solve_spd(m, b).expect("positive definite");
        for i in 0..ROWS {
            assert!((x[i] - x_true[i]).abs() < 1e-12, "{x:?}");
        }
        let mut bad = m;
        bad[2][2] = -1.0;
        assert!(solve_spd(bad, b).is_none());
    }
}
