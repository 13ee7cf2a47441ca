//! Criterion benchmarks of `closed_loop`: the generated code against the runtime evaluator
//! (`oracle::Evaluator`) on the paper spec, at the committed grids 1x1 (`generated::paper`)
//! and 3x3 (`generated::paper_3x3`). Group names read `closed_loop/<grid>/<engine>`.
//!
//! Larger grids (10x10, 20x20) are not committed models: `tests/bench-large/` (a crate outside
//! the workspace, so that the tests never compile a 20x20 module) emits them in a build script
//! and benchmarks them with criterion; `cargo xtask bench` times every grid as well.
//!
//! Both engines see the same state as `cargo xtask bench` (`xtask::bench::bench_state`).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

/// The paper spec with every plate at `modes` (the spec file itself is 1x1).
fn paper_spec(modes: [u32; 2]) -> model_spec::Spec {
    let path = xtask::workspace::root().join("model-spec/paper.toml");
    let spec = xtask::spec::load_spec(&path).expect("model-spec/paper.toml loads");
    if modes == [1, 1] {
        spec
    } else {
        spec.with_modes(modes)
            .expect("the paper spec has no per-mode damping")
    }
}

/// Times the evaluator of `spec` on `state` (its own formulation and gains).
fn bench_evaluator(c: &mut Criterion, name: &str, spec: &model_spec::Spec, state: &[f64]) {
    let evaluator = oracle::Evaluator::from_spec(spec).expect("the evaluator accepts the spec");
    let mut out = vec![0.0; state.len()];
    c.bench_function(name, |b| {
        b.iter(|| {
            evaluator
                .closed_loop_into(black_box(state), &mut out)
                .expect("state length");
            black_box(&mut out);
        })
    });
}

/// One grid: the generated module `$module` and the evaluator of the same spec.
macro_rules! bench_grid {
    ($c:expr, $grid:literal, $modes:expr, $module:path) => {{
        use $module as model;
        let spec = paper_spec($modes);
        let state = xtask::bench::bench_state(spec.modal_count());
        let x: [f64; model::DIM] = state.clone().try_into().expect("DIM matches the spec");
        let m = model::Model::new(&model::Params::default()).expect("default parameters");
        let mut dx = [0.0; model::DIM];
        $c.bench_function(concat!("closed_loop/", $grid, "/generated"), |b| {
            b.iter(|| {
                m.closed_loop_into(black_box(&x), &mut dx);
                black_box(&mut dx);
            })
        });
        bench_evaluator(
            $c,
            concat!("closed_loop/", $grid, "/evaluator"),
            &spec,
            &state,
        );
    }};
}

fn closed_loop(c: &mut Criterion) {
    bench_grid!(c, "1x1", [1, 1], generated::paper);
    bench_grid!(c, "3x3", [3, 3], generated::paper_3x3);
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
