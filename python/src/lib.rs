//! `footstrike._footstrike`: the native part of the Python package `footstrike`.
//!
//! The pure-Python package (`python/footstrike/`) normalises array shapes, builds the result
//! dictionaries and adds the conveniences (`to_pandas`, the result iterator); everything that
//! computes or talks to the daemon is here:
//!
//! - `evaluate`: the impact model (eq. 2-13 of Bencsik & Zelei) and its variants over N
//!   touchdowns, through `footstrike_model::evaluate_with` and the formatting of
//!   [`footstrike::evaluation`] (`result_fields`, `error_message`), the path `footstrike eval`
//!   takes for an input line, so the numbers and error texts are its own;
//! - `body`: `Body` (Table 1, scaled, from TOML);
//! - `client`: `_Client`, the daemon client (`footstrike-client`, wire version 2);
//! - `trial`: `read_trial`, a trial manifest's touchdowns as the replay reports them.

use pyo3::prelude::*;

mod body;
mod client;
mod columns;
mod errors;
mod evaluate;
mod trial;

/// The native module. Its names are re-exported, documented, by the package `footstrike`.
#[pymodule]
fn _footstrike(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<body::PyBody>()?;
    m.add_class::<client::PyClient>()?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(trial::read_trial, m)?)?;
    m.add("SCHEMA_VERSION", footstrike_msgs::SCHEMA_VERSION)?;
    m.add("PING_BODY_ID", footstrike_msgs::PING_BODY_ID)?;
    m.add("DEFAULT_PREFIX", footstrike_msgs::service::DEFAULT_PREFIX)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
