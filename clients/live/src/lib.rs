//! footstrike-live: a live capture in, touchdowns out as they happen.
//!
//! [`qtm`] speaks the Qualisys Track Manager real-time protocol (the client, and a server
//! that plays a recorded trial); [`capture`] appends the frames as they arrive in the
//! replay's types; [`online`] finds the touchdowns and builds their states with the replay's
//! code from the data that has arrived; [`session`] runs a connection to QTM and the daemon,
//! reconnecting when the capture goes away; [`page`] shows each step in a browser as it lands; [`lsl`] sends it to Lab Streaming Layer.

pub mod capture;
pub mod lsl;
pub mod online;
pub mod page;
pub mod qtm;
pub mod session;
