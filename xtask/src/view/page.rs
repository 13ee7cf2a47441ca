//! The page itself: the data of the scene, the modes and the motion as one JSON document,
//! inlined with the renderer (`page.html`, `viewer.css`, `viewer.js` beside this file, compiled
//! into the binary) into one HTML file.
//!
//! Numbers are written at fixed precision so that the page is deterministic and small: the
//! geometry and the eigenvalues in full (shortest round-trip form), the attitudes to 6
//! decimals, `||X||` and `V` to 6 significant digits, the participation shares to 4 decimals,
//! and deflections as integers in `[-QUANTUM, QUANTUM]` of the largest one (a mode's shape is
//! scaled to 1 already; a motion's by its largest deflection, stated in the data). A beam's
//! deflections are one list per beam: `w_2` at its nodes, then `w_3`, next to the plates'; an
//! appendage from modal data has one list of `sqrt(m_k / m) q_k` per mode, quantised alike
//! (not drawn: its data give no mode shapes), and in the geometry its interface point, frame,
//! mass, centre of mass and the covariance of its mass about that centre. The JSON is
//! put inside a `<script type="application/json">` element with every `<` escaped, so that
//! no name in a spec can end the element.

use super::modes::{Mode, Modes};
use super::motion::Motion;
use super::scene::Scene;
use crate::analyze::{Participation, Status};
use model_spec::{Formulation, Spec};
use serde_json::{Value, json};

/// The page's frame, with the placeholders `{{title}}`, `{{style}}`, `{{script}}`, `{{data}}`.
const TEMPLATE: &str = include_str!("page.html");
/// The page's style sheet.
const STYLE: &str = include_str!("viewer.css");
/// The renderer and the controls.
const SCRIPT: &str = include_str!("viewer.js");

/// Deflections are written as integers of this many parts of the largest one.
pub const QUANTUM: f64 = 999.0;

/// The plates' colours, in spec order (repeated after eight plates). None is red, green or
/// grey, which the body axes and the deflection colours use.
pub const PLATE_COLOURS: [&str; 8] = [
    "#1f77b4", "#ff7f0e", "#9467bd", "#17becf", "#8c564b", "#e377c2", "#bcbd22", "#7f7fbf",
];

/// The beams' colours, in spec order (repeated after six beams): none a plate's, red, green
/// or grey.
pub const BEAM_COLOURS: [&str; 6] = [
    "#e6a100", "#00917c", "#b0177f", "#6b6b00", "#1a2b6b", "#c0500a",
];

/// The colours of the appendages from modal data, in spec order (repeated after four): none a
/// plate's or a beam's, red, green or grey.
pub const MODAL_COLOURS: [&str; 4] = ["#4a148c", "#ff6f61", "#283593", "#f06292"];

/// The whole page.
pub fn render(
    spec: &Spec,
    scene: &Scene,
    modes: &Modes,
    motion: Option<&Motion>,
    formulation: Formulation,
    k: f64,
) -> String {
    let data = json!({
        "spec": spec_data(spec, scene, formulation, k),
        "modes": {
            "total": modes.total,
            "limit": super::modes::MAX_SHOWN,
            "shown": modes.shown.iter().map(mode_data).collect::<Vec<_>>(),
        },
        "motion": motion.map_or(Value::Null, |m| motion_data(m, formulation, k)),
    });
    let json = serde_json::to_string(&data)
        .expect("the page data are plain JSON")
        .replace('<', "\\u003c");
    TEMPLATE
        .replace("{{title}}", &format!("{} — cargo xtask view", spec.name))
        .replace("{{style}}", STYLE)
        .replace("{{script}}", SCRIPT)
        .replace("{{data}}", &json)
}

/// `x` to `digits` significant digits.
fn significant(x: f64, digits: usize) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    format!("{x:.*e}", digits.saturating_sub(1))
        .parse()
        .unwrap_or(x)
}

/// `x` to `digits` decimals.
fn decimals(x: f64, digits: i32) -> f64 {
    let scale = 10f64.powi(digits);
    let y = (x * scale).round() / scale;
    // No negative zero in the page.
    if y == 0.0 { 0.0 } else { y }
}

/// `value / largest` as an integer of [`QUANTUM`] parts.
fn quantised(value: f64, largest: f64) -> i64 {
    if largest > 0.0 {
        (value / largest * QUANTUM).round() as i64
    } else {
        0
    }
}

fn spec_data(spec: &Spec, scene: &Scene, formulation: Formulation, k: f64) -> Value {
    let plates: Vec<Value> = spec
        .plates
        .iter()
        .zip(&scene.plates)
        .enumerate()
        .map(|(p, (plate, mesh))| {
            json!({
                "name": plate.name,
                "size": plate.size,
                "offset": plate.offset,
                "rotation": plate.rotation(),
                "determinant": plate.determinant().round(),
                "edges": plate.edge_letters(),
                "modes": plate.modes,
                "basis": if plate.is_simply_supported() { "sine" } else { "Ritz" },
                "cells": mesh.cells,
                "colour": PLATE_COLOURS[p % PLATE_COLOURS.len()],
            })
        })
        .collect();
    let beams: Vec<Value> = spec
        .beams
        .iter()
        .zip(&scene.beams)
        .enumerate()
        .map(|(b, (beam, line))| {
            json!({
                "name": beam.name,
                "root": beam.root,
                "rotation": beam.rotation(),
                "determinant": beam.determinant().round(),
                "length": beam.length,
                "modes": beam.modes,
                "nodes": line.nodes.len(),
                "colour": BEAM_COLOURS[b % BEAM_COLOURS.len()],
                "tip": if beam.has_tip_body() {
                    json!({ "mass": beam.tip_mass, "inertia": beam.tip_inertia })
                } else {
                    Value::Null
                },
            })
        })
        .collect();
    let modals: Vec<Value> = spec
        .modals
        .iter()
        .zip(&scene.modals)
        .enumerate()
        .map(|(a, (modal, body))| {
            json!({
                "name": modal.name,
                "data": modal.data_file,
                "interface": modal.data.interface,
                "attach": modal.attach,
                "rotation": body.rotation,
                "determinant": modal.determinant().round(),
                "modes": modal.modes,
                "mass": body.mass,
                "offset": body.offset,
                "centre": body.centre,
                "gyration": body.gyration,
                "radius_of_gyration": body.radius_of_gyration(),
                "colour": MODAL_COLOURS[a % MODAL_COLOURS.len()],
            })
        })
        .collect();
    json!({
        "name": spec.name,
        "formulation": formulation.as_str(),
        "k": k,
        "alpha": spec.control.alpha,
        "inertia": spec.body.inertia,
        "dim": spec.dim(),
        "modal": spec.layout().modal,
        "reach": scene.reach,
        "plates": plates,
        "beams": beams,
        "modals": modals,
    })
}

fn shares(list: &[Participation]) -> Vec<Value> {
    list.iter()
        .map(|p| json!([p.coordinate, decimals(p.share, 4)]))
        .collect()
}

fn mode_data(mode: &Mode) -> Value {
    let e = &mode.eigenvalue;
    let status = match e.status {
        Status::Damped => "damped",
        Status::Undamped => "undamped",
        Status::Growing => "growing",
    };
    let deflections = |list: &[Vec<crate::analyze::linear::Complex64>]| -> Vec<Value> {
        list.iter()
            .map(|d| {
                let re: Vec<i64> = d.iter().map(|w| quantised(w.re, 1.0)).collect();
                let im: Vec<i64> = d.iter().map(|w| quantised(w.im, 1.0)).collect();
                // A real shape (every phase the same up to sign) needs no imaginary part.
                let im = if im.iter().all(|&v| v == 0) {
                    Vec::new()
                } else {
                    im
                };
                json!({ "re": re, "im": im })
            })
            .collect()
    };
    json!({
        "number": mode.number,
        "re": e.re,
        "im": e.im,
        "status": status,
        "label": e.mode,
        "participation": shares(&e.participation),
        "elastic": shares(&e.elastic_participation),
        "theta": mode.theta.map(|t| [decimals(t.re, 6), decimals(t.im, 6)]),
        "deflections": deflections(&mode.deflections),
        "beams": deflections(&mode.beam_deflections),
        "modals": deflections(&mode.modal_displacements),
    })
}

fn motion_data(m: &Motion, formulation: Formulation, k: f64) -> Value {
    let largest = m.largest_deflection;
    let frames = |list: &[Vec<Vec<f64>>]| -> Vec<Vec<Vec<i64>>> {
        list.iter()
            .map(|frame| {
                frame
                    .iter()
                    .map(|w| w.iter().map(|&x| quantised(x, largest)).collect())
                    .collect()
            })
            .collect()
    };
    json!({
        "formulation": formulation.as_str(),
        "k": k,
        "engine": m.engine,
        "times": m.times.iter().map(|&t| decimals(t, 6)).collect::<Vec<_>>(),
        "attitudes": m.attitudes.iter().map(|g| g.map(|x| decimals(x, 6))).collect::<Vec<_>>(),
        "largest_deflection": significant(largest, 6),
        "deflections": frames(&m.deflections),
        "beams": frames(&m.beam_deflections),
        "curves": {
            "t": m.curves.iter().map(|c| decimals(c[0], 6)).collect::<Vec<_>>(),
            "norm": m.curves.iter().map(|c| significant(c[1], 6)).collect::<Vec<_>>(),
            "lyapunov": m.curves.iter().map(|c| significant(c[2], 6)).collect::<Vec<_>>(),
        },
    })
}
