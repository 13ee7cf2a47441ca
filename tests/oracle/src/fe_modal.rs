//! Appendages from finite-element modal data, by the oracle's own route: the body-to-FE map
//! `T` is built column by column from rigid motions (a unit body rate `e_j` moves the
//! interface point A with `e_j x r_A` and turns the FE frame with `det(R) R^T e_j`), then
//! `b_k = T^T L_k`, `J_a = T^T M_all T`, `C_a = T^T M_free T`, `mu_k = m_k`,
//! `kappa_k = omega_k^2 m_k`, `d_k = 2 zeta_k sqrt(kappa_k mu_k)` in nalgebra.

use model_spec::Modal;
use nalgebra::{Matrix3, Matrix6, SMatrix, Vector3, Vector6};

/// What one modal appendage contributes.
pub struct ModalIntegrals {
    /// `J_a`.
    pub frozen_inertia: Matrix3<f64>,
    /// `C_a`.
    pub c_matrix: Matrix3<f64>,
    /// Per retained mode.
    pub mu: Vec<f64>,
    /// Per retained mode.
    pub kappa: Vec<f64>,
    /// Per retained mode.
    pub damping: Vec<f64>,
    /// Per retained mode, body coordinates.
    pub b: Vec<Vector3<f64>>,
}

/// The 6x3 map from the body rate to the FE frame's rigid motion of A (translation, rotation).
pub fn body_to_interface(modal: &Modal) -> SMatrix<f64, 6, 3> {
    let r = Matrix3::from_fn(|i, j| modal.axes[j][i]);
    let det = r.determinant().signum();
    let attach = Vector3::from(modal.attach);
    let mut t = SMatrix::<f64, 6, 3>::zeros();
    for j in 0..3 {
        let rate = Vector3::ith(j, 1.0);
        let velocity = r.transpose() * rate.cross(&attach);
        let turn = r.transpose() * rate * det;
        for i in 0..3 {
            t[(i, j)] = velocity[i];
            t[(3 + i, j)] = turn[i];
        }
    }
    t
}

/// The constants of a modal appendage.
pub fn integrate_modal(modal: &Modal) -> ModalIntegrals {
    let t = body_to_interface(modal);
    let six = |m: &[[f64; 6]; 6]| Matrix6::from_fn(|i, j| m[i][j]);
    let frozen_inertia = t.transpose() * six(&modal.data.mass_all) * t;
    let c_matrix = t.transpose() * six(&modal.data.mass_free) * t;
    let mut out = ModalIntegrals {
        frozen_inertia,
        c_matrix,
        mu: Vec::new(),
        kappa: Vec::new(),
        damping: Vec::new(),
        b: Vec::new(),
    };
    for (k, mode) in modal.retained().iter().enumerate() {
        let m = mode.generalized_mass;
        let l = Vector6::from(mode.participation) * m;
        let kappa = mode.frequency * mode.frequency * m;
        out.mu.push(m);
        out.kappa.push(kappa);
        out.damping
            .push(2.0 * modal.damping.ratio(k) * (kappa * m).sqrt());
        out.b.push(t.transpose() * l);
    }
    out
}
