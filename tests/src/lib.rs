//! Shared helpers of the integration tests: a seeded generator and random states
//! ([`random`]), error measures ([`compare`]), the committed specs ([`specs`]) and the
//! lowered programs run by the interpreter ([`interpreter`]).

/// The generated module's `Formulation` (of module `$m`) for a `model_spec::Formulation`.
#[macro_export]
macro_rules! to_generated {
    ($m:ident, $formulation:expr) => {
        match $formulation {
            model_spec::Formulation::Paper => $m::Formulation::Paper,
            model_spec::Formulation::Consistent => $m::Formulation::Consistent,
        }
    };
}

pub mod fuzzing;
pub mod random {
    //! The random states and torques of the tests, drawn from the shared fixed-seed generator
    //! and rotations of the `seeded` crate (deterministic: a failure reproduces).

    pub use seeded::{Rng, rotation};

    /// How the attitude part `g~ = G - Id` (row-major, `X[0..9]`) of a state is drawn.
    #[derive(Clone, Copy, Debug)]
    pub enum Attitude {
        /// From a uniformly random rotation ([`rotation`]).
        Rotation,
        /// Every entry uniform in `[-1, 1]` (the equations do not need `G` orthogonal).
        Arbitrary,
    }

    /// How the modal amplitudes `q_k` are drawn.
    #[derive(Clone, Copy, Debug)]
    pub enum Amplitudes<'a> {
        /// Uniform in `[-0.1, 0.1]`.
        Uniform,
        /// Log-uniform in `[1e-2, 1e-1]` divided by `scales[k]`, random sign.
        LogUniform(&'a [f64]),
    }

    /// How the modal rates `qdot_k` are drawn.
    #[derive(Clone, Copy, Debug)]
    pub enum ModalRates {
        /// Uniform in `[-1, 1]`.
        Uniform,
        /// Uniform in `[0.1, 1]` in magnitude, random sign.
        AwayFromZero,
    }

    /// A random state of dimension `D = 12 + 2N`: `g~` as `attitude` says, rates `w` uniform
    /// with `|w_i| <= 10`, then the `N` amplitudes and the `N` modal rates.
    pub fn state<const D: usize>(
        rng: &mut Rng,
        attitude: Attitude,
        amplitudes: Amplitudes,
        modal_rates: ModalRates,
    ) -> [f64; D] {
        let n = (D - 12) / 2;
        assert_eq!(D, 12 + 2 * n);
        let mut x = [0.0; D];
        match attitude {
            Attitude::Arbitrary => {
                for v in &mut x[..9] {
                    *v = rng.uniform(-1.0, 1.0);
                }
            }
            Attitude::Rotation => {
                let g = rotation(rng);
                for i in 0..3 {
                    for j in 0..3 {
                        x[3 * i + j] = g[i][j] - if i == j { 1.0 } else { 0.0 };
                    }
                }
            }
        }
        for v in &mut x[9..12] {
            *v = rng.uniform(-10.0, 10.0);
        }
        if let Amplitudes::LogUniform(scales) = amplitudes {
            assert_eq!(scales.len(), n, "one scale per modal coordinate");
        }
        for k in 0..n {
            x[12 + k] = match amplitudes {
                Amplitudes::Uniform => rng.uniform(-0.1, 0.1),
                Amplitudes::LogUniform(scales) => {
                    rng.sign() * 10f64.powf(rng.uniform(-2.0, -1.0)) / scales[k]
                }
            };
            x[12 + n + k] = match modal_rates {
                ModalRates::Uniform => rng.uniform(-1.0, 1.0),
                ModalRates::AwayFromZero => rng.sign() * rng.uniform(0.1, 1.0),
            };
        }
        x
    }

    /// A torque uniform in `[-10, 10]^3`.
    pub fn torque(rng: &mut Rng) -> [f64; 3] {
        [0, 1, 2].map(|_| rng.uniform(-10.0, 10.0))
    }
}

pub mod compare {
    //! Error measures in the max norm, and [`MaxNorm`], which lets `approx`'s
    //! `relative_eq!` / `abs_diff_eq!` compare whole vectors the way the tests state their
    //! tolerances: `max_i |a_i - b_i| <= max_relative * max_i |b_i|` (or `<= epsilon`), `b`
    //! the reference.

    use approx::{AbsDiffEq, RelativeEq};

    /// A vector compared in the max norm, relative to the reference's largest entry (the
    /// right-hand side of the comparison).
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct MaxNorm<'a>(pub &'a [f64]);

    impl AbsDiffEq for MaxNorm<'_> {
        type Epsilon = f64;

        fn default_epsilon() -> f64 {
            f64::EPSILON
        }

        /// `max_i |a_i - b_i| <= epsilon`; vectors of different lengths, or with a NaN
        /// difference, are never equal.
        fn abs_diff_eq(&self, other: &Self, epsilon: f64) -> bool {
            self.0.len() == other.0.len() && {
                let (worst, _) = worst_difference(self.0, other.0);
                worst <= epsilon
            }
        }
    }

    impl RelativeEq for MaxNorm<'_> {
        fn default_max_relative() -> f64 {
            f64::EPSILON
        }

        /// Within `epsilon`, or `max_i |a_i - b_i| <= max_relative * max_i |b_i|`.
        fn relative_eq(&self, other: &Self, epsilon: f64, max_relative: f64) -> bool {
            self.abs_diff_eq(other, epsilon.max(max_relative * max_abs(other.0)))
        }
    }

    /// `max_i |v_i|`.
    pub fn max_abs(v: &[f64]) -> f64 {
        v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    }

    /// `max_i |a_i - b_i|` and the index of the worst component (a NaN difference wins).
    pub fn worst_difference(a: &[f64], b: &[f64]) -> (f64, usize) {
        assert_eq!(a.len(), b.len());
        a.iter()
            .zip(b)
            .enumerate()
            .map(|(i, (x, y))| ((x - y).abs(), i))
            .fold((0.0f64, 0), |acc, e| {
                if e.0 > acc.0 || e.0.is_nan() { e } else { acc }
            })
    }

    /// Max-norm relative error `max_i |a_i - b_i| / max_i |b_i|`; 0 for two identical vectors
    /// (also two zero vectors).
    pub fn relative_max_error(a: &[f64], b: &[f64]) -> f64 {
        assert_eq!(a.len(), b.len());
        let scale = max_abs(b);
        let err = a
            .iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        if err == 0.0 { 0.0 } else { err / scale }
    }
}

pub mod specs {
    //! The workspace root and the committed specs in `model-spec/`.

    use model_spec::Spec;
    use std::path::{Path, PathBuf};

    /// The workspace root (the parent of the `tests/` crate).
    pub fn root() -> &'static Path {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .expect("tests/ has a parent")
    }

    /// The path of the committed spec `model-spec/<name>`.
    pub fn path(name: &str) -> PathBuf {
        root().join("model-spec").join(name)
    }

    /// Loads the committed spec `model-spec/<name>`; panics with the path and the message.
    pub fn load(name: &str) -> Spec {
        let path = path(name);
        xtask::spec::load_spec(&path)
            .unwrap_or_else(|e| panic!("{}: {}", path.display(), e.message))
    }

    /// `paper.toml`.
    pub fn paper() -> Spec {
        load("paper.toml")
    }

    /// `paper.toml` with 3 x 3 modes per plate.
    pub fn paper_3x3() -> Spec {
        load("paper.toml").with_modes([3, 3]).unwrap()
    }

    /// `three-plates.toml`.
    pub fn three_plates() -> Spec {
        load("three-plates.toml")
    }

    /// `paper.toml` with 10 x 10 modes per plate (emitted in the table form).
    pub fn paper_10x10() -> Spec {
        load("paper.toml").with_modes([10, 10]).unwrap()
    }

    /// `four-plates.toml`: four plates at 32 x 32 modes, N = 4096 (the table form).
    pub fn four_plates() -> Spec {
        load("four-plates.toml")
    }

    /// `cantilever-pair.toml`: the paper's body with two cantilevered, damped arrays (Ritz
    /// modes, straight-line form).
    pub fn cantilever_pair() -> Spec {
        load("cantilever-pair.toml")
    }

    /// `cantilever-pair.toml` with an 8 x 8 basis per plate (N = 128, the table form).
    pub fn cantilever_pair_8x8() -> Spec {
        load("cantilever-pair.toml").with_modes([8, 8]).unwrap()
    }

    /// `mixed-spacecraft.toml`: a cantilevered array and a panel on two opposite simple
    /// supports, both damped (one with a ratio per mode).
    pub fn mixed_spacecraft() -> Spec {
        load("mixed-spacecraft.toml")
    }

    /// `three-plates.toml` with 6 x 6 modes per plate (emitted in the table form).
    pub fn three_plates_6x6() -> Spec {
        load("three-plates.toml").with_modes([6, 6]).unwrap()
    }

    /// `boom-craft.toml`: the paper's plates and two booms, one with a tip body, one damped
    /// (N = 18, straight-line form).
    pub fn boom_craft() -> Spec {
        load("boom-craft.toml")
    }

    /// `fe-array.toml`: a panel and a mast from finite-element modal data (N = 14).
    pub fn fe_array() -> Spec {
        load("fe-array.toml")
    }

    /// `fe-mast.toml`: a panel, a boom and a mast from finite-element modal data of 32 modes
    /// (N = 40, the table form).
    pub fn fe_mast() -> Spec {
        load("fe-mast.toml")
    }

    /// `boom-array.toml`: four booms of 10 + 10 modes (N = 80, the table form).
    pub fn boom_array() -> Spec {
        load("boom-array.toml")
    }
}

pub mod interpreter {
    //! The lowered programs of `derive::compile::compile`, run by `derive::lower::interpret`:
    //! the constant slots and the state functions, without the emitted Rust; in the table form
    //! with the tables and loops of the emitted `Model` ([`TableModel`]).

    use derive::compile::Compiled;
    use derive::lower::{Operand, Program, interpret};
    use derive::modal::Tables;
    use model_spec::Formulation;

    /// The mass program's outputs (the upper triangles of `L`, 0..6, and `S`, 6..12, with the
    /// spec's parameter values) and the constant slots of `formulation`, as
    /// [`derive::compile::model_constants`] interprets them.
    pub fn constants(c: &Compiled, formulation: Formulation) -> (Vec<f64>, Vec<f64>) {
        derive::compile::model_constants(&c.spec, &c.mass, &c.constant_program, formulation)
            .expect("A is positive definite")
    }

    /// A state program (rhs, control, closed loop, Lyapunov) at state `x` and torque `f`.
    pub fn run(program: &Program, x: &[f64], f: &[f64; 3], constants: &[f64]) -> Vec<f64> {
        interpret(program, |op| match op {
            Operand::State(i) => x[i],
            Operand::Torque(i) => f[i],
            Operand::Constant(i) => constants[i],
            other => panic!("unexpected operand {other:?} in a state program"),
        })
    }

    /// A table-form model run by interpretation, as the emitted `Model` runs it: the tables
    /// filled by the programs of `Model::new` ([`derive::modal::fill_values`]), the group Gram
    /// matrices and constants as `Model::new` sums them
    /// ([`derive::compile::compiled_constants`]), the modal sums and the accelerations
    /// `qddot_k = -(kappa_k q_k + d_k qdot_k) / mu_k - (beta_k / mu_k) . v_g` as its loops
    /// compute them (block by block, only a block's components), and the core programs by
    /// [`interpret`].
    pub struct TableModel<'a> {
        compiled: &'a Compiled,
        tables: &'a Tables,
        constants: Vec<f64>,
        /// `-kappa_k / mu_k`, `-d_k / mu_k`, `mu_k`, state order.
        restoring: Vec<f64>,
        damper: Vec<f64>,
        modal_mass: Vec<f64>,
        entries: Vec<TableEntry>,
    }

    /// One entry of the coupling tables: its mode, group, the components its block reads,
    /// and per component `beta`, `(kappa / mu) beta`, `beta / mu`, `(d / mu) beta`.
    struct TableEntry {
        mode: usize,
        group: usize,
        components: Vec<bool>,
        coupling: Vec<f64>,
        elastic: Vec<f64>,
        inertial: Vec<f64>,
        damped: Vec<f64>,
    }

    impl<'a> TableModel<'a> {
        /// The model of `c` (compiled in the table form) for `formulation` at the spec's
        /// parameter values.
        pub fn new(c: &'a Compiled, formulation: Formulation) -> TableModel<'a> {
            let tables = c.tables.as_ref().expect("a table-form model");
            let (_, constants) = derive::compile::compiled_constants(c, formulation)
                .expect("A is positive definite");
            let n = c.spec.modal_count();
            let (mut restoring, mut damper, mut modal_mass) =
                (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let mut entries = Vec::new();
            for t in &tables.groups {
                let fill = |program, m, n| derive::modal::fill_values(program, &c.spec, t, m, n);
                for m in 1..=t.grid[0] {
                    for n in 1..=t.grid[1] {
                        let k = t.first_mode + (m - 1) * t.grid[1] + (n - 1);
                        let v = fill(&t.fill_modes, m, n);
                        restoring[k] = -v[0];
                        modal_mass[k] = v[1];
                        damper[k] = if tables.damped { -v[2] } else { 0.0 };
                    }
                }
                let w = t.width();
                for b in &t.coupled {
                    for row in b.rows.indices() {
                        for col in b.cols.indices() {
                            let v = fill(&t.fill_coupled, row + 1, col + 1);
                            let part = |i: usize| v.get(i * w..(i + 1) * w).unwrap_or(&[]).to_vec();
                            entries.push(TableEntry {
                                mode: t.first_mode + row * t.grid[1] + col,
                                group: t.group,
                                components: b.components.clone(),
                                coupling: part(0),
                                elastic: part(1),
                                inertial: part(2),
                                damped: if tables.damped { part(3) } else { vec![0.0; w] },
                            });
                        }
                    }
                }
            }
            TableModel {
                compiled: c,
                tables,
                constants,
                restoring,
                damper,
                modal_mass,
                entries,
            }
        }

        /// The modal sums at `x`: per group and component `S = sum_k beta_k (kappa_k q_k +
        /// d_k qdot_k) / mu_k` and `H = sum_k beta_k qdot_k`, and the energy
        /// `E = sum_k mu_k (qdot_k^2 + (kappa_k / mu_k) q_k^2)`.
        fn sums(&self, x: &[f64]) -> Vec<f64> {
            let n = self.restoring.len();
            let (q, qdot) = x[12..].split_at(n);
            let mut s = vec![0.0; self.tables.sums];
            for e in &self.entries {
                let t = &self.tables.groups[e.group];
                let k = e.mode;
                for c in (0..t.width()).filter(|&c| e.components[c]) {
                    if let Some(i) = t.elastic_sum[c] {
                        s[i] += e.elastic[c] * q[k] + e.damped[c] * qdot[k];
                    }
                    if let Some(i) = t.momentum_sum[c] {
                        s[i] += e.coupling[c] * qdot[k];
                    }
                }
            }
            for k in 0..n {
                s[self.tables.energy_sum] +=
                    self.modal_mass[k] * (qdot[k] * qdot[k] - self.restoring[k] * (q[k] * q[k]));
            }
            s
        }

        /// A core program at `x`, `f` with the modal sums.
        fn core(&self, program: &Program, x: &[f64], f: &[f64; 3]) -> Vec<f64> {
            let sums = self.sums(x);
            interpret(program, |op| match op {
                Operand::State(i) => x[i],
                Operand::Torque(i) => f[i],
                Operand::Constant(i) => self.constants[i],
                Operand::Modal(i) => sums[i],
                other => panic!("unexpected operand {other:?} in a core program"),
            })
        }

        /// `dX/dt` from a core program's outputs (`dg~`, `wdot`, then the projections).
        fn derivative(&self, core: &[f64], x: &[f64]) -> Vec<f64> {
            let n = self.restoring.len();
            let mut dx = vec![0.0; x.len()];
            dx[..12].copy_from_slice(&core[..12]);
            dx[12..12 + n].copy_from_slice(&x[12 + n..]);
            let v = &core[12..];
            for k in 0..n {
                dx[12 + n + k] = self.restoring[k] * x[12 + k] + self.damper[k] * x[12 + n + k];
            }
            for e in &self.entries {
                let pull: f64 = self
                    .tables
                    .projections
                    .iter()
                    .enumerate()
                    .filter(|&(_, &(g, c))| g == e.group && e.components[c])
                    .map(|(j, &(_, c))| e.inertial[c] * v[j])
                    .sum();
                dx[12 + n + e.mode] -= pull;
            }
            dx
        }

        /// The open loop `Phi(X)` under `f`.
        pub fn rhs(&self, x: &[f64], f: &[f64; 3]) -> Vec<f64> {
            let core = self.core(&self.compiled.rhs, x, f);
            self.derivative(&core, x)
        }

        /// The closed loop.
        pub fn closed_loop(&self, x: &[f64]) -> Vec<f64> {
            let core = self.core(&self.compiled.closed_loop, x, &[0.0; 3]);
            self.derivative(&core, x)
        }

        /// The feedback `G(X)`.
        pub fn control(&self, x: &[f64]) -> Vec<f64> {
            self.core(&self.compiled.control, x, &[0.0; 3])
        }

        /// The Lyapunov functional `V(X)`.
        pub fn lyapunov(&self, x: &[f64]) -> f64 {
            self.core(&self.compiled.lyapunov, x, &[0.0; 3])[0]
        }
    }
}

pub mod modal_export {
    //! A beam of this project written out as finite-element modal data (the format of
    //! `model_spec::modal`): the physical check of the modal-data appendage and the source
    //! of the committed example's data file.

    use model_spec::{Beam, Damping};

    /// The rows of a 6x6 matrix as the inside of a TOML array of arrays, every number to the
    /// last bit.
    pub fn toml_rows(m: &[[f64; 6]; 6]) -> String {
        let r: Vec<String> = m
            .iter()
            .map(|row| {
                let v: Vec<String> = row.iter().map(|x| format!("{x:?}")).collect();
                format!("[{}]", v.join(", "))
            })
            .collect();
        r.join(", ")
    }

    /// The mast of `model-spec/fe-array.toml`: 3 m, a tip antenna, 6 + 6 modes, 1 % damping.
    pub fn example_mast() -> Beam {
        Beam {
            name: "mast".into(),
            root: [0.0, 0.0, 0.6],
            axes: [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            length: 3.0,
            mass_per_length: 0.3,
            bending_stiffness: [12.0, 9.0],
            modes: [6, 6],
            tip_mass: 0.4,
            tip_inertia: 0.01,
            tip_axial_inertia: 0.004,
            damping: Damping::uniform(0.01),
        }
    }

    /// The mast of `model-spec/fe-mast.toml`: 6 m with a tip body, 16 + 16 modes (N = 32, so
    /// that its model is in the table form), damping ratios that rise with the mode from
    /// 0.2 % to 1.75 % (one ratio per mode in the file).
    pub fn long_mast() -> Beam {
        Beam {
            name: "mast".into(),
            root: [0.2, -0.1, 0.6],
            axes: [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            length: 6.0,
            mass_per_length: 0.25,
            bending_stiffness: [20.0, 14.0],
            modes: [16, 16],
            tip_mass: 0.5,
            tip_inertia: 0.02,
            tip_axial_inertia: 0.005,
            damping: Damping::per_mode((0..32).map(|k| 0.002 + 0.0005 * k as f64).collect()),
        }
    }

    /// `beam` as the text of a modal-data file (SI units), from the generator's own closed forms:
    /// per mode `omega_k`, `m_k = mu_k`, `MPF_k = L_k / m_k` with `L_t = P e_c`,
    /// `L_r = Q (e_1 x e_c)` in the beam frame; `M_A^free` of the bending motion and `M_A^all` of
    /// the whole beam and its tip body about the root.
    pub fn beam_as_modal_data(beam: &Beam) -> String {
        let modes = derive::appendage::beam::beam_modes(beam);
        let (l, mpl, mt, jt, j1) = (
            beam.length,
            beam.mass_per_length,
            beam.tip_mass,
            beam.tip_inertia,
            beam.tip_axial_inertia,
        );
        let mut out = String::from(
            "format = 1\ninterface = \"root\"\nsource = \"a beam of the project\"\n\
         units = { length = \"m\", mass = \"kg\" }\n",
        );
        let mass = mpl * l + mt;
        let first = mpl * l * l / 2.0 + mt * l;
        let second = mpl * l * l * l / 3.0 + mt * l * l + jt;
        let mut free = [[0.0f64; 6]; 6];
        free[1][1] = mass;
        free[1][5] = first;
        free[5][1] = first;
        free[5][5] = second;
        free[2][2] = mass;
        free[2][4] = -first;
        free[4][2] = -first;
        free[4][4] = second;
        let mut all = free;
        all[0][0] = mass;
        all[3][3] = j1;
        out += &format!(
            "[mass]\nall = [{}]\nfree = [{}]\n",
            toml_rows(&all),
            toml_rows(&free)
        );
        for (rank, (c, k)) in beam.mode_planes().enumerate() {
            let md = modes[k as usize - 1];
            let omega = md.lambda * md.lambda * (beam.bending_stiffness[c] / mpl).sqrt() / (l * l);
            let mu = mpl * l
                + mt * md.tip_deflection * md.tip_deflection / 4.0
                + 0.75 * jt * md.tip_slope * md.tip_slope / (l * l);
            let p = 2.0 * md.sigma * mpl * l / md.lambda;
            let q = 2.0 * mpl * l * l / (md.lambda * md.lambda);
            let moments = if c == 0 {
                [0.0, p, 0.0, 0.0, 0.0, q]
            } else {
                [0.0, 0.0, p, 0.0, -q, 0.0]
            };
            let mpf: Vec<String> = moments.iter().map(|x| format!("{:?}", x / mu)).collect();
            out += &format!(
                "[[mode]]\nfrequency = {omega:?}\ngeneralized_mass = {mu:?}\nparticipation = [{}]\n\
             damping = {:?}\n",
                mpf.join(", "),
                beam.damping.ratio(rank)
            );
        }
        out
    }
}
