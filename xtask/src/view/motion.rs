//! The closed-loop motion the page plays back: one run of [`crate::simulate`] from the paper's
//! `X(0)`, by the same plan and engine (`--engine`, by default the generated code as for
//! `cargo xtask simulate`), thinned to frames.
//!
//! Each frame holds the attitude `G = g~ + Id` (rows `g_i`, so that a body point `r` is at `G r`
//! in the frame of the initial axes), each plate's deflection `w_p = sum_k q_k phi_k` at its
//! mesh nodes and each beam's `(w_2, w_3)` at its nodes (an appendage from modal data moves
//! with the attitude alone: its data give no mode shapes). At most [`MAX_FRAMES`] frames, and
//! fewer when the appendages have many nodes, so
//! that the frames hold at most [`FRAME_NUMBERS`] numbers; the page interpolates between them.
//! `||X(t)||` and `V(t)` are kept at every output sample for the plots.

use super::Args;
use super::scene::Scene;
use crate::Failure;
use crate::simulate::{self, Run};
use model_spec::{Formulation, Spec};

/// Most frames of a playback.
pub const MAX_FRAMES: usize = 401;
/// Most numbers (attitudes and deflections) in the frames of a playback.
pub const FRAME_NUMBERS: usize = 60_000;

/// The motion of the closed loop, as the page plays it.
pub struct Motion {
    /// The engine that evaluated the model (`generated` or `interp`).
    pub engine: &'static str,
    /// The times of the frames.
    pub times: Vec<f64>,
    /// `G = g~ + Id` per frame, row-major.
    pub attitudes: Vec<[f64; 9]>,
    /// Per frame, per plate, the deflection at the mesh nodes.
    pub deflections: Vec<Vec<Vec<f64>>>,
    /// Per frame, per beam, `w_2` at the nodes then `w_3`.
    pub beam_deflections: Vec<Vec<Vec<f64>>>,
    /// The largest deflection magnitude over all frames, plates and beams (each bending
    /// plane apart).
    pub largest_deflection: f64,
    /// `(t, ||X(t)||, V(t))` at every output sample.
    pub curves: Vec<[f64; 3]>,
}

/// Simulates `spec` as `cargo xtask simulate --formulation F --k K --t-end T --engine E` would
/// and thins the trajectory to frames.
pub fn motion(
    args: &Args,
    spec: &Spec,
    scene: &Scene,
    formulation: Formulation,
    k: f64,
) -> Result<Motion, Failure> {
    let options = simulate::Args {
        model: args.model.clone(),
        formulation: vec![formulation],
        k: Some(format!("{k}")),
        alpha: args.closed_loop.alpha.clone(),
        t_end: args.t_end,
        engine: args.engine,
        ..simulate::Args::default()
    };
    let plan = simulate::plan(&options)?;
    // The same spec as the page's (up to the attitude weights, which the plan keeps apart).
    debug_assert!(
        plan.spec.plates == spec.plates
            && plan.spec.beams == spec.beams
            && plan.spec.modals == spec.modals
            && plan.alpha == spec.control.alpha
    );
    let show_progress = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let runs: Vec<Run> = simulate::simulate_plan(&plan, show_progress)?;
    let samples = &runs[0].trajectory.samples;
    if samples.is_empty() {
        return Err(Failure::other("the simulation returned no samples"));
    }
    let layout = spec.layout();
    let nodes: usize = scene.plates.iter().map(|p| p.nodes.len()).sum::<usize>()
        + scene.beams.iter().map(|b| 2 * b.nodes.len()).sum::<usize>();
    let frames = (FRAME_NUMBERS / (9 + nodes)).clamp(2, MAX_FRAMES);
    let stride = samples.len().div_ceil(frames).max(1);
    let mut picked: Vec<usize> = (0..samples.len()).step_by(stride).collect();
    if picked.last() != Some(&(samples.len() - 1)) {
        picked.push(samples.len() - 1);
    }
    let mut motion = Motion {
        engine: args.engine.as_str(),
        times: Vec::new(),
        attitudes: Vec::new(),
        deflections: Vec::new(),
        beam_deflections: Vec::new(),
        largest_deflection: 0.0,
        curves: samples.iter().map(|s| [s.t, s.norm, s.lyapunov]).collect(),
    };
    for i in picked {
        let s = &samples[i];
        let g = &s.x[layout.attitude_range()];
        let mut attitude = [0.0; 9];
        for (a, (j, g)) in attitude.iter_mut().zip(g.iter().enumerate()) {
            *a = g + if j % 4 == 0 { 1.0 } else { 0.0 };
        }
        let q = &s.x[layout.deflection_range()];
        let deflections: Vec<Vec<f64>> = scene.plates.iter().map(|p| p.deflection(q)).collect();
        let beam_deflections: Vec<Vec<f64>> = scene.beams.iter().map(|b| b.deflection(q)).collect();
        for w in deflections.iter().chain(&beam_deflections).flatten() {
            motion.largest_deflection = motion.largest_deflection.max(w.abs());
        }
        motion.times.push(s.t);
        motion.attitudes.push(attitude);
        motion.deflections.push(deflections);
        motion.beam_deflections.push(beam_deflections);
    }
    Ok(motion)
}
