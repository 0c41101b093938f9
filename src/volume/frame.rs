//! Volume orientation: the world-space directions of a volume's axes.
//!
//! Files store each axis as a world vector (NRRD `space directions`, NIfTI qform/sform,
//! MetaImage `TransformMatrix`). bravais keeps the sample box axis-aligned in the volume's own
//! frame and renders an oriented volume by turning the camera into that frame
//! ([`crate::render::Domain::frame`]); with headlight shading every quantity the renderer uses
//! (ray positions, gradients, the light and view directions) is carried along by an orthogonal
//! map, so the image equals the render of the volume placed in world space.
//!
//! That needs an orthogonal frame. A sheared file's axes are replaced by the nearest orthogonal
//! matrix in the Frobenius norm, its polar factor `Q` of `A = Q·S`, computed by Higham's Newton
//! iteration `Q ← ½(Q + Q⁻ᵀ)`, which converges quadratically for every non-singular `A` and keeps
//! the sign of the determinant (a reflection stays a reflection: flipped axes render flipped).

/// Rows are the world-space vectors of the volume axes x, y, z.
pub type Axes = [[f64; 3]; 3];

/// The identity frame.
pub const IDENTITY: Axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn det(m: &Axes) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

/// `(m⁻¹)ᵀ` by cofactors, or `None` when `m` is (nearly) singular.
fn inverse_transpose(m: &Axes) -> Option<Axes> {
    let d = det(m);
    if !(d.is_finite() && d.abs() > 1e-12) {
        return None;
    }
    let c =
        |r0: usize, r1: usize, c0: usize, c1: usize| m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0];
    // cofactor matrix C; (m⁻¹)ᵀ = C / det
    let cof = [
        [c(1, 2, 1, 2), -c(1, 2, 0, 2), c(1, 2, 0, 1)],
        [-c(0, 2, 1, 2), c(0, 2, 0, 2), -c(0, 2, 0, 1)],
        [c(0, 1, 1, 2), -c(0, 1, 0, 2), c(0, 1, 0, 1)],
    ];
    Some(cof.map(|r| r.map(|v| v / d)))
}

fn normalized(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|x| x / n)
}

/// Checks that `axes` can orient a volume: finite, no zero vector, not (nearly) degenerate.
/// Returns the reason otherwise, for the reader's message.
pub fn validate(axes: &Axes) -> Result<(), String> {
    if axes.iter().flatten().any(|v| !v.is_finite()) {
        return Err(format!("axis directions {axes:?} are not finite"));
    }
    if let Some(a) = axes.iter().position(|v| v.iter().all(|&x| x == 0.0)) {
        return Err(format!("axis {a} has a zero direction vector"));
    }
    let unit = axes.map(normalized);
    if det(&unit).abs() < 1e-6 {
        return Err(format!(
            "axis directions {axes:?} are linearly dependent (the axes span no volume)"
        ));
    }
    Ok(())
}

/// The orthogonal matrix nearest to `axes` with each axis scaled to unit length (the polar
/// factor, see the module documentation). Degenerate input gives [`IDENTITY`]; readers refuse it
/// first with [`validate`].
pub fn nearest_orthogonal(axes: Axes) -> Axes {
    if validate(&axes).is_err() {
        return IDENTITY;
    }
    let mut q = axes.map(normalized);
    for _ in 0..50 {
        let Some(it) = inverse_transpose(&q) else {
            return IDENTITY;
        };
        let next: Axes =
            std::array::from_fn(|r| std::array::from_fn(|c| 0.5 * (q[r][c] + it[r][c])));
        let delta = (0..3)
            .flat_map(|r| (0..3).map(move |c| (r, c)))
            .map(|(r, c)| (next[r][c] - q[r][c]).abs())
            .fold(0.0, f64::max);
        q = next;
        if delta < 1e-15 {
            break;
        }
    }
    q
}

/// The largest deviation from 90° between two of the axes, in degrees.
pub fn shear_deg(axes: Axes) -> f64 {
    if validate(&axes).is_err() {
        return 90.0;
    }
    let u = axes.map(normalized);
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    [(0, 1), (0, 2), (1, 2)]
        .iter()
        .map(|&(i, j)| (90.0 - dot(u[i], u[j]).clamp(-1.0, 1.0).acos().to_degrees()).abs())
        .fold(0.0, f64::max)
}

/// Whether `axes` is the identity (within 1e-12).
pub fn is_identity(axes: &Axes) -> bool {
    (0..3).all(|r| (0..3).all(|c| (axes[r][c] - IDENTITY[r][c]).abs() < 1e-12))
}

/// What a volume's world coordinates mean: the patient frame, a physical frame without
/// anatomical axes, or the file's index space.
///
/// bravais keeps one patient frame for every format: **RAS+**, x toward the patient's right,
/// y anterior, z superior, in millimetres, as NIfTI, nibabel, FreeSurfer and 3D Slicer do. The
/// choice is the one of the neuroimaging tools bravais is compared with; DICOM's and ITK's
/// LPS+ differs from it by a half turn about the superior axis, `(x, y, z) ↦ (−x, −y, z)`
/// ([`to_ras`]), which keeps every handedness and every image upright. A reader that finds a
/// patient frame in another convention (DICOM LPS, NRRD `left-posterior-superior` or
/// `left-anterior-superior`, MetaImage) converts origin and axes into RAS+ on reading, so two
/// files of one patient share their world coordinates whatever their formats (and clip planes,
/// crop boxes and lights are given in RAS+).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Space {
    /// No physical frame: the file's index axes scaled by its spacing (raw, Inviwo `.dat`,
    /// VTK, npy, NRRD without `space`, NIfTI with both transform codes 0).
    Index,
    /// Physical coordinates without anatomical meaning (NRRD `scanner-xyz`, `3D-right-handed`,
    /// `3D-left-handed`; OME-Zarr `coordinateTransformations`). `from` names the source.
    Physical { from: &'static str },
    /// Patient coordinates in RAS+ (see the type's documentation); `from` names the source,
    /// e.g. `DICOM patient LPS` or `NIfTI sform (MNI-152)`.
    Patient { from: &'static str },
}

impl Space {
    /// Whether the world has anatomical axes (views, radiological slices and labels apply).
    pub fn is_patient(&self) -> bool {
        matches!(self, Space::Patient { .. })
    }

    /// One line for `info`: the frame and where it came from.
    pub fn describe(&self) -> String {
        match self {
            Space::Index => "index space (the file has no patient frame)".into(),
            Space::Physical { from } => format!("physical, no anatomical axes ({from})"),
            Space::Patient { from } => format!("patient RAS+ (from {from})"),
        }
    }

    /// The short name used in JSON: `index`, `physical` or `patient-ras`.
    pub fn name(&self) -> &'static str {
        match self {
            Space::Index => "index",
            Space::Physical { .. } => "physical",
            Space::Patient { .. } => "patient-ras",
        }
    }
}

/// Signs that take a point of an anatomical frame into RAS+: each of the first two letters
/// of the frame either agrees with `R`/`A` (+1) or opposes it (−1); every frame bravais reads
/// has `S` third. `LPS` ↦ `(−1, −1, 1)`, `LAS` ↦ `(−1, 1, 1)`, `RAS` ↦ `(1, 1, 1)`.
pub fn signs_to_ras(code: &str) -> Option<[f64; 3]> {
    match code {
        "RAS" => Some([1.0, 1.0, 1.0]),
        "LAS" => Some([-1.0, 1.0, 1.0]),
        "LPS" => Some([-1.0, -1.0, 1.0]),
        "RPS" => Some([1.0, -1.0, 1.0]),
        _ => None,
    }
}

/// The origin and axes of a volume given in the frame whose [`signs_to_ras`] are `signs`,
/// expressed in RAS+: every world vector's components are multiplied by the signs (a diagonal
/// orthogonal map, applied alike to the origin and to each axis row).
pub fn to_ras(signs: [f64; 3], origin: [f64; 3], axes: Axes) -> ([f64; 3], Axes) {
    let flip = |v: [f64; 3]| [v[0] * signs[0], v[1] * signs[1], v[2] * signs[2]];
    (flip(origin), axes.map(flip))
}

/// The anatomical letters of a RAS+ direction, strongest first: each component whose magnitude
/// is at least half the largest gives its letter (`R`/`L` for x, `A`/`P` for y, `S`/`I` for z),
/// so an axis-aligned direction is one letter and an oblique one two or three (as DICOM
/// viewers label oblique edges, e.g. `LA`).
pub fn letters(v: [f64; 3]) -> String {
    let names = [['R', 'L'], ['A', 'P'], ['S', 'I']];
    let m = v.iter().fold(0.0f64, |a, c| a.max(c.abs()));
    if !(m.is_finite() && m > 0.0) {
        return String::new();
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| v[b].abs().total_cmp(&v[a].abs()));
    order
        .iter()
        .filter(|&&a| v[a].abs() >= 0.5 * m)
        .map(|&a| names[a][usize::from(v[a] < 0.0)])
        .collect()
}

/// nibabel's axis codes (`nibabel.aff2axcodes`) of a RAS+ frame: for each volume axis, the
/// letter of the anatomical direction it points toward most (`R`/`L`, `A`/`P`, `S`/`I`), each
/// world axis used once. The identity is `RAS`; a DICOM axial series (rows toward the patient's
/// left, columns posterior, slices upward) is `LPS`. The assignment is the largest component
/// first, as nibabel's `io_orientation` does for a rotation.
pub fn axis_codes(axes: &Axes) -> String {
    let names = [['R', 'L'], ['A', 'P'], ['S', 'I']];
    let q = nearest_orthogonal(*axes);
    let mut used = [false; 3];
    let mut code = [' '; 3];
    let mut taken = [false; 3];
    for _ in 0..3 {
        // the largest remaining |component| over free (axis, world) pairs
        let mut best = (0usize, 0usize, -1.0f64);
        for (a, row) in q.iter().enumerate() {
            for (w, &c) in row.iter().enumerate() {
                if !taken[a] && !used[w] && c.abs() > best.2 {
                    best = (a, w, c.abs());
                }
            }
        }
        let (a, w, _) = best;
        taken[a] = true;
        used[w] = true;
        code[a] = names[w][usize::from(q[a][w] < 0.0)];
    }
    code.iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Axes, b: &Axes, tol: f64) -> bool {
        (0..3).all(|r| (0..3).all(|c| (a[r][c] - b[r][c]).abs() < tol))
    }

    #[test]
    fn rotations_and_flips_are_kept() {
        let (s, c) = 0.3f64.sin_cos();
        let rot = [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]];
        assert!(close(&nearest_orthogonal(rot), &rot, 1e-14));
        let flip = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
        assert!(close(&nearest_orthogonal(flip), &flip, 1e-14));
        // scaled axes (NRRD space directions carry the spacing): the unit directions are kept
        let scaled = [[3.2, 0.0, 0.0], [0.0, -3.2, 0.0], [0.0, 0.0, 1.5]];
        let q = nearest_orthogonal(scaled);
        assert!(close(
            &q,
            &[[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
            1e-14
        ));
        assert_eq!(shear_deg(rot), 0.0);
    }

    #[test]
    fn shear_goes_to_the_nearest_rotation() {
        let sheared = [[1.0, 0.0, 0.0], [0.1, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let q = nearest_orthogonal(sheared);
        // orthogonal: Q Qᵀ = I, det +1
        let qqt: Axes = std::array::from_fn(|r| {
            std::array::from_fn(|c| (0..3).map(|k| q[r][k] * q[c][k]).sum())
        });
        assert!(close(&qqt, &IDENTITY, 1e-12), "{qqt:?}");
        assert!((det(&q) - 1.0).abs() < 1e-12);
        let sh = shear_deg(sheared);
        assert!(
            (sh - (90.0 - (0.1f64 / 1.01f64.sqrt()).acos().to_degrees())).abs() < 1e-9,
            "{sh}"
        );
    }

    #[test]
    fn degenerate_axes_are_refused() {
        assert!(validate(&[[0.0; 3], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_err());
        assert!(validate(&[[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).is_err());
        assert!(validate(&[[f64::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]).is_err());
        assert!(validate(&IDENTITY).is_ok());
    }

    #[test]
    fn lps_turns_into_ras_by_a_half_turn_about_superior() {
        let s = signs_to_ras("LPS").unwrap();
        let (o, a) = to_ras(s, [10.0, 20.0, 30.0], IDENTITY);
        assert_eq!(o, [-10.0, -20.0, 30.0]);
        assert_eq!(a, [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(
            (det(&a) - 1.0).abs() < 1e-15,
            "a rotation, not a reflection"
        );
        assert_eq!(axis_codes(&a), "LPS");
        assert_eq!(axis_codes(&IDENTITY), "RAS");
    }

    #[test]
    fn codes_and_letters_follow_the_strongest_components() {
        // a sagittal DICOM: rows posterior (LPS +y), columns inferior (LPS -z), slices left→right
        let (_, a) = to_ras(
            signs_to_ras("LPS").unwrap(),
            [0.0; 3],
            [[0.0, 1.0, 0.0], [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]],
        );
        assert_eq!(axis_codes(&a), "PIR");
        assert_eq!(letters([-1.0, 0.0, 0.0]), "L");
        assert_eq!(letters([0.8, 0.6, 0.0]), "RA");
        assert_eq!(letters([0.1, -0.2, 0.97]), "S");
        assert_eq!(letters([0.0; 3]), "");
        // an oblique axis goes to its largest component
        let (s, c) = 20f64.to_radians().sin_cos();
        assert_eq!(
            axis_codes(&[[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, -1.0]]),
            "RAI"
        );
    }
}
