//! The Qualisys Track Manager real-time protocol (QTM RT) over TCP, little endian (port
//! 22223), one module per concept: [`packet`] (framing and packet types), [`command`] (the
//! command lines and QTM's answers), [`params`] (the XML parameters), [`data`] (data packets
//! and their 3D and force components), [`client`] (a connection as a client sees it) and
//! [`server`] (a QTM stand-in that plays a recorded trial).

pub mod client;
pub mod command;
pub mod data;
pub mod packet;
pub mod params;
pub mod server;
