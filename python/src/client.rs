//! `footstrike._footstrike._Client`: one connection to a running daemon (`footstrike serve`),
//! the `footstrike-client` library under a Python class. `footstrike.Client` derives from it.

use std::collections::{HashMap, VecDeque};
use std::time::Duration;

use footstrike_client::{BodyError, Client, ClientError, Reply, Ticket};
use footstrike_msgs::json::{ResultFields, error_message};
use footstrike_msgs::service::{DEFAULT_PREFIX, OpenErrorKind, timeout_from_secs};
use footstrike_msgs::{Foot, ImpactResultV2, ModelOptions, SourceId, TouchdownStateV2};
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::body::PyBody;
use crate::columns::{Columns, Inputs};
use crate::errors::raise;
use crate::evaluate::{OptionArgs, inputs, vector};

/// Why a touchdown has no result when the daemon answered a later one of its source first.
const LOST: &str = "result lost: the daemon answered a later touchdown first";

/// Runs `f` with the GIL released, on the calling thread.
///
/// `Python::detach` runs its closure on the thread that calls it and only releases the GIL
/// around it. The client's iceoryx2 ports are not `Send` and must stay on the thread that
/// created them, which they do: the wrapper only carries `f` and its result through the
/// `Send` bound of `detach`, and no other thread can reach the client meanwhile (the class is
/// `unsendable`: pyo3 refuses access from any other thread).
fn on_this_thread<R>(py: Python<'_>, f: impl FnOnce() -> R) -> R {
    struct Here<X>(X);
    // SAFETY: the value never leaves the calling thread (see above).
    unsafe impl<X> Send for Here<X> {}
    impl<X> Here<X> {
        fn take(self) -> X {
            self.0
        }
    }
    let f = Here(f);
    py.detach(move || Here(f.take()())).take()
}

/// `seconds` as a `Duration` (at most a century: [`timeout_from_secs`]), or a `ValueError`
/// naming the argument.
fn duration(name: &str, seconds: f64) -> PyResult<Duration> {
    timeout_from_secs(seconds).ok_or_else(|| {
        PyValueError::new_err(format!(
            "{name} must be a positive number of seconds, found {seconds}"
        ))
    })
}

fn foot_name(f: Foot) -> &'static str {
    match f {
        Foot::Left => "left",
        Foot::Right => "right",
        Foot::Unknown => "unknown",
    }
}

/// A client error as the package's exception for it (`footstrike/_errors.py`).
pub fn client_error(py: Python<'_>, e: &ClientError) -> PyErr {
    let message = e.to_string();
    let secs = |d: &Duration| {
        d.as_secs_f64()
            .into_pyobject(py)
            .map(|x| x.into_any().unbind())
            .unwrap_or_else(|_| py.None())
    };
    let text = |s: &str| {
        s.into_pyobject(py)
            .map(|x| x.into_any().unbind())
            .unwrap_or_else(|_| py.None())
    };
    match e {
        ClientError::NotReachable { prefix, timeout } => raise(
            py,
            "DaemonNotReachableError",
            message,
            &[("prefix", text(prefix)), ("timeout", secs(timeout))],
        ),
        ClientError::Open(o) => {
            let class = if o.kind() == OpenErrorKind::Incompatible {
                "IncompatibleServiceError"
            } else {
                "ServiceOpenError"
            };
            let kind = format!("{:?}", o.kind());
            raise(
                py,
                class,
                message,
                &[("service", text(&o.service)), ("kind", text(&kind))],
            )
        }
        ClientError::InvalidPrefix { prefix, .. } => raise(
            py,
            "InvalidPrefixError",
            message,
            &[("prefix", text(prefix))],
        ),
        ClientError::Timeout { timeout } => raise(
            py,
            "ResultTimeoutError",
            message,
            &[("timeout", secs(timeout))],
        ),
        ClientError::Stalled { timeout } => raise(
            py,
            "DaemonStalledError",
            message,
            &[("timeout", secs(timeout))],
        ),
        ClientError::Disconnected => raise(py, "DisconnectedError", message, &[]),
        ClientError::Lost(_) => raise(py, "ResultLostError", message, &[]),
        ClientError::InFlightLimit { .. } => raise(py, "InFlightLimitError", message, &[]),
        _ => raise(py, "ClientError", message, &[]),
    }
}

/// A body registration's error as the package's exception: the daemon's refusal as
/// `BodyRefusedError` (its status, index and value), no answer as `ResultTimeoutError`, the
/// client's own failure as for any call.
fn body_error(py: Python<'_>, e: &BodyError) -> PyErr {
    let message = e.to_string();
    match e {
        BodyError::Refused {
            code, index, value, ..
        } => {
            let attrs = || -> PyResult<[(&str, Py<PyAny>); 3]> {
                Ok([
                    (
                        "status",
                        format!("{code:?}").into_pyobject(py)?.into_any().unbind(),
                    ),
                    ("index", index.into_pyobject(py)?.into_any().unbind()),
                    ("value", value.into_pyobject(py)?.into_any().unbind()),
                ])
            };
            match attrs() {
                Ok(a) => raise(py, "BodyRefusedError", message, &a),
                Err(err) => err,
            }
        }
        BodyError::NoAnswer { timeout } => {
            client_error(py, &ClientError::Timeout { timeout: *timeout })
        }
        BodyError::Client(c) => client_error(py, c),
        _ => raise(py, "ClientError", message, &[]),
    }
}

/// The dict of one reply: what it is (`reply`), which touchdown (`source`, `sequence`), and
/// the result fields as `footstrike.evaluate` gives them for one touchdown (NaN when there is
/// no result; `error` says why).
fn reply_dict<'py>(py: Python<'py>, reply: &Reply<ImpactResultV2>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let (kind, result) = match reply {
        Reply::Result(r) => ("result", Some(r)),
        Reply::Lost(_) => ("lost", None),
        Reply::Late(r) => ("late", Some(r)),
        Reply::Duplicate(r) => ("duplicate", Some(r)),
        Reply::Unknown(r) => ("unknown", Some(r)),
    };
    let ticket = reply.ticket();
    d.set_item("reply", kind)?;
    d.set_item("sequence", ticket.sequence)?;
    let source = PyDict::new(py);
    source.set_item("pipeline", ticket.source.pipeline)?;
    source.set_item("subject", ticket.source.subject)?;
    source.set_item("foot", foot_name(ticket.source.foot()))?;
    d.set_item("source", source)?;
    let nan = ResultFields {
        qdot_plus: [f64::NAN; 5],
        kinetic_energy: f64::NAN,
        kinetic_energy_after: f64::NAN,
        cmske: f64::NAN,
        cmske_ratio: f64::NAN,
        effective_mass: f64::NAN,
        critical_friction: f64::NAN,
        impulse: [f64::NAN; 2],
        friction_needed: None,
        joint_impulse: [f64::NAN; 2],
        slid: false,
        slip_velocity: f64::NAN,
    };
    let (values, error, code) = match result {
        Some(r) if r.is_ok() => (ResultFields::from(r), None, Some(r.status)),
        Some(r) => (nan, Some(error_message(r)), Some(r.status)),
        None => (nan, Some(LOST.to_string()), None),
    };
    d.set_item("status", if error.is_none() { "ok" } else { "error" })?;
    d.set_item("error", error)?;
    d.set_item("status_code", code)?;
    d.set_item("body_id", result.map(|r| r.body_id))?;
    d.set_item("capture_time_ns", result.map(|r| r.capture_time_ns))?;
    d.set_item("compute_time_ns", result.map(|r| r.compute_time_ns))?;
    d.set_item("qdot_plus", PyArray1::from_slice(py, &values.qdot_plus))?;
    d.set_item("kinetic_energy", values.kinetic_energy)?;
    d.set_item("kinetic_energy_after", values.kinetic_energy_after)?;
    d.set_item("cmske", values.cmske)?;
    d.set_item("cmske_ratio", values.cmske_ratio)?;
    d.set_item("effective_mass", values.effective_mass)?;
    d.set_item("critical_friction", values.critical_friction)?;
    d.set_item("impulse", PyArray1::from_slice(py, &values.impulse))?;
    d.set_item(
        "friction_needed",
        values.friction_needed.unwrap_or(f64::NAN),
    )?;
    d.set_item(
        "joint_impulse",
        PyArray1::from_slice(py, &values.joint_impulse),
    )?;
    d.set_item("slid", values.slid)?;
    d.set_item("slip_velocity", values.slip_velocity)?;
    Ok(d)
}

/// The connection state: the client and the replies that [`PyClient::_evaluate`] received
/// for touchdowns of [`PyClient::_submit`], kept for `recv`.
struct Connection {
    /// Version 2 of the wire: the touchdowns carry their model options.
    client: Client,
    stash: VecDeque<Reply<ImpactResultV2>>,
}

impl Connection {
    /// The next reply, stashed ones first; waits up to `timeout` (`None`: never blocks).
    fn next_reply(
        &mut self,
        timeout: Option<Duration>,
    ) -> Result<Option<Reply<ImpactResultV2>>, ClientError> {
        if let Some(r) = self.stash.pop_front() {
            return Ok(Some(r));
        }
        match timeout {
            None => self.client.try_recv(),
            Some(t) => self.client.recv_timeout(t).map(Some),
        }
    }

    /// Every row of `inputs` through the daemon: at most the in-flight limit in flight, each
    /// wait for the next result bounded by `timeout`. Rows the daemon rejects, or whose
    /// result was lost, get their message; replies to other touchdowns are stashed.
    fn evaluate(
        &mut self,
        inputs: &Inputs<'_>,
        body_id: u32,
        timeout: Duration,
    ) -> Result<Columns, ClientError> {
        let n = inputs.rows();
        let mut columns = Columns::new(n);
        let mut waiting: HashMap<Ticket, usize> = HashMap::new();
        let mut next = 0;
        let outcome = (|| {
            while next < n || !waiting.is_empty() {
                while next < n && self.client.in_flight() < self.client.max_in_flight() {
                    let mut state = inputs.state(next);
                    state.body_id = body_id;
                    let ticket = self.client.submit(state)?;
                    waiting.insert(ticket, next);
                    next += 1;
                }
                let mut reply = Some(self.client.recv_timeout(timeout)?);
                while let Some(r) = reply {
                    match r {
                        Reply::Result(ref result) => {
                            match waiting.remove(&Ticket::of_result(result)) {
                                Some(i) => columns.set(
                                    i,
                                    if result.is_ok() {
                                        Ok(ResultFields::from(result))
                                    } else {
                                        Err(error_message(result))
                                    },
                                ),
                                None => self.stash.push_back(r),
                            }
                        }
                        Reply::Lost(t) => match waiting.remove(&t) {
                            Some(i) => columns.push_error(i, LOST.to_string()),
                            None => self.stash.push_back(r),
                        },
                        other => self.stash.push_back(other),
                    }
                    reply = self.client.try_recv()?;
                }
            }
            Ok(())
        })();
        if let Err(e) = outcome {
            for ticket in waiting.keys() {
                self.client.give_up(*ticket);
            }
            return Err(e);
        }
        columns.extend_errors(std::iter::empty());
        Ok(columns)
    }
}

/// A connection to the footstrike daemon serving one prefix (see `footstrike.Client`).
#[pyclass(
    name = "_Client",
    module = "footstrike._footstrike",
    unsendable,
    subclass
)]
pub struct PyClient {
    connection: Option<Connection>,
    prefix: String,
}

impl PyClient {
    fn connection(&mut self, py: Python<'_>) -> PyResult<&mut Connection> {
        let prefix = &self.prefix;
        self.connection.as_mut().ok_or_else(|| {
            raise(
                py,
                "ClientError",
                format!("the client of prefix {prefix:?} is closed"),
                &[],
            )
        })
    }
}

#[pymethods]
impl PyClient {
    /// Connects to the daemon serving `prefix` and waits up to `ready_timeout` seconds for it
    /// to answer the readiness probe.
    #[new]
    #[pyo3(signature = (
        prefix = DEFAULT_PREFIX.to_string(),
        *,
        ready_timeout = 5.0,
        max_in_flight = 256,
        stall_timeout = 5.0,
        pipeline = None,
        subject = 0,
    ))]
    fn new(
        py: Python<'_>,
        prefix: String,
        ready_timeout: f64,
        max_in_flight: usize,
        stall_timeout: f64,
        pipeline: Option<u32>,
        subject: u16,
    ) -> PyResult<Self> {
        let mut builder = Client::builder(&prefix)
            .ready_timeout(duration("ready_timeout", ready_timeout)?)
            .max_in_flight(max_in_flight)
            .stall_timeout(duration("stall_timeout", stall_timeout)?);
        if let Some(pipeline) = pipeline {
            builder = builder.source(SourceId::new(pipeline, subject, Foot::Unknown));
        }
        let client =
            on_this_thread(py, move || builder.connect()).map_err(|e| client_error(py, &e))?;
        Ok(PyClient {
            connection: Some(Connection {
                client,
                stash: VecDeque::new(),
            }),
            prefix,
        })
    }

    /// Registers `body` with the daemon for this client's touchdowns; returns its id, for
    /// `body_id`. The daemon keeps it until `remove_body`, `close` or the client's end, and
    /// the client registers it again by itself after a daemon restart.
    fn register_body(&mut self, py: Python<'_>, body: PyRef<'_, PyBody>) -> PyResult<u32> {
        let params = *body.body.params();
        let c = self.connection(py)?;
        on_this_thread(py, || c.client.register_parameters(&params)).map_err(|e| body_error(py, &e))
    }

    /// Removes the body `body_id` this client registered.
    fn remove_body(&mut self, py: Python<'_>, body_id: u32) -> PyResult<()> {
        let c = self.connection(py)?;
        on_this_thread(py, || c.client.remove_body(body_id)).map_err(|e| body_error(py, &e))
    }

    /// The service prefix.
    #[getter]
    fn prefix(&self) -> &str {
        &self.prefix
    }

    /// `(pipeline, subject)` of the source id stamped on this client's touchdowns.
    #[getter]
    fn source(&mut self, py: Python<'_>) -> PyResult<(u32, u16)> {
        let s = self.connection(py)?.client.source();
        Ok((s.pipeline, s.subject))
    }

    /// Touchdowns submitted whose results have not arrived yet.
    #[getter]
    fn in_flight(&mut self, py: Python<'_>) -> PyResult<usize> {
        Ok(self.connection(py)?.client.in_flight())
    }

    /// Most touchdowns in flight at once.
    #[getter]
    fn max_in_flight(&mut self, py: Python<'_>) -> PyResult<usize> {
        Ok(self.connection(py)?.client.max_in_flight())
    }

    /// Whether `close()` was called.
    #[getter]
    fn closed(&self) -> bool {
        self.connection.is_none()
    }

    /// Counters since the client connected.
    fn stats<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.connection(py)?.client.stats();
        let d = PyDict::new(py);
        d.set_item("submitted", s.submitted)?;
        d.set_item("results", s.results)?;
        d.set_item("lost", s.lost)?;
        d.set_item("late", s.late)?;
        d.set_item("duplicates", s.duplicates)?;
        d.set_item("unknown", s.unknown)?;
        d.set_item("foreign", s.foreign)?;
        d.set_item("probes", s.probes)?;
        Ok(d)
    }

    /// Closes the connection (its iceoryx2 ports and node); later calls raise `ClientError`.
    fn close(&mut self) {
        self.connection = None;
    }

    /// The native round trip of `Client.evaluate`: rows and options as for the native
    /// `evaluate`.
    #[pyo3(signature = (q, qdot, strike_index, body_id, timeout, ankle, knee, leg, restitution, friction))]
    #[allow(clippy::too_many_arguments)] // the Python signature, one argument per model option
    fn _evaluate<'py>(
        &mut self,
        py: Python<'py>,
        q: PyReadonlyArray2<'py, f64>,
        qdot: PyReadonlyArray2<'py, f64>,
        strike_index: PyReadonlyArray1<'py, f64>,
        body_id: u32,
        timeout: f64,
        ankle: String,
        knee: String,
        leg: String,
        restitution: PyReadonlyArray1<'py, f64>,
        friction: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let timeout = duration("timeout", timeout)?;
        let options = OptionArgs {
            ankle,
            knee,
            leg,
            restitution,
            friction,
        };
        let inputs = inputs(&q, &qdot, &strike_index, &options)?;
        let connection = self.connection(py)?;
        let columns = on_this_thread(py, || connection.evaluate(&inputs, body_id, timeout))
            .map_err(|e| client_error(py, &e))?;
        columns.into_py(py)
    }

    /// The native `Client.submit`: one touchdown; returns its sequence number.
    #[pyo3(signature = (q, qdot, strike_index, body_id, capture_time_ns, ankle, knee, leg, restitution, friction))]
    #[allow(clippy::too_many_arguments)] // the Python signature, one argument per model option
    fn _submit<'py>(
        &mut self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        qdot: PyReadonlyArray1<'py, f64>,
        strike_index: f64,
        body_id: u32,
        capture_time_ns: u64,
        ankle: String,
        knee: String,
        leg: String,
        restitution: PyReadonlyArray1<'py, f64>,
        friction: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<u64> {
        let options = OptionArgs {
            ankle,
            knee,
            leg,
            restitution,
            friction,
        };
        let options = options.rows()?;
        if options.restitution.len() != 1 || options.friction.is_some_and(|f| f.len() != 1) {
            return Err(PyValueError::new_err(
                "restitution and friction take one value for one touchdown",
            ));
        }
        let options = ModelOptions {
            restitution: options.restitution[0],
            friction: options.friction.map(|f| f[0]),
            ..options.shared
        };
        let row = |name: &str, a: &PyReadonlyArray1<'_, f64>| -> PyResult<[f64; 5]> {
            vector(name, a)?.try_into().map_err(|_| {
                PyValueError::new_err(format!(
                    "{name} must have 5 values [x_A, y_A, alpha, beta, gamma] for one touchdown"
                ))
            })
        };
        let mut state = TouchdownStateV2::new(
            SourceId::default(),
            0,
            strike_index,
            row("q", &q)?,
            row("qdot", &qdot)?,
        )
        .with_options(options);
        state.body_id = body_id;
        state.capture_time_ns = capture_time_ns;
        let connection = self.connection(py)?;
        let ticket = on_this_thread(py, || connection.client.submit(state))
            .map_err(|e| client_error(py, &e))?;
        Ok(ticket.sequence)
    }

    /// The next reply, waiting up to `timeout` seconds (`ResultTimeoutError` after that).
    #[pyo3(signature = (timeout = 5.0))]
    fn recv<'py>(&mut self, py: Python<'py>, timeout: f64) -> PyResult<Bound<'py, PyDict>> {
        let timeout = duration("timeout", timeout)?;
        let connection = self.connection(py)?;
        let reply = on_this_thread(py, || connection.next_reply(Some(timeout)))
            .map_err(|e| client_error(py, &e))?;
        match reply {
            Some(r) => reply_dict(py, &r),
            None => Err(client_error(py, &ClientError::Timeout { timeout })),
        }
    }

    /// The next reply if one has arrived, else `None`; never blocks.
    fn try_recv<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let reply = self
            .connection(py)?
            .next_reply(None)
            .map_err(|e| client_error(py, &e))?;
        reply.map(|r| reply_dict(py, &r)).transpose()
    }

    fn __repr__(&self) -> String {
        let state = if self.connection.is_some() {
            "connected"
        } else {
            "closed"
        };
        format!("Client(prefix={:?}, {state})", self.prefix)
    }
}
