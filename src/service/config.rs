//! The daemon's configuration: defaults, the optional TOML file and its validation.
//!
//! Every key is optional; with no file the daemon serves the default prefix (`footstrike`)
//! with the body of Table 1 as set 0. The keys (see `deploy/footstrike.toml`):
//!
//! | key | type | default | meaning |
//! |---|---|---|---|
//! | `prefix` | string | `"footstrike"` | service prefix: `<prefix>/touchdown`, `<prefix>/impact` |
//! | `stats_interval_s` | seconds | 10 | period of the stats log line |
//! | `cleanup_interval_s` | seconds | 5 | period of the dead-node cleanup |
//! | `spin_us` | microseconds | 0 | busy-poll this long for the next touchdown before sleeping |
//! | `slow_subscriber_timeout_ms` | milliseconds | 100 | how long a result waits for a full subscriber before it is dropped for that subscriber |
//! | `[touchdown]`, `[impact]` | tables | [`ServiceLimits::TOUCHDOWN`], [`ServiceLimits::IMPACT`] | `max_publishers`, `max_subscribers`, `subscriber_buffer`, `max_nodes`, `subscriber_max_borrowed` |
//! | `[body.<id>]` | tables | `[body.0]` = Table 1 | body-parameter set `<id>` (below `2^31`: the ids from there on are clients' registered sets): any of the 13 parameters of Table 1 (missing ones keep Table 1), plus an optional `name` |
//! | `[clients]` | table | [`ClientLimits::DEFAULT`] | `max_clients` (version-2 clients with a result service of their own), `max_bodies` (registered body sets per client) |
//!
//! Unknown keys, wrong types and non-physical values are errors naming the key.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use footstrike_msgs::service::{DEFAULT_PREFIX, ServiceLimits};
use footstrike_msgs::{PING_BODY_ID, REGISTERED_BODY_IDS, ServiceNames};
use serde::Deserialize;

use super::bodies::BodySets;
use crate::model::{Body, BodyParameters, ParameterError};

/// A configuration that cannot be used. Every variant names the offending key.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid TOML, has an unknown key or a value of the wrong type.
    #[error("config{}: {message}", in_file(.path))]
    Toml {
        /// The file, when read from one.
        path: Option<PathBuf>,
        /// The parser's message (names the key and the line).
        message: String,
    },
    /// A value is out of its range.
    #[error("config key `{key}`: {message}")]
    Invalid {
        /// The key, dotted (`touchdown.subscriber_buffer`).
        key: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// A body-parameter set is not a physical body.
    #[error("config key `{key}`: {source}")]
    Body {
        /// The key of the set (`body.7`).
        key: String,
        /// What the model says is wrong.
        source: ParameterError,
    },
}

fn in_file(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => format!(" file {}", p.display()),
        None => String::new(),
    }
}

/// How many version-2 clients the daemon serves on results services of their own, and how
/// many body sets each may register. Beyond either, the daemon refuses with
/// `TooManyClients` or `TooManyBodies` (counted in the stats, logged).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClientLimits {
    /// Clients at once (a client beyond is answered `TooManyClients`). The touchdown
    /// service's `max_publishers` bounds the pipelines of both versions as well.
    pub max_clients: usize,
    /// Registered body sets per client.
    pub max_bodies: usize,
}

impl ClientLimits {
    /// 16 clients (the touchdown service's default `max_publishers`), 16 bodies each.
    pub const DEFAULT: ClientLimits = ClientLimits {
        max_clients: 16,
        max_bodies: 16,
    };
}

impl Default for ClientLimits {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Everything the daemon needs to run, validated.
#[derive(Debug, Clone)]
pub struct DaemonConfig {
    /// Service prefix.
    pub prefix: String,
    /// Body-parameter sets by id; id 0 is the default.
    pub bodies: BodySets,
    /// QoS of `<prefix>/touchdown` (and its event service).
    pub touchdown_limits: ServiceLimits,
    /// QoS of `<prefix>/impact` (and its event service).
    pub impact_limits: ServiceLimits,
    /// Period of the stats log.
    pub stats_interval: Duration,
    /// Period of the dead-node cleanup.
    pub cleanup_interval: Duration,
    /// Busy-poll for the next touchdown this long after each batch before sleeping on the
    /// WaitSet. Zero (the default) sleeps at once.
    pub spin: Duration,
    /// How long publishing a result waits for a subscriber whose buffer is full before the
    /// result is dropped for that subscriber (counted and logged).
    pub slow_subscriber_timeout: Duration,
    /// Whether SIGINT and SIGTERM stop the daemon (the binary: yes; an in-process daemon in a
    /// test or bench: usually no, it is stopped through its handle).
    pub handle_signals: bool,
    /// Clients and their registered bodies.
    pub client_limits: ClientLimits,
}

impl Default for DaemonConfig {
    fn default() -> Self {
        DaemonConfig {
            prefix: DEFAULT_PREFIX.to_string(),
            bodies: BodySets::default(),
            touchdown_limits: ServiceLimits::TOUCHDOWN,
            impact_limits: ServiceLimits::IMPACT,
            stats_interval: Duration::from_secs(10),
            cleanup_interval: Duration::from_secs(5),
            spin: Duration::ZERO,
            slow_subscriber_timeout: Duration::from_millis(100),
            handle_signals: false,
            client_limits: ClientLimits::DEFAULT,
        }
    }
}

impl DaemonConfig {
    /// The defaults under another prefix.
    pub fn with_prefix(prefix: &str) -> Self {
        DaemonConfig {
            prefix: prefix.to_string(),
            ..DaemonConfig::default()
        }
    }

    /// The service names under [`DaemonConfig::prefix`].
    pub fn service_names(&self) -> ServiceNames {
        ServiceNames::new(&self.prefix)
    }

    /// Reads and validates a TOML file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text).map_err(|e| match e {
            ConfigError::Toml { message, .. } => ConfigError::Toml {
                path: Some(path.to_path_buf()),
                message,
            },
            e => e,
        })
    }

    /// Parses and validates a TOML document; keys not given keep their defaults.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        Self::parse(text)
    }

    fn parse(text: &str) -> Result<Self, ConfigError> {
        let raw: RawConfig = toml::from_str(text).map_err(|e| ConfigError::Toml {
            path: None,
            message: e.to_string().trim_end().to_string(),
        })?;
        let mut config = DaemonConfig::default();
        if let Some(prefix) = raw.prefix {
            config.prefix = validate_prefix(&prefix).map_err(|message| ConfigError::Invalid {
                key: "prefix".into(),
                message,
            })?;
        }
        if let Some(s) = raw.stats_interval_s {
            config.stats_interval = seconds("stats_interval_s", s)?;
        }
        if let Some(s) = raw.cleanup_interval_s {
            config.cleanup_interval = seconds("cleanup_interval_s", s)?;
        }
        if let Some(us) = raw.spin_us {
            if us > 1_000_000 {
                return Err(ConfigError::Invalid {
                    key: "spin_us".into(),
                    message: format!("{us} us is more than the 1 000 000 us allowed"),
                });
            }
            config.spin = Duration::from_micros(us);
        }
        if let Some(ms) = raw.slow_subscriber_timeout_ms {
            config.slow_subscriber_timeout = Duration::from_millis(ms);
        }
        if let Some(l) = raw.touchdown {
            config.touchdown_limits = l.apply("touchdown", ServiceLimits::TOUCHDOWN)?;
        }
        if let Some(l) = raw.impact {
            config.impact_limits = l.apply("impact", ServiceLimits::IMPACT)?;
        }
        if let Some(c) = raw.clients {
            for (name, value, slot) in [
                (
                    "max_clients",
                    c.max_clients,
                    &mut config.client_limits.max_clients,
                ),
                (
                    "max_bodies",
                    c.max_bodies,
                    &mut config.client_limits.max_bodies,
                ),
            ] {
                if let Some(v) = value {
                    if v == 0 || v > 1024 {
                        return Err(ConfigError::Invalid {
                            key: format!("clients.{name}"),
                            message: format!("{v} must be between 1 and 1024"),
                        });
                    }
                    *slot = v;
                }
            }
        }
        let mut bodies = BodySets::default();
        for (id_text, mut table) in raw.body.unwrap_or_default() {
            let key = format!("body.{id_text}");
            let id: u32 = id_text.parse().map_err(|_| ConfigError::Invalid {
                key: key.clone(),
                message: format!(
                    "the set id must be an integer 0..{}, found \"{id_text}\"",
                    PING_BODY_ID - 1
                ),
            })?;
            if id == PING_BODY_ID {
                return Err(ConfigError::Invalid {
                    key,
                    message: format!("id {PING_BODY_ID} is reserved for the readiness probe"),
                });
            }
            if REGISTERED_BODY_IDS.contains(&id) {
                return Err(ConfigError::Invalid {
                    key,
                    message: format!(
                        "ids from {} on are for the bodies clients register; configured sets \
                         take ids below",
                        REGISTERED_BODY_IDS.start
                    ),
                });
            }
            let name = match table.remove("name") {
                None => None,
                Some(toml::Value::String(s)) => Some(s),
                Some(v) => {
                    return Err(ConfigError::Invalid {
                        key: format!("{key}.name"),
                        message: format!("expected a string, found {}", v.type_str()),
                    });
                }
            };
            let params: BodyParameters =
                toml::Value::Table(table)
                    .try_into()
                    .map_err(|e: toml::de::Error| ConfigError::Body {
                        key: key.clone(),
                        source: ParameterError::Toml(e.message().to_string()),
                    })?;
            let body = Body::new(params).map_err(|source| ConfigError::Body { key, source })?;
            bodies.insert(id, body, name);
        }
        config.bodies = bodies;
        Ok(config)
    }
}

/// Checks a service prefix: non-empty, no whitespace, and short enough that the longest
/// service name (`<prefix>/v2/impact/<client>`) fits iceoryx2's limit.
pub fn validate_prefix(prefix: &str) -> Result<String, String> {
    let trimmed = prefix.trim_end_matches('/');
    if trimmed.is_empty() {
        return Err("the prefix must not be empty".into());
    }
    if trimmed.chars().any(char::is_whitespace) {
        return Err(format!(
            "the prefix \"{prefix}\" must not contain whitespace"
        ));
    }
    let names = ServiceNames::new(trimmed);
    let longest = &names.all()[0];
    if let Err(e) = iceoryx2::prelude::ServiceName::new(longest) {
        return Err(format!(
            "\"{longest}\" is not a valid iceoryx2 service name ({e:?}; at most {} bytes)",
            iceoryx2::prelude::ServiceName::max_len()
        ));
    }
    Ok(trimmed.to_string())
}

fn seconds(key: &str, s: f64) -> Result<Duration, ConfigError> {
    if !s.is_finite() || s <= 0.0 || s > 86_400.0 {
        return Err(ConfigError::Invalid {
            key: key.into(),
            message: format!("{s} must be a number of seconds in (0, 86400]"),
        });
    }
    Ok(Duration::from_secs_f64(s))
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawConfig {
    prefix: Option<String>,
    stats_interval_s: Option<f64>,
    cleanup_interval_s: Option<f64>,
    spin_us: Option<u64>,
    slow_subscriber_timeout_ms: Option<u64>,
    touchdown: Option<RawLimits>,
    impact: Option<RawLimits>,
    body: Option<BTreeMap<String, toml::Table>>,
    clients: Option<RawClientLimits>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawClientLimits {
    max_clients: Option<usize>,
    max_bodies: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    max_publishers: Option<usize>,
    max_subscribers: Option<usize>,
    subscriber_buffer: Option<usize>,
    max_nodes: Option<usize>,
    subscriber_max_borrowed: Option<usize>,
}

impl RawLimits {
    fn apply(self, table: &str, mut limits: ServiceLimits) -> Result<ServiceLimits, ConfigError> {
        for (name, value, slot) in [
            (
                "max_publishers",
                self.max_publishers,
                &mut limits.max_publishers,
            ),
            (
                "max_subscribers",
                self.max_subscribers,
                &mut limits.max_subscribers,
            ),
            (
                "subscriber_buffer",
                self.subscriber_buffer,
                &mut limits.subscriber_buffer,
            ),
            ("max_nodes", self.max_nodes, &mut limits.max_nodes),
            (
                "subscriber_max_borrowed",
                self.subscriber_max_borrowed,
                &mut limits.subscriber_max_borrowed,
            ),
        ] {
            if let Some(v) = value {
                if v == 0 || v > 1 << 20 {
                    return Err(ConfigError::Invalid {
                        key: format!("{table}.{name}"),
                        message: format!("{v} must be between 1 and {}", 1 << 20),
                    });
                }
                *slot = v;
            }
        }
        Ok(limits)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_config_is_the_defaults() {
        let c = DaemonConfig::from_toml_str("").unwrap();
        assert_eq!(c.prefix, "footstrike");
        assert_eq!(c.touchdown_limits, ServiceLimits::TOUCHDOWN);
        assert_eq!(c.impact_limits, ServiceLimits::IMPACT);
        assert_eq!(c.bodies.get(0), Some(&Body::table_1()));
        assert_eq!(c.bodies.get(1), None);
    }

    #[test]
    fn keys_override_defaults() {
        let c = DaemonConfig::from_toml_str(
            "prefix = \"lab/\"\nspin_us = 20\nstats_interval_s = 0.5\n\
             [touchdown]\nsubscriber_max_borrowed = 4\n\
             [impact]\nsubscriber_buffer = 64\n\
             [body.0]\nm_b = 60.0\n[body.7]\nname = \"subject 7\"\nl_t = 0.45\n",
        )
        .unwrap();
        assert_eq!(c.prefix, "lab");
        assert_eq!(c.spin, Duration::from_micros(20));
        assert_eq!(c.stats_interval, Duration::from_millis(500));
        assert_eq!(c.impact_limits.subscriber_buffer, 64);
        assert_eq!(c.touchdown_limits.subscriber_max_borrowed, 4);
        assert_eq!(
            c.touchdown_limits.max_publishers,
            ServiceLimits::TOUCHDOWN.max_publishers
        );
        assert_eq!(
            c.impact_limits.max_subscribers,
            ServiceLimits::IMPACT.max_subscribers
        );
        assert_eq!(c.bodies.get(0).unwrap().params().m_b, 60.0);
        assert_eq!(
            c.bodies.get(0).unwrap().params().m_t,
            BodyParameters::TABLE_1.m_t
        );
        assert_eq!(c.bodies.get(7).unwrap().params().l_t, 0.45);
        assert_eq!(c.bodies.name(7), Some("subject 7"));
        assert_eq!(c.client_limits, ClientLimits::DEFAULT);
        let c =
            DaemonConfig::from_toml_str("[clients]\nmax_clients = 3\nmax_bodies = 2\n").unwrap();
        assert_eq!(
            c.client_limits,
            ClientLimits {
                max_clients: 3,
                max_bodies: 2
            }
        );
    }

    fn err(text: &str) -> String {
        DaemonConfig::from_toml_str(text).unwrap_err().to_string()
    }

    #[test]
    fn bad_config_names_the_key() {
        assert!(err("stats_intervl_s = 3").contains("stats_intervl_s"));
        assert!(err("stats_interval_s = -1").contains("`stats_interval_s`"));
        assert!(
            err("[touchdown]\nsubscriber_buffer = 0").contains("`touchdown.subscriber_buffer`")
        );
        assert!(err("[impact]\nbuffer = 3").contains("buffer"));
        let e = err("[body.3]\nm_b = -1.0");
        assert!(e.contains("`body.3`") && e.contains("m_b"), "{e}");
        let e = err("[body.3]\nd_t = 0.5");
        assert!(e.contains("`body.3`") && e.contains("d_t"), "{e}");
        let e = err("[body.3]\nmass = 1.0");
        assert!(e.contains("`body.3`") && e.contains("mass"), "{e}");
        assert!(err("[body.x]\nm_b = 1.0").contains("`body.x`"));
        assert!(err("[body.4294967295]\nm_b = 70.0").contains("reserved"));
        assert!(err("[body.2147483648]\nm_b = 70.0").contains("register"));
        assert!(err("[clients]\nmax_bodies = 0").contains("`clients.max_bodies`"));
        assert!(err("[clients]\nmax_client = 3").contains("max_client"));
        assert!(err("prefix = \"a b\"").contains("`prefix`"));
        assert!(err("prefix = \"\"").contains("`prefix`"));
        assert!(err("spin_us = \"fast\"").contains("spin_us"));
    }
}
