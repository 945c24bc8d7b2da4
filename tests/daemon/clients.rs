//! Each version-2 client's own results and bodies, against the real daemon (in-process, each
//! test on its own prefix; `footstrike send` as a child process for a client that is killed):
//!
//! - a flooder beside a paced pipeline: the paced pipeline gets every one of its results, bit
//!   for bit the model's, and none of the flooder's (and the flooder none of the paced one's);
//! - no third node can open a client's result service;
//! - another client's id and bodies cannot be used, changed or removed;
//! - registered bodies: used for the registering client's touchdowns only, validated as
//!   `--params` validates them, limited per client, removed, forgotten with the client;
//! - a daemon at its maximum of clients refuses the next one with the maximum;
//! - a client that does not read loses only its own results beyond its buffer (counted);
//! - a client killed with SIGKILL: its result service goes with its dead node;
//! - iceoryx2's segments and files are its owner's only (what holds between OS users).
//!
//! Waits are bounded by generous watchdogs; nothing asserts on timing.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread;
use std::time::{Duration, Instant};

use footstrike::model::{Body, BodyParameters};
use footstrike::service::{Daemon, DaemonConfig, RunningDaemon};
use footstrike_client::{BodyError, Client, ClientError, Reply};
use footstrike_msgs::service::{
    OpenErrorKind, ServiceLimits, open_event, open_existing_publish_subscribe,
    open_publish_subscribe,
};
use footstrike_msgs::{
    ControlRequest, ImpactResultV2, ServiceNames, StatusCode, TouchdownState, TouchdownStateV2,
};
use footstrike_testkit::ports::{assert_numbers_equal_model, node, source, touchdown};
use footstrike_testkit::unique_prefix;
use iceoryx2::prelude::*;

use crate::util::BIN;

/// The watchdog of every wait.
const LONG: Duration = Duration::from_secs(60);
/// Touchdowns of the paced pipeline, one every `PACE`.
const PACED: u64 = 200;
const PACE: Duration = Duration::from_millis(2);
/// The flooder must send at least this many touchdowns per paced one for the run to be a flood.
const FLOOD_FACTOR: u64 = 5;

fn spawn(config: DaemonConfig) -> RunningDaemon {
    Daemon::spawn(config).expect("the daemon starts")
}

fn connect(prefix: &str, pipeline: u32) -> Client {
    Client::builder(prefix)
        .source(source(pipeline))
        .ready_timeout(LONG)
        .connect()
        .expect("the client connects")
}

/// A body other than Table 1 (`m_b` kg, the rest scaled from Table 1).
fn subject(mass: f64, height: f64) -> BodyParameters {
    BodyParameters::scaled_to(mass, height).expect("a physical subject")
}

/// `state` asking for body `body_id`.
fn with_body(mut state: TouchdownState, body_id: u32) -> TouchdownState {
    state.body_id = body_id;
    state
}

/// Evaluates `state` through `client` and returns the result (any status).
fn evaluate(client: &mut Client, state: TouchdownState) -> ImpactResultV2 {
    client.evaluate(state, LONG).expect("an answer")
}

#[test]
fn a_flooder_beside_a_paced_pipeline_takes_none_of_its_results() {
    let prefix = unique_prefix("isolation");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let stop = Arc::new(AtomicBool::new(false));
    let flooded = Arc::new(AtomicU64::new(0));
    let flooder = {
        let (prefix, stop, flooded) = (prefix.clone(), stop.clone(), flooded.clone());
        thread::spawn(move || {
            let src = source(900);
            let mut client = connect(&prefix, 900);
            let mut other = 0u64;
            while !stop.load(Ordering::Relaxed) {
                match client.submit(touchdown(src, client.next_sequence())) {
                    Ok(_) => {
                        flooded.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(ClientError::InFlightLimit { .. }) => {}
                    Err(e) => panic!("flooder: {e}"),
                }
                while let Some(reply) = client.try_recv().expect("flooder receives") {
                    if let Reply::Result(r) | Reply::Unknown(r) = reply
                        && r.source != src
                    {
                        other += 1;
                    }
                }
            }
            (other, client.stats())
        })
    };
    let watchdog = Instant::now() + LONG;
    while flooded.load(Ordering::Relaxed) < 1000 {
        assert!(Instant::now() < watchdog, "the flooder does not flood");
        thread::sleep(Duration::from_millis(1));
    }

    let src = source(1);
    let mut paced = connect(&prefix, 1);
    let flood_before = flooded.load(Ordering::Relaxed);
    for seq in 0..PACED {
        let state = touchdown(src, seq);
        let ticket = paced.submit(state).expect("submitted");
        assert_eq!((ticket.source, ticket.sequence), (src, seq));
        match paced
            .recv_timeout(LONG)
            .expect("a reply within the watchdog")
        {
            Reply::Result(r) => {
                assert_eq!((r.source, r.sequence), (src, seq));
                assert_numbers_equal_model(&r.to_v1(), &state, &Body::table_1());
            }
            other => panic!("the paced pipeline got {other:?}"),
        }
        thread::sleep(PACE);
    }
    let flood_during = flooded.load(Ordering::Relaxed) - flood_before;
    stop.store(true, Ordering::Relaxed);
    let (flooder_saw_other, flooder_stats) = flooder.join().expect("the flooder ran");
    let stats = paced.stats();
    assert_eq!(stats.results, PACED);
    assert_eq!(
        (stats.foreign, stats.unknown, stats.lost, stats.late),
        (0, 0, 0, 0)
    );
    assert_eq!(paced.try_recv().unwrap(), None);
    assert_eq!(flooder_saw_other, 0);
    assert_eq!(flooder_stats.foreign, 0);
    assert!(
        flood_during >= FLOOD_FACTOR * PACED,
        "the flooder sent only {flood_during} touchdowns beside {PACED} paced ones"
    );
    let s = daemon.stop().unwrap();
    assert!(s.clients.joined >= 2, "{:?}", s.clients);
    assert_eq!(s.clients.foreign, 0);
    eprintln!(
        "isolation: {PACED} paced touchdowns answered beside {flood_during} flooded; \
         flooder results {}",
        flooder_stats.results
    );
}

#[test]
fn no_other_node_can_open_a_clients_result_service() {
    let prefix = unique_prefix("owner-only");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let mut a = connect(&prefix, 1);
    let r = evaluate(&mut a, touchdown(source(1), 0));
    assert!(r.is_ok(), "{r:?}");
    let names = ServiceNames::new(&prefix);
    let own = names.client_impact(a.client_id());
    let spy = node();
    for open in [
        open_existing_publish_subscribe::<ImpactResultV2>,
        open_publish_subscribe::<ImpactResultV2>,
    ] {
        let Err(e) = open(&spy, &own, ServiceLimits::CLIENT_IMPACT) else {
            panic!("a third node opened {own}");
        };
        assert_eq!(e.kind(), OpenErrorKind::TooManyNodes, "{e}");
    }
    // The shared version-2 result service carries none of a's results.
    let shared =
        open_publish_subscribe::<ImpactResultV2>(&spy, &names.impact_v2, ServiceLimits::IMPACT)
            .expect("the shared service");
    let listener = shared.subscriber_builder().create().unwrap();
    let r = evaluate(&mut a, touchdown(source(1), 1));
    assert!(r.is_ok(), "{r:?}");
    assert!(listener.receive().unwrap().is_none());
    drop(a);
    daemon.stop().unwrap();
}

/// A raw iceoryx2 node with no result service of its own, publishing touchdowns and control
/// requests that name another client's id.
struct Mallory {
    touchdown: iceoryx2::port::publisher::Publisher<ipc::Service, TouchdownStateV2, ()>,
    control: iceoryx2::port::publisher::Publisher<ipc::Service, ControlRequest, ()>,
    notifiers: Vec<iceoryx2::port::notifier::Notifier<ipc::Service>>,
    _node: iceoryx2::node::Node<ipc::Service>,
}

impl Mallory {
    fn new(prefix: &str) -> Mallory {
        let node = node();
        let names = ServiceNames::new(prefix);
        let td = open_publish_subscribe::<TouchdownStateV2>(
            &node,
            &names.touchdown_v2,
            ServiceLimits::TOUCHDOWN,
        )
        .unwrap();
        let td_event = open_event(&node, &names.touchdown_v2, ServiceLimits::TOUCHDOWN).unwrap();
        let ctl =
            open_publish_subscribe::<ControlRequest>(&node, &names.control, ServiceLimits::CONTROL)
                .unwrap();
        let ctl_event = open_event(&node, &names.control, ServiceLimits::CONTROL).unwrap();
        Mallory {
            touchdown: td.publisher_builder().create().unwrap(),
            control: ctl.publisher_builder().create().unwrap(),
            notifiers: vec![
                td_event.notifier_builder().create().unwrap(),
                ctl_event.notifier_builder().create().unwrap(),
            ],
            _node: node,
        }
    }

    fn send_touchdown(&self, state: TouchdownStateV2) {
        self.touchdown.send_copy(state).unwrap();
        self.notifiers[0].notify().unwrap();
    }

    fn send_control(&self, request: ControlRequest) {
        self.control.send_copy(request).unwrap();
        self.notifiers[1].notify().unwrap();
    }
}

#[test]
fn another_clients_id_and_bodies_cannot_be_used_changed_or_removed() {
    let prefix = unique_prefix("foreign");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let heavy = subject(95.0, 1.90);
    let heavy_body = Body::new(heavy).unwrap();
    let mut a = connect(&prefix, 1);
    let id = a.register_parameters(&heavy).expect("registered");
    let t = with_body(touchdown(source(1), 0), id);
    let r = evaluate(&mut a, t);
    assert_eq!(r.body_id, id);
    assert_numbers_equal_model(&r.to_v1(), &t, &heavy_body);

    // b cannot use a's body: the id is a's only.
    let mut b = connect(&prefix, 2);
    let r = evaluate(&mut b, with_body(touchdown(source(2), 0), id));
    assert_eq!(r.status_code(), Some(StatusCode::UnknownBodyParameters));
    assert_eq!(r.error_value, f64::from(id));

    // Mallory names a's client id: a touchdown (its result would go to a) and a removal and a
    // re-registration with other values of a's body.
    let mallory = Mallory::new(&prefix);
    let mut stolen = TouchdownStateV2::from(with_body(touchdown(source(66), 0), id));
    stolen.set_client(a.client_id());
    mallory.send_touchdown(stolen);
    mallory.send_control(ControlRequest::remove_body(a.client_id(), id, 1));
    mallory.send_control(ControlRequest::register_body(
        a.client_id(),
        id,
        2,
        &BodyParameters::TABLE_1,
    ));
    // Control requests are handled in order: once b's own registration is answered, all of
    // Mallory's were handled.
    b.register_parameters(&subject(60.0, 1.65))
        .expect("b registers its own body");

    // a's body is untouched and a got nothing of Mallory's.
    let t = with_body(touchdown(source(1), 1), id);
    let r = evaluate(&mut a, t);
    assert_numbers_equal_model(&r.to_v1(), &t, &heavy_body);
    let s = a.stats();
    assert_eq!((s.foreign, s.unknown), (0, 0), "{s:?}");
    assert_eq!(a.try_recv().unwrap(), None);
    drop((a, b));
    let s = daemon.stop().unwrap();
    assert_eq!(s.clients.foreign, 3, "{:?}", s.clients);
    assert_eq!(s.clients.unroutable, 3, "{:?}", s.clients);
    assert_eq!(s.clients.bodies_removed, 0);
    assert_eq!(s.clients.bodies_registered, 2);
}

fn refused(e: BodyError) -> (StatusCode, u32, f64, String) {
    match e {
        BodyError::Refused {
            code,
            index,
            value,
            message,
        } => (code, index, value, message),
        other => panic!("not a refusal: {other:?}"),
    }
}

#[test]
fn bodies_are_validated_limited_removed_and_forgotten_with_their_client() {
    let prefix = unique_prefix("bodies");
    let mut config = DaemonConfig::with_prefix(&prefix);
    config.client_limits.max_bodies = 2;
    let daemon = spawn(config);
    let mut a = connect(&prefix, 1);

    // Not physical: refused with the parameter and its value, as --params refuses it.
    let (code, index, value, message) = refused(
        a.register_parameters(&BodyParameters {
            d_s: 0.5,
            ..BodyParameters::TABLE_1
        })
        .unwrap_err(),
    );
    assert_eq!((code, index, value), (StatusCode::InvalidBody, 11, 0.5));
    assert!(message.contains("d_s = 0.5"), "{message}");
    let (code, index, value, _) = refused(
        a.register_parameters(&BodyParameters {
            m_t: -8.0,
            ..BodyParameters::TABLE_1
        })
        .unwrap_err(),
    );
    assert_eq!((code, index, value), (StatusCode::InvalidBody, 1, -8.0));
    let (code, index, _, _) = refused(
        a.register_parameters(&BodyParameters {
            j_f: f64::NAN,
            ..BodyParameters::TABLE_1
        })
        .unwrap_err(),
    );
    assert_eq!((code, index), (StatusCode::InvalidBody, 6));

    // Two bodies, then the limit.
    let (p1, p2) = (subject(62.0, 1.70), subject(88.0, 1.84));
    let id1 = a.register_parameters(&p1).unwrap();
    let id2 = a.register_parameters(&p2).unwrap();
    assert_ne!(id1, id2);
    let (code, _, value, message) =
        refused(a.register_parameters(&subject(70.0, 1.75)).unwrap_err());
    assert_eq!((code, value), (StatusCode::TooManyBodies, 2.0));
    assert!(message.contains("maximum of 2"), "{message}");

    // Each touchdown is evaluated with the body it names.
    for (seq, (id, p)) in [(id1, p1), (id2, p2)].into_iter().enumerate() {
        let t = with_body(touchdown(source(1), seq as u64), id);
        let r = evaluate(&mut a, t);
        assert_numbers_equal_model(&r.to_v1(), &t, &Body::new(p).unwrap());
    }
    // Removed: unknown from then on; removing again is refused; the other body still serves.
    a.remove_body(id1).unwrap();
    let r = evaluate(&mut a, with_body(touchdown(source(1), 2), id1));
    assert_eq!(r.status_code(), Some(StatusCode::UnknownBodyParameters));
    let (code, index, value, _) = refused(a.remove_body(id1).unwrap_err());
    assert_eq!(
        (code, index, value),
        (StatusCode::InvalidBodyId, 2, f64::from(id1))
    );
    let t = with_body(touchdown(source(1), 3), id2);
    let r = evaluate(&mut a, t);
    assert_numbers_equal_model(&r.to_v1(), &t, &Body::new(p2).unwrap());
    assert_eq!(a.bodies().len(), 1);

    // Dropping the client says goodbye: the daemon forgets it and its bodies.
    drop(a);
    let mut c = connect(&prefix, 3);
    // Control requests are handled in order: the goodbye was handled before this answer.
    c.register_parameters(&p1).unwrap();
    drop(c);
    let s = daemon.stop().unwrap();
    assert_eq!(s.clients.bodies_registered, 3, "{:?}", s.clients);
    assert_eq!(s.clients.bodies_removed, 1);
    assert_eq!(s.clients.requests_refused, 5);
    assert_eq!(s.clients.left, 2);
    assert_eq!(s.clients.joined, 2);
}

#[test]
fn a_daemon_at_its_maximum_of_clients_refuses_the_next_with_the_maximum() {
    let prefix = unique_prefix("max-clients");
    let mut config = DaemonConfig::with_prefix(&prefix);
    config.client_limits.max_clients = 1;
    let daemon = spawn(config);
    let mut a = connect(&prefix, 1);
    let e = Client::builder(&prefix)
        .source(source(2))
        .ready_timeout(LONG)
        .connect()
        .unwrap_err();
    assert!(
        matches!(e, ClientError::NotServed { max_clients: 1 }),
        "{e:?}"
    );
    assert!(e.to_string().contains("maximum of 1 clients"), "{e}");
    // a is served as before.
    let t = touchdown(source(1), 0);
    let r = evaluate(&mut a, t);
    assert_numbers_equal_model(&r.to_v1(), &t, &Body::table_1());
    drop(a);
    let s = daemon.stop().unwrap();
    assert_eq!(
        (s.clients.joined, s.clients.refused),
        (1, 1),
        "{:?}",
        s.clients
    );
}

/// A client that never reads its results has at most its own buffer's worth waiting: the
/// daemon drops the rest for that client (after one slow-subscriber timeout), counts and
/// logs them, and serves the others as before.
#[test]
fn a_client_that_does_not_read_loses_only_its_own_results_beyond_its_buffer() {
    let prefix = unique_prefix("in-flight");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let names = ServiceNames::new(&prefix);
    let raw = node();
    let id = 0x5eed_0001;
    let own = footstrike_msgs::service::create_publish_subscribe::<ImpactResultV2>(
        &raw,
        &names.client_impact(id),
        ServiceLimits::CLIENT_IMPACT,
    )
    .unwrap();
    let _own_event = footstrike_msgs::service::create_event(
        &raw,
        &names.client_impact(id),
        ServiceLimits::CLIENT_IMPACT,
    )
    .unwrap();
    const BUFFER: usize = 4;
    const SENT: u64 = 40;
    let results = own
        .subscriber_builder()
        .buffer_size(BUFFER)
        .create()
        .unwrap();
    let td = open_publish_subscribe::<TouchdownStateV2>(
        &raw,
        &names.touchdown_v2,
        ServiceLimits::TOUCHDOWN,
    )
    .unwrap();
    let td_event = open_event(&raw, &names.touchdown_v2, ServiceLimits::TOUCHDOWN).unwrap();
    let publisher = td
        .publisher_builder()
        .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
        .create()
        .unwrap();
    let notifier = td_event.notifier_builder().create().unwrap();
    // The daemon may not be subscribed yet: probe until the first answer is waiting.
    let src = source(7);
    let watchdog = Instant::now() + LONG;
    let mut probe = footstrike_msgs::service::probe::probe_v2(src, u64::MAX - 1, 1);
    probe.set_client(id);
    let mut probes = 0u64;
    while results.receive().unwrap().is_none() {
        assert!(Instant::now() < watchdog, "no pong");
        publisher.send_copy(probe).unwrap();
        notifier.notify().unwrap();
        probes += 1;
        thread::sleep(Duration::from_millis(5));
    }
    for seq in 0..SENT {
        let mut t = TouchdownStateV2::from(touchdown(src, seq));
        t.set_client(id);
        publisher.send_copy(t).unwrap();
        notifier.notify().unwrap();
    }
    // Another client is served meanwhile, beside the one whose buffer is full.
    let mut b = connect(&prefix, 2);
    let t = touchdown(source(2), 0);
    let r = evaluate(&mut b, t);
    assert_numbers_equal_model(&r.to_v1(), &t, &Body::table_1());
    drop(b);
    // Stopping answers whatever was still buffered, so every answer exists before the reader
    // looks: the first BUFFER results wait for it (any pongs beyond the first among them).
    let s = daemon.stop().unwrap();
    let mut waiting = Vec::new();
    while let Some(sample) = results.receive().unwrap() {
        waiting.push(*sample.payload());
    }
    assert_eq!(waiting.len(), BUFFER, "{waiting:?}");
    let touchdowns: Vec<u64> = waiting
        .iter()
        .filter(|r| r.status_code() == Some(StatusCode::Ok))
        .map(|r| r.sequence)
        .collect();
    assert_eq!(touchdowns, (0..touchdowns.len() as u64).collect::<Vec<_>>());
    // Every answer was either read or dropped and counted: all SENT touchdowns were
    // answered, and of the probes at least the one whose pong was read; probes sent before
    // the daemon's subscriber connected never reached it, so at most all of them.
    let read = 1 + waiting.len() as u64;
    let dropped = s.clients.results_dropped;
    assert!(
        (SENT + 1 - read..=probes + SENT - read).contains(&dropped),
        "dropped {dropped}, probes {probes}, read {read}: {:?}",
        s.clients
    );
    // The daemon answered no more probes than were sent (the other client's handshake too).
    assert!(dropped + read - SENT <= s.probes, "{s:?}");
    assert!(dropped >= SENT - BUFFER as u64);
    assert_eq!(s.publish_failures, 0);
}

/// The per-client result services under `prefix` and how many nodes each has.
fn client_services(prefix: &str) -> Vec<(String, usize)> {
    let start = format!("{prefix}/v2/impact/");
    let mut found = Vec::new();
    ipc::Service::list(Config::global_config(), |s| {
        let name = s.static_details.name().to_string();
        if name.starts_with(&start)
            && matches!(
                s.static_details.messaging_pattern(),
                iceoryx2::service::static_config::messaging_pattern::MessagingPattern::PublishSubscribe(_)
            )
        {
            let nodes = s.dynamic_details.as_ref().map_or(0, |d| d.nodes.len());
            found.push((name, nodes));
        }
        CallbackProgression::Continue
    })
    .expect("list the iceoryx2 services");
    found
}

#[test]
fn a_killed_clients_result_service_goes_with_its_dead_node() {
    let prefix = unique_prefix("killed-client");
    let mut config = DaemonConfig::with_prefix(&prefix);
    config.cleanup_interval = Duration::from_millis(100);
    let daemon = spawn(config);
    let mut child = Command::new(BIN)
        .args(["send", "--prefix", &prefix, "--timeout", "60"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("footstrike send starts");
    let mut stdin = child.stdin.take().unwrap();
    writeln!(
        stdin,
        "{{\"id\": 1, \"strike_index\": 0.0, \"q\": [0, 0, 0, 0.2618, 0.2618], \"qdot\": [0, -1, 0, 0, 0]}}"
    )
    .unwrap();
    stdin.flush().unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert!(line.contains("\"cmske_ratio\""), "{line}");
    // Answered: its service exists, with its node and the daemon's.
    let services = client_services(&prefix);
    assert_eq!(services.len(), 1, "{services:?}");
    assert_eq!(services[0].1, 2, "{services:?}");

    child.kill().unwrap();
    child.wait().unwrap();
    let watchdog = Instant::now() + LONG;
    while !client_services(&prefix).is_empty() {
        assert!(
            Instant::now() < watchdog,
            "the killed client's service is left: {:?}",
            client_services(&prefix)
        );
        thread::sleep(Duration::from_millis(20));
    }
    // The daemon serves on: another client is answered.
    let mut b = connect(&prefix, 2);
    let t = touchdown(source(2), 0);
    let r = evaluate(&mut b, t);
    assert_numbers_equal_model(&r.to_v1(), &t, &Body::table_1());
    drop(b);
    drop(stdin);
    let s = daemon.stop().unwrap();
    assert_eq!(s.clients.gone, 1, "{:?}", s.clients);
}

/// Between OS users: while a daemon and a client run, every iceoryx2 segment in `/dev/shm`
/// and every file under iceoryx2's root directory is its owner's only (no access for
/// others; no write for the group), but for iceoryx2's global node counter, which carries no
/// footstrike data. Another user's process cannot open any of footstrike's services.
#[test]
fn iceoryx2_segments_and_files_are_owner_only() {
    use std::os::unix::fs::PermissionsExt;
    let prefix = unique_prefix("owner-files");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let mut a = connect(&prefix, 1);
    let id = a.register_parameters(&subject(70.0, 1.75)).unwrap();
    let r = evaluate(&mut a, with_body(touchdown(source(1), 0), id));
    assert!(r.is_ok(), "{r:?}");
    let mut checked = 0;
    let mut open_to_others = Vec::new();
    let mut visit = |path: &std::path::Path| {
        let Ok(meta) = std::fs::symlink_metadata(path) else {
            return; // removed meanwhile by another test
        };
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let mode = meta.permissions().mode() & 0o777;
        let allowed = if meta.is_dir() { 0o750 } else { 0o600 };
        if meta.is_dir() || (name.starts_with("iox2_") && !name.ends_with(".global_mgmt")) {
            checked += 1;
            if mode & !allowed != 0 {
                open_to_others.push(format!("{mode:o} {}", path.display()));
            }
        }
    };
    for entry in std::fs::read_dir("/dev/shm").unwrap().flatten() {
        visit(&entry.path());
    }
    let root = std::path::Path::new("/tmp/iceoryx2");
    let mut dirs = vec![root.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            visit(&path);
            if entry.file_type().is_ok_and(|t| t.is_dir()) {
                dirs.push(path);
            }
        }
    }
    assert!(checked >= 10, "only {checked} iceoryx2 files found");
    assert!(open_to_others.is_empty(), "{open_to_others:?}");
    drop(a);
    daemon.stop().unwrap();
}

/// A client marked remote (behind the zenoh tunnel) has its result service in the
/// `<prefix>/v2/remote/` subtree, which the tunnel bridges, and is served as a local one.
#[test]
fn a_remote_clients_result_service_is_in_the_remote_subtree() {
    let prefix = unique_prefix("remote-subtree");
    let daemon = spawn(DaemonConfig::with_prefix(&prefix));
    let mut remote = Client::builder(&prefix)
        .source(source(1))
        .ready_timeout(LONG)
        .remote(true)
        .connect()
        .expect("the remote client connects");
    let mut local = connect(&prefix, 2);
    let id = remote.client_id();
    assert_ne!(id & footstrike_msgs::service::REMOTE_CLIENT_BIT, 0);
    assert_eq!(
        local.client_id() & footstrike_msgs::service::REMOTE_CLIENT_BIT,
        0
    );
    let names = ServiceNames::new(&prefix);
    assert_eq!(
        names.client_impact(id),
        format!("{prefix}/v2/remote/{id:08x}")
    );
    let p = subject(77.0, 1.80);
    let body_id = remote.register_parameters(&p).unwrap();
    let t = with_body(touchdown(source(1), 0), body_id);
    let r = evaluate(&mut remote, t);
    assert_numbers_equal_model(&r.to_v1(), &t, &Body::new(p).unwrap());
    let t = touchdown(source(2), 0);
    let r = evaluate(&mut local, t);
    assert_numbers_equal_model(&r.to_v1(), &t, &Body::table_1());
    // Only the local client's service is under <prefix>/v2/impact/.
    assert_eq!(client_services(&prefix).len(), 1);
    drop((remote, local));
    let s = daemon.stop().unwrap();
    assert_eq!(s.clients.joined, 2);
}
