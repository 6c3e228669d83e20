//! The error type of this crate.

/// What can go wrong when asking for a Reeds-Shepp or Dubins curve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RsError {
    /// The turning radius must be finite and strictly positive (and neither subnormal nor
    /// within a factor 64 of `f64::MAX`, where lengths in metres would overflow).
    #[error(
        "turning radius rho = {rho} is invalid: it must be finite and > 0 (between about 6e-309 and 3e306)"
    )]
    InvalidRadius {
        /// The radius that was given.
        rho: f64,
    },
    /// A pose coordinate was NaN or infinite.
    #[error("pose field `{field}` = {value} is not finite")]
    NonFinitePose {
        /// Which field: `x`, `y` or `theta`.
        field: &'static str,
        /// The value that was given.
        value: f64,
    },
    /// The poses are so far apart, in units of ρ, that the curve cannot be computed in f64.
    #[error(
        "poses are {distance:e} turning radii apart, more than the supported {max:e}: use a larger rho or closer poses"
    )]
    OutOfRange {
        /// Distance between the positions in units of ρ (may be infinite).
        distance: f64,
        /// The largest supported distance in units of ρ.
        max: f64,
    },
    /// A path was built from too few or too many segments.
    #[error("a path needs 1 to {max} segments, got {count}")]
    SegmentCount {
        /// Segments given.
        count: usize,
        /// The most a path holds.
        max: usize,
    },
    /// A segment length was NaN or infinite.
    #[error("segment {index} has non-finite length {length}")]
    NonFiniteSegment {
        /// Index of the segment.
        index: usize,
        /// The length that was given.
        length: f64,
    },
    /// A batched query was given a different number of output slots than pairs.
    #[error("{pairs} pairs but {out} output slots: the slices must be equally long")]
    LengthMismatch {
        /// Pairs given.
        pairs: usize,
        /// Output slots given.
        out: usize,
    },
    /// One pair of a batched query failed (the first that did; the others were computed).
    #[error("pair {index}: {source}")]
    Pair {
        /// Index of the pair in the batch.
        index: usize,
        /// Why it failed.
        source: Box<RsError>,
    },
    /// No word solved the query: a defect of this crate, never expected; please report the
    /// poses and radius.
    #[error("no Reeds-Shepp word reached the goal ({x}, {y}, {phi}) in units of rho (a bug)")]
    NoPath {
        /// Goal x in the start frame, units of ρ.
        x: f64,
        /// Goal y in the start frame, units of ρ.
        y: f64,
        /// Heading change, radians.
        phi: f64,
    },
}

#[cfg(test)]
mod tests {
    use super::RsError;

    #[test]
    fn huge_distances_print_in_scientific_notation() {
        let e = RsError::OutOfRange { distance: 1e300, max: 1e7 };
        assert_eq!(
            e.to_string(),
            "poses are 1e300 turning radii apart, more than the supported 1e7: use a larger rho or closer poses"
        );
        let inf = RsError::OutOfRange { distance: f64::INFINITY, max: 1e7 };
        assert!(inf.to_string().starts_with("poses are inf turning radii"), "{inf}");
    }
}
