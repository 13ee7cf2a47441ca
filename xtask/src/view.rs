//! `cargo xtask view`: one self-contained HTML page that shows a spec's spacecraft in 3-D,
//! animates the modes of `analyze` and, with `--simulate`, plays back the closed loop.
//!
//! The page is the spec's data plus a small hand-written Canvas-2D renderer (the assets under
//! `view/`: `page.html`, `viewer.css`, `viewer.js`), so it opens from disk with no network
//! access. Its data come from the code paths of the other commands, computed once here:
//!
//! - the geometry from the spec's plates ([`scene`]): `r0(x) = R_p (d_p + (x1, x2, 0))`, the
//!   normal `R_p e3`, the edge conditions, the mesh on which deflections are sampled; and
//!   from its beams: `r0(s) = r_b + s e'_1` at nodes along each, with the clamped-free mode
//!   shapes there; and from its appendages from modal data: the interface point, the FE
//!   frame, the mass, the centre of mass and the ellipsoid of gyration from `M_A^all`, drawn
//!   rigid with the body (the data give no mode shapes);
//! - the modes from [`crate::analyze::analyze`] (labels, participation shares) and the
//!   eigenvectors of the same structured solver ([`modes`]), turned into the body's rotation
//!   `theta`, each plate's deflection `w_p = sum_k q_k phi_k` on the mesh, each beam's
//!   `(w_2, w_3)` at its nodes and each modal appendage's `sqrt(m_k / m) q_k`;
//! - the motion from [`crate::simulate::simulate_plan`] with the engine `simulate` uses by
//!   default ([`motion`]): the attitude `G = g~ + Id`, the deflections, `||X||` and `V`.
//!
//! The page is written atomically by [`crate::workspace::write_atomically`], after everything
//! has been computed, so a bad spec or a failed simulation writes nothing. The same spec and
//! options give a byte-identical page: the numbers are rounded to fixed digits, the mode list
//! follows `analyze`'s order, and nothing depends on time or paths.

pub mod modes;
pub mod motion;
pub mod page;
pub mod scene;

use crate::Failure;
use crate::engine::EngineKind;
use crate::options::ModelOptions;
use crate::workspace;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The directory of the page unless `--out` says otherwise (relative to the current
/// directory).
pub const DEFAULT_OUT: &str = "target/view";

/// Options of `cargo xtask view`.
#[derive(Clone, Debug, clap::Args)]
pub struct Args {
    /// `--spec` and `--modes`.
    #[command(flatten)]
    pub model: ModelOptions,
    /// `--formulation`, `--k` and `--alpha` of the modes and the motion.
    #[command(flatten)]
    pub closed_loop: crate::options::LoopOptions,
    /// Also simulate the closed loop from the paper's X(0) and play it back in the page.
    #[arg(long)]
    pub simulate: bool,
    /// Final time of the simulation.
    #[arg(long, default_value_t = crate::simulate::DEFAULT_T_END, requires = "simulate")]
    pub t_end: f64,
    /// Which implementation evaluates the model in the simulation (as for `simulate`).
    #[arg(long, value_enum, default_value_t = EngineKind::Generated, requires = "simulate")]
    pub engine: EngineKind,
    /// Output directory of `<name>.html`; default `target/view/`.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs the task.
pub fn run(args: &Args) -> Result<(), Failure> {
    let start = Instant::now();
    let mut spec = args.model.load()?;
    let (formulation, k) = args.closed_loop.apply(&mut spec)?;
    let scene = scene::Scene::new(&spec)?;
    let modes = modes::modes(&spec, &scene, formulation, k)?;
    let motion = if args.simulate {
        Some(motion::motion(args, &spec, &scene, formulation, k)?)
    } else {
        None
    };
    let html = page::render(&spec, &scene, &modes, motion.as_ref(), formulation, k);
    let path = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_OUT))
        .join(format!("{}.html", spec.name));
    workspace::write_atomically(&path, &html)?;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "spec `{}`: {} plate(s){}{}, {} of {} eigenvalues animated{}",
        spec.name,
        spec.plates.len(),
        if spec.beams.is_empty() {
            String::new()
        } else {
            format!(", {} beam(s)", spec.beams.len())
        },
        if spec.modals.is_empty() {
            String::new()
        } else {
            format!(", {} appendage(s) from modal data", spec.modals.len())
        },
        modes.shown.len(),
        modes.total,
        motion.as_ref().map_or(String::new(), |m| format!(
            ", motion of {} frames to t = {}",
            m.times.len(),
            args.t_end
        ))
    );
    let _ = writeln!(
        text,
        "wrote {} ({} bytes) in {:.2} s",
        shown(&path),
        html.len(),
        start.elapsed().as_secs_f64()
    );
    crate::terminal::print(&text)
}

/// The path as the user should read it: relative to the workspace when inside it.
fn shown(path: &Path) -> String {
    workspace::relative(&workspace::root(), path)
}
