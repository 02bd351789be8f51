//! Natural cubic smoothing spline on uniform knots — Reinsch (1967), "Smoothing by spline
//! functions", Numer. Math. 10; in the value / second-derivative form of Green & Silverman (1994),
//! *Nonparametric Regression and Generalized Linear Models*, §2.3 (matrices Q and R, eq. 2.4–2.5)
//! and §2.6 (the Reinsch algorithm: one banded Cholesky solve, O(n)).
//!
//! Given samples `y_k` at `t_k = k·h`, the fitted spline `g` minimises
//! `Σ_k (y_k − g(t_k))² + λ ∫ g''(t)² dt`. It is cubic on each `[t_k, t_k+1]`, C², with
//! `g'' = 0` at both ends (natural). It is stored by its values `g_k` and second derivatives
//! `γ_k` at the knots, found from
//!
//! ```text
//! (R + λ QᵀQ) γ = Qᵀ y,      g = y − λ Q γ,
//! ```
//!
//! where `Q` (n × n−2) has columns `(1, −2, 1)/h` and `R` (n−2 × n−2) is tridiagonal with
//! `2h/3` on the diagonal and `h/6` beside it. `R + λ QᵀQ` is symmetric positive definite and
//! pentadiagonal; it depends only on `n`, `h` and `λ`, so one factorisation serves every
//! component of every joint. With `λ = 0` this is the interpolating natural spline (`g = y`).

/// The factorised system `R + λ QᵀQ = L D Lᵀ` for `n` uniform knots `h` apart, and the
/// smoothing parameter `λ` (units of `s³`: squared sample units per `∫ g''² dt`).
#[derive(Clone, Debug)]
pub(crate) struct UniformSmoother {
    n: usize,
    h: f64,
    lambda: f64,
    /// `L[i][i−1]` (unit lower-triangular band), index `i` of the interior system.
    l1: Vec<f64>,
    /// `L[i][i−2]`.
    l2: Vec<f64>,
    /// Diagonal of `D`.
    d: Vec<f64>,
}

impl UniformSmoother {
    /// Factorises the system for `n` knots `h > 0` apart and smoothing `lambda ≥ 0`.
    pub(crate) fn new(n: usize, h: f64, lambda: f64) -> UniformSmoother {
        debug_assert!(h > 0.0 && lambda >= 0.0);
        let m = n.saturating_sub(2);
        // Bands of A = R + λ QᵀQ (constant along each band for uniform knots).
        let a0 = 2.0 * h / 3.0 + lambda * 6.0 / (h * h);
        let a1 = h / 6.0 - lambda * 4.0 / (h * h);
        let a2 = lambda / (h * h);
        let (mut l1, mut l2, mut d) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
        // A[i][i−2] = l2_i D_{i−2};  A[i][i−1] = l1_i D_{i−1} + l2_i D_{i−2} l1_{i−1};
        // A[i][i] = D_i + l1_i² D_{i−1} + l2_i² D_{i−2}.
        for i in 0..m {
            let mut di = a0;
            if i >= 2 {
                l2[i] = a2 / d[i - 2];
                di -= l2[i] * l2[i] * d[i - 2];
            }
            if i >= 1 {
                let coupled = if i >= 2 {
                    l2[i] * d[i - 2] * l1[i - 1]
                } else {
                    0.0
                };
                l1[i] = (a1 - coupled) / d[i - 1];
                di -= l1[i] * l1[i] * d[i - 1];
            }
            d[i] = di;
        }
        UniformSmoother {
            n,
            h,
            lambda,
            l1,
            l2,
            d,
        }
    }

    /// Fits samples `y` (length `n`): writes the spline's knot values into `g` and its second
    /// derivatives into `gamma` (both length `n`; `gamma` is zero at both ends).
    pub(crate) fn fit(&self, y: &[f64], g: &mut [f64], gamma: &mut [f64]) {
        let n = self.n;
        debug_assert!(y.len() == n && g.len() == n && gamma.len() == n);
        gamma.fill(0.0);
        if n < 3 {
            g.copy_from_slice(y);
            return;
        }
        let m = n - 2;
        let h = self.h;
        // Interior unknowns γ_1..γ_{n−2} live in gamma[1..n−1]. Right-hand side Qᵀy, then
        // forward substitution L z = Qᵀy, scaling by D⁻¹, and back substitution Lᵀ x = D⁻¹ z.
        let x = &mut gamma[1..n - 1];
        for i in 0..m {
            let mut z = (y[i] - 2.0 * y[i + 1] + y[i + 2]) / h;
            if i >= 1 {
                z -= self.l1[i] * x[i - 1];
            }
            if i >= 2 {
                z -= self.l2[i] * x[i - 2];
            }
            x[i] = z;
        }
        for i in 0..m {
            x[i] /= self.d[i];
        }
        for i in (0..m).rev() {
            let mut v = x[i];
            if i + 1 < m {
                v -= self.l1[i + 1] * x[i + 1];
            }
            if i + 2 < m {
                v -= self.l2[i + 2] * x[i + 2];
            }
            x[i] = v;
        }
        // g = y − λ Q γ; row k of Q γ is (γ_{k−1} − 2 γ_k + γ_{k+1}) / h over the full γ with
        // zero ends.
        for k in 0..n {
            let left = if k > 0 { gamma[k - 1] } else { 0.0 };
            let right = if k + 1 < n { gamma[k + 1] } else { 0.0 };
            g[k] = y[k] - self.lambda * (left - 2.0 * gamma[k] + right) / h;
        }
    }
}

/// Weights of a cubic segment `[t_k, t_k + h]` at `a = t − t_k`: the spline's value, first and
/// second derivative there are `w[0]·g_k + w[1]·g_k+1 + w[2]·γ_k + w[3]·γ_k+1` with the rows of
/// [`SegmentWeights`] (Green & Silverman 1994, eq. 2.1 rearranged).
#[derive(Clone, Copy, Debug)]
pub(crate) struct SegmentWeights {
    /// Weights giving the value.
    pub(crate) value: [f64; 4],
    /// Weights giving the first derivative (per second).
    pub(crate) first: [f64; 4],
    /// Weights giving the second derivative (per second²).
    pub(crate) second: [f64; 4],
}

impl SegmentWeights {
    /// Weights at offset `a ∈ [0, h]` into a segment of length `h`.
    pub(crate) fn at(a: f64, h: f64) -> SegmentWeights {
        let b = h - a;
        let h2 = h * h;
        let s = 1.0 / (6.0 * h);
        SegmentWeights {
            value: [
                b / h,
                a / h,
                (b * b * b - h2 * b) * s,
                (a * a * a - h2 * a) * s,
            ],
            first: [
                -1.0 / h,
                1.0 / h,
                (h2 - 3.0 * b * b) * s,
                (3.0 * a * a - h2) * s,
            ],
            second: [0.0, 0.0, b / h, a / h],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(g: &[f64], c: &[f64], h: f64, t: f64) -> [f64; 3] {
        let k = ((t / h).floor() as usize).min(g.len() - 2);
        let w = SegmentWeights::at(t - k as f64 * h, h);
        let dot = |w: [f64; 4]| w[0] * g[k] + w[1] * g[k + 1] + w[2] * c[k] + w[3] * c[k + 1];
        [dot(w.value), dot(w.first), dot(w.second)]
    }

    #[test]
    fn interpolating_spline_passes_through_samples_and_is_c2() {
        let n = 50;
        let h = 0.1;
        let y: Vec<f64> = (0..n)
            .map(|k| (k as f64 * 0.37).sin() + 0.1 * k as f64)
            .collect();
        let s = UniformSmoother::new(n, h, 0.0);
        let (mut g, mut c) = (vec![0.0; n], vec![0.0; n]);
        s.fit(&y, &mut g, &mut c);
        for k in 0..n {
            assert!((g[k] - y[k]).abs() < 1e-12);
            let v = eval(&g, &c, h, k as f64 * h);
            assert!((v[0] - y[k]).abs() < 1e-12, "{k}: {v:?} vs {}", y[k]);
        }
        // Continuity of the first and second derivative across every interior knot.
        for k in 1..n - 1 {
            let t = k as f64 * h;
            let left = {
                let w = SegmentWeights::at(h, h);
                let j = k - 1;
                let dot =
                    |w: [f64; 4]| w[0] * g[j] + w[1] * g[j + 1] + w[2] * c[j] + w[3] * c[j + 1];
                [dot(w.first), dot(w.second)]
            };
            let right = eval(&g, &c, h, t);
            assert!((left[0] - right[1]).abs() < 1e-10, "g' jumps at knot {k}");
            assert!((left[1] - right[2]).abs() < 1e-10, "g'' jumps at knot {k}");
        }
        assert_eq!(c[0], 0.0);
        assert_eq!(c[n - 1], 0.0);
    }

    #[test]
    fn smoothing_reproduces_straight_lines_and_flattens_with_large_lambda() {
        // A straight line has ∫g''² = 0, so any λ leaves it unchanged.
        let n = 30;
        let y: Vec<f64> = (0..n).map(|k| 2.0 - 0.5 * k as f64).collect();
        let (mut g, mut c) = (vec![0.0; n], vec![0.0; n]);
        UniformSmoother::new(n, 0.01, 10.0).fit(&y, &mut g, &mut c);
        for k in 0..n {
            assert!((g[k] - y[k]).abs() < 1e-9, "{k}: {} vs {}", g[k], y[k]);
        }
        // A huge λ turns a parabola into its least-squares line.
        let y: Vec<f64> = (0..n).map(|k| (k as f64).powi(2)).collect();
        UniformSmoother::new(n, 1.0, 1e12).fit(&y, &mut g, &mut c);
        let second_diff = g[2] - 2.0 * g[1] + g[0];
        assert!(second_diff.abs() < 1e-3, "{second_diff}");
    }
}
