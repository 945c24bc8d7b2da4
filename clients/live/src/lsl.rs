//! Lab Streaming Layer output (`--lsl-out NAME`): one sample per touchdown, so that
//! LabRecorder records the results beside the capture.
//!
//! The outlet is liblsl's own, loaded at run time (`dlopen`) through its C API: no LSL code
//! is built into footstrike, and any liblsl 1.14 or later serves (for example the one the
//! PyPI package `mne-lsl` ships in its wheels). The library is `FOOTSTRIKE_LIBLSL` (a path)
//! when set, else `liblsl.so` from the loader's search path. liblsl reads its network
//! configuration as it always does (`LSLAPICFG`, `lsl_api.cfg`).
//!
//! **The stream**: type `Markers`, 9 channels of float64, irregular rate, source id
//! `footstrike-<pipeline>-<subject>`; its description has the XDF channel meta-data
//! (`channels/channel/{label,unit,type}`) and `footstrike/codes` (what the coded channels
//! mean). Channels: `time` (s, the touchdown's time on the capture's clock), `foot` (1 left,
//! 2 right, 0 unknown), `strike_index` (the model's), `pattern` (1 RFS, 2 MFS, 3 FFS, 0 none),
//! `T_c` (J), `T_c/T`, `m_e` (kg), `mu_c`, `status` (0 ok; else the daemon's status code, or
//! -1: no result, the error on the live client's output). A value that does not exist is NaN.
//! The sample's LSL timestamp is `lsl_local_clock()` when the result was printed.

use std::ffi::{CString, c_char, c_double, c_int, c_void};

use footstrike_msgs::Foot;
use footstrike_replay::plan::Item;
use footstrike_replay::replay::Outcome;
use libloading::Library;

/// Channel labels, units and types of the outlet's samples.
pub const CHANNELS: [(&str, &str, &str); 9] = [
    ("time", "s", "time"),
    ("foot", "code", "foot"),
    ("strike_index", "", "strike_index"),
    ("pattern", "code", "pattern"),
    ("T_c", "J", "energy"),
    ("T_c/T", "", "ratio"),
    ("m_e", "kg", "mass"),
    ("mu_c", "", "friction"),
    ("status", "code", "status"),
];

/// Why LSL output could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum LslError {
    /// liblsl could not be loaded.
    #[error("cannot load liblsl ({path}): {source}; set FOOTSTRIKE_LIBLSL to its path")]
    Load {
        /// What was tried.
        path: String,
        /// Why.
        source: libloading::Error,
    },
    /// A call of liblsl failed.
    #[error("liblsl: {0}")]
    Call(String),
}

type CreateInfo = unsafe extern "C" fn(
    *const c_char,
    *const c_char,
    c_int,
    c_double,
    c_int,
    *const c_char,
) -> *mut c_void;
type Desc = unsafe extern "C" fn(*mut c_void) -> *mut c_void;
type AppendChild = unsafe extern "C" fn(*mut c_void, *const c_char) -> *mut c_void;
type AppendChildValue =
    unsafe extern "C" fn(*mut c_void, *const c_char, *const c_char) -> *mut c_void;
type CreateOutlet = unsafe extern "C" fn(*mut c_void, c_int, c_int) -> *mut c_void;
type PushSample = unsafe extern "C" fn(*mut c_void, *const c_double, c_double) -> c_int;
type WaitForConsumers = unsafe extern "C" fn(*mut c_void, c_double) -> c_int;
type Destroy = unsafe extern "C" fn(*mut c_void);
type LocalClock = unsafe extern "C" fn() -> c_double;

/// liblsl's `cft_double64`.
const CFT_DOUBLE64: c_int = 2;

/// An LSL outlet of touchdown results.
pub struct Outlet {
    outlet: *mut c_void,
    push: PushSample,
    wait: WaitForConsumers,
    clock: LocalClock,
    destroy: Destroy,
    _lib: Library,
}

// liblsl's outlets are thread-safe; the pointers are only used through its calls.
unsafe impl Send for Outlet {}
unsafe impl Sync for Outlet {}

fn cstr(s: &str) -> Result<CString, LslError> {
    CString::new(s).map_err(|_| LslError::Call(format!("{s:?} has a NUL byte")))
}

impl Outlet {
    /// Loads liblsl and opens the outlet `name` (source id from `pipeline` and `subject`).
    pub fn open(name: &str, pipeline: u32, subject: u16) -> Result<Outlet, LslError> {
        let path = std::env::var("FOOTSTRIKE_LIBLSL").unwrap_or_else(|_| "liblsl.so".into());
        // SAFETY: loading liblsl runs its initialisers, which have no preconditions.
        let lib = unsafe { Library::new(&path) }.map_err(|source| LslError::Load {
            path: path.clone(),
            source,
        })?;
        macro_rules! sym {
            ($name:literal, $t:ty) => {
                // SAFETY: the symbol is liblsl's C API function of this signature (lsl_c.h).
                *unsafe { lib.get::<$t>($name) }.map_err(|source| LslError::Load {
                    path: path.clone(),
                    source,
                })?
            };
        }
        let create_info = sym!(b"lsl_create_streaminfo\0", CreateInfo);
        let get_desc = sym!(b"lsl_get_desc\0", Desc);
        let append_child = sym!(b"lsl_append_child\0", AppendChild);
        let append_value = sym!(b"lsl_append_child_value\0", AppendChildValue);
        let create_outlet = sym!(b"lsl_create_outlet\0", CreateOutlet);
        let destroy_info = sym!(b"lsl_destroy_streaminfo\0", Destroy);
        let push = sym!(b"lsl_push_sample_dt\0", PushSample);
        let wait = sym!(b"lsl_wait_for_consumers\0", WaitForConsumers);
        let destroy = sym!(b"lsl_destroy_outlet\0", Destroy);
        let clock = sym!(b"lsl_local_clock\0", LocalClock);
        let (n, t) = (cstr(name)?, cstr("Markers")?);
        let source = cstr(&format!("footstrike-{pipeline}-{subject}"))?;
        // SAFETY: valid NUL-terminated strings; liblsl copies them.
        let info = unsafe {
            create_info(
                n.as_ptr(),
                t.as_ptr(),
                CHANNELS.len() as c_int,
                0.0,
                CFT_DOUBLE64,
                source.as_ptr(),
            )
        };
        if info.is_null() {
            return Err(LslError::Call("lsl_create_streaminfo returned null".into()));
        }
        let child = |e: *mut c_void, name: &str| -> Result<*mut c_void, LslError> {
            let c = cstr(name)?;
            // SAFETY: `e` is an element of `info`'s description.
            Ok(unsafe { append_child(e, c.as_ptr()) })
        };
        let value = |e: *mut c_void, name: &str, v: &str| -> Result<(), LslError> {
            let (c, v) = (cstr(name)?, cstr(v)?);
            // SAFETY: as above.
            unsafe { append_value(e, c.as_ptr(), v.as_ptr()) };
            Ok(())
        };
        // SAFETY: `info` is a live stream info.
        let desc = unsafe { get_desc(info) };
        let channels = child(desc, "channels")?;
        for (label, unit, kind) in CHANNELS {
            let ch = child(channels, "channel")?;
            value(ch, "label", label)?;
            value(ch, "unit", unit)?;
            value(ch, "type", kind)?;
        }
        let fs = child(desc, "footstrike")?;
        let codes = child(fs, "codes")?;
        value(codes, "foot", "0 unknown, 1 left, 2 right")?;
        value(codes, "pattern", "0 none, 1 RFS, 2 MFS, 3 FFS")?;
        value(
            codes,
            "status",
            "0 ok, >0 the daemon's status code, -1 no result (see the client's output)",
        )?;
        value(fs, "time_clock", "the capture's (QTM frame timestamps)")?;
        // SAFETY: `info` is live; the outlet keeps its own copy.
        let outlet = unsafe { create_outlet(info, 1, 360) };
        // SAFETY: `info` is not used after this.
        unsafe { destroy_info(info) };
        if outlet.is_null() {
            return Err(LslError::Call("lsl_create_outlet returned null".into()));
        }
        Ok(Outlet {
            outlet,
            push,
            wait,
            clock,
            destroy,
            _lib: lib,
        })
    }

    /// Waits up to `secs` for a consumer (an inlet, LabRecorder); whether one came.
    pub fn wait_for_consumers(&self, secs: f64) -> bool {
        // SAFETY: the outlet is live until drop.
        unsafe { (self.wait)(self.outlet, secs) != 0 }
    }

    /// Pushes the sample of one touchdown.
    pub fn push(&self, item: &Item, outcome: &Outcome) -> Result<(), LslError> {
        let s = sample(item, outcome);
        // SAFETY: `s` has one value per channel; the outlet is live until drop.
        let rc = unsafe { (self.push)(self.outlet, s.as_ptr(), (self.clock)()) };
        if rc < 0 {
            return Err(LslError::Call(format!("lsl_push_sample_dt: error {rc}")));
        }
        Ok(())
    }
}

impl Drop for Outlet {
    fn drop(&mut self) {
        // SAFETY: the outlet is destroyed once, before the library is unloaded.
        unsafe { (self.destroy)(self.outlet) };
    }
}

/// The channels' values of one touchdown (see the module's documentation).
pub fn sample(item: &Item, outcome: &Outcome) -> [f64; 9] {
    let nan = f64::NAN;
    let foot = match item.foot {
        Foot::Left => 1.0,
        Foot::Right => 2.0,
        _ => 0.0,
    };
    let pattern = match item.pattern().map(|p| p.abbreviation()) {
        Some("RFS") => 1.0,
        Some("MFS") => 2.0,
        Some("FFS") => 3.0,
        _ => 0.0,
    };
    let si = item.state.as_ref().map_or(nan, |s| s.strike_index);
    let time = item.time_s.unwrap_or(nan);
    match outcome {
        Outcome::Result(r) if r.is_ok() => [
            time,
            foot,
            si,
            pattern,
            r.cmske,
            r.cmske_ratio,
            r.effective_mass,
            r.critical_friction,
            0.0,
        ],
        Outcome::Result(r) => [
            time,
            foot,
            si,
            pattern,
            nan,
            nan,
            nan,
            nan,
            f64::from(r.status),
        ],
        Outcome::Error(_) => [time, foot, si, pattern, nan, nan, nan, nan, -1.0],
    }
}
