//! The rectangular region the car must stay in.

use serde::{Deserialize, Serialize};

use crate::error::{WorldError, join};

/// The workspace's outer rectangle, `[xmin, xmax] × [ymin, ymax]` in metres.
///
/// Serialised as the array `[xmin, xmax, ymin, ymax]` (the problem JSON schema), and checked
/// when read: every value finite, `xmin < xmax`, `ymin < ymax`. The region is closed: a car
/// touching the edge from inside is still inside.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "[f64; 4]", into = "[f64; 4]")]
pub struct Bounds {
    /// Smallest x.
    pub xmin: f64,
    /// Largest x.
    pub xmax: f64,
    /// Smallest y.
    pub ymin: f64,
    /// Largest y.
    pub ymax: f64,
}

impl Default for Bounds {
    /// The 10 m × 10 m square `[0, 10] × [0, 10]` of the reference problems.
    fn default() -> Bounds {
        Bounds { xmin: 0.0, xmax: 10.0, ymin: 0.0, ymax: 10.0 }
    }
}

impl Bounds {
    /// Checked constructor: every value finite, `xmin < xmax` and `ymin < ymax`.
    pub fn new(xmin: f64, xmax: f64, ymin: f64, ymax: f64) -> Result<Bounds, WorldError> {
        let b = Bounds { xmin, xmax, ymin, ymax };
        b.validate("bounds")?;
        Ok(b)
    }

    /// Checks the bounds, naming fields under `field` (e.g. `workspace.bounds`).
    pub fn validate(&self, field: &str) -> Result<(), WorldError> {
        for (name, v) in
            [("xmin", self.xmin), ("xmax", self.xmax), ("ymin", self.ymin), ("ymax", self.ymax)]
        {
            WorldError::finite(|| join(field, name), v)?;
        }
        if self.xmin >= self.xmax {
            return Err(WorldError::InvertedRange {
                field: join(field, "xmin/xmax"),
                min: self.xmin,
                max: self.xmax,
            });
        }
        if self.ymin >= self.ymax {
            return Err(WorldError::InvertedRange {
                field: join(field, "ymin/ymax"),
                min: self.ymin,
                max: self.ymax,
            });
        }
        // Spans beyond f64 range would make every width, area and draw infinite.
        WorldError::finite(|| join(field, "xmax - xmin"), self.width())?;
        WorldError::finite(|| join(field, "ymax - ymin"), self.height())?;
        Ok(())
    }

    /// Extent along x.
    #[must_use]
    pub fn width(&self) -> f64 {
        self.xmax - self.xmin
    }

    /// Extent along y.
    #[must_use]
    pub fn height(&self) -> f64 {
        self.ymax - self.ymin
    }

    /// Length of the diagonal.
    #[must_use]
    pub fn diagonal(&self) -> f64 {
        self.width().hypot(self.height())
    }

    /// Whether the closed rectangle holds the point.
    #[must_use]
    pub fn contains(&self, p: [f64; 2]) -> bool {
        p[0] >= self.xmin && p[0] <= self.xmax && p[1] >= self.ymin && p[1] <= self.ymax
    }

    /// Maps a point to the unit square: `(xmin, ymin)` to `(0, 0)`, `(xmax, ymax)` to `(1, 1)`.
    /// Points outside the bounds map outside `[0, 1]²`; nothing is clamped.
    #[must_use]
    pub fn normalize(&self, p: [f64; 2]) -> [f64; 2] {
        [(p[0] - self.xmin) / self.width(), (p[1] - self.ymin) / self.height()]
    }

    /// The inverse of [`Bounds::normalize`].
    #[must_use]
    pub fn denormalize(&self, u: [f64; 2]) -> [f64; 2] {
        [self.xmin + u[0] * self.width(), self.ymin + u[1] * self.height()]
    }
}

impl TryFrom<[f64; 4]> for Bounds {
    type Error = WorldError;

    fn try_from(a: [f64; 4]) -> Result<Bounds, WorldError> {
        let [xmin, xmax, ymin, ymax] = a;
        Bounds::new(xmin, xmax, ymin, ymax)
    }
}

impl From<Bounds> for [f64; 4] {
    fn from(b: Bounds) -> [f64; 4] {
        [b.xmin, b.xmax, b.ymin, b.ymax]
    }
}
