//! Robustness (issue 11): hostile inputs refused within bounded memory, outputs that survive
//! SIGKILL, degenerate geometry through the normalizer, numeric edge cases, and the inputs
//! the fuzzers found.

mod degenerate;
mod fuzzed;
mod kill;
mod limits;
mod numeric;

use std::path::Path;
use std::process::{Command, Stdio};

/// What a measured run of the binary ended with.
pub struct Measured {
    /// The exit code (`None` when a signal ended it).
    pub code: Option<i32>,
    /// Its standard error.
    pub stderr: String,
    /// Its peak resident set (the kernel's `ru_maxrss`), in MiB.
    pub peak_mib: f64,
}

/// Runs `populace ARGS` in `dir` (stdin empty) and measures its peak
/// RSS through `wait4`, which reports the child's own high-water mark.
// The child is reaped by `wait4` below, which `Child::wait` cannot do (no rusage).
#[allow(clippy::zombie_processes)]
pub fn measured(dir: &Path, args: &[&str]) -> Measured {
    use std::io::Read;
    let mut child = Command::new(env!("CARGO_BIN_EXE_populace"))
        .args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the populace binary runs");
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: `rusage` is plain data the call fills in; `pid` is our own unwaited child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(r, pid, "wait4: {}", std::io::Error::last_os_error());
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    Measured {
        code,
        stderr,
        peak_mib: usage.ru_maxrss as f64 / 1024.0,
    }
}
