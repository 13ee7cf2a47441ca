//! `casadi-check SPEC MODES FORMULATION < state`: prints `evaluator <values>` and, when the
//! spec is the paper's and the grid is committed (1x1, 3x3), `generated <values>`: the
//! closed loop at the state read from stdin (whitespace-separated numbers). The CasADi
//! script compares its own model with these lines.

use model_spec::Formulation;
use std::io::Read;

/// One output line: a label and the values in shortest round-trip form.
fn line(label: &str, values: &[f64]) {
    let text: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
    println!("{label} {}", text.join(" "));
}

/// Closed loop of a committed generated module at `x`, in the requested formulation.
macro_rules! generated_closed_loop {
    ($module:path, $x:expr, $formulation:expr) => {{
        use $module as model;
        let mut params = model::Params::default();
        params.formulation = match $formulation {
            Formulation::Paper => model::Formulation::Paper,
            Formulation::Consistent => model::Formulation::Consistent,
        };
        let m = model::Model::new(&params).expect("default parameters");
        let x: [f64; model::DIM] = $x.try_into().expect("state of length DIM");
        m.closed_loop(&x).to_vec()
    }};
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, spec_path, modes, formulation] = args.as_slice() else {
        eprintln!("usage: casadi-check SPEC MODES FORMULATION < state");
        std::process::exit(2);
    };
    let (spec, _) = model_spec::load(std::path::Path::new(spec_path)).expect("spec loads");
    let modes = model_spec::parse_modes(modes).expect("a grid like 3x3");
    let formulation = Formulation::from_name(formulation).expect("paper or consistent");
    let is_paper = spec.name == "paper";
    let spec = spec.with_modes(modes);
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .expect("state on stdin");
    let x: Vec<f64> = text
        .split_whitespace()
        .map(|s| s.parse().expect("a number"))
        .collect();
    let evaluator = oracle::Evaluator::new(&spec, formulation, spec.control.k, spec.control.alpha)
        .expect("the evaluator accepts the spec");
    line(
        "evaluator",
        &evaluator.closed_loop(&x).expect("state length"),
    );
    let generated = match (is_paper, modes) {
        (true, [1, 1]) => Some(generated_closed_loop!(generated::paper, x, formulation)),
        (true, [3, 3]) => Some(generated_closed_loop!(generated::paper_3x3, x, formulation)),
        _ => None,
    };
    if let Some(values) = generated {
        line("generated", &values);
    }
}
