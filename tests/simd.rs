//! The SIMD packet kernels (`Field::value8`, `Field::value_gradient8`) against the scalar
//! references (`value`, `value_gradient`), for every filter on every lattice it exists on, in both
//! storage layouts: random points inside the volume, points exactly on cell / octant /
//! tetrahedron boundaries, and points at the edges and outside (clamp-to-edge), on random-valued
//! volumes and on Marschner–Lobb. Also the samplers built by `recon::build::dispatch` with each
//! gradient method, and the SIMD helpers themselves (rounding rule, pair and quad loads).
//!
//! Tolerances: values 1e-5 absolute; gradients 1e-5 relative to max(1, |g|) (4e-5 for the box
//! splines' table kernels, `table_factor`). On boundaries only values are compared, since the
//! analytic gradients of C⁰ filters jump there.

use bravais::lattice::Lattice;
use bravais::prepare::gradients;
use bravais::recon::build::{Inputs, dispatch};
use bravais::recon::conformance::PacketsMatchScalar;
use bravais::recon::simd::{self, F8, I8, P8};
use bravais::recon::{FilterKind, GradientMethod};
use bravais::volume::synth::{Signal, sample_box, sample_fn};
use bravais::volume::{Layout, Normalize, RawSamples, Volume};
use glam::Vec3;

mod common;
use common::rng::Rng;

const LAYOUTS: [Layout; 2] = [Layout::Separate, Layout::Interleaved];

/// A volume of random values in [0,1], unit coset spacing, origin (0.25, −0.5, 0.125),
/// non-cubic dims so that the axes' strides differ.
fn random_volume(lattice: Lattice, dims: [usize; 3], layout: Layout, seed: u64) -> Volume {
    let mut rng = Rng::new(seed);
    let n = lattice.cosets() * dims[0] * dims[1] * dims[2];
    let vals: Vec<f64> = (0..n).map(|_| rng.f64()).collect();
    let idx = std::cell::Cell::new(0usize);
    sample_fn(lattice, 1.0, [0.25, -0.5, 0.125], dims, layout, |_| {
        let i = idx.get();
        idx.set(i + 1);
        vals[i]
    })
    .unwrap()
}

/// Marschner–Lobb on `lattice` over a box slightly inside [−1, 1]³.
fn ml_volume(lattice: Lattice, layout: Layout) -> Volume {
    let h = lattice.coset_spacing_for(2.0 / 24.0);
    let n = (1.9 / h) as usize + 1;
    sample_box(
        Signal::ML,
        lattice,
        h,
        [-0.95; 3],
        [n, n + 1, n - 1],
        layout,
    )
    .unwrap()
}

/// Checks every filter of the table that exists on `vol`'s lattice (the exact signal aside):
/// its packet values (and gradients, with `gradients`) against its scalar ones at `pts`.
fn check_filters(vol: &Volume, what: &str, pts: &[Vec3], gradients: bool) {
    let inputs = Inputs {
        volume: vol,
        signal: None,
        gradients: None,
        records: None,
        coefficients: None,
    };
    for f in FilterKind::on_lattice(vol.lattice()) {
        let check = PacketsMatchScalar {
            points: pts,
            what: format!("{}/{f} {:?} {what}", vol.lattice(), vol.layout()),
            gradients,
            gradient_factor: table_factor(f),
        };
        dispatch(&inputs, f, GradientMethod::Filter, check)
            .unwrap()
            .unwrap_or_else(|e| panic!("{e}"));
    }
}

/// The box splines' packet kernels sum each piece's polynomial coefficients from up to 20 terms
/// of both signs in `f32` and evaluate a degree-5 (3) polynomial in monomials; their scalar
/// references sum the weights in `f64`. The gradient (up to 5 times the monomial's size) then
/// differs by a few 1e-5 of its size, not 1e-5.
fn table_factor(f: FilterKind) -> f32 {
    match f {
        FilterKind::QuinticBoxSpline | FilterKind::SixDirectionBoxSpline => 4.0,
        _ => 1.0,
    }
}

/// World point of coset-0 index coordinates `u`.
fn world(vol: &Volume, u: [f64; 3]) -> Vec3 {
    let (o, h) = (vol.origin(), vol.spacing());
    Vec3::new(
        (o[0] + h[0] * u[0]) as f32,
        (o[1] + h[1] * u[1]) as f32,
        (o[2] + h[2] * u[2]) as f32,
    )
}

/// Random points with index coordinates in `[lo, hi]` per axis (`hi` relative to `dims − 1`).
fn random_points(vol: &Volume, rng: &mut Rng, count: usize, lo: f64, hi: f64) -> Vec<Vec3> {
    let d = vol.dims();
    (0..count)
        .map(|_| {
            world(
                vol,
                [0, 1, 2].map(|k| rng.range(lo, (d[k] - 1) as f64 + hi)),
            )
        })
        .collect()
}

/// Points on the boundaries of every filter's pieces: half-unit coordinates `U = 2u` snapped to
/// integers (cell faces, octant faces, Voronoi ties), to the box-spline knot planes
/// `U_x ± U_y`, `U_x ± U_z`, `U_y ± U_z` even, and to the planes where two fractions of the box
/// spline tie, in every combination, plus points on lattice edges and corners.
fn boundary_points(vol: &Volume, rng: &mut Rng, count: usize) -> Vec<Vec3> {
    let d = vol.dims();
    let mut out = Vec::with_capacity(count);
    while out.len() < count {
        let mut uu = [0, 1, 2].map(|k| rng.range(-2.0, 2.0 * (d[k] - 1) as f64 + 2.0));
        for _ in 0..1 + rng.below(3) {
            let (k, l) = (rng.below(3), rng.below(3));
            match rng.below(5) {
                // a coordinate on the half-unit grid (integer or half-integer index)
                0 | 1 => uu[k] = uu[k].round(),
                // a quarter-unit (Voronoi faces of nearest neighbour)
                2 => uu[k] = (uu[k] * 2.0).round() / 2.0,
                // U_k ± U_l even (box-spline knot planes; fraction ties)
                _ if k != l => {
                    let sign = if rng.below(2) == 0 { 1.0 } else { -1.0 };
                    let s = uu[k] + sign * uu[l];
                    uu[l] += sign * (2.0 * (s / 2.0).round() - s);
                }
                _ => uu[k] = uu[k].round(),
            }
        }
        out.push(world(vol, uu.map(|v| v / 2.0)));
    }
    // lattice corners, edges and faces of the volume, exactly
    for &x in &[0.0, 0.5, (d[0] - 1) as f64 - 0.5, (d[0] - 1) as f64] {
        for &y in &[0.0, (d[1] - 1) as f64] {
            for &z in &[0.0, 0.5, (d[2] - 1) as f64] {
                out.push(world(vol, [x, y, z]));
            }
        }
    }
    while !out.len().is_multiple_of(8) {
        out.push(world(vol, [0.0; 3]));
    }
    out
}

/// Far-away points (clamping far outside, huge index coordinates; within 2.8e6 spacings, where
/// the scalar FCC nearest-neighbour parity sum is still exact in `f32`).
fn far_points(vol: &Volume, rng: &mut Rng) -> Vec<Vec3> {
    let mut v = random_points(vol, rng, 64, -1.0e6, 1.0e6);
    for s in [-1.0e5f32, 1.0e5, 2.0e6] {
        v.push(Vec3::splat(s));
        v.push(Vec3::new(s, 0.0, -s));
    }
    while !v.len().is_multiple_of(8) {
        v.push(Vec3::ZERO);
    }
    v
}

/// All point sets on one volume, every filter.
fn check_volume(vol: &Volume, seed: u64) {
    let mut rng = Rng::new(seed);
    let inside = random_points(vol, &mut rng, 4000, 0.0, 0.0);
    let boundary = boundary_points(vol, &mut rng, 2000);
    let outside = random_points(vol, &mut rng, 2000, -6.0, 6.0);
    let far = far_points(vol, &mut rng);
    check_filters(vol, "inside", &inside, true);
    check_filters(vol, "boundary", &boundary, false);
    check_filters(vol, "outside", &outside, true);
    check_filters(vol, "far", &far, false);
}

#[test]
fn packets_equal_scalar_on_random_volumes() {
    for l in Lattice::ALL {
        for layout in LAYOUTS {
            check_volume(&random_volume(l, [7, 9, 8], layout, 11 + l as u64), 5);
            // thin volumes: rows too short for the pair / quad loads, and single samples
            for dims in [[1, 3, 2], [2, 1, 3], [3, 4, 1], [1, 1, 1]] {
                check_volume(&random_volume(l, dims, layout, 3), 7);
            }
        }
    }
}

/// A volume of random 8- or 16-bit samples (stored compactly, decoded in registers), the full
/// type range present so that the loads' masks and shifts see every bit.
fn compact_volume(lattice: Lattice, dims: [usize; 3], layout: Layout, bits16: bool) -> Volume {
    let mut rng = Rng::new(21 + bits16 as u64);
    let n = lattice.cosets() * dims[0] * dims[1] * dims[2];
    let top = if bits16 { 65535.0 } else { 255.0 };
    let mut v: Vec<f64> = (0..n).map(|_| (rng.f64() * top).round()).collect();
    v[0] = 0.0;
    v[n - 1] = top;
    let raw = if bits16 {
        RawSamples::I16(v.iter().map(|&x| (x - 32768.0) as i16).collect())
    } else {
        RawSamples::U8(v.iter().map(|&x| x as u8).collect())
    };
    let vol = Volume::new(
        lattice,
        dims,
        [1.0; 3],
        [0.25, -0.5, 0.125],
        layout,
        &raw,
        Normalize::DataRange,
    )
    .unwrap();
    assert!(vol.is_compact());
    vol
}

#[test]
fn packets_equal_scalar_on_compact_volumes() {
    for l in Lattice::ALL {
        for layout in LAYOUTS {
            for bits16 in [false, true] {
                check_volume(&compact_volume(l, [7, 9, 8], layout, bits16), 13);
                check_volume(&compact_volume(l, [1, 3, 5], layout, bits16), 17);
            }
        }
    }
}

/// Bricked storage (the axis terms of `Grid8` change, pair and quad loads are off), with
/// partial bricks, on `f32` and compact samples.
#[test]
fn packets_equal_scalar_on_bricked_volumes() {
    for l in Lattice::ALL {
        for layout in LAYOUTS {
            for brick in [2, 4, 8] {
                let v = random_volume(l, [7, 9, 11], layout, 31).with_bricks(brick);
                check_volume(&v, 19);
                check_volume(
                    &compact_volume(l, [9, 5, 6], layout, true).with_bricks(brick),
                    23,
                );
            }
        }
    }
}

#[test]
fn packets_equal_scalar_on_marschner_lobb() {
    for l in Lattice::ALL {
        for layout in LAYOUTS {
            check_volume(&ml_volume(l, layout), 9);
        }
    }
}

/// Packets built like the renderer's: 8 consecutive samples along a ray.
#[test]
fn packets_along_rays_equal_scalar() {
    for l in Lattice::ALL {
        let vol = random_volume(l, [10, 8, 9], Layout::Interleaved, 2);
        let mut rng = Rng::new(4);
        let mut pts = Vec::new();
        for _ in 0..200 {
            let o = random_points(&vol, &mut rng, 1, -2.0, 2.0)[0];
            let d = Vec3::new(
                rng.range(-1.0, 1.0) as f32,
                rng.range(-1.0, 1.0) as f32,
                rng.range(-1.0, 1.0) as f32,
            )
            .normalize_or(Vec3::X);
            let t = F8::new(std::array::from_fn(|i| i as f32 * 0.5));
            pts.extend(P8::along(o, d, t).points());
        }
        check_filters(&vol, "rays", &pts, true);
    }
}

#[test]
fn dispatched_samplers_match_scalar() {
    for l in Lattice::ALL {
        for layout in LAYOUTS {
            let vol = ml_volume(l, layout);
            let grads = gradients::precompute(&vol);
            let mut rng = Rng::new(21);
            let pts = random_points(&vol, &mut rng, 800, -1.0, 1.0);
            for f in FilterKind::all().filter(|f| f.supports(l)) {
                let inputs = Inputs {
                    volume: &vol,
                    signal: Some(Signal::ML),
                    gradients: Some(&grads),
                    records: None,
                    coefficients: None,
                };
                for m in [
                    GradientMethod::Filter,
                    GradientMethod::Central,
                    GradientMethod::Precomputed,
                ] {
                    // Central differences divide value differences by 2δ: a wider tolerance.
                    let check = PacketsMatchScalar {
                        points: &pts,
                        what: format!("{l}/{f} {layout:?} {}", m.name()),
                        gradients: true,
                        gradient_factor: 4.0,
                    };
                    dispatch(&inputs, f, m, check)
                        .unwrap()
                        .unwrap_or_else(|e| panic!("{e}"));
                }
            }
        }
    }
}

#[test]
fn round_is_half_away_from_zero() {
    let mut xs: Vec<f32> = vec![
        0.5,
        -0.5,
        1.5,
        -1.5,
        2.5,
        -2.5,
        0.5f32.next_down(),
        -0.5f32.next_down(),
        0.5f32.next_up(),
        1.5f32.next_down(),
        2.5f32.next_up(),
        0.0,
        -0.0,
        4194304.5,
        8388607.5,
        8388608.0,
        8388609.0,
        16777217.0,
        1e30,
        -1e30,
        f32::INFINITY,
        f32::NEG_INFINITY,
    ];
    // every half-integer up to 2^12 and its neighbours, and a sweep of bit patterns
    for k in 0..8192 {
        let h = k as f32 * 0.5;
        xs.extend([
            h,
            h.next_up(),
            h.next_down(),
            -h,
            -h.next_up(),
            -h.next_down(),
        ]);
    }
    let mut bits = 0u32;
    while let Some(b) = bits.checked_add(40_009) {
        xs.push(f32::from_bits(b));
        bits = b;
    }
    xs.retain(|x| !x.is_nan());
    while !xs.len().is_multiple_of(8) {
        xs.push(0.0);
    }
    for c in xs.chunks_exact(8) {
        let r = simd::round(F8::new(c.try_into().unwrap())).to_array();
        for (x, r) in c.iter().zip(r) {
            assert_eq!(r.to_bits(), x.round().to_bits(), "round({x:e}) = {r:e}");
        }
    }
}

#[test]
fn pair_and_quad_loads() {
    let data: Vec<f32> = (0..40).map(|v| v as f32).collect();
    let idx = I8::new([0, 5, 36, 17, 2, 9, 30, 1]);
    // SAFETY: every index + 3 < 40.
    let (lo, hi) = unsafe { simd::gather_pairs(&data, idx) };
    let q = unsafe { simd::gather_quads(&data, idx) };
    for (l, &i) in idx.to_array().iter().enumerate() {
        assert_eq!(lo.to_array()[l], i as f32);
        assert_eq!(hi.to_array()[l], (i + 1) as f32);
        for (j, qj) in q.iter().enumerate() {
            assert_eq!(qj.to_array()[l], (i as usize + j) as f32);
        }
    }
    // Compact samples, with the top bits set so that shifts and masks are exercised.
    let b8: Vec<u8> = (0..40).map(|v| 255 - v as u8 * 3).collect();
    let b16: Vec<u16> = (0..40).map(|v| 65535 - v as u16 * 997).collect();
    // SAFETY: as above.
    let (g8, g16) = unsafe {
        (
            simd::gather_compact(&b8, idx),
            simd::gather_compact(&b16, idx),
        )
    };
    let (p8, p16) = unsafe {
        (
            simd::gather_pairs_compact(&b8, idx),
            simd::gather_pairs_compact(&b16, idx),
        )
    };
    let (q8, q16) = unsafe {
        (
            simd::gather_quads_compact(&b8, idx),
            simd::gather_quads_compact(&b16, idx),
        )
    };
    for (l, &i) in idx.to_array().iter().enumerate() {
        let i = i as usize;
        assert_eq!(g8.to_array()[l], b8[i] as f32);
        assert_eq!(g16.to_array()[l], b16[i] as f32);
        assert_eq!(
            (p8.0.to_array()[l], p8.1.to_array()[l]),
            (b8[i] as f32, b8[i + 1] as f32)
        );
        assert_eq!(
            (p16.0.to_array()[l], p16.1.to_array()[l]),
            (b16[i] as f32, b16[i + 1] as f32)
        );
        for j in 0..4 {
            assert_eq!(q8[j].to_array()[l], b8[i + j] as f32, "u8 quad {j}");
            assert_eq!(q16[j].to_array()[l], b16[i + j] as f32, "u16 quad {j}");
        }
    }
}

/// Voxel records (`volume::records`, `recon::records`) on 8-bit (4-byte records) and 16-bit
/// (8-byte records) CC volumes: the packet value equals the trilinear scalar reference and the
/// packet gradient the records' scalar gradient (both to 1e-5); the record gradient is within
/// `Records::gradient_bound` of the precomputed gradient it quantises, on random, boundary,
/// outside and far points.
#[test]
fn voxel_records_match_their_references_within_the_quantisation_bound() {
    use bravais::recon::records::RecordTrilinear;
    use bravais::recon::trilinear::Trilinear;
    use bravais::recon::{Field, Precomputed, Sampler};
    use bravais::volume::records::Records;
    for bits16 in [false, true] {
        for dims in [[7, 9, 8], [2, 3, 5], [16, 5, 6]] {
            let vol = compact_volume(Lattice::Cc, dims, Layout::Separate, bits16);
            let g = gradients::precompute(&vol);
            let rec = Records::build(&vol, &g).expect("records apply to compact CC volumes");
            assert_eq!(rec.record_bytes(), if bits16 { 8 } else { 4 });
            let sampler = RecordTrilinear::new(&vol, &rec);
            let exact = Precomputed {
                value: Trilinear::new(&vol),
                components: [0, 1, 2].map(|k| Trilinear::new(&g[k])),
            };
            let bound = rec.gradient_bound();
            assert!(bound.iter().all(|&b| b > 0.0));
            let mut rng = Rng::new(31 + bits16 as u64);
            let mut pts = random_points(&vol, &mut rng, 2000, 0.0, 0.0);
            pts.extend(boundary_points(&vol, &mut rng, 1000));
            pts.extend(random_points(&vol, &mut rng, 1000, -3.0, 3.0));
            pts.extend(far_points(&vol, &mut rng));
            for chunk in pts.chunks_exact(8) {
                let p8 = P8::from_points(chunk.try_into().unwrap());
                let (v8, g8) = sampler.value_gradient8(&p8);
                assert_eq!(v8.to_array(), sampler.value8(&p8).to_array());
                for (l, &p) in chunk.iter().enumerate() {
                    let what = format!("{}-bit {dims:?} at {p:?}", if bits16 { 16 } else { 8 });
                    let v = exact.value.value(p);
                    assert_eq!(sampler.value(p), v);
                    assert!((v8.to_array()[l] - v).abs() <= 1e-5, "{what}: value");
                    let gs = sampler.gradient(p);
                    let gp = g8.lane(l);
                    let tol = 1e-5 * gs.length().max(1.0);
                    assert!((gp - gs).abs().max_element() <= tol, "{what}: {gp} vs {gs}");
                    let ge = exact.gradient(p);
                    for k in 0..3 {
                        let slack = 1e-5 * ge[k].abs().max(1.0);
                        assert!(
                            (gs[k] - ge[k]).abs() <= bound[k] + slack,
                            "{what}: component {k} {} vs {} (bound {})",
                            gs[k],
                            ge[k],
                            bound[k]
                        );
                    }
                }
            }
        }
    }
    // Records apply to compact CC volumes in linear storage only.
    let cc = compact_volume(Lattice::Cc, [7, 9, 8], Layout::Separate, false);
    let bricked = cc.with_bricks(4);
    assert!(Records::build(&bricked, &gradients::precompute(&bricked)).is_none());
    let bcc = compact_volume(Lattice::Bcc, [7, 9, 8], Layout::Separate, false);
    assert!(Records::build(&bcc, &gradients::precompute(&bcc)).is_none());
    let f32s = random_volume(Lattice::Cc, [7, 9, 8], Layout::Separate, 3);
    assert!(Records::build(&f32s, &gradients::precompute(&f32s)).is_none());
}
