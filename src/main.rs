//! `footstrike`: the command line of the touchdown impact model.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use footstrike::cli;

/// How hard each foot strike hits: the touchdown impact model of Bencsik & Zelei.
#[derive(Parser)]
#[command(name = "footstrike", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate touchdowns: JSON lines in, JSON lines out, or one touchdown from flags.
    Eval(cli::eval::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let outcome = match cli.command {
        Command::Eval(args) => cli::eval::run(args),
    };
    match outcome {
        Ok(code) => code,
        Err(e) => {
            eprintln!("footstrike: {e}");
            ExitCode::from(2)
        }
    }
}
