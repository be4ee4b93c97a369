//! Temporary driver for `heatplan train` until the CLI is wired: same arguments.
#[path = "../src/cli/train.rs"]
mod train_cli;

use clap::Parser;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: train_cli::TrainArgs,
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = train_cli::run(&cli.args) {
        eprintln!("error: {e}");
        std::process::exit(2);
    }
}
