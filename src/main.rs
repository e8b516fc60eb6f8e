//! `yadefoam` command line: parse, dispatch, report errors without panics.

use clap::Parser;
use yadefoam::cli::{commands, Cli, Command};

/// Counts the heap in use (`bench dem` reports the native engine's peak per particle).
#[global_allocator]
static HEAP: yadefoam::heap::CountingAllocator = yadefoam::heap::CountingAllocator;

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => commands::run(&args),
        Command::Resume {
            run_dir,
            threads,
            cfd_procs,
        } => commands::resume(&run_dir, threads.into(), cfd_procs.map(usize::from)),
        Command::Sweep(args) => commands::sweep(args),
        Command::Verify {
            cases,
            full,
            out,
            sets,
        } => commands::verify(&cases, full, out.as_deref(), &sets),
        Command::Compare {
            run_a,
            run_b,
            rtol,
            atol,
            tols,
        } => commands::compare(&run_a, &run_b, rtol, atol, &tols),
        Command::Bench(args) => commands::bench(&args),
    };
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(2);
        }
    }
}
