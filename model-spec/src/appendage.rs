//! The appendage as one kind-independent view of the spec: [`Appendage`] and its kind.

use crate::{Beam, Damping, Modal, Plate};

/// What kind of elastic appendage a part of the model is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AppendageKind {
    /// A Kirchhoff plate (`[[plate]]`).
    Plate,
    /// An Euler–Bernoulli beam (`[[beam]]`).
    Beam,
    /// Finite-element modal data (`[[modal]]`).
    Modal,
}

impl AppendageKind {
    /// The word used in reports and JSON: `plate`, `beam`.
    pub fn as_str(self) -> &'static str {
        match self {
            AppendageKind::Plate => "plate",
            AppendageKind::Beam => "beam",
            AppendageKind::Modal => "modal",
        }
    }
}

/// One appendage of a spec, whatever its kind.
#[derive(Clone, Copy, Debug)]
pub enum Appendage<'a> {
    /// A plate.
    Plate(&'a Plate),
    /// A beam.
    Beam(&'a Beam),
    /// Modal data.
    Modal(&'a Modal),
}

impl<'a> Appendage<'a> {
    /// Its kind.
    pub fn kind(self) -> AppendageKind {
        match self {
            Appendage::Plate(_) => AppendageKind::Plate,
            Appendage::Beam(_) => AppendageKind::Beam,
            Appendage::Modal(_) => AppendageKind::Modal,
        }
    }

    /// Its name.
    pub fn name(self) -> &'a str {
        match self {
            Appendage::Plate(p) => &p.name,
            Appendage::Beam(b) => &b.name,
            Appendage::Modal(m) => &m.name,
        }
    }

    /// Its number of modal coordinates.
    pub fn mode_count(self) -> usize {
        match self {
            Appendage::Plate(p) => p.mode_count(),
            Appendage::Beam(b) => b.mode_count(),
            Appendage::Modal(m) => m.modes,
        }
    }

    /// The labels of its modes in state order.
    pub fn mode_labels(self) -> Vec<String> {
        match self {
            Appendage::Plate(p) => p.mode_labels(),
            Appendage::Beam(b) => b.mode_labels(),
            Appendage::Modal(m) => m.mode_labels(),
        }
    }

    /// Its damping ratios.
    pub fn damping(self) -> &'a Damping {
        match self {
            Appendage::Plate(p) => &p.damping,
            Appendage::Beam(b) => &b.damping,
            Appendage::Modal(m) => &m.damping,
        }
    }

    /// Its frame: columns are its axes in body coordinates, row-major as
    /// [`Plate::rotation`].
    pub fn rotation(self) -> [[f64; 3]; 3] {
        match self {
            Appendage::Plate(p) => p.rotation(),
            Appendage::Beam(b) => b.rotation(),
            Appendage::Modal(m) => m.rotation(),
        }
    }
}
