//! The fixed-seed generator (xorshift64*) and the random rotations of the tests and the
//! benchmarks, written once. Deterministic, so that a failure or a benchmark state reproduces;
//! no dependencies, so that the evaluator's tests can use it without depending on anything of
//! the derivation (the evaluator's independence is about the model, not about random numbers).

/// xorshift64* with a fixed seed.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator seeded with `seed` (0, a fixed point of xorshift, is replaced by 1).
    pub fn new(seed: u64) -> Rng {
        Rng(seed.max(1))
    }

    /// A generator whose seed is spread over all 64 bits first (small seeds 1, 2, 3 then give
    /// unrelated streams from the first number on).
    pub fn spread(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[-1, 1)`.
    pub fn signed(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// +1 or -1 with equal probability.
    pub fn sign(&mut self) -> f64 {
        if self.next_u64() & 1 == 0 { 1.0 } else { -1.0 }
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = 1.0 - self.unit();
        let v = self.unit();
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// The rotation matrix (row-major) of the quaternion `(w, x, y, z)`, normalised first (a
/// quaternion shorter than 1e-3 is scaled as if it had that length, so the result stays
/// finite).
pub fn rotation_of_quaternion(q: [f64; 4]) -> [[f64; 3]; 3] {
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-3);
    let [w, x, y, z] = q.map(|v| v / norm);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// A uniformly distributed rotation (row-major), from a Gaussian quaternion.
pub fn rotation(rng: &mut Rng) -> [[f64; 3]; 3] {
    rotation_of_quaternion([rng.normal(), rng.normal(), rng.normal(), rng.normal()])
}

/// `G - Id` of a rotation `G`, row-major: the attitude part `g~` of a state.
pub fn attitude_of(g: [[f64; 3]; 3]) -> [f64; 9] {
    std::array::from_fn(|k| g[k / 3][k % 3] - if k / 3 == k % 3 { 1.0 } else { 0.0 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotations_are_orthogonal_with_determinant_one() {
        let mut rng = Rng::new(42);
        for _ in 0..100 {
            let r = rotation(&mut rng);
            for i in 0..3 {
                for j in 0..3 {
                    let dot: f64 = (0..3).map(|k| r[i][k] * r[j][k]).sum();
                    let expected = if i == j { 1.0 } else { 0.0 };
                    assert!((dot - expected).abs() < 1e-14);
                }
            }
            let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
                - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
                + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
            assert!((det - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn the_streams_are_fixed() {
        // Changing the generator changes every test's random cases: that must be deliberate.
        assert_eq!(Rng::new(1).next_u64(), 5180492295206395165);
        let u = Rng::new(7).unit();
        assert!((0.0..1.0).contains(&u));
        assert_eq!(Rng::spread(3).signed(), Rng::spread(3).signed());
    }
}
