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
        let quantiser = |levels: f32| {
            let q = [0, 1, 2].map(|k| {
                let m = max(k);
                if m > 0.0 && m.is_finite() {
                    m / levels
                } else {
                    1.0
                }
            });
            let code = move |k: usize, g: f32| (g / q[k]).round().clamp(-levels, levels) as i32;
            (q, code)
        };
        let (data, grad_scale) = match samples {
            SampleSlice::U8(v) => {
                let (q, code) = quantiser(i8::MAX as f32);
                let rec = (0..n)
                    .map(|i| {
                        let g =
                            |k: usize| (code(k, grad(k, i)) as i8 as u8 as u32) << (8 * (k + 1));
                        v[i] as u32 | g(0) | g(1) | g(2)
                    })
                    .collect();
                (RecordData::R4(rec), q)
            }
            SampleSlice::U16(v) => {
                let (q, code) = quantiser(i16::MAX as f32);
                let rec = (0..n)
                    .map(|i| {
                        let g =
                            |k: usize| (code(k, grad(k, i)) as i16 as u16 as u64) << (16 * (k + 1));
                        v[i] as u64 | g(0) | g(1) | g(2)
                    })
                    .collect();
                (RecordData::R8(rec), q)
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

    /// Bytes of the records.
    pub fn bytes(&self) -> usize {
        match &self.data {
            RecordData::R4(v) => v.len() * 4,
            RecordData::R8(v) => v.len() * 8,
        }
    }
}
