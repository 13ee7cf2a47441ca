//! Everything a task prints on stdout goes through [`print`]: when the reader has gone away
//! (`cargo xtask analyze | head -3`), the process ends the way other command-line tools end,
//! killed by `SIGPIPE` (the shell reports status 141), without a panic or a message. Rust's
//! runtime ignores `SIGPIPE`, so that `print!` would panic instead; the signal's default
//! action is restored only at that moment, because the tasks also write into pipes of child
//! processes (runners, cargo), where a closed pipe is an error to report.

use crate::Failure;
use std::io::Write as _;

/// Writes `text` to stdout and flushes it.
pub fn print(text: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => reader_gone(),
        Err(e) => Err(Failure::other(format!("cannot write to stdout: {e}"))),
    }
}

/// Ends the process as if the write had raised `SIGPIPE` with its default action.
fn reader_gone() -> ! {
    #[cfg(unix)]
    // SAFETY: `signal` and `raise` are async-signal-safe libc calls with valid arguments;
    // nothing else runs on this thread in between.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        libc::raise(libc::SIGPIPE);
    }
    // Where there is no SIGPIPE (or it did not end the process): the status a shell reports
    // for it.
    std::process::exit(128 + 13)
}
