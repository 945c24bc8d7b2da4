//! Service names under a configurable prefix.
//!
//! | service | pattern | payload |
//! |---|---|---|
//! | `<prefix>/touchdown` | publish-subscribe | [`TouchdownState`](crate::TouchdownState) |
//! | `<prefix>/touchdown` | event | "a touchdown was published" |
//! | `<prefix>/impact` | publish-subscribe | [`ImpactResult`](crate::ImpactResult) |
//! | `<prefix>/impact` | event | "a result was published" |
//!
//! iceoryx2 keeps publish-subscribe and event services apart by messaging pattern, so each
//! pub/sub service and its wake-up event share one name.

/// Default service prefix.
pub const DEFAULT_PREFIX: &str = "footstrike";

/// The service names of one daemon.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    /// Touchdown states, pipelines to daemon.
    pub touchdown: String,
    /// Impact results, daemon to subscribers.
    pub impact: String,
}

impl ServiceNames {
    /// Names under `prefix` (trailing slashes ignored).
    pub fn new(prefix: &str) -> Self {
        let prefix = prefix.trim_end_matches('/');
        ServiceNames {
            touchdown: format!("{prefix}/touchdown"),
            impact: format!("{prefix}/impact"),
        }
    }
}

impl Default for ServiceNames {
    fn default() -> Self {
        ServiceNames::new(DEFAULT_PREFIX)
    }
}

/// Quality-of-service settings of one pub/sub service. iceoryx2 checks them when a port opens
/// a service, so daemon and clients take them from here. Plain numbers: no iceoryx2 calls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServiceLimits {
    /// Maximum number of publishers at once.
    pub max_publishers: usize,
    /// Maximum number of subscribers at once.
    pub max_subscribers: usize,
    /// Samples each subscriber buffers before the publisher sees it as full.
    pub subscriber_buffer: usize,
    /// Maximum number of nodes that may open the service.
    pub max_nodes: usize,
}

impl ServiceLimits {
    /// `<prefix>/touchdown`: many pipelines publish, the daemon subscribes. Safe overflow is
    /// off and publishers block when the daemon's buffer is full: backpressure, not loss.
    pub const TOUCHDOWN: ServiceLimits = ServiceLimits {
        max_publishers: 16,
        max_subscribers: 4,
        subscriber_buffer: 1024,
        max_nodes: 32,
    };
    /// `<prefix>/impact`: the daemon publishes, any number of clients subscribe.
    pub const IMPACT: ServiceLimits = ServiceLimits {
        max_publishers: 2,
        max_subscribers: 16,
        subscriber_buffer: 1024,
        max_nodes: 32,
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_under_prefix() {
        let n = ServiceNames::new("lab3/");
        assert_eq!(n.touchdown, "lab3/touchdown");
        assert_eq!(n.impact, "lab3/impact");
        assert_eq!(ServiceNames::default().impact, "footstrike/impact");
    }
}
