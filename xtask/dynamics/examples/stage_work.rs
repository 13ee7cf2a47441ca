//! The explicit methods' own work per step, apart from the right-hand side: integrates 806
//! damped oscillators (1612 states, the size of the paper's spec at 20 x 20 modes) whose
//! right-hand side costs a few operations per state, so that an instruction count
//! (`valgrind --tool=callgrind target/release/examples/stage_work dop853`) measures the stage
//! combinations, the error estimate and the dense output. Prints the method's counters and a
//! checksum of the final state at `t_end` (the second argument, default 2; equal checksums:
//! equal results bit for bit). The third argument sets the number of oscillators (default 806;
//! 4102 gives the 8204 states of four-plates).

use dynamics::integrate::{Method, Options, integrate};

fn main() {
    let method = match std::env::args().nth(1).as_deref() {
        Some("dopri5") => Method::Dopri5,
        Some("dop853") | None => Method::Dop853,
        Some(other) => {
            eprintln!("stage_work: unknown method {other} (dop853 or dopri5)");
            std::process::exit(2);
        }
    };
    let t_end: f64 = match std::env::args().nth(2).map(|a| a.parse()) {
        None => 2.0,
        Some(Ok(t)) => t,
        Some(Err(e)) => {
            eprintln!("stage_work: t_end: {e}");
            std::process::exit(2);
        }
    };
    let pairs: usize = match std::env::args().nth(3).map(|a| a.parse()) {
        None => 806,
        Some(Ok(p)) if p > 0 => p,
        Some(_) => {
            eprintln!("stage_work: the number of oscillators must be a positive integer");
            std::process::exit(2);
        }
    };
    let omega: Vec<f64> = (0..pairs)
        .map(|i| 1.0 + 29.0 * i as f64 / pairs as f64)
        .collect();
    let rhs = |_t: f64, y: &[f64], dy: &mut [f64]| {
        let (x, v) = y.split_at(pairs);
        let (dx, dv) = dy.split_at_mut(pairs);
        for i in 0..pairs {
            dx[i] = v[i];
            dv[i] = -omega[i] * omega[i] * x[i] - 0.01 * v[i];
        }
    };
    let y0: Vec<f64> = (0..2 * pairs)
        .map(|i| if i < pairs { 1.0 } else { 0.0 })
        .collect();
    let options = Options {
        method,
        rtol: 1e-9,
        ..Options::default()
    };
    let mut last = Vec::new();
    let stats = integrate(rhs, 0.0, &y0, t_end, 0.1, &options, |_, y| {
        last = y.to_vec()
    })
    .expect("the oscillators integrate");
    let checksum: f64 = last
        .iter()
        .enumerate()
        .map(|(i, v)| (i + 1) as f64 * v)
        .sum();
    println!(
        "{}: {} steps, {} rejected, {} rhs calls, checksum {checksum:e}",
        method.as_str(),
        stats.steps,
        stats.rejected,
        stats.rhs_calls
    );
}
