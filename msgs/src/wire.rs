//! The wire versions as types: [`Wire`] with [`V1`] and [`V2`], and the header fields every
//! message has whatever its version ([`TouchdownMessage`], [`ResultMessage`]).
//!
//! A receiver or sender that works the same on both versions (the daemon's loop, the client
//! library) is written once, generic over [`Wire`]; what differs between the versions is the
//! payload types and the service names.

use std::fmt::Debug;
use std::hash::Hash;

use iceoryx2::prelude::ZeroCopySend;

use crate::result::{ImpactResult, StatusCode};
use crate::service::ServiceNames;
use crate::service::probe;
use crate::touchdown::{SourceId, TouchdownState};
use crate::v2::{ImpactResultV2, SCHEMA_VERSION_V2, TouchdownStateV2};

/// What every touchdown message has: its identity, its body and its version; and the
/// readiness probe of its version.
pub trait TouchdownMessage: Copy + Debug + PartialEq + Send + ZeroCopySend + 'static {
    /// The answer to this message.
    type Result: ResultMessage;
    /// The schema version of this layout.
    const VERSION: u32;

    /// The `version` field (what the sender wrote).
    fn version(&self) -> u32;
    /// The `body_id` field.
    fn body_id(&self) -> u32;
    /// The `source` field.
    fn source(&self) -> SourceId;
    /// The `sequence` field.
    fn sequence(&self) -> u64;
    /// Sets `source` and `sequence`.
    fn set_ticket(&mut self, source: SourceId, sequence: u64);
    /// The sender's client id (version 2, [`TouchdownStateV2::client`]); 0 for none and
    /// always for version 1, which has no client ids.
    fn client(&self) -> u32;
    /// Sets the client id; version 1 has none and ignores it.
    fn set_client(&mut self, client: u32);
    /// A readiness probe of `source` with `sequence` and `nonce` (echoed in the answer's
    /// `capture_time_ns`): `body_id` = [`PING_BODY_ID`](crate::PING_BODY_ID), this version.
    fn probe(source: SourceId, sequence: u64, nonce: u64) -> Self;
    /// Whether this is a probe of this version, answered with [`StatusCode::Pong`].
    fn is_probe(&self) -> bool;
    /// The answer to the probe `self`, computed at `compute_time_ns`.
    fn pong(&self, compute_time_ns: u64) -> Self::Result;
}

/// What every result message has: its status and the identity of the touchdown it answers.
pub trait ResultMessage: Copy + Debug + PartialEq + Send + ZeroCopySend + 'static {
    /// The schema version of this layout.
    const VERSION: u32;

    /// The `status` field ([`StatusCode`] as `u32`).
    fn status(&self) -> u32;
    /// The `source` field, copied from the touchdown.
    fn source(&self) -> SourceId;
    /// The `sequence` field, copied from the touchdown.
    fn sequence(&self) -> u64;
    /// The `capture_time_ns` field, copied from the touchdown (a probe's nonce).
    fn capture_time_ns(&self) -> u64;
    /// The `error_index` field.
    fn error_index(&self) -> u32;
    /// The `error_value` field.
    fn error_value(&self) -> f64;
    /// The `body_id` field.
    fn body_id(&self) -> u32;
    /// The instance of the daemon that answered on a client's own result service
    /// ([`ImpactResultV2::daemon`]); 0 on a shared one and always for version 1.
    fn daemon(&self) -> u32;

    /// The status, or `None` when the code is unknown to this version.
    fn status_code(&self) -> Option<StatusCode> {
        StatusCode::from_u32(self.status())
    }
}

/// One version of the wire: its payloads and its services.
pub trait Wire: Copy + Debug + Default + PartialEq + Eq + Hash + Send + Sync + 'static {
    /// The schema version.
    const VERSION: u32;
    /// Touchdowns in.
    type Touchdown: TouchdownMessage<Result = Self::Result>;
    /// Results out.
    type Result: ResultMessage;

    /// The touchdown service of this version among `names`.
    fn touchdown_service(names: &ServiceNames) -> &str;
    /// The result service of this version among `names` (version 2: of touchdowns without a
    /// client id).
    fn impact_service(names: &ServiceNames) -> &str;
    /// Whether a client of this version has a result service of its own
    /// ([`ServiceNames::client_impact`]) and a control service: version 2 only.
    const PER_CLIENT: bool;
}

/// Version 1: [`TouchdownState`] on `<prefix>/touchdown`, [`ImpactResult`] on
/// `<prefix>/impact`; the paper's model only.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct V1;

/// Version 2: [`TouchdownStateV2`] on `<prefix>/v2/touchdown`, [`ImpactResultV2`] on
/// `<prefix>/v2/impact`; the model options in, the variants' outputs out.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct V2;

impl Wire for V1 {
    const VERSION: u32 = crate::SCHEMA_VERSION;
    type Touchdown = TouchdownState;
    type Result = ImpactResult;

    fn touchdown_service(names: &ServiceNames) -> &str {
        &names.touchdown
    }

    fn impact_service(names: &ServiceNames) -> &str {
        &names.impact
    }

    const PER_CLIENT: bool = false;
}

impl Wire for V2 {
    const VERSION: u32 = SCHEMA_VERSION_V2;
    type Touchdown = TouchdownStateV2;
    type Result = ImpactResultV2;

    fn touchdown_service(names: &ServiceNames) -> &str {
        &names.touchdown_v2
    }

    fn impact_service(names: &ServiceNames) -> &str {
        &names.impact_v2
    }

    const PER_CLIENT: bool = true;
}

macro_rules! touchdown_header {
    () => {
        fn version(&self) -> u32 {
            self.version
        }

        fn body_id(&self) -> u32 {
            self.body_id
        }

        fn source(&self) -> SourceId {
            self.source
        }

        fn sequence(&self) -> u64 {
            self.sequence
        }

        fn set_ticket(&mut self, source: SourceId, sequence: u64) {
            self.source = source;
            self.sequence = sequence;
        }
    };
}

macro_rules! result_header {
    () => {
        fn status(&self) -> u32 {
            self.status
        }

        fn source(&self) -> SourceId {
            self.source
        }

        fn sequence(&self) -> u64 {
            self.sequence
        }

        fn capture_time_ns(&self) -> u64 {
            self.capture_time_ns
        }

        fn error_index(&self) -> u32 {
            self.error_index
        }

        fn error_value(&self) -> f64 {
            self.error_value
        }

        fn body_id(&self) -> u32 {
            self.body_id
        }
    };
}

impl TouchdownMessage for TouchdownState {
    type Result = ImpactResult;
    const VERSION: u32 = crate::SCHEMA_VERSION;
    touchdown_header!();

    fn client(&self) -> u32 {
        0
    }

    fn set_client(&mut self, _client: u32) {}

    fn probe(source: SourceId, sequence: u64, nonce: u64) -> Self {
        probe::probe(source, sequence, nonce)
    }

    fn is_probe(&self) -> bool {
        probe::is_probe(self)
    }

    fn pong(&self, compute_time_ns: u64) -> ImpactResult {
        probe::pong(self, compute_time_ns)
    }
}

impl TouchdownMessage for TouchdownStateV2 {
    type Result = ImpactResultV2;
    const VERSION: u32 = SCHEMA_VERSION_V2;
    touchdown_header!();

    fn client(&self) -> u32 {
        self.options.client
    }

    fn set_client(&mut self, client: u32) {
        self.options.client = client;
    }

    fn probe(source: SourceId, sequence: u64, nonce: u64) -> Self {
        probe::probe_v2(source, sequence, nonce)
    }

    fn is_probe(&self) -> bool {
        probe::is_probe_v2(self)
    }

    fn pong(&self, compute_time_ns: u64) -> ImpactResultV2 {
        probe::pong_v2(self, compute_time_ns)
    }
}

impl ResultMessage for ImpactResult {
    const VERSION: u32 = crate::SCHEMA_VERSION;
    result_header!();

    fn daemon(&self) -> u32 {
        0
    }
}

impl ResultMessage for ImpactResultV2 {
    const VERSION: u32 = SCHEMA_VERSION_V2;
    result_header!();

    fn daemon(&self) -> u32 {
        self.daemon
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Foot, PING_BODY_ID};

    fn handshake<W: Wire>() {
        let source = SourceId::new(7, 1, Foot::Left);
        let p = W::Touchdown::probe(source, 42, 0xabc);
        assert!(p.is_probe());
        assert_eq!((p.version(), p.body_id()), (W::VERSION, PING_BODY_ID));
        let r = p.pong(99);
        assert_eq!(r.status_code(), Some(StatusCode::Pong));
        assert_eq!(
            (r.source(), r.sequence(), r.capture_time_ns()),
            (source, 42, 0xabc)
        );
        let mut t = p;
        t.set_ticket(SourceId::default(), 3);
        assert_eq!((t.source(), t.sequence()), (SourceId::default(), 3));
    }

    #[test]
    fn each_version_has_its_own_handshake_and_services() {
        handshake::<V1>();
        handshake::<V2>();
        let names = ServiceNames::new("lab");
        assert_eq!(V1::touchdown_service(&names), "lab/touchdown");
        assert_eq!(V1::impact_service(&names), "lab/impact");
        assert_eq!(V2::touchdown_service(&names), "lab/v2/touchdown");
        assert_eq!(V2::impact_service(&names), "lab/v2/impact");
        assert_eq!((V1::VERSION, V2::VERSION), (1, 2));
        assert_eq!(<V2 as Wire>::Result::VERSION, 2);
    }
}
