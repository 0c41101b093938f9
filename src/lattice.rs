//! The three cubic lattices and their Cartesian cosets (RECONSTRUCTION.md §1).
//!
//! Every lattice here is a union of Cartesian *cosets* `o + h·Z³ + h·o_k`, where `h` is the
//! coset (sub-grid) spacing and `o_k` the coset offset in units of `h`:
//!
//! | lattice | cosets | offsets `o_k`                                   | density |
//! |---------|--------|-------------------------------------------------|---------|
//! | CC      | 1      | (0,0,0)                                         | 1/h³    |
//! | BCC     | 2      | (0,0,0), (½,½,½)                                | 2/h³    |
//! | FCC     | 4      | (0,0,0), (0,½,½), (½,0,½), (½,½,0)              | 4/h³    |
//!
//! For an equal sample count the *CC-equivalent spacing* `h_cc = (volume per sample)^(1/3)` is the
//! same on all three, which gives the equal-density rule `h_bcc = 2^(1/3)·h_cc` and
//! `h_fcc = 4^(1/3)·h_cc` (§1.3). bravais expresses ray step lengths as fractions of `h_cc`, so
//! CC, BCC and FCC volumes of equal sample count are marched with equal steps.

crate::named_enum! {
    /// A cubic sampling lattice.
    #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
    pub enum Lattice("lattice") {
        /// Cartesian cubic: one coset.
        Cc = "cc" | "cartesian" => "Cartesian cubic (one coset)",
        /// Body-centred cubic: two cosets.
        Bcc = "bcc" => "body-centred cubic (two cosets)",
        /// Face-centred cubic: four cosets.
        Fcc = "fcc" => "face-centred cubic (four cosets)",
    }
}

const CC_OFFSETS: [[f32; 3]; 1] = [[0.0, 0.0, 0.0]];
const BCC_OFFSETS: [[f32; 3]; 2] = [[0.0, 0.0, 0.0], [0.5, 0.5, 0.5]];
const FCC_OFFSETS: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [0.0, 0.5, 0.5],
    [0.5, 0.0, 0.5],
    [0.5, 0.5, 0.0],
];

impl Lattice {
    /// Number of Cartesian cosets.
    pub fn cosets(self) -> usize {
        self.offsets().len()
    }

    /// Coset offsets in units of the coset spacing `h` (thesis Table 3.2, §1.2).
    pub fn offsets(self) -> &'static [[f32; 3]] {
        match self {
            Lattice::Cc => &CC_OFFSETS,
            Lattice::Bcc => &BCC_OFFSETS,
            Lattice::Fcc => &FCC_OFFSETS,
        }
    }

    /// Ratio `h / h_cc` between the coset spacing and the CC-equivalent spacing:
    /// `cosets^(1/3)`, i.e. 1, 2^(1/3), 4^(1/3) (§1.3).
    pub fn spacing_factor(self) -> f64 {
        (self.cosets() as f64).cbrt()
    }

    /// Coset spacing that gives the sample density of a CC lattice with spacing `h_cc`.
    pub fn coset_spacing_for(self, h_cc: f64) -> f64 {
        h_cc * self.spacing_factor()
    }

    /// CC-equivalent spacing of a lattice with coset spacing `h`: `h / cosets^(1/3)`.
    pub fn cc_equivalent(self, h: f64) -> f64 {
        h / self.spacing_factor()
    }
}

/// Nearest lattice point in the scaled-integer ("half-unit") form of §1.1 and §4.
///
/// `u` is a position in half-units of the coset spacing relative to the coset-0 origin,
/// `U = 2(p − o)/h`. The result is the nearest lattice point in the same units, together with
/// its coset:
/// * CC: `round(U/2)·2`; coset 0.
/// * BCC: round in each coset (all-even and all-odd `U`) and keep the closer (Voronoi cell: the
///   truncated octahedron).
/// * FCC: the Conway–Sloane rule for D₃ — round; if the coordinate sum is odd, re-round the
///   coordinate with the largest rounding error the other way (Voronoi cell: the rhombic
///   dodecahedron).
pub fn nearest_point_half_units(lattice: Lattice, u: [f64; 3]) -> ([i64; 3], usize) {
    match lattice {
        Lattice::Cc => {
            let r = u.map(|c| 2 * (c / 2.0).round() as i64);
            (r, 0)
        }
        Lattice::Bcc => {
            let even = u.map(|c| 2 * (c / 2.0).round() as i64);
            let odd = u.map(|c| 2 * ((c - 1.0) / 2.0).round() as i64 + 1);
            let d = |r: [i64; 3]| -> f64 { (0..3).map(|k| (u[k] - r[k] as f64).powi(2)).sum() };
            if d(odd) < d(even) {
                (odd, 1)
            } else {
                (even, 0)
            }
        }
        Lattice::Fcc => {
            let mut r = u.map(|c| c.round() as i64);
            if (r[0] + r[1] + r[2]).rem_euclid(2) == 1 {
                let mut worst = 0;
                let mut err = -1.0;
                for k in 0..3 {
                    let e = (u[k] - r[k] as f64).abs();
                    if e > err {
                        err = e;
                        worst = k;
                    }
                }
                r[worst] += if u[worst] > r[worst] as f64 { 1 } else { -1 };
            }
            let coset = fcc_coset_of(r);
            (r, coset)
        }
    }
}

/// FCC coset of a point in half-units from its parity pattern (§1.1):
/// (even,even,even)→0, (even,odd,odd)→1, (odd,even,odd)→2, (odd,odd,even)→3.
pub fn fcc_coset_of(u: [i64; 3]) -> usize {
    match (u[0].rem_euclid(2), u[1].rem_euclid(2), u[2].rem_euclid(2)) {
        (0, 0, 0) => 0,
        (0, 1, 1) => 1,
        (1, 0, 1) => 2,
        (1, 1, 0) => 3,
        _ => panic!("fcc_coset_of: {u:?} is not an FCC point (odd coordinate sum)"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_density_rule() {
        assert!((Lattice::Bcc.spacing_factor() - 2f64.cbrt()).abs() < 1e-12);
        assert!((Lattice::Fcc.spacing_factor() - 4f64.cbrt()).abs() < 1e-12);
        for l in Lattice::ALL {
            let h = l.coset_spacing_for(0.01);
            // density = cosets / h³ must equal 1 / h_cc³
            let density = l.cosets() as f64 / h.powi(3);
            assert!((density * 1e-6 - 1.0).abs() < 1e-9, "{l}");
            assert!((l.cc_equivalent(h) - 0.01).abs() < 1e-12);
        }
    }

    fn brute_nearest(lattice: Lattice, u: [f64; 3]) -> [i64; 3] {
        let mut best = [0; 3];
        let mut bd = f64::INFINITY;
        let c = u.map(|x| x.floor() as i64);
        for dx in -3..=3 {
            for dy in -3..=3 {
                for dz in -3..=3 {
                    let r = [c[0] + dx, c[1] + dy, c[2] + dz];
                    let ok = match lattice {
                        Lattice::Cc => r.iter().all(|v| v.rem_euclid(2) == 0),
                        Lattice::Bcc => {
                            let p = r[0].rem_euclid(2);
                            r.iter().all(|v| v.rem_euclid(2) == p)
                        }
                        Lattice::Fcc => (r[0] + r[1] + r[2]).rem_euclid(2) == 0,
                    };
                    if !ok {
                        continue;
                    }
                    let d: f64 = (0..3).map(|k| (u[k] - r[k] as f64).powi(2)).sum();
                    if d < bd {
                        bd = d;
                        best = r;
                    }
                }
            }
        }
        best
    }

    #[test]
    fn nearest_point_matches_brute_force() {
        let mut s = 0x1234_5678_u64;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for l in Lattice::ALL {
            for _ in 0..20000 {
                let u = [
                    rnd() * 20.0 - 10.0,
                    rnd() * 20.0 - 10.0,
                    rnd() * 20.0 - 10.0,
                ];
                let (r, _) = nearest_point_half_units(l, u);
                let b = brute_nearest(l, u);
                let d = |r: [i64; 3]| -> f64 { (0..3).map(|k| (u[k] - r[k] as f64).powi(2)).sum() };
                assert!(
                    (d(r) - d(b)).abs() < 1e-12,
                    "{l} at {u:?}: got {r:?}, want {b:?}"
                );
            }
        }
    }
}
