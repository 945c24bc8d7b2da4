//! The recording decoder: binary (`FSREPLAY` + bincode) and JSON lines. Any bytes must give
//! Ok or a located `ReadError`, never a panic; a decoded binary recording re-encodes to bytes
//! that decode again to as many touchdowns.
#![no_main]

use std::path::Path;

use footstrike_replay::recording::{decode_binary, encode_binary, read_json_lines};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let file = Path::new("fuzz.fsrec");
    if let Ok(v) = decode_binary(data, file) {
        let again = decode_binary(&encode_binary(&v), file).expect("re-encoded recording decodes");
        assert_eq!(again.len(), v.len(), "decode/encode round trip");
    }
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = read_json_lines(text, file);
    }
});
