//! The protocol against peers: our client reads our server's parameters and frames as they
//! were encoded; a peer that is not QTM (or breaks off) is a clear error; no byte sequence
//! in a data packet panics the decoder.

use std::io::Write;
use std::net::TcpListener;
use std::time::Duration;

use footstrike_live::qtm::client::{Message, QtmClient, QtmError};
use footstrike_live::qtm::command::{Component, Version};
use footstrike_live::qtm::data::DataFrame;
use footstrike_live::qtm::packet::{FramingError, Packet, PacketType};
use footstrike_live::qtm::server::ServerOptions;
use footstrike_testkit::random::xorshift;

use crate::util::*;

const T: Duration = Duration::from_secs(30);

#[test]
fn our_client_reads_our_server_as_encoded() {
    let (_, rec) = recording("fukuchi2017-running/RBDS001runT25.toml");
    let srv = server(&rec, ServerOptions::default());
    let mut c = QtmClient::connect(&srv.addr, Version::DEFAULT, T).unwrap();
    assert_eq!(c.parameters().unwrap(), rec.params);
    c.stream(&[Component::ThreeD, Component::Force], Some(T))
        .unwrap();
    for want in &rec.frames[..50] {
        let Message::Frame(got) = c.next_message().unwrap() else {
            panic!("a frame")
        };
        // Byte for byte (NaN markers included).
        assert_eq!(got.encode(), want.encode());
    }
}

/// A one-shot peer on 127.0.0.1 that writes `bytes` to whoever connects, then closes.
fn peer(bytes: Vec<u8>) -> String {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = l.local_addr().unwrap().to_string();
    std::thread::spawn(move || {
        if let Ok((mut s, _)) = l.accept() {
            let _ = s.write_all(&bytes);
            std::thread::sleep(Duration::from_millis(200));
        }
    });
    addr
}

#[test]
fn peers_that_are_not_qtm_are_clear_errors() {
    let http = peer(b"HTTP/1.1 200 OK\r\nContent-Length: 0\r\n\r\n".to_vec());
    let e = QtmClient::connect(&http, Version::DEFAULT, T)
        .err()
        .unwrap();
    assert!(
        matches!(
            e,
            QtmError::Framing(FramingError::Size(_) | FramingError::Type(_))
        ),
        "{e}"
    );

    let hello = peer(Packet::text(PacketType::Command, "hello").to_bytes());
    let e = QtmClient::connect(&hello, Version::DEFAULT, T)
        .err()
        .unwrap();
    assert!(matches!(e, QtmError::Unexpected { .. }), "{e}");
    assert!(e.to_string().contains("hello"), "{e}");

    let silent = peer(Vec::new());
    let e = QtmClient::connect(&silent, Version::DEFAULT, T)
        .err()
        .unwrap();
    assert!(
        matches!(e, QtmError::Framing(FramingError::Closed { .. })),
        "{e}"
    );

    let mut half = Packet::text(PacketType::Command, "QTM RT Interface connected").to_bytes();
    half.truncate(12);
    let cut = peer(half);
    let e = QtmClient::connect(&cut, Version::DEFAULT, T).err().unwrap();
    assert!(
        matches!(e, QtmError::Framing(FramingError::Closed { inside: true })),
        "{e}"
    );

    let nobody = {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap().to_string()
    };
    let e = QtmClient::connect(&nobody, Version::DEFAULT, T)
        .err()
        .unwrap();
    assert!(matches!(e, QtmError::Connect { .. }), "{e}");
}

/// Reproducible bytes: the low byte of each xorshift64 state.
fn bytes(seed: &mut u64, n: usize) -> Vec<u8> {
    (0..n).map(|_| xorshift(seed) as u8).collect()
}

#[test]
fn no_data_packet_panics_the_decoder() {
    let (_, rec) = recording("opensim-rajagopal-running/run4.toml");
    let good = rec.frames[100].encode();
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let mut errors = 0;
    for round in 0..20_000 {
        let payload = if round % 2 == 0 {
            // A valid frame with a few bytes changed.
            let mut p = good.clone();
            for b in bytes(&mut seed, 4).chunks(2) {
                let i = (usize::from(b[0]) * 131 + round) % p.len();
                p[i] = b[1];
            }
            p
        } else {
            let n = bytes(&mut seed, 1)[0] as usize;
            bytes(&mut seed, n)
        };
        if DataFrame::decode(&payload).is_err() {
            errors += 1;
        }
    }
    assert!(
        errors > 1000,
        "random bytes are mostly not frames ({errors})"
    );
}
