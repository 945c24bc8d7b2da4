//! The live client's integration tests, one module per area: a live run equals the replay of
//! the same stream ([`equivalence`]), what the capture and the network do wrong ([`faults`]),
//! the protocol against bad peers ([`protocol`]), the two binaries ([`binaries`]) and the
//! live page in headless Chromium ([`page`]). Each
//! test has its own QTM server on 127.0.0.1 (an ephemeral port) and, where it publishes, its
//! own `footstrike serve` child on a unique prefix.

mod util;

mod binaries;
mod equivalence;
mod faults;
mod page;
mod protocol;
