//! Small dense linear algebra of the marker solve: a least-squares rigid fit — Horn (1987),
//! "Closed-form solution of absolute orientation using unit quaternions" — and a Cholesky solve.

use glam::{DMat3, DQuat, DVec3};

/// The rigid motion `(R, t)` that best maps the first points of `pairs` onto the second in
/// the least-squares sense (Kabsch / Horn); `None` for fewer than three pairs.
pub(super) fn rigid_fit(pairs: &[(DVec3, DVec3)]) -> Option<(DQuat, DVec3)> {
    if pairs.len() < 3 {
        return None;
    }
    let ca = pairs.iter().map(|p| p.0).sum::<DVec3>() / pairs.len() as f64;
    let cb = pairs.iter().map(|p| p.1).sum::<DVec3>() / pairs.len() as f64;
    let mut h = DMat3::ZERO;
    for (a, b) in pairs {
        let (a, b) = (*a - ca, *b - cb);
        h += DMat3::from_cols(b * a.x, b * a.y, b * a.z);
    }
    let r = best_rotation(h);
    Some((r, cb - r * ca))
}

/// The rotation `R` maximising `tr(Rᵀ H)` for `H = Σ b aᵀ`: Horn's unit quaternion, the
/// eigenvector of the largest eigenvalue of a symmetric 4×4 matrix, found by power iteration
/// on that matrix shifted to be positive semi-definite; identity for degenerate input.
fn best_rotation(h: DMat3) -> DQuat {
    let (sxx, sxy, sxz) = (h.x_axis.x, h.y_axis.x, h.z_axis.x);
    let (syx, syy, syz) = (h.x_axis.y, h.y_axis.y, h.z_axis.y);
    let (szx, szy, szz) = (h.x_axis.z, h.y_axis.z, h.z_axis.z);
    // h = Σ b aᵀ, so h[r][c] = Σ b_r a_c; Horn uses S = Σ a bᵀ: S_ij = h[j][i].
    let s = |i: usize, j: usize| -> f64 {
        let m = [[sxx, sxy, sxz], [syx, syy, syz], [szx, szy, szz]];
        m[j][i]
    };
    let n = [
        [
            s(0, 0) + s(1, 1) + s(2, 2),
            s(1, 2) - s(2, 1),
            s(2, 0) - s(0, 2),
            s(0, 1) - s(1, 0),
        ],
        [
            s(1, 2) - s(2, 1),
            s(0, 0) - s(1, 1) - s(2, 2),
            s(0, 1) + s(1, 0),
            s(2, 0) + s(0, 2),
        ],
        [
            s(2, 0) - s(0, 2),
            s(0, 1) + s(1, 0),
            -s(0, 0) + s(1, 1) - s(2, 2),
            s(1, 2) + s(2, 1),
        ],
        [
            s(0, 1) - s(1, 0),
            s(2, 0) + s(0, 2),
            s(1, 2) + s(2, 1),
            -s(0, 0) - s(1, 1) + s(2, 2),
        ],
    ];
    let shift: f64 = n.iter().flatten().map(|x| x.abs()).sum::<f64>() + 1e-12;
    let mut v = [1.0, 0.1, 0.2, 0.3];
    for _ in 0..200 {
        let mut w = [0.0; 4];
        for i in 0..4 {
            w[i] = shift * v[i] + (0..4).map(|j| n[i][j] * v[j]).sum::<f64>();
        }
        let len = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !(len > 0.0 && len.is_finite()) {
            return DQuat::IDENTITY;
        }
        v = w.map(|x| x / len);
    }
    DQuat::from_xyzw(v[1], v[2], v[3], v[0]).normalize()
}

/// Solves `A x = b` for symmetric positive definite `A` (`n × n`, row-major, overwritten by its
/// Cholesky factor). False when `A` is not positive definite.
pub(super) fn cholesky_solve(a: &mut [f64], b: &[f64], x: &mut [f64], n: usize) -> bool {
    if !cholesky_factor(a, n) {
        return false;
    }
    cholesky_substitute(a, b, x, n);
    true
}

/// Overwrites the symmetric `n × n` matrix `a` (row-major) with its lower Cholesky factor `L`
/// (`A = L Lᵀ`; the upper triangle is left as it was). False when `A` is not positive
/// definite.
pub(crate) fn cholesky_factor(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` with the factor `l` of [`cholesky_factor`] (forward, then back
/// substitution).
pub(crate) fn cholesky_substitute(l: &[f64], b: &[f64], x: &mut [f64], n: usize) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = x[i];
        for k in i + 1..n {
            s -= l[k * n + i] * x[k];
        }
        x[i] = s / l[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigid_fit_recovers_a_rotation_and_translation() {
        let r = DQuat::from_euler(glam::EulerRot::YXZ, 2.5, -0.7, 0.3);
        let t = DVec3::new(0.3, -1.0, 2.0);
        let a = [
            DVec3::new(0.1, 0.0, 0.0),
            DVec3::new(0.0, 0.5, 0.2),
            DVec3::new(-0.3, 0.1, 0.4),
            DVec3::new(0.2, -0.2, -0.1),
        ];
        let pairs: Vec<(DVec3, DVec3)> = a.iter().map(|&p| (p, r * p + t)).collect();
        let (r2, t2) = rigid_fit(&pairs).expect("enough points");
        // Power iteration: converged to well under a microradian, not to round-off.
        assert!(r2.angle_between(r) < 1e-6, "{r2} vs {r}");
        assert!((t2 - t).length() < 1e-6);
        assert!(rigid_fit(&pairs[..2]).is_none());
    }

    #[test]
    fn cholesky_solves_and_rejects_indefinite_matrices() {
        let mut a = vec![4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let orig = a.clone();
        let b = [1.0, 2.0, 3.0];
        let mut x = [0.0; 3];
        assert!(cholesky_solve(&mut a, &b, &mut x, 3));
        for i in 0..3 {
            let ax: f64 = (0..3).map(|j| orig[i * 3 + j] * x[j]).sum();
            assert!((ax - b[i]).abs() < 1e-12);
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_solve(&mut bad, &[1.0, 1.0], &mut [0.0; 2], 2));
    }
}
