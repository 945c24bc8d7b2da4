//! `footstrike-qtm-server`: a QTM real-time server of our own that plays a committed trial
//! (`footstrike_live::qtm::server`), for tests and demonstrations.
//!
//! ```text
//! footstrike-qtm-server TRIAL.toml [--listen 127.0.0.1:22223] [--realtime|--as-fast-as-possible]
//!     [--drop FIRST:COUNT] [--vanish MARKER:FIRST:COUNT] [--restart-at FRAME]
//!     [--disconnect-at FRAME] [--malformed-at FRAME] [--bad-header-at FRAME]
//!     [--max-version 1.26] [--repeat]
//! ```

use std::net::TcpListener;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use footstrike_live::qtm::command::Version;
use footstrike_live::qtm::server::{Faults, Recording, ServerOptions, serve};
use footstrike_replay::manifest::LoadedManifest;

/// Plays a trial's recording (markers and force plates) over the QTM RT protocol, as QTM
/// plays a file in real time. Frame indices of the fault options count from 0.
#[derive(Parser)]
#[command(name = "footstrike-qtm-server", version, about, long_about = None)]
struct Cli {
    /// Trial manifest (TOML).
    trial: PathBuf,
    /// Address to listen on (port 0: any free port; the port is printed on stdout).
    #[arg(long, default_value = "127.0.0.1:22223")]
    listen: String,
    /// At the recorded frame rate (the default).
    #[arg(long, conflicts_with = "as_fast_as_possible")]
    realtime: bool,
    /// As fast as the client reads.
    #[arg(long)]
    as_fast_as_possible: bool,
    /// FIRST:COUNT: frames lost (not sent).
    #[arg(long, value_parser = pair)]
    drop: Vec<(usize, usize)>,
    /// MARKER:FIRST:COUNT: a marker not seen in these frames.
    #[arg(long, value_parser = vanish)]
    vanish: Vec<(String, usize, usize)>,
    /// Frame numbers and timestamps start again at this frame (a new capture).
    #[arg(long)]
    restart_at: Option<usize>,
    /// Close the connection before this frame (once); the next client resumes there.
    #[arg(long)]
    disconnect_at: Vec<usize>,
    /// A malformed data packet before this frame.
    #[arg(long)]
    malformed_at: Vec<usize>,
    /// A header with an undefined packet type before this frame, then close.
    #[arg(long)]
    bad_header_at: Vec<usize>,
    /// The newest protocol version accepted.
    #[arg(long, default_value = "1.26")]
    max_version: String,
    /// Play the trial again for the next client after it ended.
    #[arg(long)]
    repeat: bool,
}

fn pair(s: &str) -> Result<(usize, usize), String> {
    let (a, b) = s.split_once(':').ok_or("expected FIRST:COUNT")?;
    Ok((
        a.parse().map_err(|_| format!("{a:?} is not a frame"))?,
        b.parse().map_err(|_| format!("{b:?} is not a count"))?,
    ))
}

fn vanish(s: &str) -> Result<(String, usize, usize), String> {
    let (name, rest) = s
        .rsplit_once(':')
        .and_then(|(a, count)| {
            let (name, first) = a.rsplit_once(':')?;
            Some((name.to_string(), (first.to_string(), count.to_string())))
        })
        .ok_or("expected MARKER:FIRST:COUNT")?;
    let (a, b) = pair(&format!("{}:{}", rest.0, rest.1))?;
    Ok((name, a, b))
}

fn run(cli: Cli) -> Result<(), String> {
    let manifest = LoadedManifest::load(&cli.trial).map_err(|e| e.to_string())?;
    let rec = Recording::of_trial(&manifest).map_err(|e| e.to_string())?;
    let max_version = Version::parse(&cli.max_version)
        .ok_or_else(|| format!("--max-version {:?} is not MAJOR.MINOR", cli.max_version))?;
    let opts = ServerOptions {
        realtime: !cli.as_fast_as_possible,
        max_version,
        repeat: cli.repeat,
        faults: Faults {
            drop: cli.drop,
            vanish: cli.vanish,
            restart_at: cli.restart_at,
            disconnect_at: cli.disconnect_at,
            malformed_at: cli.malformed_at,
            bad_header_at: cli.bad_header_at,
            quit_at: None,
        },
    };
    let listener = TcpListener::bind(&cli.listen)
        .map_err(|e| format!("cannot listen on {}: {e}", cli.listen))?;
    let addr = listener.local_addr().map_err(|e| e.to_string())?;
    // The address on stdout (tests read it to find an ephemeral port), the rest on stderr.
    println!("{addr}");
    eprintln!(
        "footstrike-qtm-server: {} on {addr}: {} frames at {} Hz, {} markers, {} plates",
        manifest.manifest.name,
        rec.frames.len(),
        rec.params.frequency_hz,
        rec.params.labels.len(),
        rec.params.plates.len()
    );
    serve(&listener, &rec, &opts).map_err(|e| e.to_string())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("footstrike-qtm-server: {e}");
            ExitCode::from(2)
        }
    }
}
