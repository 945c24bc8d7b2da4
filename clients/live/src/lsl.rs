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

/// Loads liblsl from `FOOTSTRIKE_LIBLSL`, else `liblsl.so`; returns it and the path tried.
fn load() -> Result<(Library, String), LslError> {
    let path = std::env::var("FOOTSTRIKE_LIBLSL").unwrap_or_else(|_| "liblsl.so".into());
    // SAFETY: loading liblsl runs its initialisers, which have no preconditions.
    match unsafe { Library::new(&path) } {
        Ok(lib) => Ok((lib, path)),
        Err(source) => Err(LslError::Load { path, source }),
    }
}

/// The function `name` (NUL-terminated) of `lib`, loaded from `path`, as a `T`: one of the
/// signatures above, which must be that of liblsl's C API function (lsl_c.h).
fn symbol<T: Copy>(lib: &Library, path: &str, name: &[u8]) -> Result<T, LslError> {
    // SAFETY: the callers name liblsl's C API functions with their lsl_c.h signatures.
    unsafe { lib.get::<T>(name) }
        .map(|f| *f)
        .map_err(|source| LslError::Load {
            path: path.to_owned(),
            source,
        })
}

fn cstr(s: &str) -> Result<CString, LslError> {
    CString::new(s).map_err(|_| LslError::Call(format!("{s:?} has a NUL byte")))
}

impl Outlet {
    /// Loads liblsl and opens the outlet `name` (source id from `pipeline` and `subject`).
    pub fn open(name: &str, pipeline: u32, subject: u16) -> Result<Outlet, LslError> {
        let (lib, path) = load()?;
        macro_rules! sym {
            ($name:literal, $t:ty) => {
                symbol::<$t>(&lib, &path, $name)?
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

// ---------------------------------------------------------------------------------------------
// The inlet

type Resolve = unsafe extern "C" fn(
    *mut *mut c_void,
    u32,
    *const c_char,
    *const c_char,
    c_int,
    c_double,
) -> c_int;
type CreateInlet = unsafe extern "C" fn(*mut c_void, c_int, c_int, c_int) -> *mut c_void;
type FullInfo = unsafe extern "C" fn(*mut c_void, c_double, *mut c_int) -> *mut c_void;
type OpenStream = unsafe extern "C" fn(*mut c_void, c_double, *mut c_int);
type InfoInt = unsafe extern "C" fn(*mut c_void) -> c_int;
type InfoDouble = unsafe extern "C" fn(*mut c_void) -> c_double;
type Child = unsafe extern "C" fn(*mut c_void, *const c_char) -> *mut c_void;
type ChildValue = unsafe extern "C" fn(*mut c_void, *const c_char) -> *const c_char;
type IsEmpty = unsafe extern "C" fn(*mut c_void) -> c_int;
type PullF = unsafe extern "C" fn(*mut c_void, *mut f32, c_int, c_double, *mut c_int) -> c_double;
type TimeCorrection = unsafe extern "C" fn(*mut c_void, c_double, *mut c_int) -> c_double;

/// liblsl's `cft_float32`.
const CFT_FLOAT32: c_int = 1;
/// liblsl's `lsl_timeout_error`.
const LSL_TIMEOUT: c_int = -1;
/// liblsl's `lsl_lost_error`.
const LSL_LOST: c_int = -2;

/// A markers stream in the Qualisys LSL app's shape: one float32 channel per marker axis,
/// the labels in the description (`channels/channel/label`: `NAME_X`, `NAME_Y`, `NAME_Z`, or
/// a `marker` child with the name), the unit in `unit` (`mm`, `millimeters`, `cm`, `m`,
/// `meters`; absent: mm).
pub struct Inlet {
    inlet: *mut c_void,
    pull: PullF,
    correction: TimeCorrection,
    destroy: Destroy,
    /// Marker names, in the stream's order.
    pub labels: Vec<String>,
    /// Nominal rate, Hz.
    pub rate_hz: f64,
    /// Millimetres per unit of the stream.
    pub mm_per_unit: f32,
    buffer: Vec<f32>,
    _lib: Library,
}

// The inlet is used from one thread at a time.
unsafe impl Send for Inlet {}

/// The marker name and axis (0, 1, 2) of a channel label `NAME_X` (also `.`, `-`, ` `, `:`
/// before the axis; any case).
fn split_axis(label: &str) -> Option<(String, usize)> {
    let l = label.trim();
    let axis = match l.chars().last()?.to_ascii_uppercase() {
        'X' => 0,
        'Y' => 1,
        'Z' => 2,
        _ => return None,
    };
    let name = &l[..l.len() - 1];
    let name = name.strip_suffix(['_', '.', '-', ' ', ':'])?;
    (!name.is_empty()).then(|| (name.to_owned(), axis))
}

/// Markers of a stream's channel descriptions `(label, marker, unit)`: names in order, mm per
/// unit.
pub fn markers_of(channels: &[(String, String, String)]) -> Result<(Vec<String>, f32), LslError> {
    if channels.is_empty() || !channels.len().is_multiple_of(3) {
        return Err(LslError::Call(format!(
            "the stream's description has {} channel labels, not three per marker",
            channels.len()
        )));
    }
    let mut names = Vec::new();
    for (k, c) in channels.chunks(3).enumerate() {
        let mut name = None;
        for (axis, (label, marker, _)) in c.iter().enumerate() {
            let (n, a) = split_axis(label)
                .map(|(n, a)| (if marker.is_empty() { n } else { marker.clone() }, a))
                .ok_or_else(|| {
                    LslError::Call(format!(
                        "channel {} label {label:?} is not MARKER_X, _Y or _Z",
                        3 * k + axis
                    ))
                })?;
            if a != axis || name.as_ref().is_some_and(|x: &String| *x != n) {
                return Err(LslError::Call(format!(
                    "channels {}..{} are not one marker's X, Y, Z: {c:?}",
                    3 * k,
                    3 * k + 2
                )));
            }
            name = Some(n);
        }
        names.push(name.expect("three channels"));
    }
    let unit = channels[0].2.trim().to_ascii_lowercase();
    let mm = match unit.as_str() {
        "" | "mm" | "millimeter" | "millimeters" | "millimetre" | "millimetres" => 1.0,
        "cm" | "centimeters" | "centimetres" => 10.0,
        "m" | "meter" | "meters" | "metre" | "metres" => 1000.0,
        _ => return Err(LslError::Call(format!("unit {unit:?} is not mm, cm or m"))),
    };
    Ok((names, mm))
}

/// One sample: its time on the receiver's clock (LSL timestamp plus the clock offset), s,
/// and the markers in millimetres (NaN where unseen).
pub type MarkerSample = (f64, Vec<[f32; 3]>);

impl Inlet {
    /// Resolves the stream `name` (waiting up to `timeout_s`), reads its description and opens
    /// it.
    pub fn open(name: &str, timeout_s: f64) -> Result<Inlet, LslError> {
        let (lib, path) = load()?;
        macro_rules! sym {
            ($name:literal, $t:ty) => {
                symbol::<$t>(&lib, &path, $name)?
            };
        }
        let resolve = sym!(b"lsl_resolve_byprop\0", Resolve);
        let create = sym!(b"lsl_create_inlet\0", CreateInlet);
        let full_info = sym!(b"lsl_get_fullinfo\0", FullInfo);
        let open_stream = sym!(b"lsl_open_stream\0", OpenStream);
        let channel_count = sym!(b"lsl_get_channel_count\0", InfoInt);
        let channel_format = sym!(b"lsl_get_channel_format\0", InfoInt);
        let srate = sym!(b"lsl_get_nominal_srate\0", InfoDouble);
        let get_desc = sym!(b"lsl_get_desc\0", Desc);
        let child = sym!(b"lsl_child\0", Child);
        let next_sibling = sym!(b"lsl_next_sibling_n\0", Child);
        let child_value = sym!(b"lsl_child_value_n\0", ChildValue);
        let empty = sym!(b"lsl_empty\0", IsEmpty);
        let destroy_info = sym!(b"lsl_destroy_streaminfo\0", Destroy);
        let pull = sym!(b"lsl_pull_sample_f\0", PullF);
        let correction = sym!(b"lsl_time_correction\0", TimeCorrection);
        let destroy = sym!(b"lsl_destroy_inlet\0", Destroy);
        let (prop, value) = (cstr("name")?, cstr(name)?);
        let mut found = [std::ptr::null_mut::<c_void>(); 4];
        // SAFETY: `found` has room for 4 infos.
        let n = unsafe {
            resolve(
                found.as_mut_ptr(),
                4,
                prop.as_ptr(),
                value.as_ptr(),
                1,
                timeout_s,
            )
        };
        if n <= 0 {
            return Err(LslError::Call(format!(
                "no LSL stream named {name:?} found within {timeout_s} s"
            )));
        }
        for extra in &found[1..n as usize] {
            // SAFETY: resolved infos we do not use.
            unsafe { destroy_info(*extra) };
        }
        // SAFETY: `found[0]` is a resolved info; the inlet keeps its own copy.
        let inlet = unsafe { create(found[0], 360, 0, 1) };
        // SAFETY: not used after this.
        unsafe { destroy_info(found[0]) };
        if inlet.is_null() {
            return Err(LslError::Call("lsl_create_inlet returned null".into()));
        }
        let fail = |what: &str, ec: c_int| {
            // SAFETY: the inlet is not used after this.
            unsafe { destroy(inlet) };
            LslError::Call(format!("{what}: error {ec}"))
        };
        let mut ec: c_int = 0;
        // SAFETY: a live inlet.
        let info = unsafe { full_info(inlet, timeout_s, &mut ec) };
        if ec != 0 || info.is_null() {
            return Err(fail("the stream's description", ec));
        }
        // SAFETY: `info` is live until destroyed below.
        let (count, format, rate) =
            unsafe { (channel_count(info), channel_format(info), srate(info)) };
        let mut channels = Vec::new();
        let text = |e: *mut c_void, n: &str| -> String {
            let Ok(c) = cstr(n) else { return String::new() };
            // SAFETY: `e` is an element of `info`; liblsl returns a NUL-terminated string it
            // owns ("" where absent).
            let p = unsafe { child_value(e, c.as_ptr()) };
            if p.is_null() {
                String::new()
            } else {
                // SAFETY: as above.
                unsafe { std::ffi::CStr::from_ptr(p) }
                    .to_string_lossy()
                    .into_owned()
            }
        };
        let (chs, ch) = (cstr("channels")?, cstr("channel")?);
        // SAFETY: elements of `info`'s description.
        unsafe {
            let mut e = child(child(get_desc(info), chs.as_ptr()), ch.as_ptr());
            while empty(e) == 0 {
                channels.push((text(e, "label"), text(e, "marker"), text(e, "unit")));
                e = next_sibling(e, ch.as_ptr());
            }
            destroy_info(info);
        }
        if format != CFT_FLOAT32 {
            return Err(fail("the stream is not float32 (channel format)", format));
        }
        if channels.len() != count as usize {
            return Err(fail(
                &format!(
                    "the description labels {} of {count} channels",
                    channels.len()
                ),
                0,
            ));
        }
        if !(rate.is_finite() && rate > 0.0) {
            return Err(fail("the stream has no nominal rate", 0));
        }
        let (labels, mm_per_unit) = markers_of(&channels).inspect_err(|_| {
            // SAFETY: the inlet is not used after this.
            unsafe { destroy(inlet) };
        })?;
        // SAFETY: a live inlet.
        unsafe { open_stream(inlet, timeout_s, &mut ec) };
        if ec != 0 {
            return Err(fail("opening the stream", ec));
        }
        Ok(Inlet {
            inlet,
            pull,
            correction,
            destroy,
            buffer: vec![0.0; count as usize],
            labels,
            rate_hz: rate,
            mm_per_unit,
            _lib: lib,
        })
    }

    /// The offset of the sender's clock to ours, s (waits up to `timeout_s`).
    pub fn time_correction(&self, timeout_s: f64) -> Result<f64, LslError> {
        let mut ec: c_int = 0;
        // SAFETY: a live inlet.
        let c = unsafe { (self.correction)(self.inlet, timeout_s, &mut ec) };
        if ec != 0 {
            return Err(LslError::Call(format!("lsl_time_correction: error {ec}")));
        }
        Ok(c)
    }

    /// The next sample, waiting up to `timeout_s`; `None` when none came. Times are the
    /// sender's timestamps plus `offset_s`.
    pub fn pull(
        &mut self,
        timeout_s: f64,
        offset_s: f64,
    ) -> Result<Option<MarkerSample>, LslError> {
        let mut ec: c_int = 0;
        // SAFETY: `buffer` has one value per channel; a live inlet.
        let ts = unsafe {
            (self.pull)(
                self.inlet,
                self.buffer.as_mut_ptr(),
                self.buffer.len() as c_int,
                timeout_s,
                &mut ec,
            )
        };
        match ec {
            0 if ts != 0.0 => {}
            0 | LSL_TIMEOUT => return Ok(None),
            LSL_LOST => return Err(LslError::Call("the LSL stream was lost".into())),
            e => return Err(LslError::Call(format!("lsl_pull_sample_f: error {e}"))),
        }
        let k = self.mm_per_unit;
        let markers = self
            .buffer
            .chunks(3)
            .map(|c| [c[0] * k, c[1] * k, c[2] * k])
            .collect();
        Ok(Some((ts + offset_s, markers)))
    }
}

impl Drop for Inlet {
    fn drop(&mut self) {
        // SAFETY: destroyed once, before the library is unloaded.
        unsafe { (self.destroy)(self.inlet) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ch(label: &str, unit: &str) -> (String, String, String) {
        (label.into(), String::new(), unit.into())
    }

    #[test]
    fn channel_labels_to_markers() {
        let c = vec![
            ch("RCAL_X", "mm"),
            ch("RCAL_Y", "mm"),
            ch("RCAL_Z", "mm"),
            ch("L.Toe.Tip x", "mm"),
            ch("L.Toe.Tip y", "mm"),
            ch("L.Toe.Tip z", "mm"),
        ];
        assert_eq!(
            markers_of(&c).unwrap(),
            (vec!["RCAL".to_string(), "L.Toe.Tip".to_string()], 1.0)
        );
        let m = vec![ch("a_X", "meters"), ch("a_Y", "m"), ch("a_Z", "m")];
        assert_eq!(markers_of(&m).unwrap().1, 1000.0);
        for bad in [
            vec![ch("a_X", ""), ch("a_Y", "")],
            vec![ch("a_X", ""), ch("a_Z", ""), ch("a_Y", "")],
            vec![ch("a_X", ""), ch("b_Y", ""), ch("a_Z", "")],
            vec![ch("a", ""), ch("b", ""), ch("c", "")],
            vec![ch("a_X", "ft"), ch("a_Y", "ft"), ch("a_Z", "ft")],
        ] {
            assert!(markers_of(&bad).is_err(), "{bad:?}");
        }
    }
}
