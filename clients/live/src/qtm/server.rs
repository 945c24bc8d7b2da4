//! A QTM stand-in: plays a recorded trial over the QTM RT protocol as QTM plays a file in
//! real time, for tests and demonstrations, on one connection at a time.
//!
//! [`Recording::of`] turns the trial's files into QTM frames: one per marker frame, every
//! marker of the file in file order (float32 mm, NaN where the file has a gap), timestamp
//! the frame's time in microseconds (shifted so that the first is not negative), frame
//! numbers from 1; each frame carries the force samples of every plate up to its time not
//! sent yet, numbered `round(t x rate)`, with the centre of pressure in mm (NaN where the
//! file has none). The parameters give the capture rate, the labels and the plates.
//!
//! A connection gets QTM's welcome, then answers: `Version` (1.0 up to
//! [`ServerOptions::max_version`]; else QTM's error `Version NOT supported`), `GetParameters`
//! (the XML), `StreamFrames` (frames from the play head on; `Frequency:N` and
//! `FrequencyDivisor:N` skip frames), `StreamFrames Stop`, `QTMVersion`, `ByteOrder`,
//! `GetState`; other commands get an error packet. At the end of the trial it sends the event
//! `RT from file stopped`. [`Faults`] inject what a real capture and network do.

use std::io::{self, Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::{Duration, Instant};

use footstrike_mocap::markers::MarkerTrajectories;
use footstrike_msgs::service::timeout_from_secs;
use footstrike_replay::manifest::LoadedManifest;
use footstrike_replay::trial::{PlateData, Trial, TrialError};

use crate::qtm::command::{
    Command, Component, FrameRate, VERSION_NOT_SUPPORTED, Version, WELCOME, version_set,
};
use crate::qtm::data::{DataFrame, PlateSamples, to_wire_mm};
use crate::qtm::packet::{Packet, PacketType, event};
use crate::qtm::params::{Parameters, PlateParams};

/// A trial as QTM would stream it.
#[derive(Debug, Clone)]
pub struct Recording {
    /// The parameters.
    pub params: Parameters,
    /// Every frame, with both components.
    pub frames: Vec<DataFrame>,
}

impl Recording {
    /// The frames of a trial's recording ([`Trial::read_recording`]), with the manifest's
    /// up axis as QTM's `AxisUpwards`.
    pub fn of_trial(manifest: &LoadedManifest) -> Result<Recording, TrialError> {
        let (markers, plates) = Trial::read_recording(manifest)?;
        Ok(Recording::of(
            &markers,
            &plates,
            manifest.manifest.axes.up.name(),
        ))
    }

    /// The frames of a recording (markers as read from the file, gaps not filled; plates in
    /// the lab). `axis_upwards` is what the parameters say is up.
    pub fn of(markers: &MarkerTrajectories, plates: &[PlateData], axis_upwards: &str) -> Recording {
        let shift = markers.times.first().map_or(0.0, |&t| (-t).max(0.0));
        let params = Parameters {
            frequency_hz: markers.rate_hz,
            axis_upwards: Some(axis_upwards.to_owned()),
            labels: markers.names.clone(),
            force_length_unit: "mm".into(),
            plates: plates
                .iter()
                .enumerate()
                .map(|(i, p)| PlateParams {
                    id: i as u32 + 1,
                    name: format!("plate {} ({:?})", i + 1, p.foot),
                    frequency_hz: p.rate_hz,
                })
                .collect(),
        };
        let mut next = vec![0usize; plates.len()];
        let mut frames = Vec::with_capacity(markers.n_frames());
        for (f, &t) in markers.times.iter().enumerate() {
            let t = t + shift;
            let forces = plates
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let a = next[i];
                    let b = a + p.times[a..].partition_point(|&s| s + shift <= t + 1e-9);
                    next[i] = b;
                    PlateSamples {
                        id: i as i32 + 1,
                        first_sample: ((p.times.get(a).map_or(t, |&s| s + shift)) * p.rate_hz)
                            .round() as i32,
                        samples: (a..b)
                            .map(|k| {
                                let [fx, fy, fz] = p.force[k].map(|v| v as f32);
                                let [cx, cy, cz] = p.cop[k].map(to_wire_mm);
                                [fx, fy, fz, 0.0, 0.0, 0.0, cx, cy, cz]
                            })
                            .collect(),
                    }
                })
                .collect();
            frames.push(DataFrame {
                timestamp_us: (t * 1e6).round() as i64,
                frame: f as u32 + 1,
                markers: Some(
                    markers
                        .positions
                        .iter()
                        .map(|p| p[f].map(to_wire_mm))
                        .collect(),
                ),
                forces: Some(forces),
            });
        }
        Recording { params, frames }
    }
}

/// What can go wrong on the way, each at a play-head frame index (0-based).
#[derive(Debug, Clone, Default)]
pub struct Faults {
    /// `(first, count)`: frames not sent (QTM lost them); their numbers are skipped.
    pub drop: Vec<(usize, usize)>,
    /// `(marker, first, count)`: the marker is not seen in these frames (NaN).
    pub vanish: Vec<(String, usize, usize)>,
    /// From this frame on, frame numbers and timestamps start again (a new capture).
    pub restart_at: Option<usize>,
    /// Close the connection before sending this frame (each once); the next client resumes
    /// here.
    pub disconnect_at: Vec<usize>,
    /// Before this frame, a data packet whose 3D component claims more markers than it holds
    /// (framing intact).
    pub malformed_at: Vec<usize>,
    /// Before this frame, a header with an undefined packet type (framing lost); the
    /// connection is then closed.
    pub bad_header_at: Vec<usize>,
    /// Before this frame, close the connection and stop serving (QTM gone for good).
    pub quit_at: Option<usize>,
}

/// How to play.
#[derive(Debug, Clone)]
pub struct ServerOptions {
    /// At the recorded frame rate (else as fast as the client reads).
    pub realtime: bool,
    /// The newest protocol version accepted.
    pub max_version: Version,
    /// Faults to inject.
    pub faults: Faults,
    /// Start again from the first frame after the end, for the next client.
    pub repeat: bool,
}

impl Default for ServerOptions {
    fn default() -> Self {
        ServerOptions {
            realtime: false,
            max_version: Version {
                major: 1,
                minor: 26,
            },
            faults: Faults::default(),
            repeat: false,
        }
    }
}

/// The play head and the faults already used, over connections.
struct Playback<'a> {
    rec: &'a Recording,
    opts: &'a ServerOptions,
    head: usize,
    disconnected: Vec<usize>,
    ended: bool,
    quit: bool,
}

/// Serves `rec` on `listener`, one connection at a time, until the trial has been played to
/// its end and that client has gone (for ever with `repeat`).
pub fn serve(listener: &TcpListener, rec: &Recording, opts: &ServerOptions) -> io::Result<()> {
    let mut play = Playback {
        rec,
        opts,
        head: 0,
        disconnected: Vec::new(),
        ended: false,
        quit: false,
    };
    for stream in listener.incoming() {
        let stream = stream?;
        if let Err(e) = play.connection(stream)
            && !matches!(
                e.kind(),
                io::ErrorKind::BrokenPipe
                    | io::ErrorKind::ConnectionReset
                    | io::ErrorKind::ConnectionAborted
                    | io::ErrorKind::UnexpectedEof
            )
        {
            eprintln!("footstrike-qtm-server: connection: {e}");
        }
        if play.quit {
            return Ok(());
        }
        if play.ended {
            if !opts.repeat {
                return Ok(());
            }
            play.head = 0;
            play.ended = false;
            play.disconnected.clear();
        }
    }
    Ok(())
}

/// Commands read on a thread of their own, so that streaming can look at them between frames.
fn command_reader(mut stream: TcpStream) -> Receiver<Option<String>> {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        loop {
            match Packet::read_from(&mut stream) {
                Ok(p) if p.kind == PacketType::Command => {
                    if tx.send(Some(p.as_text())).is_err() {
                        return;
                    }
                }
                Ok(_) => {}
                Err(_) => {
                    let _ = tx.send(None);
                    return;
                }
            }
        }
    });
    rx
}

impl Playback<'_> {
    fn connection(&mut self, mut stream: TcpStream) -> io::Result<()> {
        stream.set_nodelay(true)?;
        let commands = command_reader(stream.try_clone()?);
        Packet::text(PacketType::Command, WELCOME).write_to(&mut stream)?;
        let mut version: Option<Version> = None;
        let mut streaming: Option<(usize, Vec<Component>)> = None;
        let mut sent = 0usize;
        let mut clock: Option<(Instant, f64)> = None;
        loop {
            // Commands: wait for one when idle, look between frames when streaming.
            let cmd = if streaming.is_some() && !self.ended {
                match commands.try_recv() {
                    Ok(c) => Some(c),
                    Err(TryRecvError::Empty) => None,
                    Err(TryRecvError::Disconnected) => Some(None),
                }
            } else {
                Some(commands.recv().unwrap_or(None))
            };
            match cmd {
                Some(None) => return Ok(()), // the client has gone
                Some(Some(line)) => {
                    self.answer(&mut stream, &line, &mut version, &mut streaming)?;
                    clock = None;
                    continue;
                }
                None => {}
            }
            let Some((every, components)) = &streaming else {
                continue;
            };
            let f = self.head;
            if f >= self.rec.frames.len() {
                self.ended = true;
                let p = Packet {
                    kind: PacketType::Event,
                    payload: vec![event::RT_FROM_FILE_STOPPED],
                };
                p.write_to(&mut stream)?;
                streaming = None;
                continue;
            }
            let faults = &self.opts.faults;
            if faults.quit_at == Some(f) {
                self.quit = true;
                let _ = stream.shutdown(Shutdown::Both);
                return Ok(());
            }
            if faults.disconnect_at.contains(&f) && !self.disconnected.contains(&f) {
                self.disconnected.push(f);
                let _ = stream.shutdown(Shutdown::Both);
                return Ok(());
            }
            if faults.bad_header_at.contains(&f) && !self.disconnected.contains(&f) {
                self.disconnected.push(f);
                let mut bad = Packet::text(PacketType::Command, "garbage").to_bytes();
                bad[4..8].copy_from_slice(&99u32.to_le_bytes());
                stream.write_all(&bad)?;
                stream.flush()?;
                // A client that lost the framing closes; wait for that, then stop.
                let _ = stream.set_read_timeout(Some(Duration::from_secs(30)));
                let _ = stream.read(&mut [0u8; 1]);
                let _ = stream.shutdown(Shutdown::Both);
                return Ok(());
            }
            self.head += 1;
            if faults.drop.iter().any(|&(a, n)| (a..a + n).contains(&f)) {
                continue;
            }
            if !sent.is_multiple_of(*every) {
                sent += 1;
                continue;
            }
            sent += 1;
            let frame = self.frame(f, components);
            if self.opts.realtime {
                let t = frame.timestamp_us as f64 * 1e-6;
                let (t0_wall, t0) = *clock.get_or_insert((Instant::now(), t));
                let due = t0_wall + timeout_from_secs(t - t0).unwrap_or_default();
                if let Some(wait) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
            }
            if faults.malformed_at.contains(&f) {
                let mut bad = frame.clone();
                bad.forces = None;
                let mut payload = bad.encode();
                if payload.len() >= 28 {
                    payload[24..28].copy_from_slice(&(u32::MAX / 16).to_le_bytes());
                }
                Packet {
                    kind: PacketType::Data,
                    payload,
                }
                .write_to(&mut stream)?;
            }
            Packet {
                kind: PacketType::Data,
                payload: frame.encode(),
            }
            .write_to(&mut stream)?;
        }
    }

    /// Frame `f` as sent: the components asked for, the faults applied.
    fn frame(&self, f: usize, components: &[Component]) -> DataFrame {
        let mut frame = self.rec.frames[f].clone();
        let faults = &self.opts.faults;
        if let Some(r) = faults.restart_at
            && f >= r
        {
            let base = &self.rec.frames[r];
            frame.frame = frame.frame - base.frame + 1;
            frame.timestamp_us -= base.timestamp_us;
            // The plates' sample numbers restart at the same instant as the timestamps.
            if let Some(plates) = &mut frame.forces {
                for (p, q) in plates.iter_mut().zip(&self.rec.params.plates) {
                    let shift = (base.timestamp_us as f64 * 1e-6 * q.frequency_hz).round();
                    p.first_sample -= shift as i32;
                }
            }
        }
        if let Some(m) = &mut frame.markers {
            for (name, a, n) in &faults.vanish {
                if (*a..a + n).contains(&f)
                    && let Some(i) = self.rec.params.labels.iter().position(|l| l == name)
                {
                    m[i] = [f32::NAN; 3];
                }
            }
        }
        if !components.contains(&Component::ThreeD) {
            frame.markers = None;
        }
        if !components.contains(&Component::Force) {
            frame.forces = None;
        }
        frame
    }

    fn answer(
        &mut self,
        stream: &mut TcpStream,
        line: &str,
        version: &mut Option<Version>,
        streaming: &mut Option<(usize, Vec<Component>)>,
    ) -> io::Result<()> {
        let reply = |kind, text: &str| Packet::text(kind, text);
        let p = match Command::parse(line) {
            Err(e) => reply(PacketType::Error, &e.to_string()),
            Ok(Command::Version(v)) => {
                let supported = Version { major: 1, minor: 0 } <= v && v <= self.opts.max_version;
                if supported {
                    *version = Some(v);
                    reply(PacketType::Command, &version_set(v))
                } else {
                    reply(PacketType::Error, VERSION_NOT_SUPPORTED)
                }
            }
            Ok(Command::GetParameters(_)) => reply(
                PacketType::Xml,
                &self.rec.params.to_xml(version.unwrap_or(Version::DEFAULT)),
            ),
            Ok(Command::StreamFrames(rate, components)) => {
                let hz = self.rec.params.frequency_hz;
                let every = match rate {
                    FrameRate::AllFrames => 1,
                    FrameRate::FrequencyDivisor(n) => n as usize,
                    FrameRate::Frequency(n) => ((hz / f64::from(n)).round() as usize).max(1),
                };
                *streaming = Some((every, components));
                if self.ended || self.rec.frames.is_empty() {
                    reply(PacketType::NoMoreData, "")
                } else {
                    return Ok(());
                }
            }
            Ok(Command::StreamFramesStop) => {
                *streaming = None;
                return Ok(());
            }
            Ok(Command::QtmVersion) => reply(
                PacketType::Command,
                "QTM Version is 2.17 (footstrike-qtm-server)",
            ),
            Ok(Command::ByteOrder) => reply(PacketType::Command, "Byte order is little endian"),
            Ok(Command::GetState) => Packet {
                kind: PacketType::Event,
                payload: vec![if self.ended {
                    event::RT_FROM_FILE_STOPPED
                } else {
                    event::RT_FROM_FILE_STARTED
                }],
            },
        };
        let p = if p.kind == PacketType::NoMoreData {
            Packet {
                kind: p.kind,
                payload: Vec::new(),
            }
        } else {
            p
        };
        p.write_to(stream)
    }
}
