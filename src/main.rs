//! The `populace` command: parses arguments and hands them to the library.

mod cli;

use std::process::ExitCode;

// mimalloc keeps freed pages for reuse instead of handing them back to the kernel at once as
// glibc's malloc does for large blocks: on these VMs every fresh page is a costly fault, and
// the PCA of N=100, M=2000 spent a third of its time centring into re-faulted memory
// (BENCHMARKS.md, `## PCA`). The library leaves the allocator to its users.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    cli::main()
}
