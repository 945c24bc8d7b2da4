//! Control requests of a version-2 client: registering and removing body-parameter sets, and
//! saying goodbye ([`ControlRequest`] on `<prefix>/v2/control`).
//!
//! The daemon answers each request with one [`ImpactResultV2`](crate::ImpactResultV2) on the
//! client's own result service (`<prefix>/v2/impact/<client>`), whose `capture_time_ns` echoes
//! the request's `nonce` and whose status says what became of it:
//!
//! | request | accepted | refused |
//! |---|---|---|
//! | [`ControlKind::RegisterBody`] | `BodyRegistered`, `body_id` = the id | `InvalidBody` (which parameter, its value), `TooManyBodies`, `InvalidBodyId`, `TooManyClients` |
//! | [`ControlKind::RemoveBody`] | `BodyRemoved` | `InvalidBodyId` (not registered) |
//! | [`ControlKind::Goodbye`] | no answer: the daemon forgets the client and its bodies | |
//!
//! Body ids of registered sets are chosen by the client, from [`REGISTERED_BODY_IDS`]: ids
//! below it name the sets of the daemon's configuration, shared by every client; a registered
//! id names a set of the registering client only. Registering an id again with the same
//! values is accepted (a client re-registers its bodies after a daemon restart with the
//! same ids, so that a touchdown in flight across the restart is never evaluated with another
//! body); with other values it is refused.
//!
//! Publish-subscribe rather than iceoryx2's request-response: the zenoh tunnel relays only
//! publish-subscribe and event services, and a remote client must be able to register too.

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

use footstrike_model::BodyParameters;

use crate::v2::SCHEMA_VERSION_V2;

/// The ids of registered body sets: from `1 << 31` to `u32::MAX - 1`
/// ([`PING_BODY_ID`](crate::PING_BODY_ID) excluded). The daemon's configuration uses the ids
/// below.
pub const REGISTERED_BODY_IDS: std::ops::Range<u32> = (1 << 31)..u32::MAX;

/// The names of the 13 body parameters in the order of [`ControlRequest::params`] and of
/// `error_index` with [`StatusCode::InvalidBody`](crate::StatusCode::InvalidBody): Table 1's
/// columns.
pub const BODY_PARAMETER_NAMES: [&str; 13] = [
    "m_b", "m_t", "m_s", "m_f", "j_t", "j_s", "j_f", "l_t", "l_s", "l_f", "d_t", "d_s", "d_f",
];

/// What a [`ControlRequest`] asks for; its `kind` as `u32`.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ControlKind {
    /// Store `params` under `body_id` for this client.
    RegisterBody = 1,
    /// Forget the body `body_id` of this client.
    RemoveBody = 2,
    /// The client is leaving: forget it and its bodies, drop its result publisher.
    Goodbye = 3,
}

impl ControlKind {
    /// The kind of a wire value, or `None`.
    pub fn from_u32(v: u32) -> Option<Self> {
        match v {
            1 => Some(ControlKind::RegisterBody),
            2 => Some(ControlKind::RemoveBody),
            3 => Some(ControlKind::Goodbye),
            _ => None,
        }
    }
}

/// One control request, published on `<prefix>/v2/control`. 128 bytes, `#[repr(C)]`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ZeroCopySend)]
#[type_name("footstrike::ControlRequest@2")]
pub struct ControlRequest {
    /// [`SCHEMA_VERSION_V2`].
    pub version: u32,
    /// [`ControlKind`] as `u32`.
    pub kind: u32,
    /// The sender's client id (as in its touchdowns).
    pub client: u32,
    /// The body set registered or removed (in [`REGISTERED_BODY_IDS`]).
    pub body_id: u32,
    /// Echoed in the answer's `capture_time_ns`.
    pub nonce: u64,
    /// The 13 parameters in the order of [`BODY_PARAMETER_NAMES`] (registration only).
    pub params: [f64; 13],
}

impl ControlRequest {
    /// A registration of `params` under `body_id` for `client`.
    pub fn register_body(client: u32, body_id: u32, nonce: u64, params: &BodyParameters) -> Self {
        ControlRequest {
            version: SCHEMA_VERSION_V2,
            kind: ControlKind::RegisterBody as u32,
            client,
            body_id,
            nonce,
            params: params.values(),
        }
    }

    /// A removal of `body_id` of `client`.
    pub fn remove_body(client: u32, body_id: u32, nonce: u64) -> Self {
        ControlRequest {
            kind: ControlKind::RemoveBody as u32,
            params: [0.0; 13],
            ..Self::register_body(client, body_id, nonce, &BodyParameters::TABLE_1)
        }
    }

    /// The goodbye of `client`.
    pub fn goodbye(client: u32, nonce: u64) -> Self {
        ControlRequest {
            kind: ControlKind::Goodbye as u32,
            ..Self::remove_body(client, 0, nonce)
        }
    }

    /// The kind, or `None` for a value this version does not know.
    pub fn control_kind(&self) -> Option<ControlKind> {
        ControlKind::from_u32(self.kind)
    }

    /// The parameters as a [`BodyParameters`] (not validated: `Body::new` checks them).
    pub fn body_parameters(&self) -> BodyParameters {
        BodyParameters::from_values(self.params)
    }
}

/// The index of parameter `name` in [`BODY_PARAMETER_NAMES`].
pub fn body_parameter_index(name: &str) -> Option<u32> {
    BODY_PARAMETER_NAMES
        .iter()
        .position(|n| *n == name)
        .map(|i| i as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_is_fixed() {
        assert_eq!(std::mem::size_of::<ControlRequest>(), 128);
        assert_eq!(std::mem::offset_of!(ControlRequest, params), 24);
    }

    #[test]
    fn parameters_round_trip_in_table_1_order() {
        let p = BodyParameters::scaled_to(81.0, 1.86).unwrap();
        let r = ControlRequest::register_body(7, REGISTERED_BODY_IDS.start, 3, &p);
        assert_eq!(r.body_parameters(), p);
        for (i, (name, value)) in p.named_values().iter().enumerate() {
            assert_eq!(BODY_PARAMETER_NAMES[i], *name);
            assert_eq!(r.params[i], *value);
            assert_eq!(body_parameter_index(name), Some(i as u32));
        }
        assert_eq!(body_parameter_index("mass"), None);
        assert_eq!(r.control_kind(), Some(ControlKind::RegisterBody));
        let rm = ControlRequest::remove_body(7, 5, 4);
        assert_eq!(
            (rm.control_kind(), rm.client, rm.body_id, rm.nonce),
            (Some(ControlKind::RemoveBody), 7, 5, 4)
        );
        assert_eq!(
            ControlRequest::goodbye(7, 1).control_kind(),
            Some(ControlKind::Goodbye)
        );
        assert_eq!(ControlKind::from_u32(0), None);
        assert!(!REGISTERED_BODY_IDS.contains(&crate::PING_BODY_ID));
    }
}
