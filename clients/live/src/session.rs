//! One live run: QTM's stream in, each touchdown published to the daemon as it is found, each
//! result printed as it comes (the replay's table rows or JSON lines).
//!
//! The connection to QTM is read on a thread of its own; the main loop takes its frames and
//! the daemon's answers in turn. A connection that breaks (closed, a malformed header, a read
//! error, no packet within the stall timeout) is reconnected for up to `reconnect` before the
//! run gives up; the capture goes on where it was when QTM's frame numbers continue (frames
//! missed meanwhile count as missing) and starts again when they restart. A malformed data
//! packet is skipped with a warning. A protocol version QTM refuses, parameters that cannot
//! be read or that lack the manifest's markers end the run with an error. The run ends when
//! QTM says the capture (or real time from a file) stopped. Every touchdown found ends with a
//! result or an error line; none is dropped.

use std::io::{self, Write};
use std::ops::Range;
use std::path::Path;
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};

use footstrike_client::ClientError;
use footstrike_model::ParameterError;
use footstrike_msgs::service::deadline_after;
use footstrike_replay::manifest::{DetectionMethod, LoadedManifest, Manifest, ManifestError};
use footstrike_replay::plan::Item;
use footstrike_replay::replay::{Options, Outcome, Publisher, ReplayError, pipeline_of};
use footstrike_replay::report::{TABLE_HEADER, json_line, summary, table_row};
use footstrike_replay::scaling::scaled_body;
use footstrike_replay::trial::Calibration;

use crate::capture::CaptureError;
use crate::lsl::{Inlet, LslError, Outlet};
use crate::online::Online;
use crate::page::Page;
use crate::qtm::client::{Message, QtmClient, QtmError};
use crate::qtm::command::{Component, Version};
use crate::qtm::data::DataFrame;
use crate::qtm::packet::event;
use crate::qtm::params::Parameters;

/// How to run.
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// QTM's `host:port`.
    pub qtm: String,
    /// The protocol version to ask for.
    pub version: Version,
    /// Bound on connecting and on each answer while negotiating.
    pub connect_timeout: Duration,
    /// How long to keep trying to (re)connect.
    pub reconnect: Duration,
    /// A connection with no packet for this long is taken as broken (`None`: wait for ever).
    pub stall: Option<Duration>,
    /// Seconds of capture before a touchdown its state is built over.
    pub history_s: f64,
    /// JSON lines instead of the table.
    pub json: bool,
    /// Touchdowns from the markers (the kinematic fallback) even where the manifest has
    /// plates; the plates are not asked for.
    pub kinematic: bool,
    /// The daemon: prefix, readiness and result timeouts, model options, remote or not. Its
    /// `body`, if `None`, becomes the subject's scaled body unless `daemon_body` is set or the
    /// manifest names a `body_id`.
    pub daemon: Options,
    /// Evaluate with the daemon's configured body (the manifest's `body_id`, else the
    /// daemon's default) rather than register the subject's scaled body.
    pub daemon_body: bool,
}

/// Why a live run failed.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The manifest.
    #[error("{0}")]
    Manifest(#[from] ManifestError),
    /// The daemon.
    #[error("the daemon: {0}")]
    Daemon(#[from] ClientError),
    /// Connecting to the daemon, or registering the subject's body with it.
    #[error("the daemon: {0}")]
    Connect(#[from] ReplayError),
    /// The subject's mass or height give no body.
    #[error("the subject's body: {0}")]
    Body(#[from] ParameterError),
    /// QTM, in a way that reconnecting does not mend.
    #[error("QTM at {addr}: {source}")]
    Qtm {
        /// The address.
        addr: String,
        /// What happened.
        source: QtmError,
    },
    /// QTM's parameters do not fit the manifest.
    #[error("QTM's capture does not fit the manifest: {0}")]
    Capture(#[from] CaptureError),
    /// QTM went away and did not come back.
    #[error("QTM at {addr} did not come back within {secs} s: {last}")]
    Gone {
        /// The address.
        addr: String,
        /// The reconnect time.
        secs: f64,
        /// The last error.
        last: String,
    },
    /// Writing the output.
    #[error("writing the output: {0}")]
    Output(#[from] io::Error),
    /// The LSL stream.
    #[error("LSL: {0}")]
    Lsl(#[from] LslError),
}

/// The daemon options of a run of manifest `m`: its model section under the options', and the
/// subject's scaled body to register (as the replay does) unless the daemon's is asked for.
fn daemon_options(opts: &LiveOptions, m: &Manifest) -> Result<Options, LiveError> {
    let mut daemon = opts.daemon.clone();
    daemon.model = m.model.over(daemon.model);
    if daemon.body.is_none() && !opts.daemon_body && m.ids.body_id == 0 {
        daemon.body = Some(scaled_body(m.subject.mass_kg, m.subject.height_m)?);
    }
    Ok(daemon)
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct LiveRun {
    /// Every touchdown found, in the order found.
    pub items: Vec<Item>,
    /// Its outcome.
    pub outcomes: Vec<Outcome>,
    /// The marker frames of its capture that its state was built from (empty where none).
    pub windows: Vec<Range<usize>>,
    /// Connections after the first.
    pub reconnects: usize,
    /// Captures (a restart of frame numbers begins a new one).
    pub captures: usize,
    /// Frames and force samples missing from the stream.
    pub missing_frames: usize,
    /// Malformed data packets skipped.
    pub skipped_packets: usize,
    /// Whether QTM said the capture stopped.
    pub stopped: bool,
    /// Why the run gave up on QTM (it went away and did not come back within `reconnect`).
    pub gave_up: Option<String>,
}

fn fatal(e: &QtmError) -> bool {
    matches!(
        e,
        QtmError::Version { .. } | QtmError::Params(_) | QtmError::Refused { .. }
    )
}

fn reader(mut client: QtmClient) -> Receiver<Result<Message, QtmError>> {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        loop {
            let m = client.next_message();
            let stop = matches!(&m, Err(e) if !e.connection_usable());
            if tx.send(m).is_err() || stop {
                return;
            }
        }
    });
    rx
}

struct Output<'a> {
    out: &'a mut dyn Write,
    page: Option<&'a Page>,
    lsl: Option<&'a Outlet>,
    json: bool,
    items: Vec<Item>,
    outcomes: Vec<Option<Outcome>>,
    windows: Vec<Range<usize>>,
}

impl<'a> Output<'a> {
    /// Nothing printed yet, to `out` and the sinks.
    fn new(out: &'a mut dyn Write, sinks: Sinks<'a>, json: bool) -> Self {
        Output {
            out,
            page: sinks.page,
            lsl: sinks.lsl,
            json,
            items: Vec::new(),
            outcomes: Vec::new(),
            windows: Vec::new(),
        }
    }

    fn print(&mut self, key: usize) -> io::Result<()> {
        let (it, o) = (
            &self.items[key],
            self.outcomes[key].as_ref().expect("known"),
        );
        if let Some(p) = self.page {
            p.push(json_line(it, o));
        }
        if let Some(l) = self.lsl
            && let Err(e) = l.push(it, o)
        {
            eprintln!("footstrike-live: LSL output: {e}");
        }
        if self.json {
            writeln!(self.out, "{}", json_line(it, o))?;
        } else {
            write!(self.out, "{}", table_row(it, o))?;
        }
        self.out.flush()
    }

    /// Hands the touchdowns, their windows and outcomes (an error for any still without
    /// one) to `run`, and prints the table's summary (not in JSON mode).
    fn finish(self, run: &mut LiveRun) -> io::Result<()> {
        run.items = self.items;
        run.windows = self.windows;
        run.outcomes = self
            .outcomes
            .into_iter()
            .map(|x| x.unwrap_or_else(|| Outcome::Error("no outcome".into())))
            .collect();
        if !self.json {
            write!(self.out, "{}", summary(&run.items, &run.outcomes))?;
        }
        Ok(())
    }

    fn record(&mut self, done: Vec<(usize, Outcome)>) -> io::Result<()> {
        for (k, o) in done {
            self.outcomes[k] = Some(o);
            self.print(k)?;
        }
        Ok(())
    }

    fn found(
        &mut self,
        publisher: &mut Publisher,
        new: Vec<Item>,
        windows: Vec<Range<usize>>,
    ) -> Result<(), LiveError> {
        debug_assert_eq!(new.len(), windows.len());
        self.windows.extend(windows);
        for it in new {
            let key = self.items.len();
            let state = it.state.clone();
            let foot = it.foot;
            self.items.push(it);
            self.outcomes.push(None);
            match state {
                Ok(s) => {
                    let done = publisher.send(key, s, foot)?;
                    self.record(done)?;
                }
                Err(e) => self.record(vec![(key, Outcome::Error(e))])?,
            }
        }
        Ok(())
    }
}

/// Runs the live client for the trial manifest at `manifest`, writing rows or lines to `out`
/// and warnings to stderr.
pub fn run(manifest: &Path, opts: &LiveOptions, out: &mut dyn Write) -> Result<LiveRun, LiveError> {
    run_with(manifest, opts, out, Sinks::default())
}

/// Where else each step goes as it is printed.
#[derive(Clone, Copy, Default)]
pub struct Sinks<'a> {
    /// The live page (told when the run is over, also when it fails).
    pub page: Option<&'a Page>,
    /// The LSL outlet: one sample per touchdown.
    pub lsl: Option<&'a Outlet>,
}

/// [`run`], each step also pushed to `sinks` as it is printed.
pub fn run_with(
    manifest: &Path,
    opts: &LiveOptions,
    out: &mut dyn Write,
    sinks: Sinks<'_>,
) -> Result<LiveRun, LiveError> {
    let r = run_inner(manifest, opts, out, sinks);
    if let Some(p) = sinks.page {
        p.finish();
    }
    r
}

/// The manifest; with `kinematic`, without its plates and with kinematic detection.
fn load(path: &Path, kinematic: bool) -> Result<LoadedManifest, LiveError> {
    let mut manifest = LoadedManifest::load(path)?;
    if kinematic {
        manifest.manifest.forces = None;
        manifest.manifest.detection.method = Some(DetectionMethod::Kinematic);
    }
    Ok(manifest)
}

/// A live run from the LSL markers stream `stream` (the Qualisys LSL app's shape, see
/// [`crate::lsl::Inlet`]) instead of QTM: touchdowns by the kinematic fallback, times on this
/// machine's LSL clock (the sender's timestamps plus the clock offset liblsl measures). The
/// run ends when no sample has come for `opts.reconnect` after the first one, or the stream
/// is lost; each touchdown found is answered.
pub fn run_lsl(
    manifest: &Path,
    stream: &str,
    opts: &LiveOptions,
    out: &mut dyn Write,
    sinks: Sinks<'_>,
) -> Result<LiveRun, LiveError> {
    let r = run_lsl_inner(manifest, stream, opts, out, sinks);
    if let Some(p) = sinks.page {
        p.finish();
    }
    r
}

fn run_lsl_inner(
    manifest: &Path,
    stream: &str,
    opts: &LiveOptions,
    out: &mut dyn Write,
    sinks: Sinks<'_>,
) -> Result<LiveRun, LiveError> {
    let manifest = load(manifest, true)?;
    let calibration = Calibration::load(&manifest);
    if let Some(p) = &calibration.static_problem {
        eprintln!("footstrike-live: {p}");
    }
    let m = &manifest.manifest;
    let daemon = daemon_options(opts, m)?;
    let mut publisher = Publisher::connect(pipeline_of(m.ids), m.ids.subject, &daemon)?;
    let mut inlet = Inlet::open(stream, opts.connect_timeout.as_secs_f64())?;
    let params = Parameters {
        frequency_hz: inlet.rate_hz,
        axis_upwards: None,
        labels: inlet.labels.clone(),
        force_length_unit: "mm".into(),
        plates: Vec::new(),
    };
    let mut on = Online::new(manifest.clone(), calibration, params, opts.history_s)?;
    let mut o = Output::new(out, sinks, opts.json);
    if !opts.json {
        write!(
            o.out,
            "{}: live from LSL stream {stream:?}\n{TABLE_HEADER}",
            m.name
        )?;
    }
    let mut offset = inlet.time_correction(opts.connect_timeout.as_secs_f64())?;
    let mut offset_at = Instant::now();
    let mut last = Instant::now();
    let mut frame = 0u32;
    let why_end = loop {
        let wait = if publisher.pending() > 0 { 50e-6 } else { 0.02 };
        match inlet.pull(wait, offset) {
            Ok(Some((t, markers))) => {
                frame += 1;
                last = Instant::now();
                let f = DataFrame {
                    timestamp_us: (t * 1e6).round() as i64,
                    frame,
                    markers: Some(markers),
                    forces: None,
                };
                match on.push(&f) {
                    Ok(new) => o.found(&mut publisher, new, on.take_windows())?,
                    Err(e) => eprintln!("footstrike-live: sample {frame} skipped: {e}"),
                }
            }
            Ok(None) => {
                if last.elapsed() >= opts.reconnect {
                    break format!("no sample for {} s", opts.reconnect.as_secs_f64());
                }
            }
            Err(e) => break e.to_string(),
        }
        if offset_at.elapsed() >= Duration::from_secs(5) {
            if let Ok(c) = inlet.time_correction(0.0) {
                offset = c;
            }
            offset_at = Instant::now();
        }
        let done = publisher.poll()?;
        o.record(done)?;
    };
    eprintln!("footstrike-live: the LSL stream ended ({why_end})");
    let new = on.finish();
    o.found(&mut publisher, new, on.take_windows())?;
    let done = publisher.finish()?;
    o.record(done)?;
    let mut run = LiveRun {
        captures: on.captures,
        stopped: true,
        ..LiveRun::default()
    };
    o.finish(&mut run)?;
    Ok(run)
}

fn run_inner(
    manifest: &Path,
    opts: &LiveOptions,
    out: &mut dyn Write,
    sinks: Sinks<'_>,
) -> Result<LiveRun, LiveError> {
    let manifest = load(manifest, opts.kinematic)?;
    let calibration = Calibration::load(&manifest);
    if let Some(p) = &calibration.static_problem {
        eprintln!("footstrike-live: {p}");
    }
    let m = &manifest.manifest;
    let components: Vec<Component> = match m.detection_method() {
        DetectionMethod::Force => vec![Component::ThreeD, Component::Force],
        DetectionMethod::Kinematic => vec![Component::ThreeD],
    };
    let daemon = daemon_options(opts, m)?;
    let mut publisher = Publisher::connect(pipeline_of(m.ids), m.ids.subject, &daemon)?;
    let mut o = Output::new(out, sinks, opts.json);
    if !opts.json {
        write!(
            o.out,
            "{}: live from QTM at {}\n{TABLE_HEADER}",
            m.name, opts.qtm
        )?;
    }
    let mut run = LiveRun::default();
    let mut online: Option<Online> = None;
    let mut give_up = deadline_after(opts.reconnect);
    let mut last_error = String::new();
    let mut connections = 0usize;
    'connect: loop {
        let attempt = QtmClient::connect(&opts.qtm, opts.version, opts.connect_timeout)
            .and_then(|mut c| c.parameters().map(|p| (c, p)));
        let (mut client, params) = match attempt {
            Ok(x) => x,
            Err(e) if fatal(&e) => {
                return Err(LiveError::Qtm {
                    addr: opts.qtm.clone(),
                    source: e,
                });
            }
            Err(e) => {
                last_error = e.to_string();
                if Instant::now() >= give_up {
                    break 'connect;
                }
                std::thread::sleep(Duration::from_millis(100));
                continue;
            }
        };
        connections += 1;
        if online.as_ref().is_none_or(|on| *on.params() != params) {
            if let Some(mut old) = online.take() {
                let new = old.finish();
                o.found(&mut publisher, new, old.take_windows())?;
            }
            online = Some(Online::new(
                manifest.clone(),
                calibration.clone(),
                params,
                opts.history_s,
            )?);
        }
        let on = online.as_mut().expect("a capture");
        if let Err(e) = client.stream(&components, opts.stall) {
            last_error = e.to_string();
            continue;
        }
        let rx = reader(client);
        loop {
            // While results are awaited, the daemon's answers are looked for every 50 us, not
            // only when the next frame comes.
            let wait = if publisher.pending() > 0 {
                Duration::from_micros(50)
            } else {
                Duration::from_millis(20)
            };
            match rx.recv_timeout(wait) {
                Ok(Ok(Message::Frame(f))) => match on.push(&f) {
                    Ok(new) => o.found(&mut publisher, new, on.take_windows())?,
                    Err(e) => {
                        eprintln!("footstrike-live: frame {} skipped: {e}", f.frame);
                        run.skipped_packets += 1;
                    }
                },
                Ok(Ok(Message::Event(
                    event::CAPTURE_STOPPED | event::RT_FROM_FILE_STOPPED | event::QTM_SHUTTING_DOWN,
                ))) => {
                    let new = on.finish();
                    o.found(&mut publisher, new, on.take_windows())?;
                    run.stopped = true;
                    break 'connect;
                }
                Ok(Ok(_)) => {}
                Ok(Err(e)) if e.connection_usable() => {
                    eprintln!("footstrike-live: {e}; skipped");
                    run.skipped_packets += 1;
                }
                Ok(Err(e)) => {
                    eprintln!("footstrike-live: connection to QTM lost: {e}; reconnecting");
                    last_error = e.to_string();
                    give_up = deadline_after(opts.reconnect);
                    continue 'connect;
                }
                Err(RecvTimeoutError::Disconnected) => {
                    last_error = "the connection closed".into();
                    give_up = deadline_after(opts.reconnect);
                    continue 'connect;
                }
                Err(RecvTimeoutError::Timeout) => {}
            }
            let done = publisher.poll()?;
            o.record(done)?;
        }
    }
    // Given up on QTM: what was found is still built and answered.
    if !run.stopped
        && let Some(on) = online.as_mut()
    {
        let new = on.finish();
        o.found(&mut publisher, new, on.take_windows())?;
    }
    let done = publisher.finish()?;
    o.record(done)?;
    if let Some(on) = &online {
        run.captures = on.captures;
        run.missing_frames = on.capture().missing_frames;
    }
    run.reconnects = connections.saturating_sub(1);
    o.finish(&mut run)?;
    if !run.stopped {
        run.gave_up = Some(
            LiveError::Gone {
                addr: opts.qtm.clone(),
                secs: opts.reconnect.as_secs_f64(),
                last: last_error,
            }
            .to_string(),
        );
    }
    Ok(run)
}
