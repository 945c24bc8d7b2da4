//! Data packets of the QTM RT protocol: an 8-byte timestamp (microseconds on the capture's
//! clock), a 4-byte frame number and a 4-byte component count, then each component as its
//! size (its 8-byte header included), its type and its body; little endian. footstrike reads
//! and writes two components and skips any other:
//!
//! - **3D** (type 1): marker count, 2-byte 2D drop rate, 2-byte out-of-sync rate, then `x y z`
//!   float32 per marker in the order of the 3D labels, millimetres; NaN where a marker is not
//!   seen.
//! - **Force** (type 4): plate count, then per plate its id, the number of samples in this
//!   frame and the running number of the first of them (`force_number`), then per sample nine
//!   float32: force `Fx Fy Fz` (N), moment `Mx My Mz` (N m) and the application point (centre
//!   of pressure) `x y z` in the plates' length unit (QTM: mm).
//!
//! Lengths travel as float32 millimetres: [`to_wire_mm`] and [`from_wire_mm`] are the one
//! conversion each way.

use crate::qtm::command::Component;

/// A length in metres as the wire carries it (float32 millimetres).
pub fn to_wire_mm(m: f64) -> f32 {
    (m * 1000.0) as f32
}

/// A length from the wire (float32 millimetres) in metres.
pub fn from_wire_mm(mm: f32) -> f64 {
    f64::from(mm) / 1000.0
}

/// One plate's samples in a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateSamples {
    /// The plate's id (`Plate_ID` of the parameters).
    pub id: i32,
    /// Running number of the first sample.
    pub first_sample: i32,
    /// Samples: force (N), moment (N m), application point (plate length unit).
    pub samples: Vec<[f32; 9]>,
}

/// One frame of data.
#[derive(Debug, Clone, PartialEq)]
pub struct DataFrame {
    /// Microseconds on the capture's clock.
    pub timestamp_us: i64,
    /// Frame number.
    pub frame: u32,
    /// The 3D component: marker positions, mm (NaN: not seen).
    pub markers: Option<Vec<[f32; 3]>>,
    /// The force component.
    pub forces: Option<Vec<PlateSamples>>,
}

/// Why a data packet cannot be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DataError {
    /// Fewer bytes than a field or a count needs.
    #[error("{what}: needs {need} bytes at offset {at}, the packet has {len}")]
    Truncated {
        /// What was being read.
        what: &'static str,
        /// Bytes needed.
        need: usize,
        /// Offset.
        at: usize,
        /// Payload length.
        len: usize,
    },
    /// A component whose size is smaller than its header or runs past the packet.
    #[error("component {index} (type {kind}) has size {size}, {left} bytes are left")]
    ComponentSize {
        /// Component index.
        index: usize,
        /// Its type.
        kind: u32,
        /// Its size field.
        size: u32,
        /// Bytes left in the packet.
        left: usize,
    },
    /// A count that is negative.
    #[error("{0} is negative")]
    Negative(&'static str),
    /// The body of a component does not fill its size exactly.
    #[error("component type {kind}: its body is {body} bytes, its contents {used}")]
    ComponentBody {
        /// Its type.
        kind: u32,
        /// Bytes of the body.
        body: usize,
        /// Bytes its counts need.
        used: usize,
    },
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], DataError> {
        if self.b.len() - self.at < n {
            return Err(DataError::Truncated {
                what,
                need: n,
                at: self.at,
                len: self.b.len(),
            });
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u32(&mut self, what: &'static str) -> Result<u32, DataError> {
        Ok(u32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4"),
        ))
    }
    fn i32(&mut self, what: &'static str) -> Result<i32, DataError> {
        Ok(i32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4"),
        ))
    }
    fn count(&mut self, what: &'static str) -> Result<usize, DataError> {
        let v = self.i32(what)?;
        usize::try_from(v).map_err(|_| DataError::Negative(what))
    }
    fn f32s<const N: usize>(&mut self, what: &'static str) -> Result<[f32; N], DataError> {
        let b = self.take(4 * N, what)?;
        Ok(std::array::from_fn(|i| {
            f32::from_le_bytes(b[4 * i..4 * i + 4].try_into().expect("4"))
        }))
    }
    /// Checks that `count` items of `size` bytes fit before reading them.
    fn fits(&self, count: usize, size: usize, what: &'static str) -> Result<(), DataError> {
        let need = count.saturating_mul(size);
        if self.b.len() - self.at < need {
            return Err(DataError::Truncated {
                what,
                need,
                at: self.at,
                len: self.b.len(),
            });
        }
        Ok(())
    }
}

impl DataFrame {
    /// The payload of a data packet with the components present.
    pub fn encode(&self) -> Vec<u8> {
        let mut comps: Vec<(Component, Vec<u8>)> = Vec::new();
        if let Some(m) = &self.markers {
            let mut b = Vec::with_capacity(8 + 12 * m.len());
            b.extend_from_slice(&(m.len() as u32).to_le_bytes());
            b.extend_from_slice(&0u16.to_le_bytes());
            b.extend_from_slice(&0u16.to_le_bytes());
            for p in m {
                for v in p {
                    b.extend_from_slice(&v.to_le_bytes());
                }
            }
            comps.push((Component::ThreeD, b));
        }
        if let Some(f) = &self.forces {
            let mut b = Vec::new();
            b.extend_from_slice(&(f.len() as i32).to_le_bytes());
            for p in f {
                b.extend_from_slice(&p.id.to_le_bytes());
                b.extend_from_slice(&(p.samples.len() as i32).to_le_bytes());
                b.extend_from_slice(&p.first_sample.to_le_bytes());
                for s in &p.samples {
                    for v in s {
                        b.extend_from_slice(&v.to_le_bytes());
                    }
                }
            }
            comps.push((Component::Force, b));
        }
        let mut out = Vec::new();
        out.extend_from_slice(&self.timestamp_us.to_le_bytes());
        out.extend_from_slice(&self.frame.to_le_bytes());
        out.extend_from_slice(&(comps.len() as u32).to_le_bytes());
        for (c, b) in comps {
            out.extend_from_slice(&((8 + b.len()) as u32).to_le_bytes());
            out.extend_from_slice(&c.type_id().to_le_bytes());
            out.extend_from_slice(&b);
        }
        out
    }

    /// Reads the payload of a data packet; components other than 3D and force are skipped.
    pub fn decode(payload: &[u8]) -> Result<DataFrame, DataError> {
        let mut r = Reader { b: payload, at: 0 };
        let timestamp_us = i64::from_le_bytes(r.take(8, "timestamp")?.try_into().expect("8"));
        let frame = r.u32("frame number")?;
        let n = r.u32("component count")? as usize;
        let mut out = DataFrame {
            timestamp_us,
            frame,
            markers: None,
            forces: None,
        };
        for index in 0..n {
            let size = r.u32("component size")?;
            let kind = r.u32("component type")?;
            let left = payload.len() - r.at;
            if (size as usize) < 8 || size as usize - 8 > left {
                return Err(DataError::ComponentSize {
                    index,
                    kind,
                    size,
                    left,
                });
            }
            let body = r.take(size as usize - 8, "component body")?;
            let mut c = Reader { b: body, at: 0 };
            match kind {
                1 => {
                    let count = c.u32("3D marker count")? as usize;
                    c.take(4, "3D drop rates")?;
                    c.fits(count, 12, "3D markers")?;
                    let mut m = Vec::with_capacity(count);
                    for _ in 0..count {
                        m.push(c.f32s::<3>("3D marker")?);
                    }
                    out.markers = Some(m);
                }
                4 => {
                    let plates = c.count("force plate count")?;
                    c.fits(plates, 12, "force plates")?;
                    let mut f = Vec::with_capacity(plates);
                    for _ in 0..plates {
                        let id = c.i32("plate id")?;
                        let count = c.count("force count")?;
                        let first_sample = c.i32("force number")?;
                        c.fits(count, 36, "force samples")?;
                        let mut samples = Vec::with_capacity(count);
                        for _ in 0..count {
                            samples.push(c.f32s::<9>("force sample")?);
                        }
                        f.push(PlateSamples {
                            id,
                            first_sample,
                            samples,
                        });
                    }
                    out.forces = Some(f);
                }
                _ => continue,
            }
            if c.at != body.len() {
                return Err(DataError::ComponentBody {
                    kind,
                    body: body.len(),
                    used: c.at,
                });
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> DataFrame {
        DataFrame {
            timestamp_us: 1_234_567,
            frame: 42,
            markers: Some(vec![[1.0, 2.0, 3.0], [f32::NAN; 3]]),
            forces: Some(vec![PlateSamples {
                id: 1,
                first_sample: 84,
                samples: vec![[1.0; 9], [2.0; 9]],
            }]),
        }
    }

    #[test]
    fn round_trip_nan_and_every_truncation() {
        let f = frame();
        let bytes = f.encode();
        let back = DataFrame::decode(&bytes).unwrap();
        assert_eq!(back.timestamp_us, f.timestamp_us);
        assert_eq!(back.forces, f.forces);
        let m = back.markers.unwrap();
        assert_eq!(m[0], [1.0, 2.0, 3.0]);
        assert!(m[1].iter().all(|v| v.is_nan()));
        // Every cut of the packet is an error, never a panic or a shorter frame.
        for n in 0..bytes.len() {
            assert!(DataFrame::decode(&bytes[..n]).is_err(), "cut at {n}");
        }
        assert_eq!(to_wire_mm(1.25), 1250.0);
        assert_eq!(from_wire_mm(1250.0), 1.25);
    }

    #[test]
    fn lying_counts_are_errors() {
        let mut bytes = frame().encode();
        // The 3D marker count (after 16 bytes of frame header and 8 of component header).
        bytes[24..28].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(matches!(
            DataFrame::decode(&bytes),
            Err(DataError::Truncated { .. })
        ));
        let mut bytes = frame().encode();
        bytes[24..28].copy_from_slice(&1u32.to_le_bytes());
        assert!(matches!(
            DataFrame::decode(&bytes),
            Err(DataError::ComponentBody { .. })
        ));
        let mut bytes = frame().encode();
        bytes[16..20].copy_from_slice(&4u32.to_le_bytes());
        assert!(matches!(
            DataFrame::decode(&bytes),
            Err(DataError::ComponentSize { .. })
        ));
    }
}
