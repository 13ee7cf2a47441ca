//! The error type of every task, carrying the process exit status.

/// Why a task failed, and with which exit status the process ends.
#[derive(Debug)]
pub struct Failure {
    /// 2 for bad input (spec, state, options), 1 for everything else.
    pub status: i32,
    /// The full message, possibly several lines, already formatted for the terminal.
    pub message: String,
}

impl Failure {
    /// Bad input from the user: exit status 2.
    pub fn input(message: impl Into<String>) -> Failure {
        Failure {
            status: 2,
            message: message.into(),
        }
    }

    /// Anything else (an I/O error, a failed build, a stale file): exit status 1.
    pub fn other(message: impl Into<String>) -> Failure {
        Failure {
            status: 1,
            message: message.into(),
        }
    }
}

impl From<model_spec::Diagnostics> for Failure {
    fn from(d: model_spec::Diagnostics) -> Failure {
        Failure::input(d.to_string().trim_end().to_string())
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}
