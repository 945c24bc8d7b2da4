//! The subcommands of the `footstrike` binary, one file each. Every subcommand is a thin layer
//! over the library: it parses arguments, does the I/O and calls the model.

pub mod eval;
pub mod figures;
pub mod send;
pub mod serve;
pub mod sweep;

/// What a subcommand returns: its exit code, or an error printed as `footstrike: <error>`
/// with exit status 2.
pub type CliResult = Result<std::process::ExitCode, Box<dyn std::error::Error>>;
