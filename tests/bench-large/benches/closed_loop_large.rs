//! Criterion benchmarks of `closed_loop` on the paper spec with the state of `cargo xtask
//! bench`: at 10x10 the table form, the straight-line form (its `Model` and `Baked`) and the
//! evaluator; at 20x20 the table form. Group names read `closed_loop/<grid>/<engine>`.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn paper_spec(modes: [u32; 2]) -> model_spec::Spec {
    let path = xtask::workspace::root().join("model-spec/paper.toml");
    xtask::spec::load_spec(&path)
        .expect("model-spec/paper.toml loads")
        .with_modes(modes)
        .expect("the paper spec has no per-mode damping")
}

macro_rules! bench_generated {
    ($c:expr, $grid:literal, $engine:literal, $modes:expr, $module:path) => {{
        use $module as model;
        let spec = paper_spec($modes);
        let state = xtask::bench::bench_state(spec.modal_count());
        let x: [f64; model::DIM] = state.clone().try_into().expect("DIM matches the spec");
        let m = model::Model::new(&model::Params::default()).expect("default parameters");
        let mut dx = [0.0; model::DIM];
        $c.bench_function(concat!("closed_loop/", $grid, "/", $engine), |b| {
            b.iter(|| {
                m.closed_loop_into(black_box(&x), &mut dx);
                black_box(&mut dx);
            })
        });
        state
    }};
}

fn closed_loop(c: &mut Criterion) {
    let state = bench_generated!(c, "10x10", "tables", [10, 10], bench_large::paper_10x10);
    bench_generated!(
        c,
        "10x10",
        "straight",
        [10, 10],
        bench_large::paper_10x10_straight
    );
    {
        use bench_large::paper_10x10_straight as model;
        let x: [f64; model::DIM] = state.clone().try_into().expect("DIM matches the spec");
        let mut dx = [0.0; model::DIM];
        c.bench_function("closed_loop/10x10/straight-baked", |b| {
            b.iter(|| {
                model::Baked.closed_loop_into(black_box(&x), &mut dx);
                black_box(&mut dx);
            })
        });
    }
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
    bench_generated!(c, "20x20", "tables", [20, 20], bench_large::paper_20x20);
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
