//! The client side of a QTM RT connection: connect, the welcome line, the protocol version
//! (`Version 1.24`, refused with an error packet by a QTM that does not speak it), the
//! parameters as XML, then a stream of frames and events.

use std::io;
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

use crate::qtm::command::{Command, Component, FrameRate, Version, WELCOME};
use crate::qtm::data::{DataError, DataFrame};
use crate::qtm::packet::{FramingError, Packet, PacketType};
use crate::qtm::params::{Parameters, ParamsError};

/// Why talking to QTM failed.
#[derive(Debug, thiserror::Error)]
pub enum QtmError {
    /// No TCP connection.
    #[error("cannot connect to {addr}: {source}")]
    Connect {
        /// The address.
        addr: String,
        /// Why.
        source: io::Error,
    },
    /// The byte stream broke (closed, malformed header, read error, timeout).
    #[error("{0}")]
    Framing(#[from] FramingError),
    /// QTM refused the protocol version.
    #[error("QTM does not speak protocol version {version}: {message}")]
    Version {
        /// The version asked for.
        version: Version,
        /// QTM's error text.
        message: String,
    },
    /// QTM answered a command with an error packet.
    #[error("QTM refused {command:?}: {message}")]
    Refused {
        /// The command.
        command: String,
        /// QTM's error text.
        message: String,
    },
    /// An answer that is not what the command asks for.
    #[error("unexpected answer to {command:?}: {got}")]
    Unexpected {
        /// The command (or `connect`).
        command: String,
        /// What came.
        got: String,
    },
    /// The parameters cannot be used.
    #[error("QTM's parameters: {0}")]
    Params(#[from] ParamsError),
    /// A data packet that cannot be read (the framing is intact: the next packet can be).
    #[error("malformed data packet: {0}")]
    Data(#[from] DataError),
    /// Writing a command failed.
    #[error("sending to QTM: {0}")]
    Send(io::Error),
}

impl QtmError {
    /// Whether the connection is still usable after this error (only a malformed data
    /// packet leaves the framing intact).
    pub fn connection_usable(&self) -> bool {
        matches!(self, QtmError::Data(_))
    }
}

/// What arrives while streaming.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    /// A frame.
    Frame(DataFrame),
    /// An event (`crate::qtm::packet::event`).
    Event(u8),
    /// No measurement is running.
    NoMoreData,
}

/// A connection to QTM that has negotiated its protocol version.
pub struct QtmClient {
    stream: TcpStream,
    /// The version in use.
    pub version: Version,
}

fn describe(p: &Packet) -> String {
    match p.kind {
        PacketType::Command | PacketType::Xml | PacketType::Error => {
            format!("{:?} packet {:?}", p.kind, p.as_text())
        }
        k => format!("{k:?} packet of {} bytes", p.payload.len()),
    }
}

impl QtmClient {
    /// Connects to `addr` (`host:port`), reads QTM's welcome and sets protocol `version`.
    /// `timeout` bounds the connection and every read while negotiating.
    pub fn connect(addr: &str, version: Version, timeout: Duration) -> Result<QtmClient, QtmError> {
        let connect_err = |source| QtmError::Connect {
            addr: addr.to_owned(),
            source,
        };
        let sock = addr
            .to_socket_addrs()
            .map_err(connect_err)?
            .next()
            .ok_or_else(|| connect_err(io::Error::other("the address resolves to nothing")))?;
        let stream = TcpStream::connect_timeout(&sock, timeout).map_err(connect_err)?;
        stream.set_nodelay(true).map_err(connect_err)?;
        stream
            .set_read_timeout(Some(timeout))
            .map_err(connect_err)?;
        let mut c = QtmClient { stream, version };
        let welcome = c.read()?;
        if !(welcome.kind == PacketType::Command && welcome.as_text() == WELCOME) {
            return Err(QtmError::Unexpected {
                command: "connect".into(),
                got: describe(&welcome),
            });
        }
        let cmd = Command::Version(version).to_string();
        c.send(&cmd)?;
        let answer = c.read()?;
        match answer.kind {
            PacketType::Command if answer.as_text().starts_with("Version set to") => Ok(c),
            PacketType::Error => Err(QtmError::Version {
                version,
                message: answer.as_text(),
            }),
            _ => Err(QtmError::Unexpected {
                command: cmd,
                got: describe(&answer),
            }),
        }
    }

    fn send(&mut self, command: &str) -> Result<(), QtmError> {
        Packet::text(PacketType::Command, command)
            .write_to(&mut self.stream)
            .map_err(QtmError::Send)
    }

    fn read(&mut self) -> Result<Packet, QtmError> {
        Ok(Packet::read_from(&mut self.stream)?)
    }

    /// The next packet that is not an event (events before an answer are skipped).
    fn answer(&mut self) -> Result<Packet, QtmError> {
        loop {
            let p = self.read()?;
            if p.kind != PacketType::Event {
                return Ok(p);
            }
        }
    }

    /// `GetParameters General 3D Force`.
    pub fn parameters(&mut self) -> Result<Parameters, QtmError> {
        let cmd =
            Command::GetParameters(vec!["General".into(), "3D".into(), "Force".into()]).to_string();
        self.send(&cmd)?;
        let p = self.answer()?;
        match p.kind {
            PacketType::Xml => Ok(Parameters::parse(&p.as_text())?),
            PacketType::Error => Err(QtmError::Refused {
                command: cmd,
                message: p.as_text(),
            }),
            _ => Err(QtmError::Unexpected {
                command: cmd,
                got: describe(&p),
            }),
        }
    }

    /// `StreamFrames AllFrames <components>`; then [`QtmClient::next_message`] gives what arrives.
    /// `read_timeout` bounds each wait for a packet from now on (`None`: wait for ever).
    pub fn stream(
        &mut self,
        components: &[Component],
        read_timeout: Option<Duration>,
    ) -> Result<(), QtmError> {
        self.stream
            .set_read_timeout(read_timeout)
            .map_err(QtmError::Send)?;
        self.send(&Command::StreamFrames(FrameRate::AllFrames, components.to_vec()).to_string())
    }

    /// The next frame or event. An error packet is [`QtmError::Refused`]; a malformed data
    /// packet [`QtmError::Data`] (the stream can go on).
    pub fn next_message(&mut self) -> Result<Message, QtmError> {
        loop {
            let p = self.read()?;
            return match p.kind {
                PacketType::Data => Ok(Message::Frame(DataFrame::decode(&p.payload)?)),
                PacketType::Event => match p.payload.first() {
                    Some(&e) => Ok(Message::Event(e)),
                    None => Err(QtmError::Unexpected {
                        command: "StreamFrames".into(),
                        got: "an empty event packet".into(),
                    }),
                },
                PacketType::NoMoreData => Ok(Message::NoMoreData),
                PacketType::Error => Err(QtmError::Refused {
                    command: "StreamFrames".into(),
                    message: p.as_text(),
                }),
                // Answers to nothing we asked (QTM's notices) are skipped.
                PacketType::Command | PacketType::Xml => continue,
                _ => Err(QtmError::Unexpected {
                    command: "StreamFrames".into(),
                    got: describe(&p),
                }),
            };
        }
    }
}
