//! The evaluator: right-hand side, feedback, Lyapunov functional, for one spec.
//!
//! Consistent formulation: the exact Lagrange equations of the truncated model,
//! `M [wdot; qddot] = [f - w x K; -kappa q - d qdot]` with the full mass matrix
//! `M = [[I + J, B], [B^T, diag(mu)]]`, solved as one `(3 + N)` system (no Schur shortcut).
//! Paper formulation: `L wdot = f - w x K + sum_k b_k (kappa_k q_k + d_k qdot_k) / mu_k`,
//! then the plate accelerations from `wdot`. Both share the Poisson equations and the
//! feedback law. A mode whose damping coefficient `d_k` is exactly zero contributes no
//! damping term at all, so undamped specs evaluate exactly as before damping existed.

use crate::Error;
use crate::constants::{PlateConstants, to_matrix3};
use model_spec::{Formulation, Spec};
use nalgebra::{Cholesky, DMatrix, DVector, Dyn, Matrix3, Vector3};

/// Where the pieces of a state of `N` modes sit.
const RATE: usize = 9;
const DEFLECTION: usize = 12;

/// Evaluates the model of one spec in one formulation with fixed feedback gains.
#[derive(Clone, Debug)]
pub struct Evaluator {
    formulation: Formulation,
    k: f64,
    alpha: [f64; 3],
    constants: PlateConstants,
    /// `I + J`.
    total_inertia: Matrix3<f64>,
    /// The paper's `L`, factored per call (it is only 3x3).
    paper_l: Matrix3<f64>,
    /// Couplings `b_k` as vectors.
    coupling: Vec<Vector3<f64>>,
    /// The full Lagrange mass matrix, assembled once (it is constant).
    mass_matrix: DMatrix<f64>,
    /// Its Cholesky factor (consistent formulation only); reused by every call of `rhs`.
    mass_factor: Option<Cholesky<f64, Dyn>>,
}

/// `(g~, w, q, qdot)` views of a state of the right length.
struct StateParts<'a> {
    attitude: &'a [f64],
    rate: Vector3<f64>,
    deflection: &'a [f64],
    deflection_rate: &'a [f64],
}

impl Evaluator {
    /// Builds the evaluator, refusing a spec whose `A` is not positive definite.
    pub fn new(
        spec: &Spec,
        formulation: Formulation,
        k: f64,
        alpha: [f64; 3],
    ) -> Result<Evaluator, Error> {
        let constants = PlateConstants::new(spec, formulation)?;
        constants.check_positive_definite()?;
        let total_inertia = to_matrix3(&constants.total_inertia());
        let paper_l = to_matrix3(&constants.paper_l);
        let coupling: Vec<Vector3<f64>> = constants.b.iter().map(|&b| Vector3::from(b)).collect();
        let mass_matrix = assemble_mass_matrix(&total_inertia, &coupling, &constants.mu);
        let mass_factor = match formulation {
            Formulation::Paper => None,
            // M > 0 iff S > 0 (mu > 0); a failure here with S > 0 is a rounding-level case.
            Formulation::Consistent => Some(
                mass_matrix
                    .clone()
                    .cholesky()
                    .ok_or(Error::Singular { formulation })?,
            ),
        };
        Ok(Evaluator {
            formulation,
            k,
            alpha,
            constants,
            total_inertia,
            paper_l,
            coupling,
            mass_matrix,
            mass_factor,
        })
    }

    /// Builds the evaluator with the spec's own formulation and gains.
    pub fn from_spec(spec: &Spec) -> Result<Evaluator, Error> {
        Evaluator::new(spec, spec.formulation, spec.control.k, spec.control.alpha)
    }

    /// The state dimension `12 + 2 N`.
    pub fn dim(&self) -> usize {
        DEFLECTION + 2 * self.modal_count()
    }

    /// Number of modal coordinates `N`.
    pub fn modal_count(&self) -> usize {
        self.coupling.len()
    }

    /// The formulation in use.
    pub fn formulation(&self) -> Formulation {
        self.formulation
    }

    /// The damping gain `k`.
    pub fn gain(&self) -> f64 {
        self.k
    }

    /// The attitude weights `alpha`.
    pub fn alpha(&self) -> [f64; 3] {
        self.alpha
    }

    /// The constants (quadrature results and the derived 3x3 matrices).
    pub fn constants(&self) -> &PlateConstants {
        &self.constants
    }

    /// The full Lagrange mass matrix `[[I + J, B], [B^T, diag(mu)]]`.
    pub fn mass_matrix(&self) -> &DMatrix<f64> {
        &self.mass_matrix
    }

    fn check_len(&self, found: usize) -> Result<(), Error> {
        let expected = self.dim();
        if found == expected {
            Ok(())
        } else {
            Err(Error::StateLength { expected, found })
        }
    }

    fn split<'a>(&self, x: &'a [f64]) -> Result<StateParts<'a>, Error> {
        self.check_len(x.len())?;
        let n = self.modal_count();
        Ok(StateParts {
            attitude: &x[..RATE],
            rate: Vector3::new(x[RATE], x[RATE + 1], x[RATE + 2]),
            deflection: &x[DEFLECTION..DEFLECTION + n],
            deflection_rate: &x[DEFLECTION + n..],
        })
    }

    /// Angular momentum, linear part: `K = (I + J) w + sum_k b_k qdot_k`.
    fn angular_momentum(&self, s: &StateParts) -> Vector3<f64> {
        let mut k = self.total_inertia * s.rate;
        for (b, &qd) in self.coupling.iter().zip(s.deflection_rate) {
            k += b * qd;
        }
        k
    }

    /// Open-loop right-hand side `Phi(X, f)`.
    pub fn rhs(&self, x: &[f64], f: [f64; 3]) -> Result<Vec<f64>, Error> {
        let mut out = vec![0.0; x.len()];
        self.rhs_into(x, f, &mut out)?;
        Ok(out)
    }

    /// As [`Evaluator::rhs`], writing into `out` (same length as `x`).
    pub fn rhs_into(&self, x: &[f64], f: [f64; 3], out: &mut [f64]) -> Result<(), Error> {
        self.rhs_with(x, f, out, false)
    }

    /// As [`Evaluator::rhs`], but assembling every matrix from the constants and factoring it
    /// with LU at this call (the full `(3 + N)` mass matrix for consistent, `L` for paper).
    /// Slow; it exists to show the cached factorisation changes nothing.
    pub fn rhs_uncached(&self, x: &[f64], f: [f64; 3]) -> Result<Vec<f64>, Error> {
        let mut out = vec![0.0; x.len()];
        self.rhs_with(x, f, &mut out, true)?;
        Ok(out)
    }

    fn rhs_with(
        &self,
        x: &[f64],
        f: [f64; 3],
        out: &mut [f64],
        uncached: bool,
    ) -> Result<(), Error> {
        let s = self.split(x)?;
        self.check_len(out.len())?;
        let n = self.modal_count();
        let w = s.rate;
        let momentum = self.angular_momentum(&s);
        let torque = Vector3::from(f) - w.cross(&momentum);

        let (wdot, qddot) = match self.formulation {
            Formulation::Consistent => self.lagrange_accelerations(&s, torque, uncached)?,
            Formulation::Paper => self.paper_accelerations(&s, torque)?,
        };

        poisson_rhs(s.attitude, &w, &mut out[..RATE]);
        out[RATE..DEFLECTION].copy_from_slice(wdot.as_slice());
        out[DEFLECTION..DEFLECTION + n].copy_from_slice(s.deflection_rate);
        out[DEFLECTION + n..].copy_from_slice(&qddot);
        Ok(())
    }

    /// Solves the full Lagrange system `M [wdot; qddot] = [f - w x K; -kappa q - d qdot]`.
    fn lagrange_accelerations(
        &self,
        s: &StateParts,
        torque: Vector3<f64>,
        uncached: bool,
    ) -> Result<(Vector3<f64>, Vec<f64>), Error> {
        let n = self.modal_count();
        let mut generalized_force = DVector::zeros(3 + n);
        generalized_force.rows_mut(0, 3).copy_from(&torque);
        let c = &self.constants;
        for (k, (&kappa, &q)) in c.kappa.iter().zip(s.deflection).enumerate() {
            generalized_force[3 + k] = -kappa * q;
            let d = c.damping[k];
            if d != 0.0 {
                generalized_force[3 + k] -= d * s.deflection_rate[k];
            }
        }
        let accel = match (&self.mass_factor, uncached) {
            (Some(factor), false) => factor.solve(&generalized_force),
            _ => {
                let mass = assemble_mass_matrix(
                    &to_matrix3(&self.constants.total_inertia()),
                    &self
                        .constants
                        .b
                        .iter()
                        .map(|&b| Vector3::from(b))
                        .collect::<Vec<_>>(),
                    &self.constants.mu,
                );
                mass.lu().solve(&generalized_force).ok_or(Error::Singular {
                    formulation: self.formulation,
                })?
            }
        };
        let wdot = Vector3::new(accel[0], accel[1], accel[2]);
        Ok((wdot, accel.as_slice()[3..].to_vec()))
    }

    /// The paper's route: `L wdot = f - w x K + sum b (kappa q + d qdot) / mu`, then
    /// `qddot_k = -(kappa_k q_k + d_k qdot_k)/mu_k - (b_k . wdot)/mu_k`.
    fn paper_accelerations(
        &self,
        s: &StateParts,
        torque: Vector3<f64>,
    ) -> Result<(Vector3<f64>, Vec<f64>), Error> {
        let c = &self.constants;
        let mut body_rhs = torque;
        for (k, ((b, &q), (&kappa, &mu))) in self
            .coupling
            .iter()
            .zip(s.deflection)
            .zip(c.kappa.iter().zip(&c.mu))
            .enumerate()
        {
            let d = c.damping[k];
            if d == 0.0 {
                body_rhs += b * (kappa / mu * q);
            } else {
                body_rhs += b * (kappa / mu * q + d / mu * s.deflection_rate[k]);
            }
        }
        let wdot = self.paper_l.lu().solve(&body_rhs).ok_or(Error::Singular {
            formulation: self.formulation,
        })?;
        let qddot = self
            .coupling
            .iter()
            .zip(s.deflection)
            .zip(c.kappa.iter().zip(&c.mu))
            .enumerate()
            .map(|(k, ((b, &q), (&kappa, &mu)))| {
                let d = c.damping[k];
                if d == 0.0 {
                    -(kappa / mu) * q - b.dot(&wdot) / mu
                } else {
                    -(kappa / mu) * q - (d / mu) * s.deflection_rate[k] - b.dot(&wdot) / mu
                }
            })
            .collect();
        Ok((wdot, qddot))
    }

    /// The attitude torque `tau = sum_i alpha_i e_i x g~_i`.
    fn attitude_torque(&self, g: &[f64]) -> Vector3<f64> {
        let [a1, a2, a3] = self.alpha;
        // g~ij = g[3(i-1) + (j-1)]
        let gij = |i: usize, j: usize| g[3 * (i - 1) + (j - 1)];
        Vector3::new(
            a2 * gij(2, 3) - a3 * gij(3, 2),
            a3 * gij(3, 1) - a1 * gij(1, 3),
            a1 * gij(1, 2) - a2 * gij(2, 1),
        )
    }

    /// The feedback `G(X)`: `f = -k w + w x K + tau`.
    pub fn control(&self, x: &[f64]) -> Result<[f64; 3], Error> {
        let s = self.split(x)?;
        let w = s.rate;
        let f =
            -self.k * w + w.cross(&self.angular_momentum(&s)) + self.attitude_torque(s.attitude);
        Ok([f.x, f.y, f.z])
    }

    /// Closed loop `Phi(X, G(X))`.
    pub fn closed_loop(&self, x: &[f64]) -> Result<Vec<f64>, Error> {
        let f = self.control(x)?;
        self.rhs(x, f)
    }

    /// As [`Evaluator::closed_loop`], writing into `out`.
    pub fn closed_loop_into(&self, x: &[f64], out: &mut [f64]) -> Result<(), Error> {
        let f = self.control(x)?;
        self.rhs_into(x, f, out)
    }

    /// The Lyapunov functional
    /// `V = 1/2 [w^T (I+J) w + 2 w^T sum b_k qdot_k + sum mu_k qdot_k^2 + sum kappa_k q_k^2]
    ///    + 1/2 sum_ij alpha_i g~_ij^2` (the same with damping; in the consistent closed loop
    /// `dV/dt = -k |w|^2 - sum_k d_k qdot_k^2`).
    pub fn lyapunov(&self, x: &[f64]) -> Result<f64, Error> {
        let s = self.split(x)?;
        let c = &self.constants;
        let w = s.rate;
        let mut twice = w.dot(&(self.total_inertia * w));
        for (k, b) in self.coupling.iter().enumerate() {
            let (q, qd) = (s.deflection[k], s.deflection_rate[k]);
            twice += 2.0 * w.dot(b) * qd + c.mu[k] * qd * qd + c.kappa[k] * q * q;
        }
        for (i, row) in s.attitude.chunks_exact(3).enumerate() {
            twice += self.alpha[i] * row.iter().map(|g| g * g).sum::<f64>();
        }
        Ok(0.5 * twice)
    }

    /// The exact gradient of [`Evaluator::lyapunov`]:
    /// `(alpha_i g~_ij, (I+J) w + sum b_k qdot_k, kappa_k q_k, b_k . w + mu_k qdot_k)`.
    pub fn lyapunov_gradient(&self, x: &[f64]) -> Result<Vec<f64>, Error> {
        let s = self.split(x)?;
        let c = &self.constants;
        let n = self.modal_count();
        let mut grad = vec![0.0; self.dim()];
        for (idx, g) in s.attitude.iter().enumerate() {
            grad[idx] = self.alpha[idx / 3] * g;
        }
        // d V / d w is the linear angular momentum K.
        let momentum = self.angular_momentum(&s);
        grad[RATE..DEFLECTION].copy_from_slice(momentum.as_slice());
        for k in 0..n {
            grad[DEFLECTION + k] = c.kappa[k] * s.deflection[k];
            grad[DEFLECTION + n + k] =
                self.coupling[k].dot(&s.rate) + c.mu[k] * s.deflection_rate[k];
        }
        Ok(grad)
    }
}

/// `M = [[I + J, B], [B^T, diag(mu)]]`, `B` the 3 x N matrix with columns `b_k`.
fn assemble_mass_matrix(
    total_inertia: &Matrix3<f64>,
    coupling: &[Vector3<f64>],
    mu: &[f64],
) -> DMatrix<f64> {
    let n = coupling.len();
    let mut m = DMatrix::zeros(3 + n, 3 + n);
    m.view_mut((0, 0), (3, 3)).copy_from(total_inertia);
    for (k, (b, &muk)) in coupling.iter().zip(mu).enumerate() {
        m.view_mut((0, 3 + k), (3, 1)).copy_from(b);
        m.view_mut((3 + k, 0), (1, 3)).copy_from(&b.transpose());
        m[(3 + k, 3 + k)] = muk;
    }
    m
}

/// Poisson equations (Z-N-15), row `i`: `d/dt g~_i = -w x (g~_i + e_i)`.
pub fn poisson_rhs(attitude: &[f64], w: &Vector3<f64>, out: &mut [f64]) {
    for (i, (row, dot)) in attitude
        .chunks_exact(3)
        .zip(out.chunks_exact_mut(3))
        .enumerate()
    {
        let mut g = Vector3::new(row[0], row[1], row[2]);
        g[i] += 1.0;
        dot.copy_from_slice((-w.cross(&g)).as_slice());
    }
}
