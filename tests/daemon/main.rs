//! The daemon's integration tests, one module per area: the daemon on a thread of this
//! process and as the `footstrike serve` child process, against raw iceoryx2 clients, the
//! client library and `footstrike send`; bad input, faults, floods and restarts; the shipped
//! iceoryx2 configuration. Every test has service prefixes of its own (`unique_prefix`).
//!
//! Two tests need a process of their own and are binaries of their own: `daemon_crash` and
//! `reliability_dead_daemon`. Both need no other iceoryx2 node to be created in the process
//! while they run, since creating a node removes the resources of dead nodes and would hide
//! what they check.

mod util;

mod clients;
mod daemon_inprocess;
mod daemon_process;
mod deploy_iceoryx2_config;
mod event_before_sample;
mod reliability_bad_input;
mod reliability_faults;
mod reliability_flood;
mod reliability_restart;
mod reliability_restart_bodies;
mod reliability_wakeups;
mod send_client;
mod send_faults;
mod wire_v2;
