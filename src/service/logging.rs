//! The daemon's logs: `tracing`, human-readable or JSON lines on stderr, and iceoryx2's own
//! log messages routed into the same subscriber. Colours only when stderr is a terminal and
//! `NO_COLOR` is unset.
//!
//! The level comes from `RUST_LOG` (an `EnvFilter`, e.g. `RUST_LOG=debug` or
//! `RUST_LOG=info,iceoryx2_bb_loggers=warn`), default `info`. iceoryx2 is built with its
//! `tracing` logger backend, which emits every iceoryx2 message as a `tracing` event with target
//! `iceoryx2_bb_loggers::tracing` (the iceoryx2 origin in the field `origin`); iceoryx2's own
//! level is set to the most verbose level the filter lets through, so the filter decides.

use std::io::IsTerminal;
use std::str::FromStr;

use iceoryx2::prelude::{LogLevel, set_log_level};
use tracing::level_filters::LevelFilter;
use tracing_subscriber::EnvFilter;

/// Output format of the logs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LogFormat {
    /// One readable line per event.
    #[default]
    Human,
    /// One JSON object per event (`timestamp`, `level`, `fields`, `target`).
    Json,
}

impl FromStr for LogFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "human" => Ok(LogFormat::Human),
            "json" => Ok(LogFormat::Json),
            other => Err(format!("unknown log format \"{other}\" (human or json)")),
        }
    }
}

/// Installs the global `tracing` subscriber (stderr, level from `RUST_LOG`, default info) and
/// aligns iceoryx2's log level with it. Fails if `RUST_LOG` does not parse or a global
/// subscriber is already set.
pub fn init(format: LogFormat) -> Result<(), String> {
    let filter = match std::env::var(EnvFilter::DEFAULT_ENV) {
        Ok(v) if !v.trim().is_empty() => EnvFilter::builder()
            .parse(&v)
            .map_err(|e| format!("RUST_LOG=\"{v}\" is not a valid log filter: {e}"))?,
        _ => EnvFilter::new("info"),
    };
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none())
        .with_writer(std::io::stderr);
    let installed = match format {
        LogFormat::Human => builder.try_init(),
        LogFormat::Json => builder.json().try_init(),
    };
    installed.map_err(|e| format!("cannot install the log subscriber: {e}"))?;
    set_log_level(iceoryx2_level(LevelFilter::current()));
    Ok(())
}

/// iceoryx2's level for a `tracing` maximum level (`OFF` keeps only iceoryx2's fatal errors).
pub fn iceoryx2_level(max: LevelFilter) -> LogLevel {
    match max {
        LevelFilter::TRACE => LogLevel::Trace,
        LevelFilter::DEBUG => LogLevel::Debug,
        LevelFilter::INFO => LogLevel::Info,
        LevelFilter::WARN => LogLevel::Warn,
        LevelFilter::ERROR => LogLevel::Error,
        _ => LogLevel::Fatal,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_parse_and_levels_map() {
        assert_eq!("json".parse::<LogFormat>(), Ok(LogFormat::Json));
        assert_eq!("human".parse::<LogFormat>(), Ok(LogFormat::Human));
        assert!("xml".parse::<LogFormat>().is_err());
        assert_eq!(iceoryx2_level(LevelFilter::DEBUG), LogLevel::Debug);
        assert_eq!(iceoryx2_level(LevelFilter::WARN), LogLevel::Warn);
        assert_eq!(iceoryx2_level(LevelFilter::OFF), LogLevel::Fatal);
    }
}
