//! The paper spec at 10x10 (both forms) and 20x20 modes, emitted by the build script.

include!(concat!(env!("OUT_DIR"), "/models.rs"));
