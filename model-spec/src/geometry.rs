//! Plate orientations: the orthonormality check of given axes, determinants, the named
//! presets and the axis-angle (Rodrigues) form.
//!
//! Orientations are handled as the three plate axes `e'_1, e'_2, e'_3` in body coordinates,
//! i.e. the columns of `R_p`, exactly as [`crate::Plate::axes`] stores them.

/// How far the given axes may be from orthonormal: `| |e'_i| - 1 |` and `|e'_i . e'_j|` must
/// both stay within this bound.
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-9;

/// The plate axes of the named orientation presets, with the spelling used in specs.
///
/// `identity` is `R = Id`; `inverted` is the paper's plate 2, `R = -Id` (`e'_i = -e_i`,
/// a point reflection with det = -1).
pub const ORIENTATION_PRESETS: [(&str, [[f64; 3]; 3]); 2] = [
    (
        "identity",
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    ),
    (
        "inverted",
        [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]],
    ),
];

/// The axes of a named preset, if the name is one of [`ORIENTATION_PRESETS`].
pub fn preset(name: &str) -> Option<[[f64; 3]; 3]> {
    ORIENTATION_PRESETS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, axes)| *axes)
}

/// One way in which three axes fail to be orthonormal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AxesDefect {
    /// Axis `axis` (0-based) has Euclidean norm `norm`, not 1.
    Norm {
        /// 0-based index of the axis.
        axis: usize,
        /// Its norm.
        norm: f64,
    },
    /// Axes `first < second` (0-based) have the non-zero dot product `dot`.
    Pair {
        /// 0-based index of the first axis.
        first: usize,
        /// 0-based index of the second axis.
        second: usize,
        /// Their dot product.
        dot: f64,
    },
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// All defects of `axes` beyond `tolerance`: norms first (axis order), then pairs
/// `(1,2), (1,3), (2,3)`. Empty means orthonormal. Non-finite entries show up as defects.
pub fn orthonormality_defects(axes: &[[f64; 3]; 3], tolerance: f64) -> Vec<AxesDefect> {
    let mut defects = Vec::new();
    for (axis, v) in axes.iter().enumerate() {
        let norm = dot(v, v).sqrt();
        // A NaN norm is a defect too.
        let off = (norm - 1.0).abs();
        if off.is_nan() || off > tolerance {
            defects.push(AxesDefect::Norm { axis, norm });
        }
    }
    for (first, second) in [(0, 1), (0, 2), (1, 2)] {
        let d = dot(&axes[first], &axes[second]);
        if d.is_nan() || d.abs() > tolerance {
            defects.push(AxesDefect::Pair {
                first,
                second,
                dot: d,
            });
        }
    }
    defects
}

/// The frame matrix of `axes` (each an axis in body coordinates) row-major: `[i][j]` is body
/// component `i` of axis `j`, i.e. the axes are its columns.
pub fn frame_matrix(axes: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let a = axes;
    [
        [a[0][0], a[1][0], a[2][0]],
        [a[0][1], a[1][1], a[2][1]],
        [a[0][2], a[1][2], a[2][2]],
    ]
}

/// `det R_p = e'_1 . (e'_2 x e'_3)` of the matrix whose columns are `axes`.
pub fn determinant(axes: &[[f64; 3]; 3]) -> f64 {
    dot(&axes[0], &cross(&axes[1], &axes[2]))
}

/// The orthonormal axes nearest to `axes` (in the Frobenius norm): the orthogonal factor of
/// the polar decomposition, by Newton's iteration `X <- (X + X^-T) / 2`, which keeps the sign
/// of the determinant (a reflection stays one). `None` when the axes are not finite or nearly
/// linearly dependent (`|det|` below `1e-8` of the product of their lengths), where no frame
/// is near them.
pub fn nearest_orthonormal(axes: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let lengths: f64 = axes.iter().map(|a| dot(a, a).sqrt()).product();
    let det = determinant(axes);
    if !det.is_finite() || !lengths.is_finite() || det.abs() <= 1e-8 * lengths {
        return None;
    }
    // The rows of `x` are the axes; the nearest orthogonal matrix to the transpose is the
    // transpose of the nearest one, so rows or columns give the same frame.
    let mut x = *axes;
    for _ in 0..100 {
        let [a, b, c] = x;
        let det = determinant(&x);
        // X^-T has the rows (b x c, c x a, a x b) / det.
        let inverse_transpose = [cross(&b, &c), cross(&c, &a), cross(&a, &b)];
        let mut next = x;
        let mut change = 0.0f64;
        for (row, inv) in next.iter_mut().zip(&inverse_transpose) {
            for (entry, i) in row.iter_mut().zip(inv) {
                let updated = 0.5 * (*entry + i / det);
                change = change.max((updated - *entry).abs());
                *entry = updated;
            }
        }
        x = next;
        if change <= 4.0 * f64::EPSILON {
            break;
        }
    }
    Some(x)
}

/// The axes (columns of `R`) of the rotation by `degrees` about `axis` (Rodrigues' formula
/// `R = cos t Id + sin t [k]x + (1 - cos t) k k^T` with `k = axis / |axis|`). `None` if the
/// axis is zero or not finite, or the angle is not finite.
pub fn axis_angle(axis: [f64; 3], degrees: f64) -> Option<[[f64; 3]; 3]> {
    if !degrees.is_finite() || axis.iter().any(|x| !x.is_finite()) {
        return None;
    }
    // Scale first so that tiny or huge axes neither underflow nor overflow when squared.
    let scale = axis.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if scale == 0.0 {
        return None;
    }
    let s = axis.map(|x| x / scale);
    let norm = dot(&s, &s).sqrt();
    let k = s.map(|x| x / norm);
    let t = degrees.to_radians();
    let (sin, cos) = t.sin_cos();
    let c1 = 1.0 - cos;
    // Row-major R[i][j].
    let r = [
        [
            cos + c1 * k[0] * k[0],
            c1 * k[0] * k[1] - sin * k[2],
            c1 * k[0] * k[2] + sin * k[1],
        ],
        [
            c1 * k[1] * k[0] + sin * k[2],
            cos + c1 * k[1] * k[1],
            c1 * k[1] * k[2] - sin * k[0],
        ],
        [
            c1 * k[2] * k[0] - sin * k[1],
            c1 * k[2] * k[1] + sin * k[0],
            cos + c1 * k[2] * k[2],
        ],
    ];
    // Columns of R are the plate axes.
    Some([
        [r[0][0], r[1][0], r[2][0]],
        [r[0][1], r[1][1], r[2][1]],
        [r[0][2], r[1][2], r[2][2]],
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    const ID: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

    fn close(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> bool {
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn presets_are_orthonormal_with_expected_determinants() {
        for (name, axes) in ORIENTATION_PRESETS {
            assert!(orthonormality_defects(&axes, 0.0).is_empty(), "{name}");
        }
        assert_eq!(determinant(&preset("identity").unwrap()), 1.0);
        assert_eq!(determinant(&preset("inverted").unwrap()), -1.0);
        assert_eq!(preset("upside-down"), None);
    }

    #[test]
    fn the_three_plates_axes_are_orthonormal() {
        let axes = [[0.36, 0.8, -0.48], [-0.48, 0.6, 0.64], [0.8, 0.0, 0.6]];
        assert!(orthonormality_defects(&axes, ORTHONORMAL_TOLERANCE).is_empty());
        assert!((determinant(&axes) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_long_axis_is_a_norm_defect() {
        let mut axes = ID;
        axes[1] = [0.0, 1.001, 0.0];
        let defects = orthonormality_defects(&axes, ORTHONORMAL_TOLERANCE);
        assert_eq!(defects.len(), 1);
        match defects[0] {
            AxesDefect::Norm { axis, norm } => {
                assert_eq!(axis, 1);
                assert!((norm - 1.001).abs() < 1e-15);
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn a_tilted_axis_is_a_pair_defect() {
        let s = 0.5f64.sqrt();
        let axes = [[1.0, 0.0, 0.0], [s, s, 0.0], [0.0, 0.0, 1.0]];
        let defects = orthonormality_defects(&axes, ORTHONORMAL_TOLERANCE);
        assert_eq!(defects.len(), 1);
        match defects[0] {
            AxesDefect::Pair { first, second, dot } => {
                assert_eq!((first, second), (0, 1));
                assert!((dot - s).abs() < 1e-15);
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn tolerance_is_respected() {
        let mut axes = ID;
        axes[0][0] = 1.0 + 1e-10;
        assert!(orthonormality_defects(&axes, ORTHONORMAL_TOLERANCE).is_empty());
        axes[0][0] = 1.0 + 1e-8;
        assert_eq!(
            orthonormality_defects(&axes, ORTHONORMAL_TOLERANCE).len(),
            1
        );
    }

    #[test]
    fn nan_axes_are_defects() {
        let mut axes = ID;
        axes[2][2] = f64::NAN;
        let defects = orthonormality_defects(&axes, ORTHONORMAL_TOLERANCE);
        assert!(
            defects
                .iter()
                .any(|d| matches!(d, AxesDefect::Norm { axis: 2, norm } if norm.is_nan()))
        );
    }

    // 0.7071 is 1/sqrt(2) rounded on purpose: the case of a spec written by hand.
    #[allow(clippy::approx_constant)]
    #[test]
    fn the_nearest_orthonormal_frame_of_rounded_axes() {
        // 0.7071 for 1/sqrt(2): the nearest frame is the exact rotation by 45 degrees.
        let rounded = [
            [0.7071, 0.7071, 0.0],
            [-0.7071, 0.7071, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let frame = nearest_orthonormal(&rounded).unwrap();
        assert!(
            orthonormality_defects(&frame, 1e-15).is_empty(),
            "{frame:?}"
        );
        assert!(close(&frame, &axis_angle([0.0, 0.0, 1.0], 45.0).unwrap()));
        // A reflection stays a reflection.
        let mut reflected = rounded;
        reflected[2] = [0.0, 0.0, -1.0];
        let frame = nearest_orthonormal(&reflected).unwrap();
        assert!((determinant(&frame) + 1.0).abs() < 1e-14);
        // Orthonormal axes are their own nearest frame.
        let three = [[0.36, 0.8, -0.48], [-0.48, 0.6, 0.64], [0.8, 0.0, 0.6]];
        assert!(close(&nearest_orthonormal(&three).unwrap(), &three));
        // Two equal axes have none.
        let degenerate = [[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(nearest_orthonormal(&degenerate), None);
    }

    #[test]
    fn axis_angle_quarter_turn_about_z() {
        let axes = axis_angle([0.0, 0.0, 2.0], 90.0).unwrap();
        // e'_1 = e2, e'_2 = -e1, e'_3 = e3.
        let expected = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(close(&axes, &expected), "{axes:?}");
    }

    #[test]
    fn axis_angle_is_orthonormal_and_proper() {
        let axes = axis_angle([1.0, -2.0, 0.5], 33.0).unwrap();
        assert!(orthonormality_defects(&axes, 1e-14).is_empty());
        assert!((determinant(&axes) - 1.0).abs() < 1e-14);
        // The axis is fixed: R k = k, i.e. sum_j axes[j] k_j = k.
        let n = (1.0f64 + 4.0 + 0.25).sqrt();
        let k = [1.0 / n, -2.0 / n, 0.5 / n];
        for i in 0..3 {
            let rk: f64 = (0..3).map(|j| axes[j][i] * k[j]).sum();
            assert!((rk - k[i]).abs() < 1e-14);
        }
    }

    #[test]
    fn axis_angle_zero_angle_and_tiny_axis() {
        assert!(close(&axis_angle([1e-300, 0.0, 0.0], 0.0).unwrap(), &ID));
        assert!(axis_angle([1e-300, 1e-300, 0.0], 45.0).is_some());
    }

    #[test]
    fn axis_angle_rejects_bad_input() {
        assert_eq!(axis_angle([0.0, 0.0, 0.0], 10.0), None);
        assert_eq!(axis_angle([1.0, 0.0, 0.0], f64::INFINITY), None);
        assert_eq!(axis_angle([f64::NAN, 0.0, 0.0], 1.0), None);
    }
}
