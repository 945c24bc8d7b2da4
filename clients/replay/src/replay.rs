//! Publishing items to the running daemon and collecting one outcome per item.
//!
//! Built on `footstrike-client`: the readiness handshake, then each touchdown published with
//! the manifest's pipeline and subject, the touchdown's foot and a sequence number per source
//! (`submit_raw`), at the recorded timing scaled by `speed` (0: as fast as possible). Replies
//! are matched by `(source, sequence)`; every item ends with a result or an explicit error
//! (no state, result lost, no answer within the timeout).

use std::collections::HashMap;
use std::io::Write;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use footstrike_client::{Client, ClientError, Reply, Ticket};
use footstrike_msgs::{ImpactResult, SourceId};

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
}

/// What became of one item.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The daemon's result (evaluated, or rejected with a status code).
    Result(ImpactResult),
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
pub fn replay(items: &[Item], ids: Ids, opts: &Options) -> Result<Vec<Outcome>, ClientError> {
    let pipeline = if ids.pipeline != 0 {
        ids.pipeline
    } else {
        (std::process::id() ^ (unix_ns() as u32)).max(1)
    };
    let mut client = Client::builder(&opts.prefix)
        .source(SourceId::new(
            pipeline,
            ids.subject,
            footstrike_msgs::Foot::Unknown,
        ))
        .ready_timeout(opts.ready_timeout)
        .connect()?;
    let mut outcomes: Vec<Option<Outcome>> = items
        .iter()
        .map(|it| it.state.as_ref().err().map(|e| Outcome::Error(e.clone())))
        .collect();
    let mut waiting: HashMap<Ticket, usize> = HashMap::new();
    let mut next_seq: HashMap<SourceId, u64> = HashMap::new();
    let t0 = items.iter().find_map(|it| it.time_s).unwrap_or(0.0);
    let start = Instant::now();
    let total = items.len();
    let mut sent = 0usize;

    let handle = |reply: Reply,
                  outcomes: &mut Vec<Option<Outcome>>,
                  waiting: &mut HashMap<Ticket, usize>| {
        match reply {
            Reply::Result(r) => {
                if let Some(i) = waiting.remove(&Ticket::of_result(&r)) {
                    outcomes[i] = Some(Outcome::Result(r));
                }
            }
            Reply::Lost(t) => {
                if let Some(i) = waiting.remove(&t) {
                    outcomes[i] = Some(Outcome::Error(
                        "result lost: the daemon answered a later touchdown first".into(),
                    ));
                }
            }
            Reply::Late(r) | Reply::Duplicate(r) | Reply::Unknown(r) => {
                eprintln!(
                    "footstrike-replay: ignoring an unexpected result for {} #{}",
                    r.source, r.sequence
                );
            }
        }
    };

    for (i, it) in items.iter().enumerate() {
        let Ok(state) = it.state else { continue };
        if opts.speed > 0.0
            && let Some(t) = it.time_s
        {
            let due = start + Duration::from_secs_f64(((t - t0) / opts.speed).max(0.0));
            while Instant::now() < due {
                match client.recv_timeout(due - Instant::now()) {
                    Ok(reply) => handle(reply, &mut outcomes, &mut waiting),
                    Err(ClientError::Timeout { .. }) => break,
                    Err(e) => return Err(e),
                }
            }
        }
        let mut s = state;
        s.source = SourceId::new(pipeline, ids.subject, it.foot);
        let seq = next_seq.entry(s.source).or_insert(0);
        s.sequence = *seq;
        *seq += 1;
        s.capture_time_ns = unix_ns();
        loop {
            match client.submit_raw(s) {
                Ok(ticket) => {
                    waiting.insert(ticket, i);
                    break;
                }
                Err(ClientError::InFlightLimit { .. }) => {
                    let reply = client.recv_timeout(opts.result_timeout)?;
                    handle(reply, &mut outcomes, &mut waiting);
                }
                Err(e) => return Err(e),
            }
        }
        sent += 1;
        while let Some(reply) = client.try_recv()? {
            handle(reply, &mut outcomes, &mut waiting);
        }
        if opts.progress {
            progress(sent, total);
        }
    }
    let deadline = Instant::now() + opts.result_timeout;
    while !waiting.is_empty() {
        let now = Instant::now();
        if now >= deadline {
            break;
        }
        match client.recv_timeout(deadline - now) {
            Ok(reply) => handle(reply, &mut outcomes, &mut waiting),
            Err(ClientError::Timeout { .. }) => break,
            Err(e) => return Err(e),
        }
    }
    if opts.progress {
        eprintln!();
    }
    for (_, i) in waiting {
        outcomes[i] = Some(Outcome::Error(format!(
            "no result within {:?} of the last touchdown",
            opts.result_timeout
        )));
    }
    Ok(outcomes
        .into_iter()
        .map(|o| o.unwrap_or_else(|| Outcome::Error("not sent".into())))
        .collect())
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
