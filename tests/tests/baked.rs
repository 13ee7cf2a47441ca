//! `Baked`, the state functions with the spec's default constants written as literals, gives
//! the same results as `Model::new(&Params::default())` to the bit: the literals are computed
//! by interpreting the very programs `Model::new` runs, and printed so that they read back
//! exactly; the compiler may only fold exact identities (`x * 1.0`).

use plate_tests::random::{Amplitudes, Attitude, ModalRates, Rng, state, torque};

macro_rules! same_bits {
    ($model:ident, $seed:expr) => {{
        use generated::$model::{Baked, DIM, Model, Params};
        let model = Model::new(&Params::default()).unwrap();
        let baked = Baked;
        let mut rng = Rng::new($seed);
        for case in 0..200 {
            let attitude = if case % 4 == 0 {
                Attitude::Arbitrary
            } else {
                Attitude::Rotation
            };
            let x: [f64; DIM] = state(&mut rng, attitude, Amplitudes::Uniform, ModalRates::Uniform);
            let f = torque(&mut rng);
            let (mut a, mut b) = ([0.0; DIM], [0.0; DIM]);
            model.rhs_into(&x, &f, &mut a);
            baked.rhs_into(&x, &f, &mut b);
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "rhs at {x:?}");
            model.closed_loop_into(&x, &mut a);
            baked.closed_loop_into(&x, &mut b);
            assert_eq!(
                a.map(f64::to_bits),
                b.map(f64::to_bits),
                "closed loop at {x:?}"
            );
            assert_eq!(
                model.control(&x).map(f64::to_bits),
                baked.control(&x).map(f64::to_bits)
            );
            assert_eq!(model.lyapunov(&x).to_bits(), baked.lyapunov(&x).to_bits());
        }
    }};
}

#[test]
fn paper_baked_is_bit_identical() {
    same_bits!(paper, 11);
}

#[test]
fn paper_3x3_baked_is_bit_identical() {
    same_bits!(paper_3x3, 12);
}

#[test]
fn three_plates_baked_is_bit_identical() {
    same_bits!(three_plates, 13);
}

#[test]
fn cantilever_pair_baked_is_bit_identical() {
    same_bits!(cantilever_pair, 14);
}

#[test]
fn mixed_spacecraft_baked_is_bit_identical() {
    same_bits!(mixed_spacecraft, 15);
}

#[test]
fn boom_craft_baked_is_bit_identical() {
    same_bits!(boom_craft, 16);
}
