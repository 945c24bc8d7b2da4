//! Faults: the daemon killed with SIGKILL and restarted while a client streams touchdowns
//! that name a body the client registered.
//!
//! A restarted daemon has forgotten every registered body. The client notices the new
//! daemon instance on its first answer from it and registers its bodies again, under the
//! same ids, before its next touchdown. What must never happen: a touchdown evaluated with
//! another body than the one it names. So every result is either the model's numbers for
//! the registered body, bit for bit, or `UnknownBodyParameters` naming the id (a touchdown
//! that reached the new daemon before the client had noticed it); and after the restart the
//! client is answered with its body again without the caller doing anything.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use footstrike::model::{Body, BodyParameters};
use footstrike_client::{Client, ClientError, Reply, Ticket};
use footstrike_msgs::{Foot, ImpactResultV2, SourceId, StatusCode, TouchdownState};
use footstrike_testkit::ports::{assert_numbers_equal_model, touchdown};
use footstrike_testkit::{ChildDaemon, unique_prefix};

use crate::util::BIN;

const LONG: Duration = Duration::from_secs(60);
/// The caller gives up a touchdown unanswered this long.
const GIVE_UP_AFTER: Duration = Duration::from_millis(300);

/// What became of the touchdowns.
#[derive(Debug, Default)]
struct Tally {
    /// Evaluated with the registered body, by the daemon instance that answered.
    ok: HashMap<u32, u64>,
    /// Answered `UnknownBodyParameters` for the registered id.
    unknown_body: u64,
    lost: u64,
    given_up: u64,
    /// `submit` refused: no daemon (`Disconnected`) or the bodies not registered again yet
    /// (`Resync`).
    refused: u64,
}

struct Run {
    client: Client,
    body: Body,
    id: u32,
    src: SourceId,
    sent: HashMap<u64, TouchdownState>,
    tally: Tally,
}

impl Run {
    fn check(&mut self, r: &ImpactResultV2) {
        let state = self
            .sent
            .get(&r.sequence)
            .expect("a result for a touchdown sent");
        assert_eq!(r.body_id, self.id, "{r:?}");
        if r.is_ok() {
            assert_numbers_equal_model(&r.to_v1(), state, &self.body);
            *self.tally.ok.entry(r.daemon).or_default() += 1;
        } else {
            assert_eq!(
                (r.status_code(), r.error_value),
                (Some(StatusCode::UnknownBodyParameters), f64::from(self.id)),
                "{r:?}"
            );
            self.tally.unknown_body += 1;
        }
    }

    /// One touchdown naming the registered body, and its reply (or giving it up).
    fn step(&mut self) {
        let state = TouchdownState {
            body_id: self.id,
            ..touchdown(self.src, self.client.next_sequence())
        };
        let ticket: Ticket = match self.client.submit(state) {
            Ok(t) => t,
            Err(ClientError::Disconnected | ClientError::Resync(_)) => {
                self.tally.refused += 1;
                std::thread::sleep(Duration::from_millis(5));
                return;
            }
            Err(e) => panic!("submit failed: {e}"),
        };
        self.sent.insert(ticket.sequence, state);
        let deadline = Instant::now() + GIVE_UP_AFTER;
        loop {
            let now = Instant::now();
            if now >= deadline {
                self.client.give_up(ticket);
                self.tally.given_up += 1;
                return;
            }
            match self.client.recv_timeout(deadline - now) {
                Ok(Reply::Result(r)) => {
                    self.check(&r);
                    if r.sequence == ticket.sequence {
                        return;
                    }
                }
                Ok(Reply::Late(r)) => self.check(&r),
                Ok(Reply::Lost(t)) => {
                    self.tally.lost += 1;
                    if t == ticket {
                        return;
                    }
                }
                Ok(other) => panic!("unexpected reply {other:?}"),
                Err(ClientError::Timeout { .. } | ClientError::Disconnected) => {}
                Err(e) => panic!("receive failed: {e}"),
            }
        }
    }

    /// Steps until `done` or the watchdog.
    fn until(&mut self, what: &str, done: impl Fn(&Run) -> bool) {
        let watchdog = Instant::now() + LONG;
        while !done(self) {
            assert!(Instant::now() < watchdog, "{what}: {:?}", self.tally);
            self.step();
        }
    }
}

#[test]
fn after_a_daemon_restart_the_client_registers_its_body_again_and_no_touchdown_gets_another() {
    let prefix = unique_prefix("restart-bodies");
    let mut first = ChildDaemon::ready(BIN, &["--prefix", &prefix]);
    let src = SourceId::new(62, 1, Foot::Right);
    let mut client = Client::builder(&prefix)
        .source(src)
        .ready_timeout(Duration::from_secs(20))
        .connect()
        .expect("the client connects to the first daemon");
    let params = BodyParameters::scaled_to(92.0, 1.93).unwrap();
    let id = client.register_parameters(&params).expect("registered");
    let mut run = Run {
        client,
        body: Body::new(params).unwrap(),
        id,
        src,
        sent: HashMap::new(),
        tally: Tally::default(),
    };
    run.until("the first daemon answers", |r| {
        r.tally.ok.values().sum::<u64>() >= 50
    });
    let first_instance = run.client.daemon_instance().expect("answered");
    assert_eq!(run.tally.unknown_body, 0, "{:?}", run.tally);

    first.signal("KILL");
    first.wait_exit(LONG);
    let down = Instant::now() + Duration::from_millis(500);
    while Instant::now() < down {
        run.step();
    }

    let mut second = ChildDaemon::ready(BIN, &["--prefix", &prefix]);
    run.until("the restarted daemon answers with the body", |r| {
        r.tally
            .ok
            .iter()
            .filter(|(d, _)| **d != first_instance)
            .map(|(_, n)| n)
            .sum::<u64>()
            >= 50
    });
    let second_instance = run.client.daemon_instance().unwrap();
    assert_ne!(second_instance, first_instance);
    assert_eq!(
        run.client.bodies().keys().copied().collect::<Vec<_>>(),
        [id]
    );
    assert!(
        second.wait_for("client joined", LONG),
        "the restarted daemon's log: {:?}",
        second.log()
    );
    eprintln!("restart with a registered body: {:?}", run.tally);
    drop(run);
    second.stop().expect("the second daemon stops");
}
