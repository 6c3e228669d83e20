//! The error type of this crate.

use std::path::PathBuf;

/// What can go wrong when describing, loading or generating a workspace or problem.
///
/// Every variant names the offending field with a dotted path such as
/// `workspace.obstacles[2].radius`, and carries the value that was rejected.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WorldError {
    /// A number is NaN, infinite, or outside its allowed range.
    #[error("`{field}` = {value} is invalid: it must be {expected}")]
    InvalidValue {
        /// Dotted path of the field, e.g. `workspace.obstacles[0].radius`.
        field: String,
        /// The value that was given.
        value: f64,
        /// What the value must be, e.g. `finite and > 0`.
        expected: &'static str,
    },
    /// A lower limit is not below its upper limit (inverted bounds or ranges).
    #[error("`{field}`: the minimum {min} must be less than the maximum {max}")]
    InvertedRange {
        /// Dotted path of the field, e.g. `workspace.bounds.x`.
        field: String,
        /// The lower value given.
        min: f64,
        /// The upper value given.
        max: f64,
    },
    /// A polygon with fewer than three points.
    #[error("`{field}`: a polygon needs at least 3 points, got {count}")]
    TooFewPoints {
        /// Dotted path of the polygon's `points`.
        field: String,
        /// How many points were given.
        count: usize,
    },
    /// A polygon outline that is not simple: it repeats a point, doubles back, touches or
    /// crosses itself, or has zero area.
    #[error(
        "`{field}`: the polygon is not simple at point {index} = [{}, {}]: {reason}; give the outline of a simple polygon (convex or not, either winding) in order",
        point[0],
        point[1]
    )]
    BadPolygon {
        /// Dotted path of the polygon's `points`.
        field: String,
        /// Index of the offending vertex.
        index: usize,
        /// The offending vertex.
        point: [f64; 2],
        /// What is wrong there.
        reason: String,
    },
    /// A required field is missing.
    #[error("`{field}` is missing: {reason}")]
    MissingField {
        /// Dotted path of the field.
        field: String,
        /// When it is required.
        reason: &'static str,
    },
    /// A map YAML file or its image that cannot be used.
    #[error("map `{}`{}: {reason}", path.display(), if field.is_empty() { String::new() } else { format!(", `{field}`") })]
    Map {
        /// The YAML or image file.
        path: PathBuf,
        /// The YAML key at fault (`image` for the image itself), or empty.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A map with more cells than [`crate::MAX_MAP_CELLS`] (or none).
    #[error("map `{}` is {width} × {height} cells; at most {max_cells} cells (and at least one) are supported", path.display())]
    MapTooLarge {
        /// The image file (empty for a grid built in memory).
        path: PathBuf,
        /// Cells along x.
        width: u64,
        /// Cells along y.
        height: u64,
        /// The limit.
        max_cells: u64,
    },
    /// A map whose blocked cells merge into more rectangles than a site may store inline
    /// ([`crate::MAX_SITE_RECTANGLES`]).
    #[error(
        "map `{}` merges into {rectangles} rectangles; a site stores them inline in every workspace of its dataset and allows at most {max}: coarsen the map (a larger `resolution`), crop it to the site, or draw the site as polygons",
        path.display()
    )]
    TooManyRectangles {
        /// The map's YAML file.
        path: PathBuf,
        /// How many rectangles its blocked cells merge into.
        rectangles: usize,
        /// The limit.
        max: usize,
    },
    /// An error in a site's base file (a [`crate::SiteConfig`]'s `file`), with the setting
    /// that names the file and the file's path.
    #[error("`{field}` = `{}`: {source}", path.display())]
    SiteFile {
        /// The setting that names the file, e.g. `site.file`.
        field: String,
        /// The file, as resolved.
        path: PathBuf,
        /// What went wrong reading it.
        source: Box<WorldError>,
    },
    /// A box given neither as `min`/`max` nor as `center`/`size`, or as both.
    #[error(
        "`{field}`: {problem}; a box is either `min` and `max`, or `center` and `size` (with an optional `angle`)"
    )]
    BoxForm {
        /// Dotted path of the obstacle.
        field: String,
        /// What was wrong with the given keys.
        problem: &'static str,
    },
    /// The text could not be parsed (syntax, a missing field, an unknown field, a wrong type).
    #[error("could not parse {format}: {message}")]
    Parse {
        /// `JSON` or `RON`.
        format: &'static str,
        /// The parser's message, with the line and column where it has them.
        message: String,
    },
    /// A file could not be read or written.
    #[error("could not access `{}`: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A generator configuration that cannot produce any workspace.
    #[error("generator `{field}`: {reason}")]
    ImpossibleGenerator {
        /// Dotted path of the offending setting.
        field: String,
        /// Why no workspace can satisfy it.
        reason: String,
    },
    /// The generator could not place an obstacle within its attempt budget.
    #[error(
        "generator could not place obstacle {index} of {count} after {tries} tries; lower `count`, `size` or `gap`, or raise `max_tries`"
    )]
    PlacementFailed {
        /// Zero-based index of the obstacle that did not fit.
        index: usize,
        /// How many obstacles were asked for.
        count: usize,
        /// How many placements were tried for it.
        tries: u32,
    },
}

impl WorldError {
    /// Checks that `value` is finite.
    pub(crate) fn finite(field: impl FnOnce() -> String, value: f64) -> Result<f64, WorldError> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(WorldError::InvalidValue { field: field(), value, expected: "finite" })
        }
    }

    /// Checks that `value` is finite and strictly positive.
    pub(crate) fn positive(field: impl FnOnce() -> String, value: f64) -> Result<f64, WorldError> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(WorldError::InvalidValue { field: field(), value, expected: "finite and > 0" })
        }
    }

    /// Checks that `value` is finite and not negative.
    pub(crate) fn non_negative(
        field: impl FnOnce() -> String,
        value: f64,
    ) -> Result<f64, WorldError> {
        if value.is_finite() && value >= 0.0 {
            Ok(value)
        } else {
            Err(WorldError::InvalidValue { field: field(), value, expected: "finite and >= 0" })
        }
    }
}

/// Joins a field path prefix and a field name with a dot (no dot when the prefix is empty).
pub(crate) fn join(prefix: &str, field: &str) -> String {
    if prefix.is_empty() { field.to_owned() } else { format!("{prefix}.{field}") }
}
