//! The error of the derivation: which stage failed and why. A valid spec always derives (the
//! spec's validation rules out what the mechanics cannot handle), so every error here is a
//! bug of the generator, reported with enough context to find it.

/// The stage of the pipeline that failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The emitted tokens did not parse as a Rust file (before formatting).
    Emission,
    /// A report or module-doc template did not compile or render.
    Report,
}

impl Stage {
    fn as_str(self) -> &'static str {
        match self {
            Stage::Emission => "emission",
            Stage::Report => "report",
        }
    }
}

/// A failed stage, what it was working on, and the underlying message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error {
    /// Which stage.
    pub stage: Stage,
    /// What it was producing, e.g. `module` or `template report`.
    pub item: String,
    /// The message of the parser or template engine.
    pub message: String,
}

impl Error {
    /// An error of `stage` while producing `item`.
    pub fn new(stage: Stage, item: impl Into<String>, message: impl std::fmt::Display) -> Error {
        Error {
            stage,
            item: item.into(),
            message: message.to_string(),
        }
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} stage failed on the {}: {}",
            self.stage.as_str(),
            self.item,
            self.message
        )
    }
}

impl std::error::Error for Error {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_that_do_not_parse_fail_the_emission_stage() {
        let e = crate::emit::format_file(quote::quote!(fn 1 () {}), "module of `x`").unwrap_err();
        assert_eq!(e.stage, Stage::Emission);
        assert!(
            e.to_string().starts_with(
                "emission stage failed on the module of `x`: the emitted code does not parse"
            ),
            "{e}"
        );
    }
}
