//! Round-trip latency and pipelined throughput of `footstrike serve`, measured in the same run
//! beside a bare iceoryx2 echo of the same payloads (`TouchdownState`, 120 B, in;
//! `ImpactResult`, 160 B, out), and the daemon's idle CPU.
//!
//! ```text
//! cargo bench --bench daemon_roundtrip              # full run, about a minute
//! cargo bench --bench daemon_roundtrip -- --quick   # a few seconds (or FOOTSTRIKE_BENCH_QUICK=1)
//! cargo bench --bench daemon_roundtrip -- --against P # only the client, against a running server
//! cargo bench --bench daemon_roundtrip -- --clients 8  # 8 clients at once (with --quick: seconds)
//! ```
//!
//! `FOOTSTRIKE_BENCH_SPIN_US` (default 50) sets `--spin-us` of the spinning daemon.
//!
//! Both servers speak the daemon's protocol: pub/sub services `<prefix>/touchdown` and
//! `<prefix>/impact` with the QoS of [`ServiceLimits`], each paired with an event service of the
//! same name, and a notification after every sample. The client code is the same for both
//! servers; only what answers differs:
//!
//! - **echo**: a thread of this process with its own node that copies source and sequence into
//!   an `ImpactResult` and publishes it. It either busy-polls its subscriber (`busy`) or sleeps
//!   on a WaitSet attached to the touchdown listener (`event`).
//! - **echo+model**: the same, but it answers with [`impact_result`], the daemon's one path to
//!   the model: it separates the model's compute time from the daemon's glue.
//! - **daemon**: the built `footstrike serve --prefix <unique>` as a child process.
//!
//! Modes of the client: `busy` spins on its subscriber for the answer; `event` sleeps on a
//! WaitSet attached to the impact listener. Pipelined throughput: the client keeps a bounded
//! window of touchdowns in flight and busy-polls for the answers.
//!
//! `--clients N` (or `FOOTSTRIKE_BENCH_CLIENTS=N`) runs instead N client threads at once, each
//! with its own node and `footstrike-client` client (so its own result service
//! `<prefix>/v2/impact/<id>`), against the daemon (no spin, and spinning) and against a bare
//! version-2 echo (busy or event-woken) that answers each client on its own service: a thread
//! and a process of its own that release each sample at once, and a process that takes the
//! samples in the daemon's fair rounds (`rounds`: it holds each until the round ends, so a
//! client answered early cannot be served again before the others). Latency rows pool the
//! round trips of all clients, and a table gives the spread of the clients' own p50s;
//! pipelined rows give the aggregate rate (every client's messages over the wall time from the
//! first start to the last result).
//!
//! Only same-run ratios count: on the 2-core VM the absolute figures follow the machine's load.

use std::cell::Cell;
use std::error::Error;
use std::fmt::Debug;
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use footstrike::evaluation::impact_result;
use footstrike::model::Body;
use footstrike_msgs::service::ServiceLimits;
use footstrike_msgs::{
    Foot, ImpactResult, PING_BODY_ID, ServiceNames, SourceId, StatusCode, TouchdownState,
};
use footstrike_testkit::ports::answer_to_v2;
use footstrike_testkit::{ChildDaemon, ServeCommand, unique_prefix};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

type Svc = ipc::Service;
type BenchResult<T> = Result<T, Box<dyn Error>>;

/// How long any single answer may take before the bench gives up.
const ANSWER_TIMEOUT: Duration = Duration::from_secs(5);
/// Drain a listener that nobody sleeps on after this many samples (untimed).
const DRAIN_EVERY: u64 = 256;

/// How often the busy echo consumes its touchdown events: every [`DRAIN_EVERY`] samples, or
/// every `FOOTSTRIKE_BENCH_ECHO_DRAIN` samples (1 = after each, as a daemon that consumes
/// events before every receive does; a diagnostic).
fn echo_drain_every() -> u64 {
    std::env::var("FOOTSTRIKE_BENCH_ECHO_DRAIN")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&n| n > 0)
        .unwrap_or(DRAIN_EVERY)
}

// ---------------------------------------------------------------------------------------------
// Settings

/// Sample counts of one run.
#[derive(Debug, Clone, Copy)]
struct Settings {
    quick: bool,
    /// Round trips discarded before recording.
    warmup: usize,
    /// Recorded round trips per (mode, server).
    samples: usize,
    /// Touchdowns per throughput run.
    throughput_msgs: u64,
    /// Touchdowns in flight at most during a throughput run.
    window: u64,
    /// Idle time over which the daemon's CPU is measured.
    idle: Duration,
    /// Calls of `impact_result` for the in-process compute time.
    model_calls: usize,
    /// Blocks per row, interleaved across the servers.
    rounds: usize,
}

impl Settings {
    fn from_env() -> Self {
        let quick = std::env::args().any(|a| a == "--quick")
            || std::env::var("FOOTSTRIKE_BENCH_QUICK").is_ok_and(|v| !v.is_empty() && v != "0");
        if quick {
            Settings {
                quick,
                warmup: 200,
                samples: 2_000,
                throughput_msgs: 50_000,
                window: 64,
                idle: Duration::from_secs(2),
                model_calls: 20_000,
                rounds: 4,
            }
        } else {
            Settings {
                quick,
                warmup: 2_000,
                samples: 20_000,
                throughput_msgs: 400_000,
                window: 64,
                idle: Duration::from_secs(10),
                model_calls: 200_000,
                rounds: 20,
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Services with the daemon's QoS

/// How a side waits for its next sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Wake {
    /// Spin on the subscriber.
    Busy,
    /// Sleep on a WaitSet attached to the paired listener.
    Event,
}

impl Wake {
    fn name(self) -> &'static str {
        match self {
            Wake::Busy => "busy",
            Wake::Event => "event",
        }
    }
}

fn service_name(name: &str) -> BenchResult<ServiceName> {
    Ok(ServiceName::new(name)?)
}

/// The pub/sub service `name` with `limits`, created when `create` (else opened).
fn pubsub<T: Debug + ZeroCopySend + Copy + 'static>(
    node: &Node<Svc>,
    name: &str,
    limits: ServiceLimits,
    create: bool,
) -> BenchResult<iceoryx2::service::port_factory::publish_subscribe::PortFactory<Svc, T, ()>> {
    let builder = node
        .service_builder(&service_name(name)?)
        .publish_subscribe::<T>()
        .max_publishers(limits.max_publishers)
        .max_subscribers(limits.max_subscribers)
        .subscriber_max_buffer_size(limits.subscriber_buffer)
        .max_nodes(limits.max_nodes)
        .history_size(0)
        .enable_safe_overflow(false);
    Ok(if create {
        builder.open_or_create()?
    } else {
        builder.open()?
    })
}

/// The event service paired with pub/sub service `name`.
fn event(
    node: &Node<Svc>,
    name: &str,
    limits: ServiceLimits,
    create: bool,
) -> BenchResult<iceoryx2::service::port_factory::event::PortFactory<Svc>> {
    let builder = node
        .service_builder(&service_name(name)?)
        .event()
        .max_notifiers(limits.max_publishers)
        .max_listeners(limits.max_subscribers)
        .max_nodes(limits.max_nodes);
    Ok(if create {
        builder.open_or_create()?
    } else {
        builder.open()?
    })
}

/// The four ports of one side: samples of `In` arrive, samples of `Out` leave.
struct Ports<In: Debug + ZeroCopySend + Copy + 'static, Out: Debug + ZeroCopySend + Copy + 'static>
{
    subscriber: Subscriber<Svc, In, ()>,
    listener: Listener<Svc>,
    publisher: Publisher<Svc, Out, ()>,
    notifier: Notifier<Svc>,
}

impl<In: Debug + ZeroCopySend + Copy + 'static, Out: Debug + ZeroCopySend + Copy + 'static>
    Ports<In, Out>
{
    /// Opens (or, for a server, creates) both services and the ports on them.
    fn open(
        node: &Node<Svc>,
        (in_name, in_limits): (&str, ServiceLimits),
        (out_name, out_limits): (&str, ServiceLimits),
        create: bool,
    ) -> BenchResult<Self> {
        let sub_service = pubsub::<In>(node, in_name, in_limits, create)?;
        let pub_service = pubsub::<Out>(node, out_name, out_limits, create)?;
        let in_event = event(node, in_name, in_limits, create)?;
        let out_event = event(node, out_name, out_limits, create)?;
        Ok(Ports {
            subscriber: sub_service
                .subscriber_builder()
                .buffer_size(in_limits.subscriber_buffer)
                .create()?,
            listener: in_event.listener_builder().create()?,
            publisher: pub_service
                .publisher_builder()
                .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
                .create()?,
            notifier: out_event.notifier_builder().create()?,
        })
    }

    /// Publishes one sample and notifies, as the daemon's protocol asks after every send.
    fn send(&self, value: Out) -> BenchResult<()> {
        self.publisher.loan_uninit()?.write_payload(value).send()?;
        self.notifier.notify()?;
        Ok(())
    }

    /// Consumes pending notifications.
    fn drain(&self) -> BenchResult<()> {
        self.listener.try_wait(|_| {})?;
        Ok(())
    }
}

fn node(name: &str) -> BenchResult<Node<Svc>> {
    Ok(NodeBuilder::new()
        .name(&NodeName::new(name)?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()?)
}

fn unix_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// CPU placement (env `FOOTSTRIKE_BENCH_PIN`): unset, the scheduler places everything;
/// `split`: the client on CPU 0, every server (echo thread, daemon) on CPU 1; `same`: all on
/// CPU 0. On a VM an event wake-up across CPUs costs several times one on the same CPU, and
/// the scheduler's choice is sticky, so unpinned event-woken figures are bimodal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pin {
    None,
    Split,
    Same,
}

impl Pin {
    fn from_env() -> Self {
        match std::env::var("FOOTSTRIKE_BENCH_PIN").as_deref() {
            Ok("split") => Pin::Split,
            Ok("same") => Pin::Same,
            _ => Pin::None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Pin::None => "unpinned",
            Pin::Split => "split (client CPU 0, servers CPU 1)",
            Pin::Same => "same (everything on CPU 0)",
        }
    }

    /// The CPU of a server, if pinned.
    fn server_cpu(self) -> Option<usize> {
        match self {
            Pin::None => None,
            Pin::Split => Some(1),
            Pin::Same => Some(0),
        }
    }

    /// Pins the calling thread to `cpu`.
    fn pin_self(cpu: Option<usize>) -> BenchResult<()> {
        use iceoryx2_bb_posix::thread::{ThreadHandle, ThreadProperties};
        if let Some(cpu) = cpu {
            ThreadHandle::from_self()
                .set_affinity(&[cpu])
                .map_err(|e| format!("cannot pin to CPU {cpu}: {e:?}"))?;
        }
        Ok(())
    }
}

/// `footstrike serve --prefix <prefix> --spin-us <spin_us>` (on the server CPU of
/// `FOOTSTRIKE_BENCH_PIN`), once it says it is ready; its stderr also goes to
/// `<tmp>/<prefix>.log` (`/` as `-`).
fn start_daemon(prefix: &str, spin_us: u64) -> BenchResult<ChildDaemon> {
    let mut daemon = ServeCommand::new(env!("CARGO_BIN_EXE_footstrike"))
        .args(["--prefix", prefix, "--spin-us", &spin_us.to_string()])
        .pin_to_cpu(Pin::from_env().server_cpu())
        .log_file(std::env::temp_dir().join(format!("{}.log", prefix.replace('/', "-"))))
        .spawn()?;
    daemon.wait_ready(Duration::from_secs(20))?;
    Ok(daemon)
}

/// The file a daemon of [`start_daemon`] logs to.
fn log_of(daemon: &ChildDaemon) -> std::path::Display<'_> {
    daemon
        .log_file()
        .expect("start_daemon gives every daemon a log file")
        .display()
}

// ---------------------------------------------------------------------------------------------
// The bare echo

/// What the echo does with a touchdown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Answer {
    /// Copy source and sequence into an otherwise empty result.
    Echo,
    /// Evaluate the model through [`impact_result`], as the daemon does.
    Model,
}

/// [`EchoServer`] state: answering.
const RUN: u8 = 0;
/// [`EchoServer`] state: a busy server sleeps instead of spinning while others are measured.
const PAUSE: u8 = 1;
/// [`EchoServer`] state: the thread ends.
const STOP: u8 = 2;

/// An echo server on its own thread.
struct EchoServer {
    state: Arc<AtomicU8>,
    thread: Option<JoinHandle<Result<u64, String>>>,
}

impl EchoServer {
    fn start(prefix: &str, wake: Wake, answer: Answer) -> BenchResult<Self> {
        let names = ServiceNames::new(prefix);
        let state = Arc::new(AtomicU8::new(RUN));
        let (ready_tx, ready_rx) = mpsc::channel::<Result<(), String>>();
        let thread_state = state.clone();
        let cpu = Pin::from_env().server_cpu();
        let thread = std::thread::spawn(move || {
            let run = || -> BenchResult<u64> {
                Pin::pin_self(cpu)?;
                let node = node("bench-echo")?;
                let ports = Ports::<TouchdownState, ImpactResult>::open(
                    &node,
                    (&names.touchdown, ServiceLimits::TOUCHDOWN),
                    (&names.impact, ServiceLimits::IMPACT),
                    true,
                )?;
                let _ = ready_tx.send(Ok(()));
                echo_loop(&ports, wake, answer, &thread_state)
            };
            run().map_err(|e| {
                let msg = e.to_string();
                let _ = ready_tx.send(Err(msg.clone()));
                msg
            })
        });
        match ready_rx.recv_timeout(ANSWER_TIMEOUT) {
            Ok(Ok(())) => Ok(EchoServer {
                state,
                thread: Some(thread),
            }),
            Ok(Err(e)) => Err(format!("echo server failed to start: {e}").into()),
            Err(_) => Err("echo server did not start".into()),
        }
    }

    fn pause(&self) {
        self.state.store(PAUSE, Ordering::Relaxed);
    }

    fn resume(&self) {
        self.state.store(RUN, Ordering::Relaxed);
        if let Some(t) = &self.thread {
            t.thread().unpark();
        }
    }

    /// Stops the server; the number of touchdowns it answered.
    fn stop(mut self) -> BenchResult<u64> {
        self.state.store(STOP, Ordering::Relaxed);
        let thread = self.thread.take().ok_or("echo already stopped")?;
        Ok(thread
            .join()
            .map_err(|_| "echo thread panicked")?
            .map_err(|e| format!("echo server: {e}"))?)
    }
}

impl Drop for EchoServer {
    fn drop(&mut self) {
        self.state.store(STOP, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn echo_loop(
    ports: &Ports<TouchdownState, ImpactResult>,
    wake: Wake,
    answer: Answer,
    state: &AtomicU8,
) -> BenchResult<u64> {
    let body = Body::table_1();
    let drain_every = echo_drain_every();
    let mut answered = 0u64;
    let reply = |s: &TouchdownState| -> BenchResult<()> {
        let result = if s.body_id == PING_BODY_ID {
            ImpactResult {
                status: StatusCode::Pong as u32,
                source: s.source,
                sequence: s.sequence,
                ..ImpactResult::default()
            }
        } else {
            match answer {
                Answer::Echo => ImpactResult {
                    source: s.source,
                    sequence: s.sequence,
                    capture_time_ns: s.capture_time_ns,
                    compute_time_ns: unix_ns(),
                    body_id: s.body_id,
                    ..ImpactResult::default()
                },
                Answer::Model => impact_result(s, Some(&body), unix_ns()),
            }
        };
        ports.send(result)
    };
    match wake {
        Wake::Busy => loop {
            match state.load(Ordering::Relaxed) {
                RUN => {}
                PAUSE => {
                    std::thread::park_timeout(Duration::from_millis(20));
                    continue;
                }
                _ => break,
            }
            match ports.subscriber.receive()? {
                Some(sample) => {
                    reply(&sample)?;
                    answered += 1;
                    if answered.is_multiple_of(drain_every) {
                        ports.drain()?;
                    }
                }
                None => std::hint::spin_loop(),
            }
        },
        Wake::Event => {
            let waitset = WaitSetBuilder::new()
                .signal_handling_mode(SignalHandlingMode::Disabled)
                .create::<Svc>()?;
            let _guard = waitset.attach_notification(&ports.listener)?;
            let _tick = waitset.attach_interval(Duration::from_millis(50))?;
            while state.load(Ordering::Relaxed) != STOP {
                waitset.wait_and_process_once(|_| CallbackProgression::Continue)?;
                ports.drain()?;
                while let Some(sample) = ports.subscriber.receive()? {
                    reply(&sample)?;
                    answered += 1;
                }
            }
        }
    }
    Ok(answered)
}

// ---------------------------------------------------------------------------------------------
// The client (the same code against every server)

struct Client {
    _node: Node<Svc>,
    ports: Ports<ImpactResult, TouchdownState>,
    source: SourceId,
    next_sequence: Cell<u64>,
    received: Cell<u64>,
    template: TouchdownState,
}

impl Client {
    /// Opens the server's services under `prefix` (retrying until they exist) and waits for
    /// the answer to a readiness probe.
    fn connect(prefix: &str) -> BenchResult<Self> {
        let names = ServiceNames::new(prefix);
        let node = node("bench-client")?;
        let deadline = Instant::now() + Duration::from_secs(20);
        let ports = loop {
            match Ports::<ImpactResult, TouchdownState>::open(
                &node,
                (&names.impact, ServiceLimits::IMPACT),
                (&names.touchdown, ServiceLimits::TOUCHDOWN),
                false,
            ) {
                Ok(p) => break p,
                Err(e) if Instant::now() > deadline => {
                    return Err(format!("services under {prefix} did not appear: {e}").into());
                }
                Err(_) => std::thread::sleep(Duration::from_millis(20)),
            }
        };
        let source = SourceId::new(7, 1, Foot::Left);
        let template = TouchdownState::new(
            source,
            0,
            0.2,
            [0.0, 0.0, 0.1, 0.2, 0.3],
            [3.0, -1.0, 0.0, 0.0, 0.0],
        );
        let client = Client {
            _node: node,
            ports,
            source,
            next_sequence: Cell::new(1),
            received: Cell::new(0),
            template,
        };
        client.handshake(deadline)?;
        Ok(client)
    }

    /// Probes until a `Pong` comes back: until then the server's subscriber may not be connected.
    fn handshake(&self, deadline: Instant) -> BenchResult<()> {
        loop {
            let probe = TouchdownState {
                body_id: PING_BODY_ID,
                sequence: 0,
                ..self.template
            };
            self.ports.send(probe)?;
            let retry = Instant::now() + Duration::from_millis(50);
            while Instant::now() < retry {
                if let Some(r) = self.ports.subscriber.receive()? {
                    if r.status == StatusCode::Pong as u32 && r.source == self.source {
                        // Answers to earlier probes may still come: `next_result` skips them.
                        self.ports.drain()?;
                        return Ok(());
                    }
                } else {
                    std::thread::sleep(Duration::from_micros(200));
                }
            }
            if Instant::now() > deadline {
                return Err("no Pong from the server".into());
            }
        }
    }

    /// Publishes the next touchdown; its sequence number.
    fn send(&self) -> BenchResult<u64> {
        let sequence = self.next_sequence.get();
        self.next_sequence.set(sequence + 1);
        self.ports.send(TouchdownState {
            sequence,
            capture_time_ns: 0,
            ..self.template
        })?;
        Ok(sequence)
    }

    /// The next result, skipping late answers to readiness probes.
    fn next_result(&self) -> BenchResult<Option<ImpactResult>> {
        loop {
            match self.ports.subscriber.receive()? {
                Some(r) if r.status == StatusCode::Pong as u32 => continue,
                Some(r) => return Ok(Some(*r)),
                None => return Ok(None),
            }
        }
    }

    /// Checks that `r` answers touchdown `sequence` of this client and was evaluated.
    fn check(&self, r: &ImpactResult, sequence: u64) -> BenchResult<()> {
        if r.source != self.source || r.sequence != sequence {
            return Err(format!(
                "expected the result of {}#{sequence}, got {}#{}",
                self.source, r.source, r.sequence
            )
            .into());
        }
        if !r.is_ok() {
            return Err(format!("touchdown {sequence} rejected with status {}", r.status).into());
        }
        self.received.set(self.received.get() + 1);
        Ok(())
    }

    /// Spins until the result of `sequence` arrives.
    fn wait_busy(&self, sequence: u64) -> BenchResult<ImpactResult> {
        let mut spins = 0u32;
        let mut started: Option<Instant> = None;
        loop {
            if let Some(r) = self.next_result()? {
                self.check(&r, sequence)?;
                return Ok(r);
            }
            std::hint::spin_loop();
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(4096) {
                let t = *started.get_or_insert_with(Instant::now);
                if t.elapsed() > ANSWER_TIMEOUT {
                    return Err(format!("no result for touchdown {sequence}").into());
                }
            }
        }
    }

    /// Sleeps on `waitset` (attached to this client's listener) until the result of
    /// `sequence` arrives.
    fn wait_event(&self, waitset: &WaitSet<Svc>, sequence: u64) -> BenchResult<ImpactResult> {
        let deadline = Instant::now() + ANSWER_TIMEOUT;
        loop {
            if let Some(r) = self.next_result()? {
                self.check(&r, sequence)?;
                return Ok(r);
            }
            waitset.wait_and_process_once_with_timeout(
                |_| CallbackProgression::Continue,
                ANSWER_TIMEOUT,
            )?;
            self.ports.drain()?;
            if Instant::now() > deadline {
                return Err(format!("no result for touchdown {sequence}").into());
            }
        }
    }

    /// Round-trip latencies in ns, `settings.samples` of them after `settings.warmup`.
    fn latency(&self, wake: Wake, settings: &Settings) -> BenchResult<Vec<u64>> {
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<Svc>()?;
        let _guard = waitset.attach_notification(&self.ports.listener)?;
        self.ports.drain()?;
        let mut out = Vec::with_capacity(settings.samples);
        for i in 0..settings.warmup + settings.samples {
            let t0 = Instant::now();
            let sequence = self.send()?;
            match wake {
                Wake::Busy => self.wait_busy(sequence)?,
                Wake::Event => self.wait_event(&waitset, sequence)?,
            };
            let dt = t0.elapsed();
            if i >= settings.warmup {
                out.push(dt.as_nanos() as u64);
            }
            if wake == Wake::Busy && self.received.get().is_multiple_of(DRAIN_EVERY) {
                self.ports.drain()?;
            }
        }
        Ok(out)
    }

    /// Pipelined throughput: at most `window` touchdowns in flight; messages per second.
    fn throughput(&self, settings: &Settings) -> BenchResult<f64> {
        let n = settings.throughput_msgs;
        let first = self.next_sequence.get();
        let (mut sent, mut received) = (0u64, 0u64);
        let mut idle_polls = 0u32;
        let mut stalled_since: Option<Instant> = None;
        let t0 = Instant::now();
        while received < n {
            while sent < n && sent - received < settings.window {
                self.send()?;
                sent += 1;
            }
            let mut got = false;
            while let Some(r) = self.next_result()? {
                self.check(&r, first + received)?;
                received += 1;
                got = true;
                if received % DRAIN_EVERY == 0 {
                    self.ports.drain()?;
                }
            }
            if got {
                idle_polls = 0;
                stalled_since = None;
            } else {
                std::hint::spin_loop();
                idle_polls = idle_polls.wrapping_add(1);
                if idle_polls.is_multiple_of(4096) {
                    let t = *stalled_since.get_or_insert_with(Instant::now);
                    if t.elapsed() > ANSWER_TIMEOUT {
                        return Err(format!("throughput stalled at {received}/{n}").into());
                    }
                }
            }
        }
        Ok(n as f64 / t0.elapsed().as_secs_f64())
    }
}

// ---------------------------------------------------------------------------------------------
// Statistics and report

#[derive(Debug, Clone, Copy)]
struct Latency {
    p50: f64,
    p99: f64,
    p999: f64,
    mean: f64,
    max: f64,
}

impl Latency {
    fn of(mut ns: Vec<u64>) -> Self {
        ns.sort_unstable();
        let n = ns.len();
        let q = |p: f64| {
            let i = ((p * n as f64).ceil() as usize).clamp(1, n) - 1;
            ns[i] as f64 / 1e3
        };
        Latency {
            p50: q(0.50),
            p99: q(0.99),
            p999: q(0.999),
            mean: ns.iter().sum::<u64>() as f64 / n as f64 / 1e3,
            max: ns[n - 1] as f64 / 1e3,
        }
    }
}

enum Row {
    Latency {
        group: String,
        server: String,
        lat: Latency,
        /// (pooled p50 of the group's first row, paired ratio over rounds)
        base: Option<(f64, f64)>,
    },
    Throughput {
        server: String,
        rate: f64,
        /// (pooled rate of the group's first row, paired ratio over rounds)
        base: Option<(f64, f64)>,
    },
}

fn print_rows(rows: &[Row]) {
    println!(
        "{:<22} {:<40} {:>9} {:>9} {:>9} {:>9} {:>9} {:>8} {:>8}",
        "measurement",
        "server",
        "p50 us",
        "p99 us",
        "p99.9 us",
        "mean us",
        "max us",
        "ratio",
        "paired"
    );
    for row in rows {
        match row {
            Row::Latency {
                group,
                server,
                lat,
                base,
            } => println!(
                "{:<22} {:<40} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>9.1} {:>8} {:>8}",
                group,
                server,
                lat.p50,
                lat.p99,
                lat.p999,
                lat.mean,
                lat.max,
                base.map_or("-".into(), |b| format!("{:.2}x", lat.p50 / b.0)),
                base.map_or("-".into(), |b| format!("{:.2}x", b.1)),
            ),
            Row::Throughput { server, rate, base } => println!(
                "{:<22} {:<40} {:>9.3} {:>39} {:>8} {:>8}",
                "pipelined [M msg/s]",
                server,
                rate / 1e6,
                "",
                base.map_or("-".into(), |b| format!("{:.2}x", rate / b.0)),
                base.map_or("-".into(), |b| format!("{:.2}x", b.1)),
            ),
        }
    }
}

/// In-process cost of `impact_result` for the bench's touchdown: mean ns per call.
fn model_cost(settings: &Settings) -> f64 {
    let body = Body::table_1();
    let state = TouchdownState::new(
        SourceId::new(7, 1, Foot::Left),
        1,
        0.2,
        [0.0, 0.0, 0.1, 0.2, 0.3],
        [3.0, -1.0, 0.0, 0.0, 0.0],
    );
    let mut sink = 0.0;
    let t0 = Instant::now();
    for i in 0..settings.model_calls {
        let mut s = state;
        s.sequence = i as u64;
        // An opaque copy: the compiler may not hoist the evaluation out of the loop.
        let s = std::hint::black_box(s);
        sink += std::hint::black_box(impact_result(&s, Some(&body), 0)).cmske;
    }
    let dt = t0.elapsed();
    std::hint::black_box(sink);
    dt.as_nanos() as f64 / settings.model_calls as f64
}

/// Spin of the daemon's "spin" variant, microseconds (env `FOOTSTRIKE_BENCH_SPIN_US`).
fn spin_us() -> u64 {
    std::env::var("FOOTSTRIKE_BENCH_SPIN_US")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(50)
}

/// What answers a target's client.
enum Server {
    Echo(EchoServer),
    Daemon(ChildDaemon),
}

/// One server with a connected client.
struct Target {
    label: String,
    server: Server,
    client: Client,
}

impl Target {
    fn echo(wake: Wake, answer: Answer) -> BenchResult<Self> {
        let prefix = unique_prefix("echo");
        let server = EchoServer::start(&prefix, wake, answer)?;
        let client = Client::connect(&prefix)?;
        server.pause();
        let label = match answer {
            Answer::Echo => format!("echo ({})", wake.name()),
            Answer::Model => format!("echo+model ({})", wake.name()),
        };
        Ok(Target {
            label,
            server: Server::Echo(server),
            client,
        })
    }

    fn daemon(spin_us: u64) -> BenchResult<Self> {
        let prefix = unique_prefix(&format!("daemon-spin{spin_us}"));
        let daemon = start_daemon(&prefix, spin_us)?;
        let client = Client::connect(&prefix)
            .map_err(|e| format!("{e} (daemon log: {})", log_of(&daemon)))?;
        let label = if spin_us == 0 {
            "daemon (no spin)".into()
        } else {
            format!("daemon (spin {spin_us} us)")
        };
        Ok(Target {
            label,
            server: Server::Daemon(daemon),
            client,
        })
    }

    /// Runs `f` with the server answering (a paused busy echo spins again).
    fn with<T>(&self, f: impl FnOnce(&Client) -> BenchResult<T>) -> BenchResult<T> {
        if let Server::Echo(e) = &self.server {
            e.resume();
        }
        let out = f(&self.client);
        if let Server::Echo(e) = &self.server {
            e.pause();
        }
        out
    }

    /// Disconnects and stops the server: a summary line.
    fn finish(self) -> BenchResult<String> {
        let Target {
            label,
            server,
            client,
        } = self;
        let checked = client.received.get();
        drop(client);
        Ok(match server {
            Server::Echo(e) => {
                format!("{label}: {checked} results checked, {} answered", e.stop()?)
            }
            Server::Daemon(d) => {
                let log = log_of(&d).to_string();
                format!(
                    "{label}: {checked} results checked; stopped on SIGTERM: {}; log {}",
                    d.stop()?,
                    log
                )
            }
        })
    }
}

/// Something whose round trips can be measured.
trait Measured {
    fn label(&self) -> String;
    /// Round-trip latencies (ns) with the client waiting in `wake` mode.
    fn latency(&self, wake: Wake, block: &Settings) -> BenchResult<Vec<u64>>;
    /// Pipelined messages per second.
    fn throughput(&self, block: &Settings) -> BenchResult<f64>;
    /// With several clients: each client's median round trip (us) in `wake` mode so far, in
    /// ascending order (empty for one client).
    fn client_p50s(&self, _wake: Wake) -> Vec<f64> {
        Vec::new()
    }
}

impl Measured for Target {
    fn label(&self) -> String {
        self.label.clone()
    }
    fn latency(&self, wake: Wake, block: &Settings) -> BenchResult<Vec<u64>> {
        self.with(|c| c.latency(wake, block))
    }
    fn throughput(&self, block: &Settings) -> BenchResult<f64> {
        self.with(|c| c.throughput(block))
    }
}

/// A daemon of its own measured through the client library (`footstrike-client`):
/// `Client::evaluate` for latency (it sleeps on the result event), `submit` / `try_recv` with
/// a bounded window for throughput.
struct LibTarget {
    label: String,
    daemon: ChildDaemon,
    client: std::cell::RefCell<footstrike_client::Client>,
}

impl LibTarget {
    fn start(spin_us: u64, window: u64) -> BenchResult<Self> {
        let prefix = unique_prefix(&format!("lib-spin{spin_us}"));
        let daemon = start_daemon(&prefix, spin_us)?;
        let client = footstrike_client::Client::builder(&prefix)
            .source(SourceId::new(8, 1, Foot::Right))
            .max_in_flight(window as usize)
            .ready_timeout(Duration::from_secs(20))
            .connect()
            .map_err(|e| format!("{e} (daemon log: {})", log_of(&daemon)))?;
        let label = if spin_us == 0 {
            "footstrike-client, daemon (no spin)".into()
        } else {
            format!("footstrike-client, daemon (spin {spin_us} us)")
        };
        Ok(LibTarget {
            label,
            daemon,
            client: std::cell::RefCell::new(client),
        })
    }

    fn touchdown() -> TouchdownState {
        TouchdownState::new(
            SourceId::default(),
            0,
            0.2,
            [0.0, 0.0, 0.1, 0.2, 0.3],
            [3.0, -1.0, 0.0, 0.0, 0.0],
        )
    }

    fn finish(self) -> BenchResult<String> {
        let stats = self.client.borrow().stats();
        drop(self.client);
        let log = log_of(&self.daemon).to_string();
        Ok(format!(
            "{}: {} results, {} lost, {} late; stopped on SIGTERM: {}; log {}",
            self.label,
            stats.results,
            stats.lost,
            stats.late,
            self.daemon.stop()?,
            log
        ))
    }
}

impl Measured for LibTarget {
    fn label(&self) -> String {
        self.label.clone()
    }

    fn latency(&self, wake: Wake, block: &Settings) -> BenchResult<Vec<u64>> {
        if wake != Wake::Event {
            return Err("the client library only waits on events".into());
        }
        lib_latency(&mut self.client.borrow_mut(), wake, block)
    }

    fn throughput(&self, block: &Settings) -> BenchResult<f64> {
        Self::throughput_of(&mut self.client.borrow_mut(), block)
    }
}

impl LibTarget {
    /// Pipelined messages per second of `client`, at most `block.window` in flight.
    fn throughput_of(client: &mut footstrike_client::Client, block: &Settings) -> BenchResult<f64> {
        use footstrike_client::Reply;
        let n = block.throughput_msgs;
        let (mut sent, mut received) = (0u64, 0u64);
        let mut stalled_since: Option<Instant> = None;
        let t0 = Instant::now();
        while received < n {
            while sent < n && (client.in_flight() as u64) < block.window {
                client.submit(Self::touchdown())?;
                sent += 1;
            }
            match client.try_recv()? {
                Some(Reply::Result(r)) if r.is_ok() => {
                    received += 1;
                    stalled_since = None;
                }
                Some(other) => return Err(format!("unexpected reply {other:?}").into()),
                None => {
                    std::hint::spin_loop();
                    let t = *stalled_since.get_or_insert_with(Instant::now);
                    if t.elapsed() > ANSWER_TIMEOUT {
                        return Err(format!("throughput stalled at {received}/{n}").into());
                    }
                }
            }
        }
        Ok(n as f64 / t0.elapsed().as_secs_f64())
    }
}

/// Latency of each target with the client in `wake` mode, interleaved over `rounds` blocks
/// so that a change of the machine's load hits all targets alike.
///
/// Returns the pooled statistics of each target and, per target, the p50 of each round.
fn interleaved_latency(
    targets: &[&dyn Measured],
    wake: Wake,
    settings: &Settings,
) -> BenchResult<(Vec<Latency>, Vec<Vec<f64>>)> {
    let rounds = settings.rounds;
    let block = Settings {
        warmup: settings.warmup / rounds,
        samples: settings.samples / rounds,
        ..*settings
    };
    let mut pooled = vec![Vec::with_capacity(settings.samples); targets.len()];
    let mut per_round = vec![Vec::with_capacity(rounds); targets.len()];
    for _ in 0..rounds {
        for ((t, out), p50s) in targets
            .iter()
            .zip(pooled.iter_mut())
            .zip(per_round.iter_mut())
        {
            let block_ns = t.latency(wake, &block)?;
            p50s.push(Latency::of(block_ns.clone()).p50);
            out.extend(block_ns);
        }
    }
    Ok((pooled.into_iter().map(Latency::of).collect(), per_round))
}

/// Median over rounds of `a[r] / b[r]`: a paired ratio, robust to the machine's state
/// changing between rounds.
fn paired_ratio(a: &[f64], b: &[f64]) -> f64 {
    let mut r: Vec<f64> = a.iter().zip(b).map(|(x, y)| x / y).collect();
    r.sort_by(f64::total_cmp);
    let n = r.len();
    if n % 2 == 1 {
        r[n / 2]
    } else {
        (r[n / 2 - 1] + r[n / 2]) / 2.0
    }
}

/// Pipelined throughput of each target (total messages over total time), interleaved.
/// Also returns, per target, the rate of each round.
fn interleaved_throughput(
    targets: &[&dyn Measured],
    settings: &Settings,
) -> BenchResult<(Vec<f64>, Vec<Vec<f64>>)> {
    let rounds = settings.rounds;
    let block = Settings {
        throughput_msgs: settings.throughput_msgs / rounds as u64,
        ..*settings
    };
    let mut seconds = vec![0.0; targets.len()];
    let mut per_round = vec![Vec::with_capacity(rounds); targets.len()];
    for _ in 0..rounds {
        for ((t, secs), rates) in targets
            .iter()
            .zip(seconds.iter_mut())
            .zip(per_round.iter_mut())
        {
            let rate = t.throughput(&block)?;
            *secs += block.throughput_msgs as f64 / rate;
            rates.push(rate);
        }
    }
    let total = (block.throughput_msgs * rounds as u64) as f64;
    Ok((seconds.into_iter().map(|s| total / s).collect(), per_round))
}

/// `--against PREFIX`: only the client's measurements against a server that is already
/// running (for profiling a daemon started by hand, e.g. under `strace -c` or callgrind).
fn against(prefix: &str, settings: &Settings) -> BenchResult<()> {
    let client = Client::connect(prefix)?;
    let mut rows = Vec::new();
    for wake in [Wake::Busy, Wake::Event] {
        rows.push(Row::Latency {
            group: format!("{} round trip", wake.name()),
            server: prefix.to_string(),
            lat: Latency::of(client.latency(wake, settings)?),
            base: None,
        });
    }
    rows.push(Row::Throughput {
        server: prefix.to_string(),
        rate: client.throughput(settings)?,
        base: None,
    });
    print_rows(&rows);
    println!("{} results checked", client.received.get());
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Many clients at once (`--clients N`)

/// A bare echo of the version-2 services: one node, the touchdown service with the daemon's
/// QoS, and each client answered on its own result service `<prefix>/v2/impact/<id>`, which
/// the client created before its readiness probe; the echo opens it on the client's first
/// message, as the daemon binds it at the handshake.
struct EchoV2 {
    state: Arc<AtomicU8>,
    thread: Option<JoinHandle<Result<u64, String>>>,
    /// The echo as a process of its own (this binary with `--serve-echo-v2`), told `run`,
    /// `pause` and `stop` on its standard input, instead of `thread`.
    process: Option<EchoProcess>,
}

struct EchoProcess {
    child: std::process::Child,
    stdin: std::process::ChildStdin,
    stdout: std::io::BufReader<std::process::ChildStdout>,
}

/// How a version-2 echo takes the touchdowns of several clients.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Serving {
    /// Releases each sample at once: iceoryx2's `receive` takes from the first publisher
    /// connection with data, so a client that sends again at once is served again before the
    /// others.
    Plain,
    /// In the daemon's fair rounds: holds each sample until every connection with data is at
    /// the borrow limit or none has data, then releases them all, so that each client gets at
    /// most that many (2) answers per round.
    Rounds,
}

impl Serving {
    fn name(self) -> &'static str {
        match self {
            Serving::Plain => "plain",
            Serving::Rounds => "rounds",
        }
    }
}

/// The version-2 echo's loop: answers every touchdown under `names` (a pong for a probe) on
/// the sending client's own result service, opened on its first message, until `state` is
/// `STOP` (`PAUSE` parks a busy echo), taking them as `serving` says. Calls `ready` once its
/// ports exist; returns how many touchdowns it answered.
fn echo_v2_serve(
    names: &ServiceNames,
    wake: Wake,
    serving: Serving,
    state: &AtomicU8,
    ready: impl FnOnce(),
) -> BenchResult<u64> {
    use footstrike_msgs::service::{
        open_event, open_existing_event, open_existing_publish_subscribe, open_publish_subscribe,
        probe,
    };
    use footstrike_msgs::{ImpactResultV2, TouchdownStateV2};
    let node = node("bench-echo-v2")?;
    let td = open_publish_subscribe::<TouchdownStateV2>(
        &node,
        &names.touchdown_v2,
        ServiceLimits::TOUCHDOWN,
    )?;
    let td_event = open_event(&node, &names.touchdown_v2, ServiceLimits::TOUCHDOWN)?;
    let subscriber = td
        .subscriber_builder()
        .buffer_size(ServiceLimits::TOUCHDOWN.subscriber_buffer)
        .create()?;
    let listener = td_event.listener_builder().create()?;
    let mut clients = std::collections::HashMap::new();
    ready();
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()?;
    let _guard = waitset.attach_notification(&listener)?;
    let _tick = waitset.attach_interval(Duration::from_millis(50))?;
    let drain_every = echo_drain_every();
    let mut answered = 0u64;
    loop {
        match state.load(Ordering::Relaxed) {
            RUN => {}
            PAUSE if wake == Wake::Busy => {
                std::thread::park_timeout(Duration::from_millis(20));
                continue;
            }
            PAUSE => {}
            _ => break,
        }
        if wake == Wake::Event {
            waitset.wait_and_process_once(|_| CallbackProgression::Continue)?;
            listener.try_wait(|_| {})?;
        }
        let mut got = false;
        let mut held = Vec::new();
        loop {
            let s = match subscriber.receive() {
                Ok(Some(s)) => s,
                Ok(None) | Err(iceoryx2::port::ReceiveError::ExceedsMaxBorrows)
                    if !held.is_empty() =>
                {
                    // The end of a round: release its samples, and go on.
                    held.clear();
                    continue;
                }
                Ok(None) => break,
                Err(e) => return Err(e.into()),
            };
            got = true;
            let r = if probe::is_probe_v2(&s) {
                probe::pong_v2(&s, 0)
            } else {
                ImpactResultV2 {
                    compute_time_ns: unix_ns(),
                    ..answer_to_v2(&s)
                }
            };
            let client = s.client();
            match serving {
                Serving::Plain => drop(s),
                Serving::Rounds => held.push(s),
            }
            if let std::collections::hash_map::Entry::Vacant(e) = clients.entry(client) {
                let name = names.client_impact(client);
                let limits = ServiceLimits::CLIENT_IMPACT;
                let im = open_existing_publish_subscribe::<ImpactResultV2>(&node, &name, limits)?;
                let im_event = open_existing_event(&node, &name, limits)?;
                let publisher = im
                    .publisher_builder()
                    .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
                    .create()?;
                let notifier = im_event.notifier_builder().create()?;
                e.insert((publisher, notifier, im, im_event));
            }
            let (publisher, notifier, _, _) = &clients[&client];
            publisher.loan_uninit()?.write_payload(r).send()?;
            notifier.notify()?;
            answered += 1;
            if wake == Wake::Busy && answered.is_multiple_of(drain_every) {
                listener.try_wait(|_| {})?;
            }
        }
        if !got && wake == Wake::Busy {
            std::hint::spin_loop();
        }
    }
    Ok(answered)
}

/// `--serve-echo-v2 PREFIX event|busy plain|rounds`: [`echo_v2_serve`] as a process of its
/// own, pinned as the servers are. Prints `ready` once its ports exist and `answered N` when
/// it stops; reads `run`, `pause` and `stop` lines on its standard input (its end is a stop).
fn serve_echo_v2_process(prefix: &str, wake: &str, serving: &str) -> BenchResult<()> {
    use std::io::{BufRead, Write};
    let wake = match wake {
        "event" => Wake::Event,
        "busy" => Wake::Busy,
        other => return Err(format!("--serve-echo-v2: not event or busy: {other}").into()),
    };
    let serving = match serving {
        "plain" => Serving::Plain,
        "rounds" => Serving::Rounds,
        other => return Err(format!("--serve-echo-v2: not plain or rounds: {other}").into()),
    };
    Pin::pin_self(Pin::from_env().server_cpu())?;
    let state = Arc::new(AtomicU8::new(RUN));
    let (commands, main) = (state.clone(), std::thread::current());
    std::thread::spawn(move || {
        for line in std::io::stdin().lock().lines() {
            let next = match line.as_deref().map(str::trim) {
                Ok("run") => RUN,
                Ok("pause") => PAUSE,
                _ => STOP,
            };
            commands.store(next, Ordering::Relaxed);
            main.unpark();
            if next == STOP {
                return;
            }
        }
        commands.store(STOP, Ordering::Relaxed);
        main.unpark();
    });
    let answered = echo_v2_serve(&ServiceNames::new(prefix), wake, serving, &state, || {
        println!("ready");
        let _ = std::io::stdout().flush();
    })?;
    println!("answered {answered}");
    Ok(())
}

impl EchoV2 {
    fn start(prefix: &str, wake: Wake) -> BenchResult<Self> {
        let names = ServiceNames::new(prefix);
        let state = Arc::new(AtomicU8::new(RUN));
        let thread_state = state.clone();
        let (ready_tx, ready_rx) = mpsc::channel::<Result<(), String>>();
        let cpu = Pin::from_env().server_cpu();
        let thread = std::thread::spawn(move || {
            let run = || -> BenchResult<u64> {
                Pin::pin_self(cpu)?;
                echo_v2_serve(&names, wake, Serving::Plain, &thread_state, || {
                    let _ = ready_tx.send(Ok(()));
                })
            };
            run().map_err(|e| {
                let msg = e.to_string();
                let _ = ready_tx.send(Err(msg.clone()));
                msg
            })
        });
        match ready_rx.recv_timeout(ANSWER_TIMEOUT) {
            Ok(Ok(())) => Ok(EchoV2 {
                state,
                thread: Some(thread),
                process: None,
            }),
            Ok(Err(e)) => Err(format!("version-2 echo failed to start: {e}").into()),
            Err(_) => Err("version-2 echo did not start".into()),
        }
    }

    /// The same echo as a process of its own, as the daemon is, serving as `serving` says.
    fn start_process(prefix: &str, wake: Wake, serving: Serving) -> BenchResult<Self> {
        use std::io::BufRead;
        use std::process::{Command, Stdio};
        let mut child = Command::new(std::env::current_exe()?)
            .args(["--serve-echo-v2", prefix, wake.name(), serving.name()])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()?;
        let stdin = child.stdin.take().ok_or("echo process: no stdin")?;
        let mut stdout =
            std::io::BufReader::new(child.stdout.take().ok_or("echo process: no stdout")?);
        // The child prints `ready` once its ports exist (its errors go to stderr, and it
        // exits: an empty line).
        let mut line = String::new();
        stdout.read_line(&mut line)?;
        if line.trim() != "ready" {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("version-2 echo process did not start: {line:?}").into());
        }
        Ok(EchoV2 {
            state: Arc::new(AtomicU8::new(RUN)),
            thread: None,
            process: Some(EchoProcess {
                child,
                stdin,
                stdout,
            }),
        })
    }

    fn set(&self, state: u8) {
        self.state.store(state, Ordering::Relaxed);
        if let Some(t) = &self.thread {
            t.thread().unpark();
        }
        if let Some(p) = &self.process {
            use std::io::Write;
            let word = match state {
                RUN => "run",
                PAUSE => "pause",
                _ => "stop",
            };
            let mut stdin = &p.stdin;
            let _ = writeln!(stdin, "{word}").and_then(|()| stdin.flush());
        }
    }

    /// Stops the echo; the number of touchdowns it answered.
    fn stop(mut self) -> BenchResult<u64> {
        self.set(STOP);
        if let Some(EchoProcess {
            mut child,
            stdin,
            mut stdout,
        }) = self.process.take()
        {
            use std::io::BufRead;
            drop(stdin);
            let mut line = String::new();
            stdout.read_line(&mut line)?;
            let status = child.wait()?;
            return line
                .trim()
                .strip_prefix("answered ")
                .and_then(|n| n.parse().ok())
                .ok_or_else(|| format!("version-2 echo process ended {status}: {line:?}").into());
        }
        let thread = self.thread.take().ok_or("echo already stopped")?;
        Ok(thread
            .join()
            .map_err(|_| "echo thread panicked")?
            .map_err(|e| format!("version-2 echo: {e}"))?)
    }
}

impl Drop for EchoV2 {
    fn drop(&mut self) {
        self.state.store(STOP, Ordering::Relaxed);
        if let Some(mut p) = self.process.take() {
            let _ = p.child.kill();
            let _ = p.child.wait();
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Round trips of one `footstrike-client` client: `evaluate` (sleeping on the result event)
/// when `wake` is `Event`, else `submit` and spinning on `try_recv`.
fn lib_latency(
    client: &mut footstrike_client::Client,
    wake: Wake,
    block: &Settings,
) -> BenchResult<Vec<u64>> {
    use footstrike_client::Reply;
    let mut out = Vec::with_capacity(block.samples);
    for i in 0..block.warmup + block.samples {
        let t0 = Instant::now();
        let r = match wake {
            Wake::Event => client.evaluate(LibTarget::touchdown(), ANSWER_TIMEOUT)?,
            Wake::Busy => {
                client.submit(LibTarget::touchdown())?;
                let mut spins = 0u32;
                loop {
                    match client.try_recv()? {
                        Some(Reply::Result(r)) => break r,
                        Some(other) => return Err(format!("unexpected reply {other:?}").into()),
                        None => {
                            std::hint::spin_loop();
                            spins = spins.wrapping_add(1);
                            if spins.is_multiple_of(4096) && t0.elapsed() > ANSWER_TIMEOUT {
                                return Err("no result within the answer timeout".into());
                            }
                        }
                    }
                }
            }
        };
        let dt = t0.elapsed();
        if !r.is_ok() {
            return Err(format!("rejected with status {}", r.status).into());
        }
        if i >= block.warmup {
            out.push(dt.as_nanos() as u64);
        }
    }
    Ok(out)
}

/// What a [`Fleet`] worker does next.
#[derive(Clone, Copy)]
enum Job {
    Latency(Wake, Settings),
    Throughput(Settings),
}

/// What a [`Fleet`] worker measured.
enum Done {
    /// The worker's index and its round trips (ns).
    Latency(usize, Vec<u64>),
    /// Messages, when this client started (after the barrier) and when it had all results.
    Throughput(u64, Instant, Instant),
}

/// `n` client threads, each with its own node and `footstrike-client` client (so its own
/// result service), against one server; every job starts on all of them at once (a barrier).
struct Fleet {
    label: String,
    echo: Option<EchoV2>,
    daemon: Option<ChildDaemon>,
    jobs: Vec<mpsc::Sender<Job>>,
    done: mpsc::Receiver<Result<Done, String>>,
    workers: Vec<JoinHandle<Result<(u64, u64), String>>>,
    /// Each client's round trips so far (ns), by the wake mode's name.
    per_client: std::cell::RefCell<std::collections::HashMap<&'static str, Vec<Vec<u64>>>>,
}

impl Fleet {
    fn echo(n: usize, wake: Wake, window: u64) -> BenchResult<Self> {
        let prefix = unique_prefix(&format!("fleet-echo-{}", wake.name()));
        let echo = EchoV2::start(&prefix, wake)?;
        let mut fleet = Self::connect(n, &prefix, window, format!("{n} x echo ({})", wake.name()))?;
        echo.set(PAUSE);
        fleet.echo = Some(echo);
        Ok(fleet)
    }

    /// As [`Fleet::echo`], the echo a process of its own (as the daemon is), serving as
    /// `serving` says.
    fn echo_process(n: usize, wake: Wake, serving: Serving, window: u64) -> BenchResult<Self> {
        let prefix = unique_prefix(&format!(
            "fleet-echo-process-{}-{}",
            wake.name(),
            serving.name()
        ));
        let echo = EchoV2::start_process(&prefix, wake, serving)?;
        let label = match serving {
            Serving::Plain => format!("{n} x echo process ({})", wake.name()),
            Serving::Rounds => format!("{n} x echo process, rounds ({})", wake.name()),
        };
        let mut fleet = Self::connect(n, &prefix, window, label)?;
        echo.set(PAUSE);
        fleet.echo = Some(echo);
        Ok(fleet)
    }

    fn daemon(n: usize, spin_us: u64, window: u64) -> BenchResult<Self> {
        let prefix = unique_prefix(&format!("fleet-daemon-spin{spin_us}"));
        let daemon = start_daemon(&prefix, spin_us)?;
        let label = if spin_us == 0 {
            format!("{n} x footstrike-client, daemon (no spin)")
        } else {
            format!("{n} x footstrike-client, daemon (spin {spin_us} us)")
        };
        let mut fleet = Self::connect(n, &prefix, window, label)
            .map_err(|e| format!("{e} (daemon log: {})", log_of(&daemon)))?;
        fleet.daemon = Some(daemon);
        Ok(fleet)
    }

    /// Starts `n` workers, each connecting its client to `prefix`.
    fn connect(n: usize, prefix: &str, window: u64, label: String) -> BenchResult<Self> {
        let barrier = Arc::new(std::sync::Barrier::new(n));
        let (done_tx, done) = mpsc::channel();
        let (ready_tx, ready_rx) = mpsc::channel::<Result<(), String>>();
        let mut jobs = Vec::new();
        let mut workers = Vec::new();
        for index in 0..n {
            let (job_tx, job_rx) = mpsc::channel::<Job>();
            jobs.push(job_tx);
            let (prefix, barrier, done_tx, ready_tx) = (
                prefix.to_string(),
                barrier.clone(),
                done_tx.clone(),
                ready_tx.clone(),
            );
            workers.push(std::thread::spawn(move || {
                let mut client = match footstrike_client::Client::builder(&prefix)
                    .max_in_flight(window as usize)
                    .ready_timeout(Duration::from_secs(20))
                    .connect()
                {
                    Ok(c) => {
                        let _ = ready_tx.send(Ok(()));
                        c
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e.to_string()));
                        return Err(e.to_string());
                    }
                };
                while let Ok(job) = job_rx.recv() {
                    barrier.wait();
                    let t0 = Instant::now();
                    let out = match job {
                        Job::Latency(wake, block) => lib_latency(&mut client, wake, &block)
                            .map(|ns| Done::Latency(index, ns)),
                        Job::Throughput(block) => {
                            let target = LibTarget::throughput_of(&mut client, &block);
                            target.map(|_| {
                                Done::Throughput(block.throughput_msgs, t0, Instant::now())
                            })
                        }
                    };
                    let _ = done_tx.send(out.map_err(|e| e.to_string()));
                }
                let stats = client.stats();
                Ok((stats.results, stats.lost))
            }));
        }
        for _ in 0..n {
            ready_rx
                .recv_timeout(Duration::from_secs(30))
                .map_err(|_| "a client did not connect")??;
        }
        Ok(Fleet {
            label,
            echo: None,
            daemon: None,
            jobs,
            done,
            workers,
            per_client: Default::default(),
        })
    }

    /// Runs `job` on every worker at once; their answers.
    fn run(&self, job: Job) -> BenchResult<Vec<Done>> {
        if let Some(e) = &self.echo {
            e.set(RUN);
        }
        for j in &self.jobs {
            j.send(job).map_err(|_| "a client thread ended")?;
        }
        let mut out = Vec::with_capacity(self.jobs.len());
        let mut failed = None;
        for _ in 0..self.jobs.len() {
            match self.done.recv_timeout(Duration::from_secs(120)) {
                Ok(Ok(d)) => out.push(d),
                Ok(Err(e)) => failed = Some(e),
                Err(_) => failed = Some("a client did not finish".into()),
            }
        }
        if let Some(e) = &self.echo {
            e.set(PAUSE);
        }
        match failed {
            Some(e) => Err(format!("{}: {e}", self.label).into()),
            None => Ok(out),
        }
    }

    /// Ends the clients and stops the server: a summary line.
    fn finish(self) -> BenchResult<String> {
        let Fleet {
            label,
            echo,
            daemon,
            jobs,
            workers,
            ..
        } = self;
        drop(jobs);
        let (mut results, mut lost) = (0, 0);
        for w in workers {
            let (r, l) = w.join().map_err(|_| "client thread panicked")??;
            results += r;
            lost += l;
        }
        let mut line = format!("{label}: {results} results, {lost} lost");
        if let Some(e) = echo {
            line += &format!("; {} answered", e.stop()?);
        }
        if let Some(d) = daemon {
            let log = log_of(&d).to_string();
            line += &format!("; stopped on SIGTERM: {}; log {log}", d.stop()?);
        }
        Ok(line)
    }
}

impl Measured for Fleet {
    fn label(&self) -> String {
        self.label.clone()
    }

    /// The round trips of all clients, pooled; each client makes `block`'s count.
    fn latency(&self, wake: Wake, block: &Settings) -> BenchResult<Vec<u64>> {
        let mut pooled = Vec::new();
        for d in self.run(Job::Latency(wake, *block))? {
            if let Done::Latency(index, ns) = d {
                let mut per_client = self.per_client.borrow_mut();
                let clients = per_client.entry(wake.name()).or_default();
                if clients.len() <= index {
                    clients.resize_with(index + 1, Vec::new);
                }
                clients[index].extend_from_slice(&ns);
                pooled.extend(ns);
            }
        }
        Ok(pooled)
    }

    /// Aggregate rate: `block.throughput_msgs` from each client, over the wall time
    /// from the first client's start to the last client's last result (the clients' own
    /// times would overlap little when they run one after another on a busy CPU).
    fn throughput(&self, block: &Settings) -> BenchResult<f64> {
        let (mut msgs, mut first, mut last) = (0u64, None::<Instant>, None::<Instant>);
        for d in self.run(Job::Throughput(*block))? {
            if let Done::Throughput(m, start, end) = d {
                msgs += m;
                first = Some(first.map_or(start, |f| f.min(start)));
                last = Some(last.map_or(end, |l| l.max(end)));
            }
        }
        let wall = last.zip(first).ok_or("no client measured")?;
        Ok(msgs as f64 / (wall.0 - wall.1).as_secs_f64())
    }

    fn client_p50s(&self, wake: Wake) -> Vec<f64> {
        let per_client = self.per_client.borrow();
        let mut p50s: Vec<f64> = per_client
            .get(wake.name())
            .into_iter()
            .flatten()
            .filter(|ns| !ns.is_empty())
            .map(|ns| Latency::of(ns.clone()).p50)
            .collect();
        p50s.sort_by(f64::total_cmp);
        p50s
    }
}

/// `--clients N` (or `FOOTSTRIKE_BENCH_CLIENTS=N`): the daemon's round trips and pipelined
/// throughput with `n` clients at once, beside a bare version-2 echo answering each client on
/// its own result service, interleaved over rounds as the single-client rows.
fn many_clients(n: usize, settings: &Settings) -> BenchResult<()> {
    let spin = spin_us();
    println!(
        "footstrike daemon vs bare iceoryx2 echo, {n} clients at once (footstrike-client, each \
         its own node and result service)"
    );
    println!(
        "mode: {}; per row {} rounds of (warm-up {} + {} round trips) per client, interleaved; \
         throughput {} msgs per client, window {} each",
        if settings.quick { "quick" } else { "full" },
        settings.rounds,
        settings.warmup / settings.rounds,
        settings.samples / settings.rounds,
        settings.throughput_msgs,
        settings.window,
    );
    let pin = Pin::from_env();
    println!(
        "cpus {}; placement {}; loadavg at start {}",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        pin.name(),
        loadavg()
    );
    if pin != Pin::None {
        // Only the client threads go to CPU 0 (they inherit the affinity of this thread).
        Pin::pin_self(Some(0))?;
    }
    let echo_event = Fleet::echo(n, Wake::Event, settings.window)?;
    let echo_event_process = Fleet::echo_process(n, Wake::Event, Serving::Plain, settings.window)?;
    let echo_event_rounds = Fleet::echo_process(n, Wake::Event, Serving::Rounds, settings.window)?;
    let echo_busy = Fleet::echo(n, Wake::Busy, settings.window)?;
    let echo_busy_process = Fleet::echo_process(n, Wake::Busy, Serving::Plain, settings.window)?;
    let echo_busy_rounds = Fleet::echo_process(n, Wake::Busy, Serving::Rounds, settings.window)?;
    let daemon = Fleet::daemon(n, 0, settings.window)?;
    let daemon_spin = Fleet::daemon(n, spin, settings.window)?;
    println!();

    let mut rows = Vec::new();
    let mut checks: Vec<Check> = Vec::new();
    let mut spreads = Vec::new();
    for (wake, echoes, matched) in [
        (
            Wake::Event,
            [&echo_event, &echo_event_process, &echo_event_rounds],
            &daemon,
        ),
        (
            Wake::Busy,
            [&echo_busy, &echo_busy_process, &echo_busy_rounds],
            &daemon_spin,
        ),
    ] {
        let group = format!("{} round trip", wake.name());
        let targets: [&dyn Measured; 5] = [echoes[0], echoes[1], echoes[2], &daemon, &daemon_spin];
        let (lat, rounds) = interleaved_latency(&targets, wake, settings)?;
        for (i, (t, l)) in targets.iter().zip(&lat).enumerate() {
            rows.push(Row::Latency {
                group: group.clone(),
                server: t.label(),
                lat: *l,
                base: (i > 0).then(|| (lat[0].p50, paired_ratio(&rounds[i], &rounds[0]))),
            });
            spreads.push((group.clone(), t.label(), t.client_p50s(wake)));
        }
        let m = if std::ptr::eq(matched, &daemon) { 3 } else { 4 };
        for (e, against) in echoes.iter().enumerate() {
            checks.push((
                format!("{group} p50: {} / {}", matched.label, against.label),
                paired_ratio(&rounds[m], &rounds[e]),
                lat[m].p50 / lat[e].p50,
                1.3,
                false,
            ));
        }
    }
    let targets: [&dyn Measured; 8] = [
        &echo_event,
        &echo_event_process,
        &echo_event_rounds,
        &daemon,
        &echo_busy,
        &echo_busy_process,
        &echo_busy_rounds,
        &daemon_spin,
    ];
    let (rates, rounds) = interleaved_throughput(&targets, settings)?;
    for (i, (t, r)) in targets.iter().zip(&rates).enumerate() {
        let base = i / 4 * 4;
        rows.push(Row::Throughput {
            server: t.label(),
            rate: *r,
            base: (i != base).then(|| (rates[base], paired_ratio(&rounds[i], &rounds[base]))),
        });
    }
    for (d, e) in [(3, 0), (3, 1), (3, 2), (7, 4), (7, 5), (7, 6)] {
        checks.push((
            format!("pipelined: {} / {}", targets[d].label(), targets[e].label()),
            paired_ratio(&rounds[d], &rounds[e]),
            rates[d] / rates[e],
            0.8,
            true,
        ));
    }
    print_rows(&rows);
    println!(
        "latency: pooled over all clients; ratio: p50 (throughput: aggregate rate) over the first \
         row of its group (pipelined: the first echo of its four)"
    );
    println!();
    print_client_spreads(&spreads);
    println!();
    print_targets(&checks, 88);
    println!("loadavg at end {}", loadavg());
    for f in [
        echo_event,
        echo_event_process,
        echo_event_rounds,
        echo_busy,
        echo_busy_process,
        echo_busy_rounds,
        daemon,
        daemon_spin,
    ] {
        println!("{}", f.finish()?);
    }
    Ok(())
}

/// Prints, per group and server, the spread of the clients' own median round trips: the
/// fastest client's, the median client's and the slowest client's. A server that takes from the
/// first connection with data lets the clients it happens to serve first go faster, and the
/// others slower, than one that serves all in turn; the pooled p50 does not show which.
fn print_client_spreads(spreads: &[(String, String, Vec<f64>)]) {
    println!("per-client p50 (us): fastest / median / slowest client");
    for (group, server, p50s) in spreads {
        if let (Some(first), Some(last)) = (p50s.first(), p50s.last()) {
            println!(
                "  {group:<18} {server:<48} {first:>8.2} {:>8.2} {last:>8.2}",
                p50s[p50s.len() / 2]
            );
        }
    }
}

/// A same-run target: what, paired ratio, pooled ratio, target, whether higher is better.
type Check = (String, f64, f64, f64, bool);

/// Prints the targets, each with its paired and pooled ratio and whether it is met; `width`
/// is the width of the first column.
fn print_targets(checks: &[Check], width: usize) {
    println!(
        "targets (same-run ratios: paired = median over rounds of the per-round ratio; pooled):"
    );
    for (what, value, pooled, target, higher_is_better) in checks {
        let ok = if *higher_is_better {
            value >= target
        } else {
            value <= target
        };
        println!(
            "  {:<width$} {:>8.3} {:>8.3}  (target {} {})  {}",
            what,
            value,
            pooled,
            if *higher_is_better { ">=" } else { "<=" },
            target,
            if ok { "met" } else { "MISSED" }
        );
    }
}

/// `/proc/loadavg`, trimmed (empty where there is none).
fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .trim()
        .to_string()
}

fn main() -> BenchResult<()> {
    let settings = Settings::from_env();
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--serve-echo-v2") {
        let prefix = args
            .get(i + 1)
            .ok_or("--serve-echo-v2 needs a service prefix")?;
        let wake = args
            .get(i + 2)
            .ok_or("--serve-echo-v2 needs event or busy")?;
        let serving = args
            .get(i + 3)
            .ok_or("--serve-echo-v2 needs plain or rounds")?;
        return serve_echo_v2_process(prefix, wake, serving);
    }
    if let Some(i) = args.iter().position(|a| a == "--against") {
        let prefix = args.get(i + 1).ok_or("--against needs a service prefix")?;
        return against(prefix, &settings);
    }
    let clients = match args.iter().position(|a| a == "--clients") {
        Some(i) => Some(args.get(i + 1).ok_or("--clients needs a number")?.clone()),
        None => std::env::var("FOOTSTRIKE_BENCH_CLIENTS").ok(),
    };
    if let Some(n) = clients.filter(|n| !n.is_empty()) {
        let n: usize = n
            .parse()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| format!("--clients: not a positive number: {n}"))?;
        return many_clients(n, &settings);
    }
    let spin = spin_us();
    let load = loadavg();
    println!(
        "footstrike daemon round trip vs bare iceoryx2 echo: TouchdownState {} B in, ImpactResult {} B out",
        size_of::<TouchdownState>(),
        size_of::<ImpactResult>()
    );
    println!(
        "mode: {}; per row {} rounds of (warm-up {} + {} round trips), interleaved; throughput {} msgs, window {}",
        if settings.quick { "quick" } else { "full" },
        settings.rounds,
        settings.warmup / settings.rounds,
        settings.samples / settings.rounds,
        settings.throughput_msgs,
        settings.window,
    );
    let pin = Pin::from_env();
    println!(
        "cpus {}; placement {}; loadavg at start {}",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        pin.name(),
        load
    );
    if pin != Pin::None {
        Pin::pin_self(Some(0))?;
    }
    let model_ns = model_cost(&settings);
    println!(
        "impact_result in-process: {:.0} ns per call (mean of {})",
        model_ns, settings.model_calls
    );

    let echo_busy = Target::echo(Wake::Busy, Answer::Echo)?;
    let model_busy = Target::echo(Wake::Busy, Answer::Model)?;
    let echo_event = Target::echo(Wake::Event, Answer::Echo)?;
    let model_event = Target::echo(Wake::Event, Answer::Model)?;
    let daemon = Target::daemon(0)?;
    let daemon_spin = Target::daemon(spin)?;
    let lib = LibTarget::start(0, settings.window)?;
    let lib_spin = LibTarget::start(spin, settings.window)?;
    let mut daemons: Vec<(String, &ChildDaemon)> = Vec::new();
    for d in [&daemon, &daemon_spin] {
        if let Server::Daemon(p) = &d.server {
            daemons.push((d.label.clone(), p));
        }
    }
    for l in [&lib, &lib_spin] {
        daemons.push((l.label.clone(), &l.daemon));
    }
    for (label, d) in &daemons {
        println!("{label}: pid {}", d.pid());
    }
    println!();

    let mut rows = Vec::new();
    // (what, paired ratio, pooled ratio, target, higher is better)
    let mut checks: Vec<Check> = Vec::new();
    for (wake, echo, model) in [
        (Wake::Busy, &echo_busy, &model_busy),
        (Wake::Event, &echo_event, &model_event),
    ] {
        let group = format!("{} round trip", wake.name());
        let mut targets: Vec<&dyn Measured> = vec![echo, model, &daemon, &daemon_spin];
        if wake == Wake::Event {
            targets.push(&lib);
            targets.push(&lib_spin);
        }
        let (lat, rounds) = interleaved_latency(&targets, wake, &settings)?;
        for (i, (t, l)) in targets.iter().zip(&lat).enumerate() {
            rows.push(Row::Latency {
                group: group.clone(),
                server: t.label(),
                lat: *l,
                base: (i > 0).then(|| (lat[0].p50, paired_ratio(&rounds[i], &rounds[0]))),
            });
        }
        // The daemon's counterpart of a busy echo is the spinning daemon; of an event-woken
        // echo, the daemon that sleeps at once.
        let (matched, name) = match wake {
            Wake::Busy => (3, &daemon_spin.label),
            Wake::Event => (2, &daemon.label),
        };
        checks.push((
            format!("{} p50: {name} / {}", group, targets[0].label()),
            paired_ratio(&rounds[matched], &rounds[0]),
            lat[matched].p50 / lat[0].p50,
            1.3,
            false,
        ));
    }
    // Throughput: the event-woken echo against the daemons that sleep at once, the busy echo
    // against the spinning ones; all eight interleaved.
    let targets: [&dyn Measured; 8] = [
        &echo_event,
        &model_event,
        &daemon,
        &lib,
        &echo_busy,
        &model_busy,
        &daemon_spin,
        &lib_spin,
    ];
    let (rates, rounds) = interleaved_throughput(&targets, &settings)?;
    for (i, (t, r)) in targets.iter().zip(&rates).enumerate() {
        let base = if i < 4 { 0 } else { 4 };
        rows.push(Row::Throughput {
            server: t.label(),
            rate: *r,
            base: (i != base).then(|| (rates[base], paired_ratio(&rounds[i], &rounds[base]))),
        });
    }
    for (d, e) in [(2, 0), (6, 4)] {
        checks.push((
            format!("pipelined: {} / {}", targets[d].label(), targets[e].label()),
            paired_ratio(&rounds[d], &rounds[e]),
            rates[d] / rates[e],
            0.8,
            true,
        ));
    }
    print_rows(&rows);
    println!(
        "ratio: p50 (throughput: rate) over the first row of its group (pipelined: echo (event) for \
         the first four, echo (busy) for the last four); echo servers wait like the client in latency rows"
    );
    println!();

    // Idle CPU of the daemons, after the load, with their clients still connected.
    let before = daemons
        .iter()
        .map(|(_, d)| d.cpu())
        .collect::<BenchResult<Vec<_>>>()?;
    let t0 = Instant::now();
    std::thread::sleep(settings.idle);
    let wall = t0.elapsed();
    for ((label, d), (cpu0, sw0)) in daemons.iter().zip(before) {
        let (cpu1, sw1) = d.cpu()?;
        let percent = 100.0 * (cpu1 - cpu0) as f64 / wall.as_nanos() as f64;
        println!(
            "idle CPU {:<40} {:>7.4} % of one core over {:.1} s ({} us CPU, {:.1} wake-ups/s){}",
            label,
            percent,
            wall.as_secs_f64(),
            (cpu1 - cpu0) / 1000,
            (sw1 - sw0) as f64 / wall.as_secs_f64(),
            if percent < 1.0 {
                ""
            } else {
                "  ABOVE THE 1 % TARGET"
            }
        );
        checks.push((
            format!("idle CPU % of {label}"),
            percent,
            percent,
            1.0,
            false,
        ));
    }
    println!();
    print_targets(&checks, 66);
    println!("loadavg at end {}", loadavg());
    for t in [
        echo_busy,
        model_busy,
        echo_event,
        model_event,
        daemon,
        daemon_spin,
    ] {
        println!("{}", t.finish()?);
    }
    for l in [lib, lib_spin] {
        println!("{}", l.finish()?);
    }
    Ok(())
}
