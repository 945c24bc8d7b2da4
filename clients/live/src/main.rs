//! `footstrike-live`: a Qualisys (QTM) real-time stream in, each touchdown published to the
//! running footstrike daemon as it happens, each result printed as it comes.
//!
//! ```text
//! footstrike-live TRIAL.toml (--qtm HOST:PORT | --lsl NAME) [--prefix P] [--json] [--kinematic]
//!     [--http 127.0.0.1:PORT] [--lsl-out NAME [--lsl-wait S]]
//! ```

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::Parser;
use footstrike_live::lsl::Outlet;
use footstrike_live::page::Page;
use footstrike_live::qtm::command::Version;
use footstrike_live::session::{LiveOptions, Sinks, run_lsl, run_with};
use footstrike_msgs::ModelOptions;
use footstrike_msgs::service::{DEFAULT_PREFIX, option_seconds, timeout_from_secs};
use footstrike_replay::replay::Options;

/// Streams 3D markers and force plates from QTM's real-time server, finds each touchdown as it
/// happens (force plates, or the kinematic fallback), builds its state from the data that has
/// arrived, publishes it to the footstrike daemon and prints each result as it comes, in the
/// replay's table or JSON lines.
#[derive(Parser)]
#[command(name = "footstrike-live", version, about, long_about = None)]
struct Cli {
    /// Trial manifest (TOML): the landmarks' markers, the plates, subject, settings (the
    /// recording's file names are not used; the static trial is).
    trial: PathBuf,
    /// QTM's real-time server, HOST:PORT (QTM's little-endian port is 22223).
    #[arg(long, required_unless_present = "lsl", conflicts_with = "lsl")]
    qtm: Option<String>,
    /// Instead of QTM: the LSL markers stream of this name (the Qualisys LSL app's shape:
    /// float32, one channel per marker axis, labels NAME_X/_Y/_Z); touchdowns by the
    /// kinematic fallback.
    #[arg(long)]
    lsl: Option<String>,
    /// Touchdowns from the markers even where the manifest has plates (plates not asked for).
    #[arg(long)]
    kinematic: bool,
    /// Service prefix of the daemon, as given to `footstrike serve --prefix`.
    #[arg(long, default_value = DEFAULT_PREFIX)]
    prefix: String,
    /// One JSON line per touchdown instead of the table.
    #[arg(long)]
    json: bool,
    /// QTM RT protocol version to ask for.
    #[arg(long, default_value = "1.24")]
    qtm_version: String,
    /// Seconds to keep trying to (re)connect to QTM.
    #[arg(long, default_value_t = 10.0)]
    reconnect: f64,
    /// Seconds without a packet after which the connection counts as broken (0: wait for ever).
    #[arg(long, default_value_t = 0.0)]
    stall: f64,
    /// Seconds of capture before a touchdown that its state is built over.
    #[arg(long, default_value_t = 10.0)]
    history: f64,
    /// Evaluate with the daemon's configured body (the manifest's `ids.body_id`, else its
    /// default) rather than register the subject's scaled body. A manifest that names a
    /// `body_id` uses that set without this flag too.
    #[arg(long)]
    daemon_body: bool,
    /// This host is not the daemon's: results come across the zenoh tunnel (see
    /// deploy/README.md).
    #[arg(long)]
    remote: bool,
    /// Seconds to wait for the daemon's readiness answer.
    #[arg(long, default_value_t = 5.0)]
    ready_timeout: f64,
    /// Seconds to wait for the last results.
    #[arg(long, default_value_t = 5.0)]
    result_timeout: f64,
    /// Serve the live page on this address (HOST:PORT, port 0: any free one; the URL is
    /// printed on stderr).
    #[arg(long)]
    http: Option<String>,
    /// Seconds to keep serving the live page after the run is over.
    #[arg(long, default_value_t = 0.0)]
    http_linger: f64,
    /// An LSL outlet of this name: one sample per touchdown (liblsl loaded at run time:
    /// FOOTSTRIKE_LIBLSL, else liblsl.so).
    #[arg(long)]
    lsl_out: Option<String>,
    /// Seconds to wait for a consumer of the LSL outlet (LabRecorder) before connecting to QTM.
    #[arg(long, default_value_t = 0.0)]
    lsl_wait: f64,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let opts = (|| -> Result<LiveOptions, String> {
        Ok(LiveOptions {
            qtm: cli.qtm.clone().unwrap_or_default(),
            kinematic: cli.kinematic,
            version: Version::parse(&cli.qtm_version)
                .ok_or_else(|| format!("--qtm-version {:?} is not MAJOR.MINOR", cli.qtm_version))?,
            connect_timeout: Duration::from_secs(5),
            reconnect: option_seconds("reconnect", cli.reconnect)?,
            stall: (cli.stall != 0.0)
                .then(|| option_seconds("stall", cli.stall))
                .transpose()?,
            history_s: option_seconds("history", cli.history)?.as_secs_f64(),
            json: cli.json,
            daemon: Options {
                prefix: cli.prefix.clone(),
                speed: 0.0,
                ready_timeout: option_seconds("ready-timeout", cli.ready_timeout)?,
                result_timeout: option_seconds("result-timeout", cli.result_timeout)?,
                progress: false,
                model: ModelOptions::PAPER,
                body: None,
                remote: cli.remote,
            },
            daemon_body: cli.daemon_body,
        })
    })();
    let opts = match opts {
        Ok(o) => o,
        Err(e) => {
            eprintln!("footstrike-live: {e}");
            return ExitCode::from(2);
        }
    };
    let page = match &cli.http {
        Some(addr) => {
            let title = footstrike_replay::manifest::LoadedManifest::load(&cli.trial)
                .map(|m| m.manifest.name.clone())
                .unwrap_or_else(|_| cli.trial.display().to_string());
            match Page::start(addr, &title) {
                Ok(p) => {
                    eprintln!("footstrike-live: live page on http://{}/", p.addr());
                    Some(p)
                }
                Err(e) => {
                    eprintln!("footstrike-live: --http {addr}: {e}");
                    return ExitCode::from(2);
                }
            }
        }
        None => None,
    };
    let outlet = match &cli.lsl_out {
        Some(name) => {
            let ids = footstrike_replay::manifest::LoadedManifest::load(&cli.trial)
                .map(|m| (m.manifest.ids.pipeline, m.manifest.ids.subject))
                .unwrap_or((0, 0));
            match Outlet::open(name, ids.0, ids.1) {
                Ok(o) => {
                    eprintln!("footstrike-live: LSL outlet {name:?}");
                    if cli.lsl_wait > 0.0 && cli.lsl_wait.is_finite() {
                        if o.wait_for_consumers(cli.lsl_wait) {
                            eprintln!("footstrike-live: LSL outlet {name:?} has a consumer");
                        } else {
                            eprintln!(
                                "footstrike-live: no consumer of LSL outlet {name:?} within {} s; going on",
                                cli.lsl_wait
                            );
                        }
                    }
                    Some(o)
                }
                Err(e) => {
                    eprintln!("footstrike-live: --lsl-out: {e}");
                    return ExitCode::from(2);
                }
            }
        }
        None => None,
    };
    let mut out = std::io::stdout().lock();
    let sinks = Sinks {
        page: page.as_ref(),
        lsl: outlet.as_ref(),
    };
    let result = match &cli.lsl {
        Some(stream) => run_lsl(&cli.trial, stream, &opts, &mut out, sinks),
        None => run_with(&cli.trial, &opts, &mut out, sinks),
    };
    if outlet.is_some() {
        // The last samples on their way to the consumers before the outlet closes.
        std::thread::sleep(Duration::from_secs(1));
    }
    if let Some(linger) = timeout_from_secs(cli.http_linger).filter(|_| page.is_some()) {
        std::thread::sleep(linger);
    }
    match result {
        Ok(r) => {
            eprintln!(
                "footstrike-live: {} touchdowns, {} capture(s), {} reconnect(s), {} frames missing, {} malformed packets skipped",
                r.items.len(),
                r.captures,
                r.reconnects,
                r.missing_frames,
                r.skipped_packets
            );
            if let Some(e) = &r.gave_up {
                eprintln!("footstrike-live: {e}");
            }
            let failed = r
                .outcomes
                .iter()
                .any(|o| !matches!(o, footstrike_replay::replay::Outcome::Result(r) if r.is_ok()));
            if failed || r.gave_up.is_some() {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            }
        }
        Err(e) => {
            eprintln!("footstrike-live: {e}");
            ExitCode::from(2)
        }
    }
}
