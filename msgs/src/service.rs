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
