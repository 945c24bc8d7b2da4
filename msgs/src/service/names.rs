//! Service names under a configurable prefix.

/// Default service prefix.
pub const DEFAULT_PREFIX: &str = "footstrike";

/// The bit of a client id that marks a client on another host: its result service is
/// `<prefix>/v2/remote/<client>` ([`ServiceNames::client_impact`]).
pub const REMOTE_CLIENT_BIT: u32 = 1 << 31;

/// The service names of one daemon: each wire version on services of its own, since iceoryx2
/// checks the payload type when a port opens a service.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceNames {
    /// Touchdown states, pipelines to daemon: `<prefix>/touchdown` (version 1).
    pub touchdown: String,
    /// Impact results, daemon to subscribers: `<prefix>/impact` (version 1).
    pub impact: String,
    /// Version-2 touchdown states: `<prefix>/v2/touchdown`.
    pub touchdown_v2: String,
    /// Version-2 impact results of touchdowns without a client id: `<prefix>/v2/impact`.
    pub impact_v2: String,
    /// Version-2 control requests, clients to daemon: `<prefix>/v2/control`.
    pub control: String,
}

impl ServiceNames {
    /// Names under `prefix` (trailing slashes ignored).
    pub fn new(prefix: &str) -> Self {
        let prefix = prefix.trim_end_matches('/');
        ServiceNames {
            touchdown: format!("{prefix}/touchdown"),
            impact: format!("{prefix}/impact"),
            touchdown_v2: format!("{prefix}/v2/touchdown"),
            impact_v2: format!("{prefix}/v2/impact"),
            control: format!("{prefix}/v2/control"),
        }
    }

    /// The result service of the version-2 client `client`, the id as 8 hexadecimal digits:
    /// `<prefix>/v2/impact/<client>` for a client on the daemon's host,
    /// `<prefix>/v2/remote/<client>` for one whose id has [`REMOTE_CLIENT_BIT`] set (a client
    /// on another host, behind the zenoh tunnel). Two subtrees so that a tunnel can bridge
    /// the remote clients' services and leave the local ones alone: each admits two nodes.
    pub fn client_impact(&self, client: u32) -> String {
        if client & REMOTE_CLIENT_BIT != 0 {
            format!("{}/v2/remote/{client:08x}", self.prefix())
        } else {
            format!("{}/{client:08x}", self.impact_v2)
        }
    }

    /// The prefix these names are under.
    pub fn prefix(&self) -> &str {
        self.control
            .strip_suffix("/v2/control")
            .unwrap_or(&self.control)
    }

    /// Every fixed name and the longest per-client one, the longest first:
    /// `<prefix>/v2/impact/<client>`, then the others.
    pub fn all(&self) -> [String; 6] {
        [
            self.client_impact(u32::MAX),
            self.touchdown_v2.clone(),
            self.control.clone(),
            self.impact_v2.clone(),
            self.touchdown.clone(),
            self.impact.clone(),
        ]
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
        assert_eq!(n.touchdown_v2, "lab3/v2/touchdown");
        assert_eq!(n.impact_v2, "lab3/v2/impact");
        assert_eq!(n.control, "lab3/v2/control");
        assert_eq!(n.client_impact(0xab), "lab3/v2/impact/000000ab");
        assert_eq!(n.client_impact(0x8000_00ab), "lab3/v2/remote/800000ab");
        assert_eq!(n.prefix(), "lab3");
        assert_eq!(
            n.client_impact(u32::MAX).len(),
            n.client_impact(1).len(),
            "both subtrees' names are equally long"
        );
        assert_eq!(ServiceNames::default().impact, "footstrike/impact");
        let longest = n.all().iter().map(|s| s.len()).max();
        assert_eq!(longest, Some(n.all()[0].len()));
    }
}
