//! The model's integration tests, one module per area: the impact map's invariants, the mass
//! matrix derived independently, the paper's Fig. 5 claims, and the model's variants (locked
//! joints, restitution, friction-limited sliding, the foot-shank leg). Only the model crate is
//! linked (and the test kit's proptest strategies).
//!
//! The allocation counter (`no_allocation.rs`) is a binary of its own: it replaces the global
//! allocator of its whole process.

mod batch;
mod impact_invariants;
mod mass_matrix_derivation;
mod paper_claims;
mod trig;
mod util;
mod variants;
