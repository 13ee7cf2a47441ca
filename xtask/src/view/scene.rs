//! The vehicle as the page draws it: each plate's frame `R_p`, offset `d_p`, size, edge
//! conditions and the mesh of points `x = (x1, x2)` of its domain at which deflections are
//! sampled, with the plate's mode shapes `phi_k(x)` at those points; each beam's root, axes,
//! length and the nodes `s` along it ([`BeamLine`]) with its mode shapes there; each appendage
//! from modal data as the rigid body its data describe ([`ModalBody`]).
//!
//! A plate point is `r0(x) = R_p (d_p + (x1, x2, 0))` and its deflection moves it along the
//! normal `n_p = R_p e3` (README, "The model"); the page applies exactly that, with `R_p` and
//! `d_p` as the spec gives them (a reflection, `det R_p = -1`, included). The mode shapes are
//! the model's own: `sin(m pi x1 / l1) sin(n pi x2 / l2)` in the order of
//! [`model_spec::Plate::mode_numbers`] for plates simply supported all round, and the oracle's
//! Ritz modes ([`oracle::ritz::RitzModes::value`], the modes of the constants behind
//! `analyze`) otherwise.
//!
//! The mesh is coarse on purpose: [`cells`] per side between [`MIN_CELLS`] and [`MAX_CELLS`],
//! four per half-wave of the plate's highest mode number along that side. That is enough for
//! the slow modes the page animates and keeps the page small and the drawing smooth at four
//! plates of 32 x 32 modes.
//!
//! A beam point is `r0(s) = r_b + s e'_1`, `s` in `[0, l]`, displaced by `w_2(s) e'_2 + w_3(s)
//! e'_3` with `w_c = sum_k q_ck phi_k(s)` (plane `e'_2` first in the state order). The shapes
//! are the clamped-free ones of the model, `phi_k(s) = cosh(beta s) - cos(beta s) - sigma_k
//! (sinh(beta s) - sin(beta s))`, `beta = lambda_k / l`, with `lambda_k` and `sigma_k` of
//! [`derive::appendage::beam::beam_modes`] (the tip body included), evaluated without the
//! cancellation of `cosh - sigma sinh` at large `lambda` ([`BeamShape`]). A beam has
//! [`BEAM_CELLS`] segments.
//!
//! An appendage from modal data has no geometry beyond its interface point A, its frame `R`
//! (the FE basic axes in body coordinates, `det R = -1` allowed) and its rigid-body mass
//! matrix `M_A^all` about A in the FE frame. From that matrix ([`modal_body`]): the mass `m`
//! (the translational block is `m Id`), the centre of mass `c` (the coupling block is
//! `M_tr = -m [c - A]x`, [`crate::import::rigid::centre`]) and the second moment of the mass
//! about c, `E_c = tr(J_A)/2 Id - J_A - m (c - A)(c - A)^T` (`J_A` the rotational block:
//! `J = int(|r|^2 Id - r r^T) dm` gives `int r r^T dm = tr(J)/2 Id - J`). `E_c / m`, turned
//! into body coordinates by `R . R^T`, is the covariance of the mass about c: its ellipsoid
//! (the ellipsoid of gyration) has the root-mean-square distances of the mass from c along
//! its principal axes as semi-axes. The data give no mode shapes, so the page moves the
//! appendage rigidly with the body; its modal coordinate `q_k` displaces its mass by
//! `sqrt(m_k / m) |q_k|` in the root-mean-square ([`ModalBody::mode_scales`]), which is what
//! the modes compare with the other appendages' deflections.

use crate::Failure;
use model_spec::{Beam, Modal, Plate, Spec};
use std::f64::consts::PI;

/// Fewest mesh cells along a plate side.
pub const MIN_CELLS: usize = 10;
/// Most mesh cells along a plate side.
pub const MAX_CELLS: usize = 16;

/// Mesh cells along a side with `modes` basis functions: four per half-wave, within
/// [`MIN_CELLS`, `MAX_CELLS`].
pub fn cells(modes: u32) -> usize {
    (4 * modes as usize).clamp(MIN_CELLS, MAX_CELLS)
}

/// One plate of the scene.
pub struct PlateMesh {
    /// Cells along `x1` and `x2`; the mesh has `(cells[0] + 1) * (cells[1] + 1)` nodes.
    pub cells: [usize; 2],
    /// The nodes `(x1, x2)`, `x2` fastest: node `i * (cells[1] + 1) + j` is
    /// `(i l1 / cells[0], j l2 / cells[1])`.
    pub nodes: Vec<[f64; 2]>,
    /// Per modal coordinate of the plate (state order), `phi_k` at every node.
    pub shapes: Vec<Vec<f64>>,
    /// Index of the plate's first modal coordinate in `q`.
    pub first_mode: usize,
}

impl PlateMesh {
    /// `sum_k q_k phi_k` at every node, for the plate's slice of a modal vector `q` (all
    /// modal coordinates of the model, in state order).
    pub fn deflection<T>(&self, q: &[T]) -> Vec<T>
    where
        T: Copy + Default + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
    {
        let mut out = vec![T::default(); self.nodes.len()];
        for (k, shape) in self.shapes.iter().enumerate() {
            let qk = q[self.first_mode + k];
            for (o, &phi) in out.iter_mut().zip(shape) {
                *o = *o + qk * phi;
            }
        }
        out
    }
}

/// Segments of a beam's polyline (it has one node more).
pub const BEAM_CELLS: usize = 23;

/// One clamped-free mode shape `phi(s)` of a beam, stable for large `lambda`.
#[derive(Clone, Copy, Debug)]
pub struct BeamShape {
    /// `lambda = beta l`.
    pub lambda: f64,
    /// The coefficient of `-(sinh - sin)`.
    pub sigma: f64,
    /// `rho = (1 - sigma) e^lambda`, computed without cancellation.
    pub rho: f64,
}

impl BeamShape {
    /// The shape of root `lambda` of a beam with tip mass ratio `m = m_t / (m' l)`: `rho` by
    /// the tip's shear condition, as [`derive::appendage::beam`] computes it.
    pub fn new(lambda: f64, m: f64) -> BeamShape {
        let e = (-lambda).exp();
        let (s, c) = lambda.sin_cos();
        let lm = lambda * m;
        let rho = (e + c + s + lm * (c - s - e))
            / (0.5 * (1.0 + e * e) + c * e + lm * (0.5 * (1.0 - e * e) - s * e));
        BeamShape {
            lambda,
            sigma: 1.0 - rho * e,
            rho,
        }
    }

    /// `phi` at `xi = s / l` in `[0, 1]`: `cosh x - sigma sinh x = (rho e^(x - lambda) + (1 +
    /// sigma) e^(-x)) / 2` with `x = lambda xi`, no term larger than the result by much.
    pub fn value(&self, xi: f64) -> f64 {
        let x = self.lambda * xi;
        let (sx, cx) = x.sin_cos();
        0.5 * (self.rho * (x - self.lambda).exp() + (1.0 + self.sigma) * (-x).exp()) - cx
            + self.sigma * sx
    }
}

/// One beam of the scene: its polyline and its mode shapes at the nodes.
pub struct BeamLine {
    /// The root `r_b`, body coordinates.
    pub root: [f64; 3],
    /// `R_b` row-major (columns `e'_1, e'_2, e'_3`), as [`Beam::rotation`].
    pub rotation: [[f64; 3]; 3],
    /// The arc lengths `s` of the nodes, `k l / BEAM_CELLS`.
    pub nodes: Vec<f64>,
    /// Per modal coordinate of the beam (state order): the bending plane (0: along `e'_2`,
    /// 1: along `e'_3`) and `phi_k` at every node.
    pub shapes: Vec<(usize, Vec<f64>)>,
    /// Index of the beam's first modal coordinate in `q`.
    pub first_mode: usize,
}

impl BeamLine {
    /// `r0(s) = r_b + s e'_1` in body coordinates.
    pub fn point(&self, s: f64) -> [f64; 3] {
        [0, 1, 2].map(|i| self.root[i] + s * self.rotation[i][0])
    }

    /// `(w_2, w_3)` at every node for the beam's slice of a modal vector `q` (all modal
    /// coordinates, state order), as one list: `w_2` at the nodes, then `w_3`.
    pub fn deflection<T>(&self, q: &[T]) -> Vec<T>
    where
        T: Copy + Default + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
    {
        let n = self.nodes.len();
        let mut out = vec![T::default(); 2 * n];
        for (k, (plane, shape)) in self.shapes.iter().enumerate() {
            let qk = q[self.first_mode + k];
            for (o, &phi) in out[plane * n..(plane + 1) * n].iter_mut().zip(shape) {
                *o = *o + qk * phi;
            }
        }
        out
    }
}

/// One appendage from modal data as the page draws it: a rigid body at its interface point
/// (module docs).
pub struct ModalBody {
    /// The interface point A, body coordinates.
    pub attach: [f64; 3],
    /// `R` row-major (columns: the FE basic axes in body coordinates), as [`Modal::rotation`].
    pub rotation: [[f64; 3]; 3],
    /// The total mass `m`, the mean of the diagonal of `M_A^all`'s translational block.
    pub mass: f64,
    /// `c - A` in the FE frame.
    pub offset: [f64; 3],
    /// The centre of mass `c = A + R (c - A)`, body coordinates.
    pub centre: [f64; 3],
    /// The covariance of the mass about c, `R (E_c / m) R^T`, body coordinates (m^2).
    pub gyration: [[f64; 3]; 3],
    /// Per retained mode (state order), `sqrt(m_k / m)`: the root-mean-square displacement of
    /// the appendage's mass per unit of `q_k` (the modes are mass-orthogonal).
    pub mode_scales: Vec<f64>,
    /// Index of the appendage's first modal coordinate in `q`.
    pub first_mode: usize,
}

impl ModalBody {
    /// The radius of gyration about c, `sqrt(tr(E_c) / m)`: the root-mean-square distance of
    /// the mass from c, at least the largest semi-axis of the ellipsoid of gyration.
    pub fn radius_of_gyration(&self) -> f64 {
        (0..3)
            .map(|i| self.gyration[i][i])
            .sum::<f64>()
            .max(0.0)
            .sqrt()
    }

    /// `sqrt(m_k / m) q_k` per mode for the appendage's slice of a modal vector `q` (all
    /// modal coordinates, state order).
    pub fn displacements<T>(&self, q: &[T]) -> Vec<T>
    where
        T: Copy + std::ops::Mul<f64, Output = T>,
    {
        self.mode_scales
            .iter()
            .enumerate()
            .map(|(k, &s)| q[self.first_mode + k] * s)
            .collect()
    }
}

/// Every plate's mesh and mode shapes, every beam's nodes and mode shapes, every appendage
/// from modal data as a rigid body, and the size of the vehicle.
pub struct Scene {
    /// One per plate, in spec order.
    pub plates: Vec<PlateMesh>,
    /// One per beam, in spec order.
    pub beams: Vec<BeamLine>,
    /// One per appendage from modal data, in spec order.
    pub modals: Vec<ModalBody>,
    /// The largest distance from the centre `O` of a plate corner, a beam's root or tip, an
    /// interface point A or the sphere of the radius of gyration about a centre of mass (1
    /// without appendages): the length unit of the page (camera, axes, amplitudes).
    pub reach: f64,
}

impl Scene {
    /// The scene of `spec`.
    pub fn new(spec: &Spec) -> Result<Scene, Failure> {
        let mut plates = Vec::new();
        let mut first_mode = 0;
        let mut reach: f64 = 0.0;
        for plate in &spec.plates {
            let mesh = plate_mesh(plate, first_mode)?;
            first_mode += plate.mode_count();
            for corner in [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]] {
                let x = [corner[0] * plate.size[0], corner[1] * plate.size[1]];
                reach = reach.max(norm(point(plate, x)));
            }
            plates.push(mesh);
        }
        let mut beams = Vec::new();
        for beam in &spec.beams {
            let line = beam_line(beam, first_mode);
            first_mode += beam.mode_count();
            for r in [line.point(0.0), line.point(beam.length)] {
                reach = reach.max(norm(r));
            }
            beams.push(line);
        }
        let mut modals = Vec::new();
        for modal in &spec.modals {
            let body = modal_body(modal, first_mode);
            first_mode += modal.modes;
            reach = reach
                .max(norm(body.attach))
                .max(norm(body.centre) + body.radius_of_gyration());
            modals.push(body);
        }
        Ok(Scene {
            plates,
            beams,
            modals,
            reach: if reach > 0.0 { reach } else { 1.0 },
        })
    }
}

/// `|r|`.
fn norm(r: [f64; 3]) -> f64 {
    (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt()
}

/// The rigid body of one appendage from modal data (module docs).
pub fn modal_body(modal: &Modal, first_mode: usize) -> ModalBody {
    let all = &modal.data.mass_all;
    let mass = (all[0][0] + all[1][1] + all[2][2]) / 3.0;
    let r = modal.rotation();
    // Without mass (data no FE model gives, but the reader accepts) the centre is A and
    // nothing has a size.
    let (offset, second) = if mass > 0.0 {
        let d = crate::import::rigid::centre(all, mass);
        let trace = all[3][3] + all[4][4] + all[5][5];
        let mut e = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let about_a = if i == j { trace / 2.0 } else { 0.0 } - all[3 + i][3 + j];
                e[i][j] = (about_a - mass * d[i] * d[j]) / mass;
            }
        }
        (d, e)
    } else {
        ([0.0; 3], [[0.0; 3]; 3])
    };
    let turned = |v: [f64; 3]| [0, 1, 2].map(|i| (0..3).map(|j| r[i][j] * v[j]).sum::<f64>());
    let centre = turned(offset);
    let gyration = [0, 1, 2].map(|i| {
        [0, 1, 2].map(|j| {
            (0..3)
                .map(|k| {
                    (0..3)
                        .map(|l| r[i][k] * second[k][l] * r[j][l])
                        .sum::<f64>()
                })
                .sum()
        })
    });
    ModalBody {
        attach: modal.attach,
        rotation: r,
        mass,
        offset,
        centre: [0, 1, 2].map(|i| modal.attach[i] + centre[i]),
        gyration,
        mode_scales: modal
            .retained()
            .iter()
            .map(|m| {
                if mass > 0.0 {
                    (m.generalized_mass / mass).sqrt()
                } else {
                    0.0
                }
            })
            .collect(),
        first_mode,
    }
}

/// `r0(x) = R_p (d_p + (x1, x2, 0))` in body coordinates.
pub fn point(plate: &Plate, x: [f64; 2]) -> [f64; 3] {
    let local = [
        plate.offset[0] + x[0],
        plate.offset[1] + x[1],
        plate.offset[2],
    ];
    let r = plate.rotation();
    [0, 1, 2].map(|i| r[i][0] * local[0] + r[i][1] * local[1] + r[i][2] * local[2])
}

/// The polyline of one beam with its mode shapes at the nodes.
pub fn beam_line(beam: &Beam, first_mode: usize) -> BeamLine {
    let l = beam.length;
    let nodes: Vec<f64> = (0..=BEAM_CELLS)
        .map(|k| l * k as f64 / BEAM_CELLS as f64)
        .collect();
    let m = beam.tip_mass / (beam.mass_per_length * l);
    let modes: Vec<BeamShape> = derive::appendage::beam::beam_modes(beam)
        .iter()
        .map(|mode| BeamShape::new(mode.lambda, m))
        .collect();
    let shapes = beam
        .mode_planes()
        .map(|(plane, k)| {
            let shape = modes[k as usize - 1];
            (plane, nodes.iter().map(|s| shape.value(s / l)).collect())
        })
        .collect();
    BeamLine {
        root: beam.root,
        rotation: beam.rotation(),
        nodes,
        shapes,
        first_mode,
    }
}

/// The mesh of one plate with its mode shapes at the nodes.
fn plate_mesh(plate: &Plate, first_mode: usize) -> Result<PlateMesh, Failure> {
    let cells = [cells(plate.modes[0]), cells(plate.modes[1])];
    let [l1, l2] = plate.size;
    let nodes: Vec<[f64; 2]> = (0..=cells[0])
        .flat_map(|i| {
            (0..=cells[1]).map(move |j| {
                [
                    l1 * i as f64 / cells[0] as f64,
                    l2 * j as f64 / cells[1] as f64,
                ]
            })
        })
        .collect();
    let shapes: Vec<Vec<f64>> = if plate.is_simply_supported() {
        plate
            .mode_numbers()
            .map(|(m, n)| {
                nodes
                    .iter()
                    .map(|x| {
                        (f64::from(m) * PI * x[0] / l1).sin()
                            * (f64::from(n) * PI * x[1] / l2).sin()
                    })
                    .collect()
            })
            .collect()
    } else {
        let ritz = oracle::ritz::RitzModes::new(plate, 0)
            .map_err(|e| Failure::input(format!("plate `{}`: {e}", plate.name)))?;
        (0..ritz.len())
            .map(|k| nodes.iter().map(|x| ritz.value(k, x[0], x[1])[0]).collect())
            .collect()
    };
    Ok(PlateMesh {
        cells,
        nodes,
        shapes,
        first_mode,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use derive::appendage::beam::beam_modes;

    fn spec(file: &str, text: &str) -> Spec {
        model_spec::parse_str(file, text)
            .unwrap_or_else(|e| panic!("{file}: {e:?}"))
            .0
    }

    fn boom_craft() -> Spec {
        spec(
            "boom-craft.toml",
            include_str!("../../../model-spec/boom-craft.toml"),
        )
    }

    fn fe_array() -> Spec {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../model-spec/fe-array.toml");
        model_spec::load(&path)
            .unwrap_or_else(|e| panic!("{}: {e:?}", path.display()))
            .0
    }

    fn close(got: [f64; 3], want: [f64; 3], what: &str) {
        for i in 0..3 {
            assert!(
                (got[i] - want[i]).abs() <= 1e-12 * want[i].abs().max(1.0),
                "{what}: {got:?}, expected {want:?}"
            );
        }
    }

    /// The mast of `fe-array`: its mass, centre of mass and mode scales as the numbers of its
    /// data file give them, read here as plain TOML: the entries `M(T1,R2) = m c_3`,
    /// `M(T3,R1) = m c_2`, `M(T2,R3) = m c_1` of `M_tr = -m [c]x` (the file is in m and kg),
    /// turned into body coordinates by the spec's axes and moved to its `attach`.
    #[test]
    fn the_mast_of_fe_array_sits_where_its_data_file_puts_its_mass() {
        let spec = fe_array();
        let scene = Scene::new(&spec).unwrap();
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../model-spec");
        let text = |name: &str| -> toml::Table {
            toml::from_str(&std::fs::read_to_string(root.join(name)).unwrap()).unwrap()
        };
        let spec_file = text("fe-array.toml");
        let entry = &spec_file["modal"].as_array().unwrap()[0];
        let data = text(entry["data"].as_str().unwrap());
        assert_eq!(data["units"]["length"].as_str(), Some("m"));
        assert_eq!(data["units"]["mass"].as_str(), Some("kg"));
        let number = |v: &toml::Value| v.as_float().unwrap();
        let all: Vec<Vec<f64>> = data["mass"]["all"]
            .as_array()
            .unwrap()
            .iter()
            .map(|row| row.as_array().unwrap().iter().map(number).collect())
            .collect();
        let vector = |v: &toml::Value| -> [f64; 3] {
            let a = v.as_array().unwrap();
            [0, 1, 2].map(|i| number(&a[i]))
        };
        let attach = vector(&entry["attach"]);
        let axes: Vec<[f64; 3]> = entry["axes"]
            .as_array()
            .unwrap()
            .iter()
            .map(vector)
            .collect();
        let m = all[0][0];
        let local = [all[1][5] / m, all[2][3] / m, all[0][4] / m];
        let want =
            [0, 1, 2].map(|i| attach[i] + (0..3).map(|j| axes[j][i] * local[j]).sum::<f64>());

        assert_eq!(scene.modals.len(), 1);
        let mast = &scene.modals[0];
        assert!((mast.mass - m).abs() <= 1e-14 * m, "mass {}", mast.mass);
        close(mast.offset, local, "c - A in the FE frame");
        close(mast.centre, want, "the centre of mass");
        // The mast stands along e3 above A, so its centre is above A.
        assert!(mast.centre[2] > attach[2]);
        assert!(scene.reach >= norm(mast.centre) + mast.radius_of_gyration());
        assert!(scene.reach >= norm(attach));
        // Plates first in the state order; sqrt(m_k / m) of the file's first `modes` modes.
        assert_eq!(
            mast.first_mode,
            spec.plates.iter().map(Plate::mode_count).sum::<usize>()
        );
        let modes = data["mode"].as_array().unwrap();
        let retained = entry["modes"].as_integer().unwrap() as usize;
        assert_eq!(mast.mode_scales.len(), retained);
        for (scale, mode) in mast.mode_scales.iter().zip(modes) {
            let want = (number(&mode["generalized_mass"]) / m).sqrt();
            assert!((scale - want).abs() <= 1e-14 * want, "{scale} vs {want}");
        }
    }

    /// Point masses about A in a mirrored FE frame (`det R = -1`) off the body's axes: the
    /// mass, the centre of mass and the covariance of the mass about it, in body
    /// coordinates, are those of the points placed in the body by `A + R r_j`; and the
    /// vehicle's size reaches the sphere of gyration when it is the farthest part.
    #[test]
    fn point_masses_in_a_mirrored_frame_give_their_centre_and_spread() {
        let mut spec = fe_array();
        let points = [
            (2.0, [0.5, 0.1, -0.2]),
            (3.0, [1.5, -0.4, 0.3]),
            (1.0, [-0.3, 0.8, 0.6]),
        ];
        // M_A of the points about A (in the FE frame), by its definition.
        let all = crate::import::rigid::about(&points, [0.0; 3]);
        let modal = &mut spec.modals[0];
        modal.data.mass_all = all;
        modal.axes = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]];
        modal.attach = [0.3, -0.2, 4.5];
        assert_eq!(modal.determinant(), -1.0);
        let (attach, axes) = (modal.attach, modal.axes);
        let placed: Vec<(f64, [f64; 3])> = points
            .iter()
            .map(|&(m, r)| {
                let p =
                    [0, 1, 2].map(|i| attach[i] + (0..3).map(|j| axes[j][i] * r[j]).sum::<f64>());
                (m, p)
            })
            .collect();
        let mass: f64 = points.iter().map(|p| p.0).sum();
        let centre = [0, 1, 2].map(|i| placed.iter().map(|(m, p)| m * p[i]).sum::<f64>() / mass);
        let scene = Scene::new(&spec).unwrap();
        let body = &scene.modals[0];
        assert!((body.mass - mass).abs() <= 1e-14 * mass);
        close(body.centre, centre, "the centre of mass");
        for i in 0..3 {
            for j in 0..3 {
                let want: f64 = placed
                    .iter()
                    .map(|(m, p)| m * (p[i] - centre[i]) * (p[j] - centre[j]))
                    .sum::<f64>()
                    / mass;
                let got = body.gyration[i][j];
                assert!(
                    (got - want).abs() <= 1e-12,
                    "covariance ({i}, {j}): {got} vs {want}"
                );
            }
        }
        let mut bare = spec.clone();
        bare.modals.clear();
        let farthest = norm(body.centre) + body.radius_of_gyration();
        assert!(farthest > Scene::new(&bare).unwrap().reach && farthest > norm(attach));
        assert_eq!(scene.reach, farthest);
        // A modal coordinate displaces the mass by sqrt(m_k / m) per unit, and only its own.
        let mut q = vec![0.0; spec.modal_count()];
        q[body.first_mode + 2] = -0.5;
        let d = body.displacements(&q);
        let m2 = spec.modals[0].retained()[2].generalized_mass;
        assert_eq!(d[2], -0.5 * (m2 / mass).sqrt());
        assert!(d.iter().enumerate().all(|(k, &x)| k == 2 || x == 0.0));
    }

    /// The last node of every beam is its tip `r_b + l e'_1`, the first its root, and each
    /// mode shape is 0 at the root and `BeamMode::tip_deflection` at the tip, in the planes and
    /// the state order of the spec (plates first).
    #[test]
    fn beam_nodes_run_from_root_to_tip_and_shapes_end_at_the_tip_deflection() {
        let spec = boom_craft();
        let scene = Scene::new(&spec).unwrap();
        assert_eq!(scene.beams.len(), 2);
        let mut first: usize = spec.plates.iter().map(Plate::mode_count).sum();
        for (beam, line) in spec.beams.iter().zip(&scene.beams) {
            assert_eq!(line.first_mode, first, "{}", beam.name);
            first += beam.mode_count();
            assert_eq!(line.nodes.len(), BEAM_CELLS + 1);
            assert_eq!(line.nodes[0], 0.0);
            assert_eq!(line.nodes[BEAM_CELLS], beam.length);
            let tip = line.point(line.nodes[BEAM_CELLS]);
            let root = line.point(line.nodes[0]);
            for i in 0..3 {
                let want = beam.root[i] + beam.length * beam.axes[0][i];
                assert!((tip[i] - want).abs() <= 1e-14, "{}: tip {tip:?}", beam.name);
                assert_eq!(root[i], beam.root[i]);
            }
            assert!(scene.reach >= norm(tip));
            let modes = beam_modes(beam);
            assert_eq!(line.shapes.len(), beam.mode_count());
            for ((plane, k), (p, shape)) in beam.mode_planes().zip(&line.shapes) {
                assert_eq!(plane, *p);
                let want = modes[k as usize - 1].tip_deflection;
                let got = shape[BEAM_CELLS];
                assert!(
                    (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                    "{} plane {plane} mode {k}: phi(l) = {got}, tip_deflection {want}",
                    beam.name
                );
                assert!(shape[0].abs() <= 1e-12, "phi(0) = {}", shape[0]);
            }
        }
    }

    /// `deflection` puts a coordinate of plane `e'_2` in the first half of the list and one of
    /// plane `e'_3` in the second, each times its shape.
    #[test]
    fn beam_deflection_is_w2_then_w3() {
        let spec = boom_craft();
        let scene = Scene::new(&spec).unwrap();
        let n = BEAM_CELLS + 1;
        let line = &scene.beams[1];
        let beam = &spec.beams[1];
        let mut q = vec![0.0; spec.modal_count()];
        // Mode 2 of plane e'_2 and mode 1 of plane e'_3.
        q[line.first_mode + 1] = 0.5;
        q[line.first_mode + beam.modes[0] as usize] = -2.0;
        let w = line.deflection(&q);
        assert_eq!(w.len(), 2 * n);
        for k in 0..n {
            assert_eq!(w[k], 0.5 * line.shapes[1].1[k]);
            assert_eq!(w[n + k], -2.0 * line.shapes[beam.modes[0] as usize].1[k]);
        }
        // The first beam's coordinates move only the first beam.
        assert!(scene.beams[0].deflection(&q).iter().all(|&x| x == 0.0));
    }

    /// Without plates the length unit is the farthest beam tip; the shapes stay bounded and
    /// agree with the oracle's cantilever at the highest mode count (`lambda` near 200, where
    /// `cosh - sigma sinh` evaluated naively loses every digit).
    #[test]
    fn beam_only_scene_reaches_the_tips_and_high_modes_are_stable() {
        let text = include_str!("../../../model-spec/boom-array.toml").replacen(
            "modes = [10, 10]",
            "modes = [64, 64]",
            1,
        );
        let spec = spec("boom-array.toml", &text);
        assert!(spec.plates.is_empty());
        let scene = Scene::new(&spec).unwrap();
        let farthest = spec
            .beams
            .iter()
            .zip(&scene.beams)
            .map(|(b, line)| norm(line.point(b.length)))
            .fold(0.0, f64::max);
        assert_eq!(scene.reach, farthest);
        assert!((farthest - 6.8).abs() < 1e-12);
        let beam = &spec.beams[0];
        let (m, j) = (
            beam.tip_mass / (beam.mass_per_length * beam.length),
            beam.tip_inertia / (beam.mass_per_length * beam.length.powi(3)),
        );
        let modes = beam_modes(beam);
        assert_eq!(modes.len(), 64);
        assert!(modes[63].lambda > 190.0);
        for mode in &modes {
            let shape = BeamShape::new(mode.lambda, m);
            let oracle = oracle::cantilever::CantileverMode::new(mode.lambda, m, j);
            for i in 0..=200 {
                let xi = i as f64 / 200.0;
                let (got, want) = (shape.value(xi), oracle.shape(xi)[0]);
                assert!(
                    got.is_finite() && got.abs() < 3.0,
                    "lambda {}: {got}",
                    mode.lambda
                );
                assert!(
                    (got - want).abs() <= 1e-9,
                    "lambda {} xi {xi}: {got} vs the oracle's {want}",
                    mode.lambda
                );
            }
        }
    }
}
