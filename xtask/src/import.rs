//! `cargo xtask import nastran FILE.f06 [--out FILE.modal.toml] [--subcase N]
//! [--grid-location X,Y,Z] [--units LENGTH,MASS]`: the modal data of one appendage from the
//! printed output of a Nastran SOL 103 run (MSC/MD/NX Nastran; MYSTRAN prints the same
//! tables), analysed clamped at its interface grid A with `MEFFMASS(GRID=A, ALL) = YES` and
//! `PARAM,GRDPNT,...`.
//!
//! [`f06`] reads the tables, [`nastran`] checks them and moves the mass matrix to A
//! ([`rigid`]), [`modal`] writes the project's modal-data file. The file is written
//! atomically after every check has passed, so a refused f06 writes nothing.

pub mod f06;
pub mod modal;
pub mod nastran;
pub mod rigid;

use crate::Failure;
use std::path::{Path, PathBuf};

/// Options of `cargo xtask import`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub format: Format,
}

/// The formats that can be imported.
#[derive(Debug, clap::Subcommand)]
pub enum Format {
    /// A Nastran SOL 103 .f06 (eigenvalues, MEFFMASS tables, grid point weight generator).
    Nastran(NastranArgs),
}

/// Options of `cargo xtask import nastran`.
#[derive(Debug, clap::Args)]
pub struct NastranArgs {
    /// The f06 file of the SOL 103 run.
    #[arg(value_name = "FILE.f06")]
    pub file: PathBuf,
    /// The modal-data file to write; default FILE with the extension `.modal.toml`.
    #[arg(long, value_name = "FILE.modal.toml")]
    pub out: Option<PathBuf>,
    /// The subcase to import, when the file has several.
    #[arg(long, value_name = "N")]
    pub subcase: Option<u32>,
    /// A's coordinates in the basic frame relative to the weight generator's reference
    /// point; by default derived from the first moments (needs no mass on the constrained
    /// points).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_location)]
    pub grid_location: Option<Location>,
    /// The model's units (Nastran does not record them): length m|mm|cm|in|ft, mass
    /// kg|g|t|lbm|slug.
    #[arg(long, value_name = "LENGTH,MASS", default_value = "m,kg", value_parser = parse_units)]
    pub units: Units,
}

/// `--grid-location X,Y,Z`.
#[derive(Clone, Copy, Debug)]
pub struct Location(pub [f64; 3]);

/// `--units LENGTH,MASS`.
#[derive(Clone, Debug)]
pub struct Units {
    pub length: String,
    pub mass: String,
}

fn parse_location(s: &str) -> Result<Location, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("`{s}`: expected three numbers X,Y,Z"));
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = p
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{p}` is not a finite number"))?;
    }
    Ok(Location(out))
}

fn parse_units(s: &str) -> Result<Units, String> {
    let (length, mass) = s
        .split_once(',')
        .ok_or_else(|| format!("`{s}`: expected LENGTH,MASS such as m,kg"))?;
    let (length, mass) = (length.trim(), mass.trim());
    if !nastran::LENGTHS.contains(&length) {
        return Err(format!(
            "length `{length}`: one of {}",
            nastran::LENGTHS.join(", ")
        ));
    }
    if !nastran::MASSES.contains(&mass) {
        return Err(format!(
            "mass `{mass}`: one of {}",
            nastran::MASSES.join(", ")
        ));
    }
    Ok(Units {
        length: length.into(),
        mass: mass.into(),
    })
}

/// `array.f06` -> `array.modal.toml`, next to it.
pub fn default_out(file: &Path) -> PathBuf {
    file.with_extension("modal.toml")
}

/// Runs the task.
pub fn run(args: &Args) -> Result<(), Failure> {
    match &args.format {
        Format::Nastran(a) => {
            let summary = import_nastran(a)?;
            crate::terminal::print(&summary)
        }
    }
}

/// Reads, checks and writes; returns the summary. The library entry of the tests.
pub fn import_nastran(a: &NastranArgs) -> Result<String, Failure> {
    let shown = a.file.display().to_string();
    let meta = std::fs::metadata(&a.file)
        .map_err(|e| Failure::input(format!("{shown}: error: cannot read: {e}")))?;
    if meta.len() > f06::MAX_BYTES as u64 {
        return Err(Failure::input(format!(
            "{shown}: error: {} bytes is more than the {} an f06 may have",
            meta.len(),
            f06::MAX_BYTES
        )));
    }
    let bytes = std::fs::read(&a.file)
        .map_err(|e| Failure::input(format!("{shown}: error: cannot read: {e}")))?;
    // Nastran writes ASCII; a stray byte elsewhere should not hide the tables.
    let text = String::from_utf8_lossy(&bytes);
    let options = nastran::Options {
        subcase: a.subcase,
        grid_location: a.grid_location.map(|l| l.0),
        length: a.units.length.clone(),
        mass: a.units.mass.clone(),
    };
    let imported =
        nastran::import_str(&shown, &text, &options).map_err(|e| Failure::input(e.to_string()))?;
    let out = a.out.clone().unwrap_or_else(|| default_out(&a.file));
    crate::workspace::write_atomically(&out, &imported.modal.to_toml())?;
    Ok(format!(
        "{}\nwrote {} ({} modes)\n",
        imported.summary,
        out.display(),
        imported.modal.modes.len()
    ))
}
