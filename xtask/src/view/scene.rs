//! The vehicle as the page draws it: each plate's frame `R_p`, offset `d_p`, size, edge
//! conditions and the mesh of points `x = (x1, x2)` of its domain at which deflections are
//! sampled, with the plate's mode shapes `phi_k(x)` at those points; each beam's root, axes,
//! length and the nodes `s` along it ([`BeamLine`]) with its mode shapes there.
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

use crate::Failure;
use model_spec::{Beam, Plate, Spec};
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

/// Every plate's mesh and mode shapes, every beam's nodes and mode shapes, and the size of the
/// vehicle.
pub struct Scene {
    /// One per plate, in spec order.
    pub plates: Vec<PlateMesh>,
    /// One per beam, in spec order.
    pub beams: Vec<BeamLine>,
    /// The largest distance of a plate corner or a beam's root or tip from the centre `O` (1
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
                let r = point(plate, x);
                reach = reach.max((r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt());
            }
            plates.push(mesh);
        }
        let mut beams = Vec::new();
        for beam in &spec.beams {
            let line = beam_line(beam, first_mode);
            first_mode += beam.mode_count();
            for r in [line.point(0.0), line.point(beam.length)] {
                reach = reach.max((r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt());
            }
            beams.push(line);
        }
        Ok(Scene {
            plates,
            beams,
            reach: if reach > 0.0 { reach } else { 1.0 },
        })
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

    fn norm(r: [f64; 3]) -> f64 {
        (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt()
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
