//! `footstrike send`: `footstrike eval`'s JSON lines, evaluated by a running daemon.
//!
//! Reads the input of `footstrike eval` (stdin or a file), publishes each touchdown to the
//! daemon serving `--prefix` through [`footstrike_client::Client`] on the version-2 services
//! (each touchdown carries its line's model options), and prints one output line per input
//! line **in input order**, exactly as `footstrike eval` would: the daemon answers through
//! [`footstrike::evaluation::impact_result_v2`], which evaluates with the same
//! `evaluate_with` as `eval`, and lines that do not parse get the same `line N: ...` error
//! lines without reaching the daemon. Exit status 1 when any line was
//! rejected; 2 (with a message) when no daemon answers within `--timeout`.
//!
//! Touchdowns are pipelined: up to `--max-in-flight` await their results at once. The JSON
//! `id` is the caller's and may repeat; results are matched by the sequence number the client
//! assigns, never by `id`. Input is read on its own thread, so while the input pauses (a
//! person typing, a slow pipe) results keep being collected and each line's output appears
//! as soon as it and the lines before it are answered. `--timeout` bounds every wait without
//! progress: no result while touchdowns are in flight for that long, or a daemon whose input
//! buffer stays full for that long (frozen, or killed and not yet reaped), ends `send` with
//! status 2 after printing what is known.

use std::collections::{HashMap, VecDeque};
use std::fs::File;
use std::io::{self, BufRead, BufReader, BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::mpsc::{self, TryRecvError};
use std::time::{Duration, Instant};

use footstrike_client::{Client, ClientBuilder, ClientError, Reply};
use footstrike_msgs::json::{ResultLine, TouchdownLine};
use footstrike_msgs::service::DEFAULT_PREFIX;

use super::CliResult;
use footstrike::evaluation::state_v2_from_line;

/// Send touchdowns to a running daemon (`footstrike serve`): JSON lines in, JSON lines out.
///
/// Input and output are those of `footstrike eval`: `{"id": 7, "strike_index": 0.25,
/// "q": [x_a, y_a, alpha, beta, gamma], "qdot": [..5]}` per line (SI units, radians), with the
/// optional model options (`ankle`, `knee`, `restitution`, `friction`, `leg`), one output line
/// per input line, in input order. The daemon evaluates with its default body (Table 1 of the
/// paper unless its configuration says otherwise).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// JSON-lines input file (default: stdin).
    pub file: Option<PathBuf>,
    /// Service prefix of the daemon (`footstrike serve --prefix`).
    #[arg(long, default_value = DEFAULT_PREFIX)]
    pub prefix: String,
    /// Seconds to wait for the daemon: for its answer to the readiness probe at start, for
    /// each next result while touchdowns are in flight, and for room in its full input buffer.
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 5.0,
        allow_negative_numbers = true
    )]
    pub timeout: f64,
    /// Most touchdowns awaiting their results at once (1 to 512).
    #[arg(long, value_name = "N", default_value_t = ClientBuilder::DEFAULT_MAX_IN_FLIGHT)]
    pub max_in_flight: usize,
    /// This host is not the daemon's: its results come across the zenoh tunnel, on
    /// `<prefix>/v2/remote/<client>` (see deploy/README.md).
    #[arg(long)]
    pub remote: bool,
}

/// Runs `footstrike send`.
pub fn run(args: Args) -> CliResult {
    if !args.timeout.is_finite() || args.timeout <= 0.0 || args.timeout > 86_400.0 {
        return Err(format!(
            "--timeout {} must be a number of seconds in (0, 86400]",
            args.timeout
        )
        .into());
    }
    if args.max_in_flight == 0 || args.max_in_flight > ClientBuilder::MAX_IN_FLIGHT_LIMIT {
        return Err(format!(
            "--max-in-flight {} must be between 1 and {}",
            args.max_in_flight,
            ClientBuilder::MAX_IN_FLIGHT_LIMIT
        )
        .into());
    }
    let timeout = Duration::from_secs_f64(args.timeout);
    // Open the input first: a missing file is reported as such, not as a missing daemon.
    let input: Box<dyn BufRead + Send> = match &args.file {
        Some(path) => Box::new(BufReader::new(
            File::open(path).map_err(|e| format!("cannot open {}: {e}", path.display()))?,
        )),
        None => Box::new(BufReader::new(io::stdin())),
    };
    let mut client = Client::builder(&args.prefix)
        .ready_timeout(timeout)
        .stall_timeout(timeout)
        .max_in_flight(args.max_in_flight)
        .remote(args.remote)
        .connect()?;
    let rejected = send_lines(
        &mut client,
        input,
        BufWriter::new(io::stdout().lock()),
        timeout,
    )?;
    Ok(if rejected > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// One output line, in input order: printed once known.
enum Slot {
    Done(String),
    Waiting,
}

/// Where a touchdown in flight came from.
struct InFlight {
    /// Index of its output slot.
    slot: u64,
    /// Its input line number (1-based, blank lines counted, as `footstrike eval` counts).
    line_no: u64,
    /// The caller's id.
    id: u64,
}

/// Output lines in input order, each printed as soon as it and all before it are known.
struct Ordered<W: Write> {
    slots: VecDeque<Slot>,
    /// Slot index of `slots[0]`.
    first: u64,
    rejected: u64,
    output: W,
}

impl<W: Write> Ordered<W> {
    fn push(&mut self, slot: Slot) -> u64 {
        self.slots.push_back(slot);
        self.first + self.slots.len() as u64 - 1
    }

    fn done(&mut self, line: ResultLine) {
        if line.error.is_some() {
            self.rejected += 1;
        }
        self.push(Slot::Done(line.to_json()));
    }

    fn fill(&mut self, slot: u64, line: ResultLine) {
        if line.error.is_some() {
            self.rejected += 1;
        }
        self.slots[(slot - self.first) as usize] = Slot::Done(line.to_json());
    }

    /// Writes the leading finished lines.
    fn write_ready(&mut self) -> io::Result<()> {
        while let Some(Slot::Done(_)) = self.slots.front() {
            let Some(Slot::Done(text)) = self.slots.pop_front() else {
                unreachable!("front just matched")
            };
            self.first += 1;
            writeln!(self.output, "{text}")?;
        }
        Ok(())
    }
}

/// Sends the JSON lines of `input` to the daemon behind `client` and writes the output lines
/// to `output` in input order; returns how many lines were rejected (by the parser or the
/// daemon). `timeout` bounds each wait without progress (no line read and no result received)
/// while touchdowns are in flight.
///
/// Fails when the daemon stops answering (no result within `timeout` while touchdowns are in
/// flight), when it disappears, or on an I/O error; the output lines known by then are
/// written first.
pub fn send_lines<R, W>(
    client: &mut Client,
    input: R,
    output: W,
    timeout: Duration,
) -> Result<u64, Box<dyn std::error::Error>>
where
    R: BufRead + Send + 'static,
    W: Write,
{
    // A reader thread, so that results can be collected while the input pauses.
    let (lines_tx, lines_rx) = mpsc::sync_channel::<io::Result<Vec<u8>>>(1024);
    std::thread::Builder::new()
        .name("footstrike send: input".into())
        .spawn(move || read_lines(input, lines_tx))?;

    let mut out = Ordered {
        slots: VecDeque::new(),
        first: 0,
        rejected: 0,
        output,
    };
    let mut in_flight: HashMap<u64, InFlight> = HashMap::new();
    let mut line_no = 0u64;
    let mut waiting = Waiting::new(timeout);
    let outcome = (|| -> Result<(), Box<dyn std::error::Error>> {
        let mut input_open = true;
        while input_open || client.in_flight() > 0 {
            let window_full = client.in_flight() >= client.max_in_flight();
            let next = if !input_open || window_full {
                None
            } else if client.in_flight() == 0 {
                out.output.flush()?;
                lines_rx.recv().ok()
            } else {
                match lines_rx.try_recv() {
                    Ok(line) => Some(line),
                    Err(TryRecvError::Empty) => None,
                    Err(TryRecvError::Disconnected) => {
                        input_open = false;
                        None
                    }
                }
            };
            match next {
                Some(bytes) => {
                    line_no += 1;
                    submit_line(client, &bytes?, line_no, &mut out, &mut in_flight)?;
                    waiting.progress();
                }
                None if input_open && client.in_flight() == 0 => input_open = false,
                None => {
                    // Wait for results; while input may still come, in short slices so that
                    // a new line is not kept waiting behind a result that never comes.
                    let slice = if input_open && !window_full {
                        INPUT_CHECK
                    } else {
                        timeout
                    };
                    if collect(
                        client,
                        waiting.remaining().min(slice),
                        &mut out,
                        &mut in_flight,
                    )? {
                        waiting.progress();
                    } else if waiting.remaining().is_zero() {
                        let oldest = in_flight.values().map(|f| f.line_no).min().unwrap_or(0);
                        return Err(format!(
                            "no result from the daemon on prefix {:?} within {timeout:?}: {} \
                             touchdowns unanswered, the first from line {oldest} (has the daemon \
                             stopped?)",
                            client.prefix(),
                            client.in_flight()
                        )
                        .into());
                    }
                }
            }
            out.write_ready()?;
        }
        Ok(())
    })();
    out.write_ready()?;
    out.output.flush()?;
    outcome?;
    Ok(out.rejected)
}

/// While input may still arrive and results are awaited, the reader's channel is looked at
/// this often.
const INPUT_CHECK: Duration = Duration::from_millis(2);

/// The `--timeout` clock: time since the last progress (a line read, a result received).
struct Waiting {
    timeout: Duration,
    since: Instant,
}

impl Waiting {
    fn new(timeout: Duration) -> Self {
        Waiting {
            timeout,
            since: Instant::now(),
        }
    }

    fn progress(&mut self) {
        self.since = Instant::now();
    }

    fn remaining(&self) -> Duration {
        self.timeout.saturating_sub(self.since.elapsed())
    }
}

fn read_lines<R: BufRead>(mut input: R, lines: mpsc::SyncSender<io::Result<Vec<u8>>>) {
    loop {
        let mut buf = Vec::new();
        match input.read_until(b'\n', &mut buf) {
            Ok(0) => return,
            Ok(_) => {
                if lines.send(Ok(buf)).is_err() {
                    return;
                }
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {
                if !buf.is_empty() && lines.send(Ok(buf)).is_err() {
                    return;
                }
            }
            Err(e) => {
                let _ = lines.send(Err(e));
                return;
            }
        }
    }
}

/// Parses one input line exactly as `footstrike eval` does and submits it, or records its
/// error line.
fn submit_line<W: Write>(
    client: &mut Client,
    bytes: &[u8],
    line_no: u64,
    out: &mut Ordered<W>,
    in_flight: &mut HashMap<u64, InFlight>,
) -> Result<(), ClientError> {
    let text = match std::str::from_utf8(bytes) {
        Err(e) => {
            out.done(ResultLine::error(
                None,
                format!("line {line_no}: not valid UTF-8: {e}"),
            ));
            return Ok(());
        }
        Ok(text) if text.trim().is_empty() => return Ok(()),
        Ok(text) => text,
    };
    match TouchdownLine::parse(text) {
        Err(e) => out.done(ResultLine::error(
            e.id,
            format!("line {line_no}: {}", e.message),
        )),
        Ok(line) => {
            let ticket = client.submit(state_v2_from_line(&line, client.source()))?;
            let slot = out.push(Slot::Waiting);
            in_flight.insert(
                ticket.sequence,
                InFlight {
                    slot,
                    line_no,
                    id: line.id,
                },
            );
        }
    }
    Ok(())
}

/// Waits up to `wait` for the next reply, then takes every reply already there; returns
/// whether any came.
fn collect<W: Write>(
    client: &mut Client,
    wait: Duration,
    out: &mut Ordered<W>,
    in_flight: &mut HashMap<u64, InFlight>,
) -> Result<bool, ClientError> {
    let mut next = match client.recv_timeout(wait) {
        Ok(reply) => Some(reply),
        Err(ClientError::Timeout { .. }) => return Ok(false),
        Err(e) => return Err(e),
    };
    while let Some(reply) = next {
        apply(client, reply, out, in_flight);
        next = client.try_recv()?;
    }
    Ok(true)
}

fn apply<W: Write>(
    client: &Client,
    reply: Reply,
    out: &mut Ordered<W>,
    in_flight: &mut HashMap<u64, InFlight>,
) {
    match reply {
        Reply::Result(r) => {
            if let Some(f) = in_flight.remove(&r.sequence) {
                out.fill(f.slot, ResultLine::from_impact_result_v2(f.id, &r));
            }
        }
        Reply::Lost(ticket) => {
            if let Some(f) = in_flight.remove(&ticket.sequence) {
                out.fill(
                    f.slot,
                    ResultLine::error(
                        Some(f.id),
                        format!(
                            "line {}: the daemon's result for this touchdown was lost \
                             (it answered a later one first)",
                            f.line_no
                        ),
                    ),
                );
            }
        }
        Reply::Late(r) | Reply::Duplicate(r) | Reply::Unknown(r) => {
            eprintln!(
                "footstrike send: ignoring an unexpected result for {} #{} on prefix {:?}",
                r.source,
                r.sequence,
                client.prefix()
            );
        }
    }
}
