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
}
