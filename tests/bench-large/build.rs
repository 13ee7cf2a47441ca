//! Emits the paper spec at 10x10 and 20x20 modes into `OUT_DIR` with the generator (in the
//! form it picks, the table form, and at 10x10 also in the straight-line form, module
//! `paper_10x10_straight`), and a `models.rs` that declares them as modules (an `include!`d
//! file may not carry the inner attributes of a generated module, a `#[path]` module may).

use std::path::Path;

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let spec_path = root.join("model-spec/paper.toml");
    println!("cargo::rerun-if-changed={}", spec_path.display());
    println!(
        "cargo::rerun-if-changed={}",
        root.join("derive/src").display()
    );
    let (spec, _) = model_spec::load(&spec_path).expect("model-spec/paper.toml is valid");
    let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    let mut models = String::new();
    let forms = [
        ([10, 10], derive::modal::Form::Tables, ""),
        ([10, 10], derive::modal::Form::StraightLine, "_straight"),
        ([20, 20], derive::modal::Form::Tables, ""),
    ];
    for (modes, form, suffix) in forms {
        let mut spec = spec.with_modes(modes).expect("the paper spec has no per-mode damping");
        spec.name.push_str(suffix);
        let files =
            derive::generate_as(&spec, form, "tests/bench-large/build.rs").expect("emission");
        let file = Path::new(&out).join(format!("{}.rs", files.name));
        std::fs::write(&file, files.module).expect("write the module");
        models.push_str(&format!(
            "#[path = {:?}]\npub mod {};\n",
            file.display().to_string(),
            files.name
        ));
    }
    std::fs::write(Path::new(&out).join("models.rs"), models).expect("write models.rs");
}
