//! Eigen-decomposition of a dense real symmetric matrix: Householder reduction to tridiagonal
//! form, then implicitly shifted QL iterations on the tridiagonal matrix, with the orthogonal
//! transformations accumulated into the eigenvectors (the scheme of EISPACK's `tred2`/`tql2`).
//!
//! Everything runs in a fixed order on one thread, so equal inputs give bit-identical outputs.
//! The eigenvectors are kept as rows (`W = Z^T`), so that each plane rotation of the QL sweep
//! touches two contiguous rows instead of two strided columns.
//!
//! Both stages work from the last row up, so a matrix graded with its large entries at the
//! bottom right (diagonal ascending) keeps the small eigenvalues accurate relative to their own
//! size rather than to the norm of the matrix; callers that can order their basis should.

// Index loops here transcribe the matrix formulas.
#![allow(clippy::needless_range_loop)]

/// Eigenvalues in ascending order with orthonormal eigenvectors.
#[derive(Clone, Debug, PartialEq)]
pub struct SymmetricEigen {
    /// The dimension `n`.
    pub n: usize,
    /// `lambda_0 <= lambda_1 <= ...`.
    pub values: Vec<f64>,
    /// Row-major `n x n`; row `k` is the unit eigenvector of `values[k]`.
    pub vectors: Vec<f64>,
}

impl SymmetricEigen {
    /// The eigenvector of `values[k]`.
    pub fn vector(&self, k: usize) -> &[f64] {
        &self.vectors[k * self.n..(k + 1) * self.n]
    }
}

/// The eigen-decomposition of the symmetric `n x n` row-major `matrix`. Only the lower triangle
/// is read.
///
/// # Panics
/// If `matrix.len() != n * n`, or if the QL iteration fails to converge (which does not happen
/// for finite input).
pub fn symmetric_eigen(matrix: &[f64], n: usize) -> SymmetricEigen {
    assert_eq!(matrix.len(), n * n, "a {n} x {n} matrix");
    if n == 0 {
        return SymmetricEigen {
            n,
            values: Vec::new(),
            vectors: Vec::new(),
        };
    }
    let mut a = matrix.to_vec();
    let (mut diagonal, offdiagonal, mut w) = tridiagonalize(&mut a, n);
    // QL wants sub[i] = T[i + 1][i], with a zero past the end.
    let mut sub: Vec<f64> = offdiagonal[1..].to_vec();
    sub.push(0.0);
    ql(&mut diagonal, &mut sub, &mut w, n);
    // Ascending, ties in the order QL left them (deterministic).
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| diagonal[i].total_cmp(&diagonal[j]));
    let mut vectors = Vec::with_capacity(n * n);
    for &k in &order {
        vectors.extend_from_slice(&w[k * n..(k + 1) * n]);
    }
    SymmetricEigen {
        n,
        values: order.iter().map(|&k| diagonal[k]).collect(),
        vectors,
    }
}

/// Reduces `a` (lower triangle used, destroyed) to `T = Q^T A Q` and returns the diagonal of
/// `T`, its subdiagonal `e[i] = T[i][i - 1]` (`e[0] = 0`) and `W = Q^T` row-major.
///
/// Step `i` (from `n - 1` down to 2) takes the part `x = A[i][0..i]` of row `i` left of the
/// diagonal and the reflector `P = I - u u^T / h` that maps `x` onto a multiple of `e_{i-1}`;
/// `P A P` then has row and column `i` tridiagonal and changes only the leading `i x i` block.
/// The reflector `u` is kept in row `i` of `a` for the accumulation of `Q = P_{n-1} ... P_2`.
fn tridiagonalize(a: &mut [f64], n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut d = vec![0.0; n];
    let mut e = vec![0.0; n];
    let mut h = vec![0.0; n];
    let mut p = vec![0.0; n];
    for i in (1..n).rev() {
        d[i] = a[i * n + i];
        let (block, rest) = a.split_at_mut(i * n);
        let u = &mut rest[..i];
        if i == 1 {
            e[1] = u[0];
            continue;
        }
        // Scaling by the 1-norm keeps the sum of squares free of overflow and underflow.
        let scale: f64 = u.iter().map(|x| x.abs()).sum();
        if scale == 0.0 {
            continue;
        }
        u.iter_mut().for_each(|x| *x /= scale);
        let sigma: f64 = u.iter().map(|x| x * x).sum();
        let f = u[i - 1];
        // The sign opposite to f avoids cancellation in u[i - 1] = f - g.
        let g = if f >= 0.0 {
            -sigma.sqrt()
        } else {
            sigma.sqrt()
        };
        e[i] = scale * g;
        let hh = sigma - f * g; // = |u|^2 / 2
        u[i - 1] = f - g;
        h[i] = hh;
        // p = A u / h over the leading block, from its lower triangle only.
        let p = &mut p[..i];
        p.iter_mut().for_each(|x| *x = 0.0);
        for r in 0..i {
            let row = &block[r * n..r * n + r];
            let mut dot = block[r * n + r] * u[r];
            for c in 0..r {
                dot += row[c] * u[c];
                p[c] += row[c] * u[r];
            }
            p[r] += dot;
        }
        p.iter_mut().for_each(|x| *x /= hh);
        // P A P = A - u q^T - q u^T with q = p - (u.p / 2h) u.
        let k = u.iter().zip(p.iter()).map(|(a, b)| a * b).sum::<f64>() / (2.0 * hh);
        p.iter_mut().zip(u.iter()).for_each(|(q, u)| *q -= k * u);
        for r in 0..i {
            let (ur, qr) = (u[r], p[r]);
            let row = &mut block[r * n..=r * n + r];
            for c in 0..=r {
                row[c] -= ur * p[c] + qr * u[c];
            }
        }
    }
    d[0] = a[0];
    // Q = P_{n-1} ... P_2, built as Z <- P_i Z for i ascending; at step i, Z differs from the
    // identity only in its leading i x i block, which is all P_i touches.
    let mut z = vec![0.0; n * n];
    for i in 0..n {
        z[i * n + i] = 1.0;
    }
    let mut t = vec![0.0; n];
    for i in 2..n {
        if h[i] == 0.0 {
            continue;
        }
        let u = &a[i * n..i * n + i];
        let t = &mut t[..i];
        t.iter_mut().for_each(|x| *x = 0.0);
        for r in 0..i {
            let row = &z[r * n..r * n + i];
            t.iter_mut().zip(row).for_each(|(t, z)| *t += u[r] * z);
        }
        for r in 0..i {
            let factor = u[r] / h[i];
            let row = &mut z[r * n..r * n + i];
            row.iter_mut()
                .zip(t.iter())
                .for_each(|(z, t)| *z -= factor * t);
        }
    }
    // W = Q^T.
    let mut w = vec![0.0; n * n];
    for r in 0..n {
        for c in 0..n {
            w[c * n + r] = z[r * n + c];
        }
    }
    (d, e, w)
}

/// Diagonalises the tridiagonal matrix (`d`, `sub[i] = T[i + 1][i]`) by implicit QL, rotating
/// the rows of `w` alongside; on return `d` holds the eigenvalues and row `k` of `w` the
/// eigenvector of `d[k]`.
///
/// For each `l`, the unreduced block `l..=m` (the first negligible `sub[m]` ends it) is swept
/// until `sub[l]` is negligible: the shift is the eigenvalue of the leading 2 x 2 block nearer
/// `d[l]`; the first rotation, in the plane `(m - 1, m)`, is the one QL would apply to
/// `T - shift I`, and each later rotation, in the plane `(i, i + 1)`, removes the entry it
/// pushed outside the band, up to the top of the block.
fn ql(d: &mut [f64], sub: &mut [f64], w: &mut [f64], n: usize) {
    let norm = (0..n).fold(0.0f64, |m, i| m.max(d[i].abs() + sub[i].abs()));
    for l in 0..n {
        let mut iterations = 0;
        loop {
            // Negligible relative to its neighbours (which keeps graded matrices accurate), or,
            // after many sweeps, relative to the whole matrix.
            let negligible = |d: &[f64], s: f64, m: usize, iterations: usize| {
                let local = d[m].abs() + d[m + 1].abs();
                s.abs() <= f64::EPSILON * local
                    || (iterations > 30 && s.abs() <= f64::EPSILON * norm)
            };
            let mut m = l;
            while m + 1 < n && !negligible(d, sub[m], m, iterations) {
                m += 1;
            }
            if m == l {
                break;
            }
            iterations += 1;
            assert!(iterations < 200, "QL iteration did not converge");
            let g0 = (d[l + 1] - d[l]) / (2.0 * sub[l]);
            let r0 = g0.hypot(1.0);
            let shift = d[l] - sub[l] / (g0 + r0.copysign(g0));
            // (c, s): the current rotation; g: the entry to rotate against; p: the amount
            // d[i + 1] moved by the previous rotation, to carry to the next one.
            let (mut c, mut s, mut p) = (1.0, 1.0, 0.0);
            let mut g = d[m] - shift;
            let mut deflated = false;
            for i in (l..m).rev() {
                let f = s * sub[i];
                let b = c * sub[i];
                let r = f.hypot(g);
                sub[i + 1] = r;
                if r == 0.0 {
                    // An exact zero split the block: restart on the smaller one.
                    d[i + 1] -= p;
                    sub[m] = 0.0;
                    deflated = true;
                    break;
                }
                s = f / r;
                c = g / r;
                let gi = d[i + 1] - p;
                let t = (d[i] - gi) * s + 2.0 * c * b;
                p = s * t;
                d[i + 1] = gi + p;
                g = c * t - b;
                let (upper, lower) = w.split_at_mut((i + 1) * n);
                let wi = &mut upper[i * n..];
                let wj = &mut lower[..n];
                for (x, y) in wi.iter_mut().zip(wj.iter_mut()) {
                    let (xi, yi) = (*x, *y);
                    *y = s * xi + c * yi;
                    *x = c * xi - s * yi;
                }
            }
            if deflated {
                continue;
            }
            d[l] -= p;
            sub[l] = g;
            sub[m] = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic generator of uniform numbers in [-1, 1) (SplitMix64).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    fn random_symmetric(n: usize, rng: &mut Rng) -> Vec<f64> {
        let mut a = vec![0.0; n * n];
        for r in 0..n {
            for c in 0..=r {
                let v = rng.next();
                a[r * n + c] = v;
                a[c * n + r] = v;
            }
        }
        a
    }

    /// Checks `A v = lambda v`, orthonormality and the order, all relative to `||A||`.
    fn check(a: &[f64], n: usize, eig: &SymmetricEigen, tol: f64) {
        let norm = (0..n)
            .map(|r| (0..n).map(|c| a[r * n + c].abs()).sum::<f64>())
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        for k in 0..n {
            let v = eig.vector(k);
            for r in 0..n {
                let av: f64 = (0..n).map(|c| a[r * n + c] * v[c]).sum();
                let res = av - eig.values[k] * v[r];
                assert!(
                    res.abs() <= tol * norm,
                    "n = {n}, k = {k}: residual {res:e}"
                );
            }
            for j in 0..n {
                let dot: f64 = v.iter().zip(eig.vector(j)).map(|(x, y)| x * y).sum();
                let expected = if j == k { 1.0 } else { 0.0 };
                assert!((dot - expected).abs() <= tol, "n = {n}: v{k}.v{j} = {dot}");
            }
        }
        for w in eig.values.windows(2) {
            assert!(w[0] <= w[1]);
        }
    }

    #[test]
    fn random_matrices() {
        let mut rng = Rng(7);
        for n in [1, 2, 3, 4, 7, 16, 50, 120] {
            let a = random_symmetric(n, &mut rng);
            let eig = symmetric_eigen(&a, n);
            check(&a, n, &eig, 1e-12);
            // The trace is the sum of the eigenvalues.
            let trace: f64 = (0..n).map(|i| a[i * n + i]).sum();
            let sum: f64 = eig.values.iter().sum();
            assert!((trace - sum).abs() < 1e-12 * n as f64);
        }
    }

    #[test]
    fn known_spectra() {
        let mut rng = Rng(11);
        // Q diag(lambda) Q^T with a random reflector Q, including repeated and zero eigenvalues.
        let n = 9;
        let lambda = [3.0, -1.0, 0.0, 2.5, 3.0, 10.0, -7.0, 2.5, 3.0];
        let v: Vec<f64> = (0..n).map(|_| rng.next()).collect();
        let vv: f64 = v.iter().map(|x| x * x).sum();
        let q = |r: usize, c: usize| f64::from(u8::from(r == c)) - 2.0 * v[r] * v[c] / vv;
        let mut a = vec![0.0; n * n];
        for r in 0..n {
            for c in 0..n {
                a[r * n + c] = (0..n).map(|k| q(r, k) * lambda[k] * q(c, k)).sum();
            }
        }
        for r in 0..n {
            for c in 0..r {
                a[c * n + r] = a[r * n + c];
            }
        }
        let eig = symmetric_eigen(&a, n);
        check(&a, n, &eig, 1e-12);
        let mut sorted = lambda.to_vec();
        sorted.sort_by(f64::total_cmp);
        for (x, y) in eig.values.iter().zip(&sorted) {
            assert!((x - y).abs() < 1e-13 * 10.0, "{x} vs {y}");
        }
        // The second-difference matrix: 2 - 2 cos(k pi / (n + 1)).
        let n = 60;
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            a[i * n + i] = 2.0;
            if i + 1 < n {
                a[i * n + i + 1] = -1.0;
                a[(i + 1) * n + i] = -1.0;
            }
        }
        let eig = symmetric_eigen(&a, n);
        check(&a, n, &eig, 1e-12);
        for (k, x) in eig.values.iter().enumerate() {
            let exact = 2.0 - 2.0 * ((k + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).cos();
            assert!((x - exact).abs() < 1e-14 * 4.0, "{k}: {x} vs {exact}");
        }
        // Diagonal (nothing to reduce), unsorted; and the zero matrix.
        let a = [5.0, 0.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0, 1.0];
        let eig = symmetric_eigen(&a, 3);
        assert_eq!(eig.values, [-2.0, 1.0, 5.0]);
        check(&a, 3, &eig, 0.0);
        let eig = symmetric_eigen(&[0.0; 16], 4);
        assert_eq!(eig.values, [0.0; 4]);
        check(&[0.0; 16], 4, &eig, 0.0);
        // 2 x 2: [[2, 1], [1, 2]] has 1 and 3.
        let eig = symmetric_eigen(&[2.0, 1.0, 1.0, 2.0], 2);
        assert!((eig.values[0] - 1.0).abs() < 1e-15 && (eig.values[1] - 3.0).abs() < 1e-15);
        assert!(symmetric_eigen(&[], 0).values.is_empty());
    }

    /// Inverts a small well-conditioned matrix by Gauss-Jordan with partial pivoting.
    fn inverse(a: &[f64], n: usize) -> Vec<f64> {
        let mut m = a.to_vec();
        let mut inv = vec![0.0; n * n];
        for i in 0..n {
            inv[i * n + i] = 1.0;
        }
        for col in 0..n {
            let pivot = (col..n)
                .max_by(|&x, &y| m[x * n + col].abs().total_cmp(&m[y * n + col].abs()))
                .unwrap();
            for c in 0..n {
                m.swap(col * n + c, pivot * n + c);
                inv.swap(col * n + c, pivot * n + c);
            }
            let p = m[col * n + col];
            for c in 0..n {
                m[col * n + c] /= p;
                inv[col * n + c] /= p;
            }
            for r in 0..n {
                if r != col {
                    let f = m[r * n + col];
                    for c in 0..n {
                        m[r * n + c] -= f * m[col * n + c];
                        inv[r * n + c] -= f * inv[col * n + c];
                    }
                }
            }
        }
        inv
    }

    #[test]
    fn graded_matrix_keeps_small_eigenvalues() {
        // A = D^(1/2) R D^(1/2) with D ascending over 11 decades and R well conditioned: the
        // smallest eigenvalue is of order 1 while ||A|| ~ 1e11, so an error of eps ||A|| would
        // show at 1e-5. The reference is 1 / (largest eigenvalue of A^-1 = D^(-1/2) R^-1
        // D^(-1/2)), which any backward-stable solver gets to full relative precision.
        let n = 12;
        let mut rng = Rng(3);
        let scale: Vec<f64> = (0..n).map(|i| 10f64.powi(i as i32)).collect();
        let mut r = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                let v = if i == j { 4.0 } else { 0.3 * rng.next() };
                r[i * n + j] = v;
                r[j * n + i] = v;
            }
        }
        let graded = |m: &[f64], power: f64| -> Vec<f64> {
            let mut out = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    out[i * n + j] = m[i * n + j] * (scale[i] * scale[j]).powf(power);
                }
            }
            out
        };
        let a = graded(&r, 0.5);
        let a_inv = graded(&inverse(&r, n), -0.5);
        let smallest = symmetric_eigen(&a, n).values[0];
        let reference = 1.0 / symmetric_eigen(&a_inv, n).values[n - 1];
        assert!(
            (smallest - reference).abs() <= 1e-10 * reference,
            "{smallest} vs {reference}"
        );
    }

    #[test]
    fn deterministic() {
        let mut rng = Rng(5);
        let a = random_symmetric(40, &mut rng);
        let (x, y) = (symmetric_eigen(&a, 40), symmetric_eigen(&a, 40));
        let bits = |e: &SymmetricEigen| -> Vec<u64> {
            e.values
                .iter()
                .chain(&e.vectors)
                .map(|v| v.to_bits())
                .collect()
        };
        assert_eq!(bits(&x), bits(&y));
    }

    /// Timing aid: `cargo test --release -p derive ritz::eigen -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn timing_1024() {
        let n = 1024;
        let a = random_symmetric(n, &mut Rng(1));
        let start = std::time::Instant::now();
        let eig = symmetric_eigen(&a, n);
        eprintln!("n = {n}: {:?}", start.elapsed());
        check(&a, n, &eig, 1e-11);
    }
}
