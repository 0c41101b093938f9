//! Gradients precomputed on the lattice (RECONSTRUCTION.md §5.1–§5.2), stored as three volumes
//! of the same geometry and reconstructed with the scene's filter.
//!
//! * **CC**: central differences `g_k = (f(x + h e_k) − f(x − h e_k)) / 2h_k`; one-sided
//!   differences on the first and last sample of an axis.
//! * **BCC**: the 8 first neighbours `d = (h/2)(±1,±1,±1)` (all in the other coset) satisfy
//!   `Σ d dᵀ = 2h² I` and `Σ d = 0`, so the least-squares gradient is
//!   `g = (1/2h²) Σ d f(x + d) = (1/4h) Σ sign(d) f(x + d)`.
//! * **FCC**: the 12 first neighbours `(h/2)(±1,±1,0)` and permutations give the same
//!   `Σ d dᵀ = 2h² I`, so again `g = (1/4h) Σ (2d/h) f(x + d)`.
//!
//! All three are exact for quadratics (the odd moments vanish) and second-order accurate. Near
//! the boundary BCC/FCC neighbours are read clamp-to-edge, like every other read.
//!
//! Storage: the gradient of an 8- or 16-bit source is kept as 16-bit values over each
//! component's own range (`volume::samples::quantize_u16`, an error of at most 1/131070 of that
//! range, far below the source's own quantisation), so the three components take 6 bytes per
//! sample instead of 12; the gradient of an `f32` source stays `f32`.

use crate::lattice::Lattice;
use crate::recon::grid::at_half_units;
use crate::volume::Volume;

/// Half-unit offsets of the first neighbours of a BCC (8) or FCC (12) point.
fn first_neighbours(lattice: Lattice) -> Vec<[i64; 3]> {
    let mut out = Vec::new();
    match lattice {
        Lattice::Cc => {}
        Lattice::Bcc => {
            for x in [-1, 1] {
                for y in [-1, 1] {
                    for z in [-1, 1] {
                        out.push([x, y, z]);
                    }
                }
            }
        }
        Lattice::Fcc => {
            for a in [-1, 1] {
                for b in [-1, 1] {
                    out.push([a, b, 0]);
                    out.push([a, 0, b]);
                    out.push([0, a, b]);
                }
            }
        }
    }
    out
}

/// The three gradient components of `vol`, each a volume of the same geometry and layout.
///
/// In a volume with no data ([`Volume::no_data`]), a neighbour without data is replaced by the
/// sample itself (on CC: the one-sided difference, as at the border), and a sample without data
/// gets a zero gradient, so gradients stay finite wherever the value is.
pub fn precompute(vol: &Volume) -> [Volume; 3] {
    let lattice = vol.lattice();
    let h = vol.spacing();
    let dims = vol.dims();
    let nb = first_neighbours(lattice);
    let offsets = lattice.offsets();
    let holes = vol.no_data() > 0;
    [0usize, 1, 2].map(|axis| {
        vol.map_samples(vol.is_compact(), |c, i, j, k| match lattice {
            Lattice::Cc => {
                let idx = [i, j, k];
                let n = dims[axis] as i64;
                let (mut lo, mut hi) = (idx, idx);
                lo[axis] = (idx[axis] - 1).max(0);
                hi[axis] = (idx[axis] + 1).min(n - 1);
                let at = |q: [i64; 3]| vol.at(0, q[0], q[1], q[2]);
                let (mut a, mut b) = (at(lo), at(hi));
                if holes {
                    let centre = at(idx);
                    if centre.is_nan() {
                        return 0.0;
                    }
                    if a.is_nan() {
                        (a, lo) = (centre, idx);
                    }
                    if b.is_nan() {
                        (b, hi) = (centre, idx);
                    }
                }
                let span = (hi[axis] - lo[axis]) as f64 * h[axis];
                if span == 0.0 {
                    return 0.0;
                }
                ((b - a) as f64 / span) as f32
            }
            _ => {
                // half-unit position of this sample: 2j + 2o_c
                let o = offsets[c];
                let base = [
                    2 * i + (2.0 * o[0]) as i64,
                    2 * j + (2.0 * o[1]) as i64,
                    2 * k + (2.0 * o[2]) as i64,
                ];
                let centre = if holes {
                    let v = at_half_units(vol, base);
                    if v.is_nan() {
                        return 0.0;
                    }
                    v
                } else {
                    0.0
                };
                let mut acc = 0.0f64;
                for d in &nb {
                    if d[axis] == 0 {
                        continue;
                    }
                    let q = [base[0] + d[0], base[1] + d[1], base[2] + d[2]];
                    let v = at_half_units(vol, q);
                    let v = if v.is_nan() { centre } else { v };
                    acc += d[axis] as f64 * v as f64;
                }
                (acc / (4.0 * h[0])) as f32
            }
        })
    })
}
