//! The `heatplan` command line: plan, render, eval, train, bench, import.
//!
//! A thin layer over the library: argument parsing, file I/O, progress bars and pictures.
//! Bad input prints a message naming the problem and exits with status 2.

mod cli;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "heatplan", version, about = "Heat-inspired diffusion with insulators for collision-free motion planning")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan a scenario: draw the particle paths and print the metrics.
    Plan(cli::plan::PlanArgs),
    /// Render the network's input image of a scenario.
    Render(cli::render::RenderArgs),
    /// Evaluate scenario files, or the paper's protocol on random maps.
    Eval(cli::eval::EvalArgs),
    /// Train the U-net score model on random maps.
    Train(cli::train::TrainArgs),
    /// Import a real map (ROS map_server, Moving AI .map, image) as a scenario file.
    Import(cli::import::ImportArgs),
    /// Time the solver and the other stages, with the plain explicit loop for comparison.
    Bench(cli::bench::BenchArgs),
}

fn main() {
    // A closed stdout (`heatplan eval | head`) ends the process quietly, as it ends other Unix
    // tools, instead of a panic in `println!` (Rust ignores SIGPIPE by default).
    #[cfg(unix)]
    // A write past the file-size limit (`ulimit -f`) fails with an error instead of killing the
    // process, so the whole-or-nothing writer (`heatplan::files`) removes its temporary file and
    // reports the failure.
    // SAFETY: setting the action of two signals before any thread is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Plan(a) => cli::plan::run(a),
        Command::Render(a) => cli::render::run(a),
        Command::Eval(a) => cli::eval::run(a),
        Command::Train(a) => cli::train::run(a),
        Command::Bench(a) => cli::bench::run(a),
        Command::Import(a) => cli::import::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}
