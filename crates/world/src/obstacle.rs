//! Obstacles: axis-aligned and rotated boxes, circles, convex polygons, and their JSON form.

use glam::DVec2;
use parry2d_f64::math::Pose as ParryPose;
use parry2d_f64::shape::SharedShape;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

use crate::error::{WorldError, join};

/// One obstacle: a closed set (touching it is a collision).
///
/// JSON forms (the problem schema):
/// - `{"type": "box", "min": [x0, y0], "max": [x1, y1]}` → [`Obstacle::Aabb`];
/// - `{"type": "box", "center": [cx, cy], "size": [sx, sy]}`, with an optional
///   `"angle": a` (radians, counter-clockwise about the centre) → [`Obstacle::Box`];
/// - `{"type": "circle", "center": [cx, cy], "radius": r}` → [`Obstacle::Circle`];
/// - `{"type": "polygon", "points": [[x, y], ...]}` (a convex polygon, in either winding
///   order) → [`Obstacle::Polygon`].
///
/// Unknown keys are errors. Values are checked by [`Obstacle::validate`], which
/// [`crate::Workspace`] runs on reading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ObstacleRaw", into = "ObstacleRaw")]
pub enum Obstacle {
    /// An axis-aligned box given by its corners.
    Aabb {
        /// Lower-left corner `[x, y]`.
        min: [f64; 2],
        /// Upper-right corner `[x, y]`.
        max: [f64; 2],
    },
    /// A box given by its centre, its side lengths and a rotation.
    Box {
        /// Centre `[x, y]`.
        center: [f64; 2],
        /// Side lengths `[along the box's x, along the box's y]` before rotation.
        size: [f64; 2],
        /// Rotation in radians, counter-clockwise (0 is axis-aligned).
        angle: f64,
    },
    /// A disc.
    Circle {
        /// Centre `[x, y]`.
        center: [f64; 2],
        /// Radius (> 0).
        radius: f64,
    },
    /// A convex polygon, vertices in order (clockwise or counter-clockwise).
    Polygon {
        /// The vertices `[x, y]`.
        points: Vec<[f64; 2]>,
    },
}

impl Obstacle {
    /// Checks every value, naming fields under `field` (e.g. `workspace.obstacles[3]`):
    /// finite coordinates, positive sizes and radii, `min < max`, and a convex polygon of at
    /// least three distinct points.
    pub fn validate(&self, field: &str) -> Result<(), WorldError> {
        let point = |name: &str, p: [f64; 2]| -> Result<(), WorldError> {
            WorldError::finite(|| format!("{}[0]", join(field, name)), p[0])?;
            WorldError::finite(|| format!("{}[1]", join(field, name)), p[1])?;
            Ok(())
        };
        match self {
            Obstacle::Aabb { min, max } => {
                point("min", *min)?;
                point("max", *max)?;
                for (axis, name) in ["x", "y"].iter().enumerate() {
                    if min[axis] >= max[axis] {
                        return Err(WorldError::InvertedRange {
                            field: join(field, &format!("min/max ({name})")),
                            min: min[axis],
                            max: max[axis],
                        });
                    }
                }
                Ok(())
            }
            Obstacle::Box { center, size, angle } => {
                point("center", *center)?;
                WorldError::positive(|| format!("{}[0]", join(field, "size")), size[0])?;
                WorldError::positive(|| format!("{}[1]", join(field, "size")), size[1])?;
                WorldError::finite(|| join(field, "angle"), *angle)?;
                Ok(())
            }
            Obstacle::Circle { center, radius } => {
                point("center", *center)?;
                WorldError::positive(|| join(field, "radius"), *radius)?;
                Ok(())
            }
            Obstacle::Polygon { points } => convex_ccw(points, &join(field, "points")).map(|_| ()),
        }
    }

    /// The vertices counter-clockwise (collinear vertices dropped), or `None` for a circle.
    /// Fails like [`Obstacle::validate`].
    pub fn vertices(&self) -> Result<Option<Vec<[f64; 2]>>, WorldError> {
        self.validate("obstacle")?;
        Ok(self.vertices_unchecked().map(|v| v.into_iter().map(|p| [p.x, p.y]).collect()))
    }

    /// The vertices counter-clockwise for a validated polygonal obstacle.
    pub(crate) fn vertices_unchecked(&self) -> Option<Vec<DVec2>> {
        match self {
            Obstacle::Aabb { min, max } => Some(vec![
                DVec2::new(min[0], min[1]),
                DVec2::new(max[0], min[1]),
                DVec2::new(max[0], max[1]),
                DVec2::new(min[0], max[1]),
            ]),
            Obstacle::Box { center, size, angle } => {
                let c = DVec2::from(*center);
                let (s, co) = angle.sin_cos();
                let u = DVec2::new(co, s) * (0.5 * size[0]);
                let w = DVec2::new(-s, co) * (0.5 * size[1]);
                Some(vec![c - u - w, c + u - w, c + u + w, c - u + w])
            }
            Obstacle::Circle { .. } => None,
            Obstacle::Polygon { points } => convex_ccw(points, "points").ok(),
        }
    }

    /// The axis-aligned bounding box `[xmin, xmax, ymin, ymax]` of a validated obstacle.
    #[must_use]
    pub fn extent(&self) -> [f64; 4] {
        match self {
            Obstacle::Circle { center, radius } => {
                [center[0] - radius, center[0] + radius, center[1] - radius, center[1] + radius]
            }
            _ => {
                let v = self.vertices_unchecked().unwrap_or_default();
                let mut e = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
                for p in v {
                    e = [e[0].min(p.x), e[1].max(p.x), e[2].min(p.y), e[3].max(p.y)];
                }
                e
            }
        }
    }

    /// Length of the boundary of a validated obstacle.
    #[must_use]
    pub fn perimeter(&self) -> f64 {
        match self {
            Obstacle::Circle { radius, .. } => TAU * radius,
            _ => {
                let v = self.vertices_unchecked().unwrap_or_default();
                (0..v.len()).map(|i| v[i].distance(v[(i + 1) % v.len()])).sum()
            }
        }
    }

    /// The point at arc length `s` (wrapped into `[0, perimeter)`) along the boundary of a
    /// validated obstacle, counter-clockwise from its first vertex (circles: from angle 0).
    #[must_use]
    pub fn boundary_point(&self, s: f64) -> [f64; 2] {
        match self {
            Obstacle::Circle { center, radius } => {
                let (sn, c) = (s / radius).sin_cos();
                [center[0] + radius * c, center[1] + radius * sn]
            }
            _ => {
                let v = self.vertices_unchecked().unwrap_or_default();
                let total = self.perimeter();
                let mut s = if total > 0.0 { s.rem_euclid(total) } else { 0.0 };
                for i in 0..v.len() {
                    let (a, b) = (v[i], v[(i + 1) % v.len()]);
                    let len = a.distance(b);
                    if s <= len && len > 0.0 {
                        let p = a.lerp(b, s / len);
                        return [p.x, p.y];
                    }
                    s -= len;
                }
                v.first().map_or([0.0, 0.0], |p| [p.x, p.y])
            }
        }
    }

    /// The obstacle as a parry2d shape and its placement, for queries the checker does not
    /// offer (distances, contacts). Fails like [`Obstacle::validate`].
    pub fn to_parry(&self) -> Result<(ParryPose, SharedShape), WorldError> {
        self.validate("obstacle")?;
        Ok(match self {
            Obstacle::Aabb { min, max } => {
                let c = DVec2::new(0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1]));
                (
                    ParryPose::from_translation(c),
                    SharedShape::cuboid(0.5 * (max[0] - min[0]), 0.5 * (max[1] - min[1])),
                )
            }
            Obstacle::Box { center, size, angle } => (
                ParryPose::new(DVec2::from(*center), *angle),
                SharedShape::cuboid(0.5 * size[0], 0.5 * size[1]),
            ),
            Obstacle::Circle { center, radius } => {
                (ParryPose::from_translation(DVec2::from(*center)), SharedShape::ball(*radius))
            }
            Obstacle::Polygon { .. } => {
                let v = self.vertices_unchecked().unwrap_or_default();
                let shape = SharedShape::convex_polyline(v.clone())
                    .or_else(|| SharedShape::convex_hull(&v))
                    .ok_or_else(|| WorldError::NonConvexPolygon {
                        field: "obstacle.points".into(),
                        index: 0,
                        point: v.first().map_or([0.0; 2], |p| [p.x, p.y]),
                        reason: "parry2d rejected it as degenerate",
                    })?;
                (ParryPose::identity(), shape)
            }
        })
    }
}

/// Checks that `points` is a convex polygon and returns its vertices counter-clockwise with
/// collinear vertices dropped.
pub(crate) fn convex_ccw(points: &[[f64; 2]], field: &str) -> Result<Vec<DVec2>, WorldError> {
    if points.len() < 3 {
        return Err(WorldError::TooFewPoints { field: field.to_owned(), count: points.len() });
    }
    for (i, p) in points.iter().enumerate() {
        WorldError::finite(|| format!("{field}[{i}][0]"), p[0])?;
        WorldError::finite(|| format!("{field}[{i}][1]"), p[1])?;
    }
    let v: Vec<DVec2> = points.iter().map(|p| DVec2::from(*p)).collect();
    let k = v.len();
    let bad = |index: usize, reason: &'static str| WorldError::NonConvexPolygon {
        field: field.to_owned(),
        index,
        point: points[index],
        reason,
    };
    for i in 0..k {
        if v[i] == v[(i + 1) % k] {
            return Err(bad((i + 1) % k, "it repeats the previous point"));
        }
    }
    let scale = v.iter().fold(0.0_f64, |m, p| m.max(p.abs().max_element())).max(1.0);
    let area2: f64 = (0..k).map(|i| v[i].perp_dot(v[(i + 1) % k])).sum();
    if area2.abs() <= 1e-12 * scale * scale {
        return Err(bad(0, "the polygon has zero area"));
    }
    let sign = area2.signum();
    let mut turning = 0.0;
    let mut keep = Vec::with_capacity(k);
    for i in 0..k {
        let (a, b, c) = (v[(i + k - 1) % k], v[i], v[(i + 1) % k]);
        let (e1, e2) = (b - a, c - b);
        let turn = e1.perp_dot(e2) * sign;
        let tol = 1e-12 * e1.length() * e2.length();
        if turn < -tol {
            return Err(bad(i, "the outline turns the other way there"));
        }
        turning += (e1.perp_dot(e2) * sign).atan2(e1.dot(e2));
        if turn > tol {
            keep.push(b);
        }
    }
    if turning > 1.5 * TAU {
        return Err(bad(0, "the outline winds around more than once"));
    }
    if keep.len() < 3 {
        return Err(bad(0, "the polygon has zero area"));
    }
    if sign < 0.0 {
        keep.reverse();
    }
    Ok(keep)
}

/// The JSON/RON shape of an obstacle, before its form is resolved.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub(crate) enum ObstacleRaw {
    Box {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        min: Option<[f64; 2]>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max: Option<[f64; 2]>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        center: Option<[f64; 2]>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        size: Option<[f64; 2]>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        angle: Option<f64>,
    },
    Circle {
        center: [f64; 2],
        radius: f64,
    },
    Polygon {
        points: Vec<[f64; 2]>,
    },
}

impl ObstacleRaw {
    /// Resolves the box form and validates, naming fields under `field`.
    pub(crate) fn resolve(self, field: &str) -> Result<Obstacle, WorldError> {
        let o = match self {
            ObstacleRaw::Box { min, max, center, size, angle } => match (min, max, center, size) {
                (Some(min), Some(max), None, None) => {
                    if angle.is_some() {
                        return Err(WorldError::BoxForm {
                            field: field.to_owned(),
                            problem: "`angle` needs the `center`/`size` form",
                        });
                    }
                    Obstacle::Aabb { min, max }
                }
                (None, None, Some(center), Some(size)) => {
                    Obstacle::Box { center, size, angle: angle.unwrap_or(0.0) }
                }
                (None, None, _, _) => {
                    return Err(WorldError::BoxForm {
                        field: field.to_owned(),
                        problem: "`center` and `size` go together",
                    });
                }
                (_, _, None, None) => {
                    return Err(WorldError::BoxForm {
                        field: field.to_owned(),
                        problem: "`min` and `max` go together",
                    });
                }
                _ => {
                    return Err(WorldError::BoxForm {
                        field: field.to_owned(),
                        problem: "both forms were given at once",
                    });
                }
            },
            ObstacleRaw::Circle { center, radius } => Obstacle::Circle { center, radius },
            ObstacleRaw::Polygon { points } => Obstacle::Polygon { points },
        };
        o.validate(field)?;
        Ok(o)
    }
}

impl TryFrom<ObstacleRaw> for Obstacle {
    type Error = WorldError;

    fn try_from(raw: ObstacleRaw) -> Result<Obstacle, WorldError> {
        raw.resolve("obstacle")
    }
}

impl From<Obstacle> for ObstacleRaw {
    fn from(o: Obstacle) -> ObstacleRaw {
        match o {
            Obstacle::Aabb { min, max } => ObstacleRaw::Box {
                min: Some(min),
                max: Some(max),
                center: None,
                size: None,
                angle: None,
            },
            Obstacle::Box { center, size, angle } => ObstacleRaw::Box {
                min: None,
                max: None,
                center: Some(center),
                size: Some(size),
                angle: (angle != 0.0).then_some(angle),
            },
            Obstacle::Circle { center, radius } => ObstacleRaw::Circle { center, radius },
            Obstacle::Polygon { points } => ObstacleRaw::Polygon { points },
        }
    }
}
