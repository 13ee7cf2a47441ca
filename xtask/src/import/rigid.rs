//! Rigid-body 6x6 mass matrices (T1 T2 T3 R1 R2 R3) and the move of their reference point.
//!
//! A rigid motion given at point P by its translation `u_P` and rotation `theta` moves a point
//! X by `u_P + theta x (X - P)`. The mass matrix about P of masses m_j at X_j is therefore
//! `[[m I, -sum m_j [X_j - P]x], [sum m_j [X_j - P]x, J_P]]`: the translational-rotational
//! block is `M_tr = -m [c - P]x` with c the centre of mass (Nastran's sign: for a mass at +x,
//! `MO(T2,R3) > 0`). With `d = A - P` the motion at P of a motion given at A is
//! `u_P = u_A + [d]x theta`, i.e. `S = [[I, [d]x], [0, I]]`, and `M_A = S^T M_P S`.

/// A 6x6 matrix, row-major.
pub type M6 = [[f64; 6]; 6];

/// `[v]x`, the matrix of `v x .`.
pub fn skew(v: [f64; 3]) -> [[f64; 3]; 3] {
    [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]]
}

/// The vector of the antisymmetric part of a 3x3 block: `vex([v]x) = v`.
pub fn vex(b: [[f64; 3]; 3]) -> [f64; 3] {
    [
        0.5 * (b[2][1] - b[1][2]),
        0.5 * (b[0][2] - b[2][0]),
        0.5 * (b[1][0] - b[0][1]),
    ]
}

/// The translational-rotational block (rows T, columns R).
pub fn coupling(m: &M6) -> [[f64; 3]; 3] {
    let mut b = [[0.0; 3]; 3];
    for (i, row) in b.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = m[i][3 + j];
        }
    }
    b
}

/// The centre of mass relative to the matrix's reference point, from `M_tr = -m [c - P]x`.
pub fn centre(m: &M6, mass: f64) -> [f64; 3] {
    let v = vex(coupling(m));
    [-v[0] / mass, -v[1] / mass, -v[2] / mass]
}

/// `S^T M S` with `S = [[I, [d]x], [0, I]]`: the matrix about `A = P + d` of one about P.
pub fn moved(m: &M6, d: [f64; 3]) -> M6 {
    let mut s = [[0.0; 6]; 6];
    for (i, row) in s.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    let k = skew(d);
    for i in 0..3 {
        for j in 0..3 {
            s[i][3 + j] = k[i][j];
        }
    }
    let mut ms = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            ms[i][j] = (0..6).map(|l| m[i][l] * s[l][j]).sum();
        }
    }
    let mut out = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            out[i][j] = (0..6).map(|l| s[l][i] * ms[l][j]).sum();
        }
    }
    out
}

/// `(M + M^T) / 2`: leaves a printed symmetric matrix bit-for-bit as it was.
pub fn symmetric(m: &M6) -> M6 {
    let mut out = *m;
    for i in 0..6 {
        for j in 0..6 {
            out[i][j] = 0.5 * (m[i][j] + m[j][i]);
        }
    }
    out
}

/// Point masses about P, by the definition in the module docs (for the tests of this module
/// and of the view).
#[cfg(test)]
pub(crate) fn about(points: &[(f64, [f64; 3])], p: [f64; 3]) -> M6 {
    let mut m = [[0.0; 6]; 6];
    for &(mass, x) in points {
        let r = [x[0] - p[0], x[1] - p[1], x[2] - p[2]];
        // Rows of D: the point's translation from (u, theta) at P is u - [r]x theta.
        let k = skew(r);
        let mut d = [[0.0; 6]; 3];
        for i in 0..3 {
            d[i][i] = 1.0;
            for j in 0..3 {
                d[i][3 + j] = -k[i][j];
            }
        }
        for a in 0..6 {
            for b in 0..6 {
                m[a][b] += mass * (0..3).map(|i| d[i][a] * d[i][b]).sum::<f64>();
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_the_reference_point_matches_the_definition() {
        let pts = [(2.0, [0.5, 0.1, -0.2]), (3.0, [1.5, -0.4, 0.3])];
        let p = [0.1, 0.2, 0.3];
        let a = [-0.7, 0.4, 1.1];
        let d = [a[0] - p[0], a[1] - p[1], a[2] - p[2]];
        let got = moved(&about(&pts, p), d);
        let want = about(&pts, a);
        for i in 0..6 {
            for j in 0..6 {
                assert!((got[i][j] - want[i][j]).abs() < 1e-12, "{i},{j}");
            }
        }
        // Nastran's sign: a mass at +x about the origin gives MO(T2,R3) = +m x.
        let one = about(&[(4.0, [0.5, 0.0, 0.0])], [0.0; 3]);
        assert_eq!(one[1][5], 2.0);
        assert_eq!(one[2][4], -2.0);
        let c = centre(&about(&pts, p), 5.0);
        let want_c = [
            (2.0 * 0.4 + 3.0 * 1.4) / 5.0,
            (2.0 * -0.1 + 3.0 * -0.6) / 5.0,
            -0.2,
        ];
        for i in 0..3 {
            assert!((c[i] - want_c[i]).abs() < 1e-12);
        }
    }
}
