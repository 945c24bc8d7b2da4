//! Publishing items to the running daemon and collecting one outcome per item.
//!
//! Built on `footstrike-client`, on the version-2 services: each recorded (version-1) touchdown
//! is sent as a version-2 one carrying the model options of the replay (the manifest's
//! `[model]`, the command line's flags; the paper's model by default). The readiness
//! handshake, then each touchdown published with
//! the manifest's pipeline and subject, the touchdown's foot and a sequence number per source
//! (`submit_raw`), at the recorded timing scaled by `speed` (0: as fast as possible). Replies
//! are matched by `(source, sequence)`; every item ends with a result or an explicit error
//! (no state, result lost, no answer within the timeout).
//!
//! With [`Options::body`] the client registers that body with the daemon after the handshake
//! and every touchdown names it: the daemon evaluates with the subject's body without a
//! configuration file or a restart, and the body is this client's only (another client can
//! neither use nor change it). After a daemon restart the client registers it again by
//! itself before its next touchdown.

use std::collections::HashMap;
use std::io::Write;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use footstrike_client::{BodyError, Client, ClientError, Reply, Ticket};
use footstrike_model::BodyParameters;
use footstrike_msgs::service::{deadline_after, timeout_from_secs};
use footstrike_msgs::{
    Foot, ImpactResultV2, ModelOptions, SourceId, TouchdownState, TouchdownStateV2, V2,
};

use crate::manifest::Ids;
use crate::plan::Item;

/// How to replay.
#[derive(Debug, Clone)]
pub struct Options {
    /// Service prefix of the daemon.
    pub prefix: String,
    /// 1 real time, 2 twice as fast, 0 as fast as possible.
    pub speed: f64,
    /// How long to wait for the daemon's readiness answer.
    pub ready_timeout: Duration,
    /// How long to wait for the last results after the last touchdown was sent.
    pub result_timeout: Duration,
    /// Draw a progress bar on stderr.
    pub progress: bool,
    /// The variant of the model every touchdown asks for.
    pub model: ModelOptions,
    /// A body to register with the daemon and evaluate every touchdown with (the subject's
    /// scaled body); `None`: each touchdown names its own `body_id`, a set of the daemon's
    /// configuration (0: its default).
    pub body: Option<BodyParameters>,
    /// The daemon runs on another host, behind the zenoh tunnel (`ClientBuilder::remote`);
    /// at most [`REMOTE_MAX_IN_FLIGHT`] touchdowns are then in flight (the tunnel drops
    /// frames beyond its inbox, and backpressure does not cross hosts).
    pub remote: bool,
}

/// Why a replay could not run.
#[derive(Debug)]
pub enum ReplayError {
    /// Connecting, sending or receiving failed.
    Client(ClientError),
    /// The daemon refused the body of [`Options::body`] (or did not answer).
    Body(BodyError),
}

impl From<ClientError> for ReplayError {
    fn from(e: ClientError) -> Self {
        ReplayError::Client(e)
    }
}

impl std::fmt::Display for ReplayError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReplayError::Client(e) => write!(f, "{e}"),
            ReplayError::Body(e) => write!(f, "registering the subject's body: {e}"),
        }
    }
}

impl std::error::Error for ReplayError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReplayError::Client(e) => Some(e),
            ReplayError::Body(e) => Some(e),
        }
    }
}

/// Touchdowns in flight at most across the zenoh tunnel (deploy/README.md, section 4).
pub const REMOTE_MAX_IN_FLIGHT: usize = 32;

/// What became of one item.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The daemon's result (evaluated, or rejected with a status code).
    Result(ImpactResultV2),
    /// No result: why.
    Error(String),
}

fn unix_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// Publishes `items` and returns one outcome per item, in order. `ids.pipeline == 0` picks a
/// pipeline number from the process id and the clock.
pub fn replay(items: &[Item], ids: Ids, opts: &Options) -> Result<Vec<Outcome>, ReplayError> {
    let mut session = Session::connect(items, ids, opts)?;
    session.stream(items)?;
    Ok(session.finish()?)
}

/// The pipeline number of `ids`, or one picked from the process id and the clock for 0.
pub fn pipeline_of(ids: Ids) -> u32 {
    if ids.pipeline != 0 {
        ids.pipeline
    } else {
        (std::process::id() ^ (unix_ns() as u32)).max(1)
    }
}

/// Touchdowns to the daemon and their outcomes back, each touchdown known by the caller's key
/// (an item's index): the readiness handshake on connecting, each state stamped with the
/// pipeline and subject, its foot and the next sequence number of its source and published on
/// the version-2 services with the model options; replies matched by `(source, sequence)`.
/// Every key sent ends with exactly one outcome: the result, or an error (result lost, no
/// answer within the timeout).
pub struct Publisher {
    client: Client<V2>,
    model: ModelOptions,
    result_timeout: Duration,
    /// `SourceId::pipeline` of every message.
    pipeline: u32,
    /// `SourceId::subject` of every message.
    subject: u16,
    /// Key of each touchdown sent and not yet answered.
    waiting: HashMap<Ticket, usize>,
    /// The next sequence number per source.
    next_seq: HashMap<SourceId, u64>,
    /// The id of the registered [`Options::body`], put in every touchdown.
    body_id: Option<u32>,
}

impl Publisher {
    /// Connects to the daemon at `opts.prefix` (waiting up to `opts.ready_timeout` for its
    /// readiness answer) as `pipeline`, `subject`.
    /// Registers [`Options::body`], if any, and names it in every touchdown.
    pub fn connect(pipeline: u32, subject: u16, opts: &Options) -> Result<Self, ReplayError> {
        let mut client = Client::builder(&opts.prefix)
            .source(SourceId::new(pipeline, subject, Foot::Unknown))
            .ready_timeout(opts.ready_timeout)
            .remote(opts.remote)
            .max_in_flight(if opts.remote {
                REMOTE_MAX_IN_FLIGHT
            } else {
                footstrike_client::ClientBuilder::DEFAULT_MAX_IN_FLIGHT
            })
            .connect()?;
        let body_id = match &opts.body {
            Some(p) => Some(client.register_parameters(p).map_err(ReplayError::Body)?),
            None => None,
        };
        Ok(Publisher {
            client,
            model: opts.model,
            result_timeout: opts.result_timeout,
            pipeline,
            subject,
            waiting: HashMap::new(),
            next_seq: HashMap::new(),
            body_id,
        })
    }

    /// Number of touchdowns sent and not yet answered.
    pub fn pending(&self) -> usize {
        self.waiting.len()
    }

    /// Stamps `state` (source, next sequence number, capture time) and submits it as `key`;
    /// while the in-flight limit refuses it, waits for a reply first. Returns the outcomes
    /// that arrived meanwhile.
    pub fn send(
        &mut self,
        key: usize,
        state: TouchdownState,
        foot: Foot,
    ) -> Result<Vec<(usize, Outcome)>, ClientError> {
        let mut s = state;
        s.source = SourceId::new(self.pipeline, self.subject, foot);
        let seq = self.next_seq.entry(s.source).or_insert(0);
        s.sequence = *seq;
        *seq += 1;
        s.capture_time_ns = unix_ns();
        if let Some(id) = self.body_id {
            s.body_id = id;
        }
        let s = TouchdownStateV2::from(s).with_options(self.model);
        let mut done = Vec::new();
        loop {
            match self.client.submit_raw(s) {
                Ok(ticket) => {
                    self.waiting.insert(ticket, key);
                    return Ok(done);
                }
                Err(ClientError::InFlightLimit { .. }) => {
                    let reply = self.client.recv_timeout(self.result_timeout)?;
                    done.extend(self.handle(reply));
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// The outcomes that have arrived, without waiting.
    pub fn poll(&mut self) -> Result<Vec<(usize, Outcome)>, ClientError> {
        let mut done = Vec::new();
        while let Some(reply) = self.client.try_recv()? {
            done.extend(self.handle(reply));
        }
        Ok(done)
    }

    /// The outcomes that arrive before `due`.
    pub fn collect_until(&mut self, due: Instant) -> Result<Vec<(usize, Outcome)>, ClientError> {
        let mut done = Vec::new();
        while Instant::now() < due {
            match self.client.recv_timeout(due - Instant::now()) {
                Ok(reply) => done.extend(self.handle(reply)),
                Err(ClientError::Timeout { .. }) => break,
                Err(e) => return Err(e),
            }
        }
        Ok(done)
    }

    /// The outcome a reply gives, if it answers a touchdown sent; unexpected results are
    /// logged and ignored.
    fn handle(&mut self, reply: Reply<ImpactResultV2>) -> Option<(usize, Outcome)> {
        match reply {
            Reply::Result(r) => {
                let key = self.waiting.remove(&Ticket::of_result(&r))?;
                Some((key, Outcome::Result(r)))
            }
            Reply::Lost(t) => {
                let key = self.waiting.remove(&t)?;
                Some((
                    key,
                    Outcome::Error(
                        "result lost: the daemon answered a later touchdown first".into(),
                    ),
                ))
            }
            Reply::Late(r) | Reply::Duplicate(r) | Reply::Unknown(r) => {
                eprintln!(
                    "footstrike: ignoring an unexpected result for {} #{}",
                    r.source, r.sequence
                );
                None
            }
        }
    }

    /// Waits up to the result timeout for the outcomes still outstanding; those that do not
    /// come get an error for the timeout. Returns every outcome, keyed.
    pub fn finish(&mut self) -> Result<Vec<(usize, Outcome)>, ClientError> {
        let deadline = deadline_after(self.result_timeout);
        let mut done = Vec::new();
        while !self.waiting.is_empty() {
            let now = Instant::now();
            if now >= deadline {
                break;
            }
            match self.client.recv_timeout(deadline - now) {
                Ok(reply) => done.extend(self.handle(reply)),
                Err(ClientError::Timeout { .. }) => break,
                Err(e) => return Err(e),
            }
        }
        for (_, key) in self.waiting.drain() {
            done.push((
                key,
                Outcome::Error(format!(
                    "no result within {:?} of the last touchdown",
                    self.result_timeout
                )),
            ));
        }
        Ok(done)
    }
}

/// One replay in progress: the publisher and what became of each item so far.
struct Session<'a> {
    publisher: Publisher,
    opts: &'a Options,
    /// Per item: its outcome once known (items without a state start with their error).
    outcomes: Vec<Option<Outcome>>,
}

impl<'a> Session<'a> {
    /// Picks the pipeline number, connects (the readiness handshake, the body of the options
    /// registered if any) and records the items that have no state as errors.
    fn connect(items: &[Item], ids: Ids, opts: &'a Options) -> Result<Self, ReplayError> {
        let publisher = Publisher::connect(pipeline_of(ids), ids.subject, opts)?;
        let outcomes = items
            .iter()
            .map(|it| it.state.as_ref().err().map(|e| Outcome::Error(e.clone())))
            .collect();
        Ok(Session {
            publisher,
            opts,
            outcomes,
        })
    }

    fn record(&mut self, done: Vec<(usize, Outcome)>) {
        for (i, o) in done {
            self.outcomes[i] = Some(o);
        }
    }

    /// Sends every item that has a state, each at its recorded time scaled by `speed` (at
    /// once with `speed` 0 or without a time), collecting the replies that arrive meanwhile.
    fn stream(&mut self, items: &[Item]) -> Result<(), ClientError> {
        let t0 = items.iter().find_map(|it| it.time_s).unwrap_or(0.0);
        let start = Instant::now();
        let total = items.len();
        let mut sent = 0usize;
        for (i, it) in items.iter().enumerate() {
            let Ok(state) = it.state else { continue };
            if self.opts.speed > 0.0
                && let Some(t) = it.time_s
            {
                // At most a century after the start, however slow the speed or odd the time.
                let after = timeout_from_secs((t - t0) / self.opts.speed).unwrap_or_default();
                let due = start + after;
                let done = self.publisher.collect_until(due)?;
                self.record(done);
            }
            let done = self.publisher.send(i, state, it.foot)?;
            self.record(done);
            sent += 1;
            let done = self.publisher.poll()?;
            self.record(done);
            if self.opts.progress {
                progress(sent, total);
            }
        }
        Ok(())
    }

    /// Waits for the results still outstanding, then gives every item its outcome:
    /// unanswered ones an error for the timeout, unsent ones "not sent".
    fn finish(mut self) -> Result<Vec<Outcome>, ClientError> {
        let done = self.publisher.finish()?;
        self.record(done);
        if self.opts.progress {
            eprintln!();
        }
        Ok(self
            .outcomes
            .into_iter()
            .map(|o| o.unwrap_or_else(|| Outcome::Error("not sent".into())))
            .collect())
    }
}

fn progress(done: usize, total: usize) {
    let width = 40;
    let filled = (done * width).checked_div(total).unwrap_or(width);
    let mut err = std::io::stderr().lock();
    let _ = write!(
        err,
        "\r[{}{}] {done}/{total}",
        "=".repeat(filled),
        " ".repeat(width - filled)
    );
    let _ = err.flush();
}
