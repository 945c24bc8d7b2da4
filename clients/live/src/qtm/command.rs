//! The commands of the QTM RT protocol that footstrike speaks, as text (case-insensitive
//! words separated by spaces): `Version 1.24`, `GetParameters General 3D Force`,
//! `StreamFrames AllFrames 3D Force` (or `Frequency:N`, `FrequencyDivisor:N`),
//! `StreamFrames Stop`, `QTMVersion`, `ByteOrder`, `GetState`.

use std::fmt;

/// A protocol version `major.minor` (`1.24`: minor 24).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Version {
    /// Major version (1).
    pub major: u32,
    /// Minor version.
    pub minor: u32,
}

impl Version {
    /// The version footstrike asks for: the one the qtm-rt Python SDK uses by default.
    pub const DEFAULT: Version = Version {
        major: 1,
        minor: 24,
    };

    /// Parses `1.24`.
    pub fn parse(s: &str) -> Option<Version> {
        let (a, b) = s.trim().split_once('.')?;
        Some(Version {
            major: a.parse().ok()?,
            minor: b.parse().ok()?,
        })
    }
}

impl fmt::Display for Version {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.major, self.minor)
    }
}

/// Which frames a stream carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrameRate {
    /// Every frame.
    AllFrames,
    /// About this many frames per second.
    Frequency(u32),
    /// Every n-th frame.
    FrequencyDivisor(u32),
}

/// A data component a stream can carry (those footstrike uses).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    /// Labelled 3D markers.
    ThreeD,
    /// Force plates.
    Force,
}

impl Component {
    /// The component type in a data packet.
    pub fn type_id(self) -> u32 {
        match self {
            Component::ThreeD => 1,
            Component::Force => 4,
        }
    }

    fn word(self) -> &'static str {
        match self {
            Component::ThreeD => "3D",
            Component::Force => "Force",
        }
    }
}

/// One command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Command {
    /// Select the protocol version.
    Version(Version),
    /// Ask for the parameters of these groups (`General`, `3D`, `Force`, `All`, ...), as XML.
    GetParameters(Vec<String>),
    /// Start streaming frames with these components.
    StreamFrames(FrameRate, Vec<Component>),
    /// Stop streaming.
    StreamFramesStop,
    /// Ask for QTM's version.
    QtmVersion,
    /// Ask for the byte order.
    ByteOrder,
    /// Ask for the last event (answered with an event packet).
    GetState,
}

/// Why a command line is not one footstrike understands.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CommandError {
    /// An empty command.
    #[error("empty command")]
    Empty,
    /// A command word that is not known.
    #[error("command {0:?} is not supported")]
    Unknown(String),
    /// A command with an argument it does not take.
    #[error("{command}: cannot read {argument:?}")]
    Argument {
        /// The command.
        command: &'static str,
        /// The argument.
        argument: String,
    },
}

impl Command {
    /// Reads a command line.
    pub fn parse(line: &str) -> Result<Command, CommandError> {
        let words: Vec<&str> = line.split_whitespace().collect();
        let Some(first) = words.first() else {
            return Err(CommandError::Empty);
        };
        let arg = |command: &'static str, a: &str| CommandError::Argument {
            command,
            argument: a.to_owned(),
        };
        match first.to_ascii_lowercase().as_str() {
            "version" => {
                let a = words.get(1).copied().unwrap_or("");
                Version::parse(a)
                    .map(Command::Version)
                    .ok_or_else(|| arg("Version", a))
            }
            "getparameters" => Ok(Command::GetParameters(
                words[1..].iter().map(|w| group_name(w)).collect(),
            )),
            "streamframes" => {
                let rate = words.get(1).copied().unwrap_or("");
                let lower = rate.to_ascii_lowercase();
                if lower == "stop" {
                    return Ok(Command::StreamFramesStop);
                }
                let number = |s: &str| s.parse::<u32>().ok().filter(|&n| n > 0);
                let rate = if lower == "allframes" {
                    FrameRate::AllFrames
                } else if let Some(n) = lower.strip_prefix("frequencydivisor:") {
                    FrameRate::FrequencyDivisor(number(n).ok_or_else(|| arg("StreamFrames", rate))?)
                } else if let Some(n) = lower.strip_prefix("frequency:") {
                    FrameRate::Frequency(number(n).ok_or_else(|| arg("StreamFrames", rate))?)
                } else {
                    return Err(arg("StreamFrames", rate));
                };
                let mut components = Vec::new();
                for w in &words[2..] {
                    components.push(match w.to_ascii_lowercase().as_str() {
                        "3d" => Component::ThreeD,
                        "force" => Component::Force,
                        _ => return Err(arg("StreamFrames", w)),
                    });
                }
                Ok(Command::StreamFrames(rate, components))
            }
            "qtmversion" => Ok(Command::QtmVersion),
            "byteorder" => Ok(Command::ByteOrder),
            "getstate" => Ok(Command::GetState),
            _ => Err(CommandError::Unknown(first.to_string())),
        }
    }
}

/// A parameter group's name as QTM spells it (`3d` reads as `3D`); a group footstrike does
/// not know is kept as written.
fn group_name(w: &str) -> String {
    const GROUPS: [&str; 12] = [
        "All",
        "General",
        "3D",
        "6D",
        "Analog",
        "Force",
        "Image",
        "GazeVector",
        "EyeTracker",
        "Skeleton",
        "Calibration",
        "Timecode",
    ];
    GROUPS
        .iter()
        .find(|g| g.eq_ignore_ascii_case(w))
        .map_or_else(|| w.to_owned(), |g| (*g).to_owned())
}

impl fmt::Display for Command {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Command::Version(v) => write!(f, "Version {v}"),
            Command::GetParameters(groups) => write!(f, "GetParameters {}", groups.join(" ")),
            Command::StreamFrames(rate, components) => {
                let rate = match rate {
                    FrameRate::AllFrames => "AllFrames".to_string(),
                    FrameRate::Frequency(n) => format!("Frequency:{n}"),
                    FrameRate::FrequencyDivisor(n) => format!("FrequencyDivisor:{n}"),
                };
                let c: Vec<&str> = components.iter().map(|c| c.word()).collect();
                write!(f, "StreamFrames {rate} {}", c.join(" "))
            }
            Command::StreamFramesStop => write!(f, "StreamFrames Stop"),
            Command::QtmVersion => write!(f, "QTMVersion"),
            Command::ByteOrder => write!(f, "ByteOrder"),
            Command::GetState => write!(f, "GetState"),
        }
    }
}

/// What QTM sends on a new connection.
pub const WELCOME: &str = "QTM RT Interface connected";

/// QTM's answer to a `Version` it accepts.
pub fn version_set(v: Version) -> String {
    format!("Version set to {v}")
}

/// QTM's error text for a `Version` it does not support.
pub const VERSION_NOT_SUPPORTED: &str = "Version NOT supported";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_read_as_written_any_case() {
        for c in [
            Command::Version(Version::DEFAULT),
            Command::GetParameters(vec!["General".into(), "3D".into(), "Force".into()]),
            Command::StreamFrames(
                FrameRate::AllFrames,
                vec![Component::ThreeD, Component::Force],
            ),
            Command::StreamFrames(FrameRate::Frequency(50), vec![Component::ThreeD]),
            Command::StreamFrames(FrameRate::FrequencyDivisor(3), vec![Component::Force]),
            Command::StreamFramesStop,
        ] {
            assert_eq!(Command::parse(&c.to_string()), Ok(c.clone()), "{c}");
            assert_eq!(
                Command::parse(&c.to_string().to_lowercase()),
                Ok(c.clone()),
                "{c}"
            );
        }
        assert_eq!(
            Command::parse("streamframes allframes 3d force"),
            Ok(Command::StreamFrames(
                FrameRate::AllFrames,
                vec![Component::ThreeD, Component::Force]
            ))
        );
        assert!(matches!(
            Command::parse("StreamFrames Frequency:0 3D"),
            Err(CommandError::Argument { .. })
        ));
        assert!(matches!(
            Command::parse("Version x"),
            Err(CommandError::Argument { .. })
        ));
        assert_eq!(Command::parse("  "), Err(CommandError::Empty));
        assert!(matches!(
            Command::parse("Fly"),
            Err(CommandError::Unknown(_))
        ));
    }
}
