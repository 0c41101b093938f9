//! Voxel records: a sample and its precomputed gradient side by side, so that one load per cell
//! corner (one wider load per x-pair of corners) brings all four channels.
//!
//! With `gradient = "precomputed"` a shaded sample reads the value and three gradient
//! components: four reconstructions from four arrays, four cache lines per corner. A record packs
//! the four channels of one voxel into one word:
//!
//! | source | record | value | gradient component `k` |
//! |---|---|---|---|
//! | 8-bit  | 4 bytes ([`RecordData::R4`]) | the `u8` code, bits 0–7 | `i8`, bits `8(k+1)…` |
//! | 16-bit | 8 bytes ([`RecordData::R8`]) | the `u16` code, bits 0–15 | `i16`, bits `16(k+1)…` |
//!
//! The value is the volume's own compact code, decoded by the volume's own `u·scale + bias`, so
//! a record reconstructs exactly the value the volume does. Gradient component `k` (the
//! precomputed lattice gradient, `prepare::gradients`) is quantised with one scale per axis
//! over the volume, `q_k = max |g_k| / M` (`M` = 127 or 32767) and `n = round(g_k / q_k)`; it
//! decodes as `n · q_k`, within `q_k / 2` of the precomputed component at every voxel, and so
//! (trilinear weights are non-negative and sum to one) within `q_k / 2` of the precomputed
//! gradient's reconstruction at every point ([`Records::gradient_bound`]).
//!
//! Records exist for CC volumes of 8- or 16-bit samples in linear storage (the trilinear record
//! kernel, `recon::records`); bricked, `f32`, BCC and FCC volumes keep separate arrays.

use super::{Decode, SampleSlice, Volume};
use crate::lattice::Lattice;

/// The packed records, one per voxel in the volume's own (linear, x-fastest) order.
#[derive(Clone, Debug)]
pub enum RecordData {
    /// `u8` value and three `i8` gradient components.
    R4(Vec<u32>),
    /// `u16` value and three `i16` gradient components.
    R8(Vec<u64>),
}

/// A volume's voxel records (see the module documentation).
#[derive(Clone, Debug)]
pub struct Records {
    data: RecordData,
    value: Decode,
    /// `q_k`: the gradient component of code `n` is `n · q_k`.
    grad_scale: [f32; 3],
}

impl Records {
    /// The records of `vol` with its precomputed `gradients`, or `None` where records do not
    /// apply (not CC, `f32` samples, bricked storage, fewer than 2 samples along x).
    pub fn build(vol: &Volume, gradients: &[Volume; 3]) -> Option<Records> {
        if vol.lattice() != Lattice::Cc || vol.brick() != 1 || vol.dims()[0] < 2 {
            return None;
        }
        let (samples, value) = vol.samples();
        let n = vol.sample_count();
        let grad = |k: usize, i: usize| gradients[k].value(i);
        let max = |k: usize| (0..n).map(|i| grad(k, i).abs()).fold(0.0f32, f32::max);
        // Record `i` for `bits`-bit channels: the value code in the low channel, gradient
        // component `k` as a two's-complement code in channel `k + 1`; and the scales `q_k`.
        let pack = |bits: u32, value: &dyn Fn(usize) -> u64| {
            let levels = ((1u64 << (bits - 1)) - 1) as f32;
            let q = [0, 1, 2].map(|k| {
                let m = max(k);
                if m > 0.0 && m.is_finite() {
                    m / levels
                } else {
                    1.0
                }
            });
            let mask = (1u64 << bits) - 1;
            let record = |i: usize| {
                (0..3).fold(value(i), |r, k| {
                    let code = (grad(k, i) / q[k]).round().clamp(-levels, levels) as i64;
                    r | ((code as u64 & mask) << (bits * (k as u32 + 1)))
                })
            };
            ((0..n).map(record).collect::<Vec<u64>>(), q)
        };
        let (data, grad_scale) = match samples {
            SampleSlice::U8(v) => {
                let (r, q) = pack(8, &|i| v[i] as u64);
                (RecordData::R4(r.into_iter().map(|w| w as u32).collect()), q)
            }
            SampleSlice::U16(v) => {
                let (r, q) = pack(16, &|i| v[i] as u64);
                (RecordData::R8(r), q)
            }
            SampleSlice::F32(_) => return None,
        };
        Some(Records {
            data,
            value,
            grad_scale,
        })
    }

    /// The packed records.
    pub fn data(&self) -> &RecordData {
        &self.data
    }

    /// The value decoding (the volume's).
    pub fn value_decode(&self) -> Decode {
        self.value
    }

    /// `q_k` per axis.
    pub fn grad_scale(&self) -> [f32; 3] {
        self.grad_scale
    }

    /// `q_k / 2`: the largest difference, per component, between a record gradient and the
    /// precomputed gradient it quantises, at voxels and (by convexity of the trilinear weights)
    /// everywhere between them.
    pub fn gradient_bound(&self) -> [f32; 3] {
        self.grad_scale.map(|q| q / 2.0)
    }

    /// Bytes per record (4 or 8).
    pub fn record_bytes(&self) -> usize {
        match self.data {
            RecordData::R4(_) => 4,
            RecordData::R8(_) => 8,
        }
    }
}
