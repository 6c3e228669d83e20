//! The car's footprint: the shape that must stay clear of obstacles and inside the bounds.

use glam::DVec2;
use rs_curves::Pose;
use serde::{Deserialize, Serialize};

use crate::error::{WorldError, join};

/// The region the car covers, relative to its pose's reference point (the rear axle).
///
/// JSON: `{"type": "point"}`, `{"type": "disc", "radius": r}`, or
/// `{"type": "rectangle", "length": L, "width": W, "ref_to_center": d}` where `L` runs along
/// the heading and the reference point sits `d` metres *behind* the rectangle's centre
/// (`d` may be negative, and defaults to 0 when omitted). Unknown keys are errors.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(from = "FootprintRaw", into = "FootprintRaw")]
pub enum Footprint {
    /// The reference point alone (the default).
    #[default]
    Point,
    /// A disc centred on the reference point.
    Disc {
        /// Radius (> 0).
        radius: f64,
    },
    /// A rectangle aligned with the heading.
    Rectangle {
        /// Extent along the heading (> 0).
        length: f64,
        /// Extent across the heading (> 0).
        width: f64,
        /// How far the rectangle's centre lies ahead of the reference point.
        ref_to_center: f64,
    },
}

impl Footprint {
    /// Checks every value, naming fields under `field` (e.g. `workspace.robot`).
    pub fn validate(&self, field: &str) -> Result<(), WorldError> {
        match *self {
            Footprint::Point => Ok(()),
            Footprint::Disc { radius } => {
                WorldError::positive(|| join(field, "radius"), radius).map(|_| ())
            }
            Footprint::Rectangle { length, width, ref_to_center } => {
                WorldError::positive(|| join(field, "length"), length)?;
                WorldError::positive(|| join(field, "width"), width)?;
                WorldError::finite(|| join(field, "ref_to_center"), ref_to_center)?;
                Ok(())
            }
        }
    }

    /// The largest distance from the reference point to any point of the footprint.
    #[must_use]
    pub fn reach(&self) -> f64 {
        match *self {
            Footprint::Point => 0.0,
            Footprint::Disc { radius } => radius,
            Footprint::Rectangle { length, width, ref_to_center } => {
                (ref_to_center.abs() + 0.5 * length).hypot(0.5 * width)
            }
        }
    }

    /// The radius of the largest disc centred on the reference point that lies inside the
    /// footprint: 0 for a point, the radius of a disc, and for a rectangle the distance from
    /// the reference point to its nearest side (0 when the point lies outside it). Any pose
    /// of the footprint covers this disc, so a path that this disc cannot take, the car
    /// cannot either.
    #[must_use]
    pub fn inscribed_radius(&self) -> f64 {
        match *self {
            Footprint::Point => 0.0,
            Footprint::Disc { radius } => radius,
            Footprint::Rectangle { length, width, ref_to_center } => {
                (0.5 * width).min(0.5 * length - ref_to_center.abs()).max(0.0)
            }
        }
    }

    /// The rectangle's corners at `pose`, counter-clockwise from the rear right, or `None`
    /// for a point or a disc.
    #[must_use]
    pub fn corners(&self, pose: &Pose) -> Option<[[f64; 2]; 4]> {
        self.corners_dvec(pose).map(|c| c.map(|p| [p.x, p.y]))
    }

    /// [`Footprint::corners`] in glam vectors.
    pub(crate) fn corners_dvec(&self, pose: &Pose) -> Option<[DVec2; 4]> {
        let Footprint::Rectangle { .. } = *self else {
            return None;
        };
        let (s, c) = pose.theta.sin_cos();
        Some(self.corners_at(DVec2::new(pose.x, pose.y), DVec2::new(c, s)))
    }

    /// The rectangle's corners (counter-clockwise from the rear right) with the reference
    /// point at `p` and unit heading `u`; all four at `p` for a point or a disc.
    pub(crate) fn corners_at(&self, p: DVec2, u: DVec2) -> [DVec2; 4] {
        let Footprint::Rectangle { length, width, ref_to_center } = *self else {
            return [p; 4];
        };
        let w = u.perp();
        let centre = p + u * ref_to_center;
        let (hu, hw) = (u * (0.5 * length), w * (0.5 * width));
        [centre - hu - hw, centre + hu - hw, centre + hu + hw, centre - hu + hw]
    }
}

/// The serialised form: `Point` is an empty struct variant so that unknown keys next to
/// `"type": "point"` are rejected too.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum FootprintRaw {
    Point {},
    Disc {
        radius: f64,
    },
    Rectangle {
        length: f64,
        width: f64,
        #[serde(default)]
        ref_to_center: f64,
    },
}

impl From<FootprintRaw> for Footprint {
    fn from(raw: FootprintRaw) -> Footprint {
        match raw {
            FootprintRaw::Point {} => Footprint::Point,
            FootprintRaw::Disc { radius } => Footprint::Disc { radius },
            FootprintRaw::Rectangle { length, width, ref_to_center } => {
                Footprint::Rectangle { length, width, ref_to_center }
            }
        }
    }
}

impl From<Footprint> for FootprintRaw {
    fn from(f: Footprint) -> FootprintRaw {
        match f {
            Footprint::Point => FootprintRaw::Point {},
            Footprint::Disc { radius } => FootprintRaw::Disc { radius },
            Footprint::Rectangle { length, width, ref_to_center } => {
                FootprintRaw::Rectangle { length, width, ref_to_center }
            }
        }
    }
}
