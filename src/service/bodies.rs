//! The daemon's body-parameter sets and its answer to one message.
//!
//! A [`TouchdownState`] names the body it was captured from by `body_id`: 0 is the daemon's
//! default (Table 1 unless the configuration overrides it), other ids are sets from the
//! configuration. [`BodySets::answer`] turns one message of either wire version into its one
//! result of that version: a readiness probe (`body_id` = [`PING_BODY_ID`]) gets
//! [`StatusCode::Pong`] without touching the model; everything else goes through
//! [`evaluation::impact_result`] (version 1) or [`evaluation::impact_result_v2`] (version 2),
//! the single path from a message to the model and back (an unknown `body_id` becomes
//! [`StatusCode::UnknownBodyParameters`] there).
//!
//! A version-2 client may also register sets of its own ([`RegisteredBodies`], ids in
//! [`REGISTERED_BODY_IDS`]): [`BodySets::answer_for`] looks such an id up among that
//! client's sets only, every other id among the configured ones. A registered body is
//! validated by [`Body::new`], the same check as `--params` and the configuration file.

use std::collections::BTreeMap;

#[cfg(doc)]
use footstrike_msgs::{ImpactResult, PING_BODY_ID, TouchdownState};
use footstrike_msgs::{REGISTERED_BODY_IDS, ResultMessage, StatusCode, body_parameter_index};

#[cfg(doc)]
use crate::evaluation;
use crate::evaluation::Answer;
use crate::model::{Body, BodyParameters};

/// Body-parameter sets by id. Always holds id 0.
#[derive(Debug, Clone, PartialEq)]
pub struct BodySets {
    sets: BTreeMap<u32, (Body, Option<String>)>,
}

impl Default for BodySets {
    /// Only set 0: Table 1 of the paper.
    fn default() -> Self {
        let mut sets = BTreeMap::new();
        sets.insert(0, (Body::table_1(), Some("Table 1".to_string())));
        BodySets { sets }
    }
}

/// What kind of message a [`BodySets::answer`] answered, for the stats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answered {
    /// A readiness probe: answered with `Pong`, not a touchdown.
    Probe,
    /// A touchdown evaluated with status `Ok`.
    Evaluated,
    /// A touchdown rejected with an error status.
    Rejected(StatusCode),
}

impl BodySets {
    /// Adds or replaces set `id` (an optional human-readable `name` for the logs).
    pub fn insert(&mut self, id: u32, body: Body, name: Option<String>) {
        self.sets.insert(id, (body, name));
    }

    /// The set `id`, if configured.
    pub fn get(&self, id: u32) -> Option<&Body> {
        self.sets.get(&id).map(|(b, _)| b)
    }

    /// The name of set `id`, if it has one.
    pub fn name(&self, id: u32) -> Option<&str> {
        self.sets.get(&id).and_then(|(_, n)| n.as_deref())
    }

    /// The configured ids, ascending.
    pub fn ids(&self) -> impl Iterator<Item = u32> + '_ {
        self.sets.keys().copied()
    }

    /// Number of sets (at least 1).
    pub fn len(&self) -> usize {
        self.sets.len()
    }

    /// Never true: set 0 always exists.
    pub fn is_empty(&self) -> bool {
        self.sets.is_empty()
    }

    /// As [`BodySets::answer`], with the registered sets `own` of the sender: a `body_id` in
    /// [`REGISTERED_BODY_IDS`] is looked up there (and is unknown without `own`), any other
    /// among the configured sets.
    pub fn answer_for<S: Answer>(
        &self,
        state: &S,
        own: Option<&RegisteredBodies>,
        compute_time_ns: u64,
    ) -> (S::Result, Answered) {
        if state.is_probe() {
            return (state.pong(compute_time_ns), Answered::Probe);
        }
        let id = state.body_id();
        let body = if REGISTERED_BODY_IDS.contains(&id) {
            own.and_then(|o| o.get(id))
        } else {
            self.get(id)
        };
        let result = state.answer(body, compute_time_ns);
        (result, Self::kind_of(&result))
    }

    fn kind_of<R: ResultMessage>(result: &R) -> Answered {
        match result.status_code() {
            Some(StatusCode::Ok) => Answered::Evaluated,
            Some(code) => Answered::Rejected(code),
            None => Answered::Rejected(StatusCode::Internal),
        }
    }

    /// The one result for `state` (a [`TouchdownState`] or a
    /// [`TouchdownStateV2`](footstrike_msgs::TouchdownStateV2)), of its wire version, computed at
    /// `compute_time_ns` (ns since the Unix epoch).
    ///
    /// A probe of the message's own schema version gets `Pong` with the probe's source,
    /// sequence and capture time. A probe of another version is not understood: like any
    /// message of another version it gets `UnknownVersion`, which tells an incompatible client
    /// at its handshake.
    pub fn answer<S: Answer>(&self, state: &S, compute_time_ns: u64) -> (S::Result, Answered) {
        if state.is_probe() {
            return (state.pong(compute_time_ns), Answered::Probe);
        }
        let result = state.answer(self.get(state.body_id()), compute_time_ns);
        (result, Self::kind_of(&result))
    }
}

/// Why a registration or removal of a client's body was refused: the status of the answer
/// with its `error_index` and `error_value`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refusal {
    /// `InvalidBody`, `TooManyBodies` or `InvalidBodyId`.
    pub code: StatusCode,
    /// See [`StatusCode`].
    pub index: u32,
    /// See [`StatusCode`].
    pub value: f64,
}

/// The body-parameter sets one client registered, by id (in [`REGISTERED_BODY_IDS`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RegisteredBodies {
    sets: BTreeMap<u32, Body>,
}

impl RegisteredBodies {
    /// The set `id`, if registered.
    pub fn get(&self, id: u32) -> Option<&Body> {
        self.sets.get(&id)
    }

    /// Number of sets.
    pub fn len(&self) -> usize {
        self.sets.len()
    }

    /// Whether none is registered.
    pub fn is_empty(&self) -> bool {
        self.sets.is_empty()
    }

    /// Stores `params` under `id`, at most `max` sets. Registering an id again with the same
    /// values succeeds and changes nothing.
    ///
    /// Refused: an id outside [`REGISTERED_BODY_IDS`] or taken by other values
    /// (`InvalidBodyId`, index 0 or 1), `max` sets already (`TooManyBodies`, the maximum), a
    /// non-physical body (`InvalidBody`: the parameter's index in Table 1's order and its
    /// value, as [`Body::new`] reports it).
    pub fn register(&mut self, id: u32, params: BodyParameters, max: usize) -> Result<(), Refusal> {
        let refuse = |code, index, value| Refusal { code, index, value };
        if !REGISTERED_BODY_IDS.contains(&id) {
            return Err(refuse(StatusCode::InvalidBodyId, 0, f64::from(id)));
        }
        let body = Body::new(params).map_err(|e| {
            let (index, value) = match &e {
                crate::model::ParameterError::NotFinite { name, value }
                | crate::model::ParameterError::NotPositive { name, value }
                | crate::model::ParameterError::CentreOfMassOutsideSegment {
                    name, value, ..
                } => (body_parameter_index(name).unwrap_or(u32::MAX), *value),
                crate::model::ParameterError::Toml(_) => (u32::MAX, f64::NAN),
            };
            refuse(StatusCode::InvalidBody, index, value)
        })?;
        match self.sets.get(&id) {
            Some(existing) if *existing.params() == params => return Ok(()),
            Some(_) => return Err(refuse(StatusCode::InvalidBodyId, 1, f64::from(id))),
            None => {}
        }
        if self.sets.len() >= max {
            return Err(refuse(StatusCode::TooManyBodies, 0, max as f64));
        }
        self.sets.insert(id, body);
        Ok(())
    }

    /// Forgets set `id`; refused (`InvalidBodyId`, index 2) when it is not registered.
    pub fn remove(&mut self, id: u32) -> Result<(), Refusal> {
        match self.sets.remove(&id) {
            Some(_) => Ok(()),
            None => Err(Refusal {
                code: StatusCode::InvalidBodyId,
                index: 2,
                value: f64::from(id),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluation;
    use footstrike_msgs::{
        Foot, JointSetting, ModelOptions, PING_BODY_ID, SCHEMA_VERSION, SCHEMA_VERSION_V2,
        SourceId, TouchdownState, TouchdownStateV2,
    };

    fn touchdown() -> TouchdownState {
        TouchdownState::new(
            SourceId::new(4, 1, Foot::Right),
            17,
            0.3,
            [0.0, 0.0, 0.1, 0.25, 0.2],
            [3.0, -1.2, 0.5, -2.0, 1.0],
        )
    }

    #[test]
    fn probe_gets_pong_and_is_not_evaluated() {
        let sets = BodySets::default();
        let mut probe = touchdown();
        probe.body_id = PING_BODY_ID;
        probe.strike_index = f64::NAN; // a probe's payload is not looked at
        let (r, kind) = sets.answer(&probe, 99);
        assert_eq!(kind, Answered::Probe);
        assert_eq!(r.status_code(), Some(StatusCode::Pong));
        assert_eq!(
            (r.source, r.sequence, r.compute_time_ns),
            (probe.source, 17, 99)
        );
        probe.version = SCHEMA_VERSION + 1;
        let (r, kind) = sets.answer(&probe, 0);
        assert_eq!(kind, Answered::Rejected(StatusCode::UnknownVersion));
        assert_eq!(r.status_code(), Some(StatusCode::UnknownVersion));
    }

    #[test]
    fn body_id_selects_the_set_and_unknown_ids_are_rejected() {
        let mut sets = BodySets::default();
        let heavy = Body::new(BodyParameters {
            m_b: 90.0,
            ..BodyParameters::TABLE_1
        })
        .unwrap();
        sets.insert(5, heavy, None);
        let mut s = touchdown();
        let (default, _) = sets.answer(&s, 0);
        s.body_id = 5;
        let (r, kind) = sets.answer(&s, 0);
        assert_eq!(kind, Answered::Evaluated);
        assert_eq!(r, evaluation::impact_result(&s, Some(&heavy), 0));
        assert!(r.kinetic_energy > default.kinetic_energy);
        s.body_id = 6;
        let (r, kind) = sets.answer(&s, 0);
        assert_eq!(kind, Answered::Rejected(StatusCode::UnknownBodyParameters));
        assert_eq!(r.error_value, 6.0);
    }

    #[test]
    fn registered_ids_are_looked_up_among_the_senders_sets_only() {
        let sets = BodySets::default();
        let heavy = BodyParameters {
            m_b: 90.0,
            ..BodyParameters::TABLE_1
        };
        let id = REGISTERED_BODY_IDS.start + 3;
        let mut own = RegisteredBodies::default();
        own.register(id, heavy, 2).unwrap();
        own.register(id, heavy, 2).unwrap(); // again, the same values: accepted
        assert_eq!(own.len(), 1);
        let mut s = TouchdownStateV2::from(touchdown());
        s.body_id = id;
        let (r, kind) = sets.answer_for(&s, Some(&own), 0);
        assert_eq!(kind, Answered::Evaluated);
        assert_eq!(
            r,
            evaluation::impact_result_v2(&s, Some(&Body::new(heavy).unwrap()), 0)
        );
        // Another client (other sets, or none) does not know the id.
        for other in [None, Some(&RegisteredBodies::default())] {
            let (r, kind) = sets.answer_for(&s, other, 0);
            assert_eq!(kind, Answered::Rejected(StatusCode::UnknownBodyParameters));
            assert_eq!(r.error_value, f64::from(id));
        }
        // Configured ids are shared.
        s.body_id = 0;
        let (r, _) = sets.answer_for(&s, Some(&own), 0);
        assert_eq!(
            r,
            evaluation::impact_result_v2(&s, Some(&Body::table_1()), 0)
        );
    }

    #[test]
    fn registrations_are_refused_with_their_reasons() {
        let base = REGISTERED_BODY_IDS.start;
        let mut own = RegisteredBodies::default();
        let refusal = |r: Result<(), Refusal>| r.map_err(|e| (e.code, e.index, e.value));
        assert_eq!(
            refusal(own.register(7, BodyParameters::TABLE_1, 2)),
            Err((StatusCode::InvalidBodyId, 0, 7.0))
        );
        let bad = BodyParameters {
            d_s: 0.5, // beyond l_s = 0.428
            ..BodyParameters::TABLE_1
        };
        assert_eq!(
            refusal(own.register(base, bad, 2)),
            Err((StatusCode::InvalidBody, 11, 0.5))
        );
        let nan = BodyParameters {
            j_f: f64::NAN,
            ..BodyParameters::TABLE_1
        };
        let e = own.register(base, nan, 2).unwrap_err();
        assert_eq!((e.code, e.index), (StatusCode::InvalidBody, 6));
        assert!(e.value.is_nan());
        own.register(base, BodyParameters::TABLE_1, 2).unwrap();
        let other = BodyParameters {
            m_b: 60.0,
            ..BodyParameters::TABLE_1
        };
        assert_eq!(
            refusal(own.register(base, other, 2)),
            Err((StatusCode::InvalidBodyId, 1, f64::from(base)))
        );
        own.register(base + 1, other, 2).unwrap();
        assert_eq!(
            refusal(own.register(base + 2, other, 2)),
            Err((StatusCode::TooManyBodies, 0, 2.0))
        );
        own.remove(base).unwrap();
        assert_eq!(
            refusal(own.remove(base)),
            Err((StatusCode::InvalidBodyId, 2, f64::from(base)))
        );
        own.register(base + 2, other, 2).unwrap();
        assert_eq!(own.len(), 2);
    }

    #[test]
    fn a_version_2_message_gets_a_version_2_answer() {
        let mut sets = BodySets::default();
        let heavy = Body::new(BodyParameters {
            m_b: 90.0,
            ..BodyParameters::TABLE_1
        })
        .unwrap();
        sets.insert(5, heavy, None);
        let locked = ModelOptions {
            knee: JointSetting::Locked,
            ..ModelOptions::PAPER
        };
        let mut s = TouchdownStateV2::from(touchdown()).with_options(locked);
        s.body_id = 5;
        let (r, kind) = sets.answer(&s, 3);
        assert_eq!(kind, Answered::Evaluated);
        assert_eq!(r, evaluation::impact_result_v2(&s, Some(&heavy), 3));
        assert_ne!(r.joint_impulse, [0.0; 2]);

        let mut probe = s;
        probe.body_id = PING_BODY_ID;
        let (r, kind) = sets.answer(&probe, 99);
        assert_eq!(kind, Answered::Probe);
        assert_eq!(
            (r.version, r.status_code()),
            (SCHEMA_VERSION_V2, Some(StatusCode::Pong))
        );
        assert_eq!(
            (r.source, r.sequence, r.compute_time_ns),
            (s.source, 17, 99)
        );
        // A probe stamped with version 1 on the version-2 service is not understood.
        probe.version = SCHEMA_VERSION;
        let (r, kind) = sets.answer(&probe, 0);
        assert_eq!(kind, Answered::Rejected(StatusCode::UnknownVersion));
        assert_eq!((r.version, r.error_value), (SCHEMA_VERSION_V2, 1.0));
    }
}
