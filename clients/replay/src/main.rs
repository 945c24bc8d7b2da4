//! `footstrike-replay`: replays recorded gaits through the running footstrike daemon.
//!
//! ```text
//! footstrike-replay TRIAL.toml [--prefix P] [--speed 1|0] [--json]   replay a trial (registers
//!                                                                    the subject's body)
//! footstrike-replay RECORDING.jsonl|RECORDING.bin [...]              replay a recording
//! footstrike-replay record TRIAL.toml -o OUT.bin                     record a trial's states
//! footstrike-replay body TRIAL.toml [--id N]                         the subject's body set
//! footstrike-replay inspect FILE [--json] [--rate HZ]                what a capture file holds
//! footstrike-replay report TRIAL.toml --out DIR                      the per-trial HTML report
//! ```

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use footstrike_mocap::inspect::{Options as InspectOptions, inspect};
use footstrike_model::BodyParameters;
use footstrike_msgs::ModelOptions;
use footstrike_msgs::service::{DEFAULT_PREFIX, option_seconds};
use footstrike_replay::manifest::{Ids, ModelSection};
use footstrike_replay::plan::{Item, from_recording, from_trial, to_recording};
use footstrike_replay::recording::{read_recording, write_binary};
use footstrike_replay::replay::{Options, Outcome, replay};
use footstrike_replay::report::{json_line, table};
use footstrike_replay::scaling::{body_table, scaled_body};
use footstrike_replay::trial::Trial;

/// Replays recorded gaits (a trial manifest, or a touchdown-state recording) through the
/// running footstrike daemon and prints what it answers for each touchdown.
#[derive(Parser)]
#[command(name = "footstrike-replay", version, about, long_about = None)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    replay: ReplayArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Write a trial's touchdown states as a binary recording (no daemon needed).
    Record {
        /// Trial manifest (TOML).
        trial: PathBuf,
        /// Output file.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Print the body parameters scaled to the trial's subject as a `[body.<id>]` table for
    /// the daemon's configuration (no daemon needed).
    Body {
        /// Trial manifest (TOML).
        trial: PathBuf,
        /// Id of the set [default: the manifest's ids.body_id, else 1].
        #[arg(long)]
        id: Option<u32>,
    },
    /// Print what a capture file holds (C3D, TRC, MOT/STO, Fukuchi text): point rate, frames,
    /// point labels and units, analog rate and channels, force platforms (type, channels,
    /// corners, origin), events, every point in the first and last frame, gaps per point.
    Inspect {
        /// The file.
        file: PathBuf,
        /// One JSON object instead of the text summary.
        #[arg(long)]
        json: bool,
        /// Sampling rate of a Fukuchi text file, Hz [default: markers from their time column,
        /// forces 300].
        #[arg(long)]
        rate: Option<f64>,
    },
    /// Write the per-trial report, one self-contained HTML page: the force, every step's
    /// strike, model outputs and plate numbers, model against measured effective mass,
    /// left/right summaries (evaluated locally: no daemon needed).
    Report {
        /// Trial manifest (TOML).
        trial: PathBuf,
        /// Directory for the page (created if missing); the page is `<manifest stem>.html`.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Args)]
struct ReplayArgs {
    /// Trial manifest (.toml), JSON-lines recording (footstrike eval input format) or binary
    /// recording (written by `footstrike-replay record`).
    #[arg(required = true)]
    input: Option<PathBuf>,
    /// Service prefix of the daemon, as given to `footstrike serve --prefix`.
    #[arg(long, default_value = DEFAULT_PREFIX)]
    prefix: String,
    /// Timing: 1 real time (the recorded intervals), 2 twice as fast, 0 as fast as possible.
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// One JSON line per touchdown instead of the table.
    #[arg(long)]
    json: bool,
    /// Seconds to wait for the daemon's readiness answer.
    #[arg(long, default_value_t = 5.0)]
    ready_timeout: f64,
    /// Seconds to wait for the last results after the last touchdown.
    #[arg(long, default_value_t = 5.0)]
    result_timeout: f64,
    /// Evaluate with the daemon's configured body (the manifest's `ids.body_id`, else its
    /// default) rather than register the subject's scaled body. A manifest that names a
    /// `body_id` uses that set without this flag too.
    #[arg(long)]
    daemon_body: bool,
    /// This host is not the daemon's: results come across the zenoh tunnel (see
    /// deploy/README.md).
    #[arg(long)]
    remote: bool,
    /// The model's variant, over the manifest's `[model]`.
    #[command(flatten)]
    model: ModelFlags,
}

/// The model options on the command line (each overrides the manifest's `[model]`).
#[derive(Args)]
struct ModelFlags {
    /// The ankle during the impact: free (the paper) or locked.
    #[arg(long, value_parser = ["free", "locked"])]
    ankle: Option<String>,
    /// The knee during the impact: free (the paper) or locked.
    #[arg(long, value_parser = ["free", "locked"])]
    knee: Option<String>,
    /// Coefficient of restitution e in [0, 1] (0: plastic, the paper).
    #[arg(long)]
    restitution: Option<f64>,
    /// The floor's friction coefficient mu >= 0 (absent: the contact never slips).
    #[arg(long)]
    friction: Option<f64>,
    /// The leg: full (the paper) or foot-shank.
    #[arg(long, value_parser = ["full", "foot-shank"])]
    leg: Option<String>,
}

impl ModelFlags {
    /// These flags over `base`. The values were checked by clap; the ranges of the numbers
    /// are checked by the model (the daemon answers a bad one with its error).
    fn over(&self, base: ModelOptions) -> ModelOptions {
        use footstrike_msgs::{JointSetting, LegSetting};
        let joint =
            |j: &Option<String>, b| j.as_deref().and_then(JointSetting::from_name).unwrap_or(b);
        ModelOptions {
            ankle: joint(&self.ankle, base.ankle),
            knee: joint(&self.knee, base.knee),
            restitution: self.restitution.unwrap_or(base.restitution),
            friction: self.friction.or(base.friction),
            leg: self
                .leg
                .as_deref()
                .and_then(LegSetting::from_name)
                .unwrap_or(base.leg),
        }
    }
}

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// What a replay input holds: the items, the ids, a name, the `[model]` section (empty for
/// a recording) and the subject's scaled body (a trial manifest only).
type Loaded = (Vec<Item>, Ids, String, ModelSection, Option<BodyParameters>);

/// The items of a trial manifest or a recording, its ids, its name, its `[model]` and its
/// subject's scaled body.
fn load_items(path: &Path) -> Result<Loaded> {
    if path.extension().is_some_and(|e| e == "toml") {
        let trial = Trial::load(path)?;
        for p in &trial.problems {
            eprintln!("footstrike-replay: {p}");
        }
        let m = &trial.manifest.manifest;
        let (ids, name, model) = (m.ids, m.name.clone(), m.model);
        let body = scaled_body(m.subject.mass_kg, m.subject.height_m)?;
        Ok((from_trial(&trial), ids, name, model, Some(body)))
    } else {
        let rec = read_recording(path)?;
        Ok((
            from_recording(&rec),
            Ids::default(),
            path.display().to_string(),
            ModelSection::default(),
            None,
        ))
    }
}

fn run_replay(a: ReplayArgs) -> Result<ExitCode> {
    let input = a.input.expect("clap requires the input");
    if !(a.speed.is_finite() && a.speed >= 0.0) {
        return Err(format!(
            "--speed must be >= 0 (0: as fast as possible), found {}",
            a.speed
        )
        .into());
    }
    let (items, ids, name, section, subject_body) = load_items(&input)?;
    // The subject's body, registered by this client, unless the daemon's is asked for.
    let body = subject_body.filter(|_| !a.daemon_body && ids.body_id == 0);
    // The flags override the manifest, which overrides the paper's model.
    let model = a.model.over(section.over(ModelOptions::PAPER));
    let opts = Options {
        model,
        body,
        remote: a.remote,
        prefix: a.prefix,
        speed: a.speed,
        ready_timeout: option_seconds("ready-timeout", a.ready_timeout)?,
        result_timeout: option_seconds("result-timeout", a.result_timeout)?,
        progress: items.len() > 20
            && std::io::stderr().is_terminal()
            && std::io::stdout().is_terminal(),
    };
    let outcomes = replay(&items, ids, &opts)?;
    let mut out = std::io::stdout().lock();
    if a.json {
        for (it, o) in items.iter().zip(&outcomes) {
            writeln!(out, "{}", json_line(it, o))?;
        }
    } else {
        writeln!(out, "{name}: {} touchdowns", items.len())?;
        write!(out, "{}", table(&items, &outcomes))?;
    }
    let failed = outcomes
        .iter()
        .any(|o| !matches!(o, Outcome::Result(r) if r.is_ok()));
    Ok(if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

fn run_report(trial: &Path, out: &Path) -> Result<ExitCode> {
    use footstrike_replay::local::{evaluate_items_with, subject_body};
    let t = Trial::load(trial)?;
    for p in &t.problems {
        eprintln!("footstrike-replay: {p}");
    }
    let m = &t.manifest.manifest;
    let params = scaled_body(m.subject.mass_kg, m.subject.height_m)?;
    let body = subject_body(m.subject.mass_kg, m.subject.height_m)?;
    let items = from_trial(&t);
    let outcomes = evaluate_items_with(&body, &items, &m.model.over(ModelOptions::PAPER));
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let stem = trial.file_stem().unwrap_or_default().to_string_lossy();
    let page = out.join(format!("{stem}.html"));
    let html = footstrike_replay::html::trial_report(&t, &items, &outcomes, &params);
    std::fs::write(&page, html).map_err(|e| format!("{}: {e}", page.display()))?;
    eprintln!(
        "footstrike-replay: {} touchdowns, report written to {}",
        items.len(),
        page.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn run() -> Result<ExitCode> {
    let cli = Cli::parse();
    match cli.command {
        None => run_replay(cli.replay),
        Some(Command::Record { trial, output }) => {
            let t = Trial::load(&trial)?;
            let items = from_trial(&t);
            let rec = to_recording(&items);
            write_binary(&output, &rec).map_err(|e| format!("{}: {e}", output.display()))?;
            for it in &items {
                if let Err(e) = &it.state {
                    eprintln!("footstrike-replay: touchdown {} not recorded: {e}", it.id);
                }
            }
            eprintln!(
                "footstrike-replay: recorded {} of {} touchdowns to {}",
                rec.len(),
                items.len(),
                output.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Report { trial, out }) => run_report(&trial, &out),
        Some(Command::Body { trial, id }) => {
            let t = footstrike_replay::manifest::LoadedManifest::load(&trial)?;
            let m = &t.manifest;
            let id = id.unwrap_or(if m.ids.body_id != 0 { m.ids.body_id } else { 1 });
            let p = scaled_body(m.subject.mass_kg, m.subject.height_m)?;
            let name = format!(
                "{} ({} kg, {} m), Table 1 scaled",
                m.name, m.subject.mass_kg, m.subject.height_m
            );
            print!("{}", body_table(id, &name, &p));
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Inspect { file, json, rate }) => {
            if let Some(r) = rate
                && !(r.is_finite() && r > 0.0)
            {
                return Err(format!("--rate must be a positive number of Hz, found {r}").into());
            }
            let s = inspect(&file, &InspectOptions { rate_hz: rate })?;
            let text = if json {
                format!("{}\n", footstrike_replay::inspect::json(&s))
            } else {
                footstrike_replay::inspect::text(&s)
            };
            // A reader that stops early (`| head`) is not an error.
            match std::io::stdout().lock().write_all(text.as_bytes()) {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
                _ => Ok(ExitCode::SUCCESS),
            }
        }
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("footstrike-replay: {e}");
            ExitCode::from(2)
        }
    }
}
