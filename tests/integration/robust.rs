//! Robustness (issue 11): hostile inputs refused within bounded memory, outputs that survive
//! SIGKILL, degenerate geometry through the normalizer, numeric edge cases, and the inputs
//! the fuzzers found.

mod degenerate;
mod fuzzed;
mod kill;
mod limits;
mod mutate;
mod numeric;

use std::path::Path;
use std::process::{Command, Stdio};

/// What a measured run of the binary ended with.
pub struct Measured {
    /// The exit code (`None` when a signal ended it).
    pub code: Option<i32>,
    /// Its standard error.
    pub stderr: String,
    /// Its peak resident set (`VmHWM` as it exits), in MiB.
    pub peak_mib: f64,
}

/// Runs `populace ARGS` in `dir` (stdin empty) and measures its peak RSS: the child runs
/// traced, stops as it exits (before its memory is torn down) and its `VmHWM` is read then.
/// (`wait4`'s `ru_maxrss` cannot be used: Linux carries the forking parent's RSS into it.)
// The child is reaped by `waitpid` below, which `Child::wait` cannot do while it is traced.
#[allow(clippy::zombie_processes)]
pub fn measured(dir: &Path, args: &[&str]) -> Measured {
    use std::io::Read;
    use std::os::unix::process::CommandExt;
    let null = std::ptr::null_mut::<libc::c_void>();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_populace"));
    cmd.args(args)
        .current_dir(dir)
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    // SAFETY: ptrace(PTRACE_TRACEME) only marks the forked child as traced by its parent; it
    // allocates nothing and is async-signal-safe.
    unsafe {
        cmd.pre_exec(|| {
            let null = std::ptr::null_mut::<libc::c_void>();
            if libc::ptrace(libc::PTRACE_TRACEME, 0, null, null) == -1 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let mut child = cmd.spawn().expect("the populace binary runs");
    let mut err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        err.read_to_string(&mut s).unwrap();
        s
    });
    let pid = child.id() as libc::pid_t;
    let (mut code, mut peak_kib, mut started) = (None, None, false);
    loop {
        let mut status = 0;
        // SAFETY: waiting on our own child; `status` is written by the call.
        let r = unsafe { libc::waitpid(pid, &mut status, 0) };
        assert_eq!(r, pid, "waitpid: {}", std::io::Error::last_os_error());
        if libc::WIFEXITED(status) {
            code = Some(libc::WEXITSTATUS(status));
            break;
        }
        if libc::WIFSIGNALED(status) {
            break;
        }
        let sig = libc::WSTOPSIG(status);
        let event = (status >> 16) & 0xff;
        let mut deliver = 0;
        if sig == libc::SIGTRAP && event == libc::PTRACE_EVENT_EXIT {
            peak_kib = vm_hwm_kib(pid);
        } else if sig == libc::SIGTRAP && !started {
            // The stop at exec: from here on, stop again at exit.
            started = true;
            let opts = libc::PTRACE_O_TRACEEXIT as usize as *mut libc::c_void;
            // SAFETY: `pid` is our traced child, stopped.
            unsafe { libc::ptrace(libc::PTRACE_SETOPTIONS, pid, null, opts) };
        } else {
            deliver = sig;
        }
        // SAFETY: as above; `deliver` passes on any signal that was not the tracer's own stop.
        unsafe {
            libc::ptrace(
                libc::PTRACE_CONT,
                pid,
                null,
                deliver as usize as *mut libc::c_void,
            )
        };
    }
    Measured {
        code,
        stderr: reader.join().unwrap(),
        peak_mib: peak_kib.expect("the child stopped at its exit") as f64 / 1024.0,
    }
}

/// `VmHWM` (peak resident set) of a live process, in KiB.
fn vm_hwm_kib(pid: libc::pid_t) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
