//! Criterion benchmarks of `closed_loop` at 10x10 (generated and evaluator) and 20x20
//! (generated, both the parametric `Model` and `Baked`) on the paper spec, with the state of
//! `cargo xtask bench`. Group names read `closed_loop/<grid>/<engine>`.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn paper_spec(modes: [u32; 2]) -> model_spec::Spec {
    let path = xtask::workspace::root().join("model-spec/paper.toml");
    xtask::spec::load_spec(&path)
        .expect("model-spec/paper.toml loads")
        .with_modes(modes)
}

macro_rules! bench_generated {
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
        $c.bench_function(concat!("closed_loop/", $grid, "/baked"), |b| {
            b.iter(|| {
                model::Baked.closed_loop_into(black_box(&x), &mut dx);
                black_box(&mut dx);
            })
        });
        state
    }};
}

fn closed_loop(c: &mut Criterion) {
    let state = bench_generated!(c, "10x10", [10, 10], bench_large::paper_10x10);
    let spec = paper_spec([10, 10]);
    let evaluator = oracle::Evaluator::from_spec(&spec).expect("the evaluator accepts the spec");
    let mut out = vec![0.0; state.len()];
    c.bench_function("closed_loop/10x10/evaluator", |b| {
        b.iter(|| {
            evaluator
                .closed_loop_into(black_box(&state), &mut out)
                .expect("state length");
            black_box(&mut out);
        })
    });
    bench_generated!(c, "20x20", [20, 20], bench_large::paper_20x20);
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
