//! The vehicle as the page draws it: each plate's frame `R_p`, offset `d_p`, size, edge
//! conditions and the mesh of points `x = (x1, x2)` of its domain at which deflections are
//! sampled, with the plate's mode shapes `phi_k(x)` at those points.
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

use crate::Failure;
use model_spec::{Plate, Spec};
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

/// Every plate's mesh and mode shapes, and the size of the vehicle.
pub struct Scene {
    /// One per plate, in spec order.
    pub plates: Vec<PlateMesh>,
    /// The largest distance of a plate corner from the centre `O` (1 without plates): the
    /// length unit of the page (camera, axes, amplitudes).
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
        Ok(Scene {
            plates,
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
