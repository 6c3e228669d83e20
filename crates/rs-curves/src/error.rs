//! The error type of this crate.

/// What can go wrong when asking for a Reeds-Shepp or Dubins curve.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RsError {
    /// The turning radius must be finite and strictly positive.
    #[error("turning radius rho = {rho} is invalid: it must be finite and > 0")]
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
}
