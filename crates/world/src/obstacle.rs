//! Obstacles: axis-aligned and rotated boxes, circles, simple polygons, occupancy-grid maps,
//! and their JSON form.

use glam::DVec2;
use parry2d_f64::math::Pose as ParryPose;
use parry2d_f64::shape::SharedShape;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;
use std::path::Path;
use std::sync::Arc;

use crate::error::{WorldError, join};
use crate::map::{GridMap, UnknownCells};
use crate::polygon::simple_ccw;

/// One obstacle: a closed set (touching it is a collision).
///
/// JSON forms (the problem schema):
/// - `{"type": "box", "min": [x0, y0], "max": [x1, y1]}` → [`Obstacle::Aabb`];
/// - `{"type": "box", "center": [cx, cy], "size": [sx, sy]}`, with an optional
///   `"angle": a` (radians, counter-clockwise about the centre) → [`Obstacle::Box`];
/// - `{"type": "circle", "center": [cx, cy], "radius": r}` → [`Obstacle::Circle`];
/// - `{"type": "polygon", "points": [[x, y], ...]}` (any simple polygon, convex or not, in
///   either winding order) → [`Obstacle::Polygon`];
/// - `{"type": "map", "file": "lot.yaml"}`, with an optional `"unknown": "free"` (default
///   `"occupied"`) → [`Obstacle::Grid`]: the blocked cells of a ROS `map_server` map, the
///   path relative to the file being read. A workspace's `"map"` key is the usual way to
///   name one (see [`crate::Workspace`]).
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
    /// A simple polygon (convex or not), vertices in order (clockwise or counter-clockwise).
    Polygon {
        /// The vertices `[x, y]`.
        points: Vec<[f64; 2]>,
    },
    /// The blocked cells of an occupancy-grid map (shared: cloning is cheap).
    Grid(Arc<GridMap>),
}

impl Obstacle {
    /// Checks every value, naming fields under `field` (e.g. `workspace.obstacles[3]`):
    /// finite coordinates, positive sizes and radii, `min < max`, and a simple polygon of at
    /// least three points (no repeated point, no doubling back, no self-contact, non-zero
    /// area). A map was checked when it was read.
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
            Obstacle::Polygon { points } => {
                let field = join(field, "points");
                let poly = simple_ccw(points, &field)?;
                if poly.convex_pieces().is_none() {
                    return Err(WorldError::BadPolygon {
                        field,
                        index: 0,
                        point: points[0],
                        reason: "rounding defeated its split into convex pieces".into(),
                    });
                }
                Ok(())
            }
            Obstacle::Grid(_) => Ok(()),
        }
    }

    /// The outline counter-clockwise (collinear vertices dropped; not convex for a
    /// non-convex polygon), or `None` for a circle or a map. Fails like
    /// [`Obstacle::validate`].
    pub fn vertices(&self) -> Result<Option<Vec<[f64; 2]>>, WorldError> {
        self.validate("obstacle")?;
        Ok(self.vertices_unchecked().map(|v| v.into_iter().map(|p| [p.x, p.y]).collect()))
    }

    /// The outline counter-clockwise for a validated polygonal obstacle.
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
            Obstacle::Circle { .. } | Obstacle::Grid(_) => None,
            Obstacle::Polygon { points } => simple_ccw(points, "points").ok().map(|p| p.outline),
        }
    }

    /// Convex pieces, counter-clockwise, whose union is a validated polygonal obstacle
    /// (boxes and convex polygons are one piece); empty for a circle or a map.
    pub(crate) fn convex_pieces_unchecked(&self) -> Vec<Vec<DVec2>> {
        match self {
            Obstacle::Polygon { points } => simple_ccw(points, "points")
                .ok()
                .and_then(|p| p.convex_pieces())
                .unwrap_or_default(),
            _ => self.vertices_unchecked().map(|v| vec![v]).unwrap_or_default(),
        }
    }

    /// The axis-aligned bounding box `[xmin, xmax, ymin, ymax]` of a validated obstacle.
    #[must_use]
    pub fn extent(&self) -> [f64; 4] {
        match self {
            Obstacle::Circle { center, radius } => {
                [center[0] - radius, center[0] + radius, center[1] - radius, center[1] + radius]
            }
            Obstacle::Grid(map) => map.blocked_extent(),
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
            Obstacle::Grid(map) => map.boundary().map(|(a, b)| a.distance(b)).sum(),
            _ => {
                let v = self.vertices_unchecked().unwrap_or_default();
                (0..v.len()).map(|i| v[i].distance(v[(i + 1) % v.len()])).sum()
            }
        }
    }

    /// The point at arc length `s` (wrapped into `[0, perimeter)`) along the boundary of a
    /// validated obstacle, counter-clockwise from its first vertex (circles: from angle 0;
    /// maps: along the boundary runs in their stored order).
    #[must_use]
    pub fn boundary_point(&self, s: f64) -> [f64; 2] {
        match self {
            Obstacle::Grid(map) => {
                let total = self.perimeter();
                let mut s = if total > 0.0 { s.rem_euclid(total) } else { 0.0 };
                let mut last = [0.0, 0.0];
                for (a, b) in map.boundary() {
                    let len = a.distance(b);
                    if s <= len && len > 0.0 {
                        let p = a.lerp(b, s / len);
                        return [p.x, p.y];
                    }
                    s -= len;
                    last = [b.x, b.y];
                }
                last
            }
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
                let degenerate = |v: &[DVec2]| WorldError::BadPolygon {
                    field: "obstacle.points".into(),
                    index: 0,
                    point: v.first().map_or([0.0; 2], |p| [p.x, p.y]),
                    reason: "parry2d rejected a convex piece as degenerate".into(),
                };
                let mut parts = Vec::new();
                for v in self.convex_pieces_unchecked() {
                    let shape = SharedShape::convex_polyline(v.clone())
                        .or_else(|| SharedShape::convex_hull(&v))
                        .ok_or_else(|| degenerate(&v))?;
                    parts.push((ParryPose::identity(), shape));
                }
                if parts.len() == 1 {
                    parts.remove(0)
                } else {
                    (ParryPose::identity(), SharedShape::compound(parts))
                }
            }
            Obstacle::Grid(map) => {
                let parts: Vec<_> = map
                    .rectangles()
                    .map(|(a, b)| {
                        (
                            ParryPose::from_translation((a + b) * 0.5),
                            SharedShape::cuboid(0.5 * (b.x - a.x), 0.5 * (b.y - a.y)),
                        )
                    })
                    .collect();
                if parts.is_empty() {
                    return Err(WorldError::Map {
                        path: map.resolved_path().unwrap_or(Path::new("")).to_owned(),
                        field: String::new(),
                        reason: "no blocked cell: nothing to give parry2d".into(),
                    });
                }
                (ParryPose::identity(), SharedShape::compound(parts))
            }
        })
    }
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
    Map {
        /// `None` only when writing a map built in memory (it cannot be read back).
        file: Option<String>,
        #[serde(default, skip_serializing_if = "is_default_unknown")]
        unknown: UnknownCells,
    },
}

fn is_default_unknown(u: &UnknownCells) -> bool {
    *u == UnknownCells::default()
}

/// Loads the map `file` (relative to `base` when it is relative), naming `field` in errors.
pub(crate) fn load_map(
    file: Option<String>,
    unknown: UnknownCells,
    base: Option<&Path>,
    field: &str,
) -> Result<Obstacle, WorldError> {
    let Some(file) = file else {
        return Err(WorldError::MissingField {
            field: join(field, "file"),
            reason: "a map needs the path of its map_server YAML file",
        });
    };
    let path = Path::new(&file);
    let resolved = match base {
        Some(dir) if path.is_relative() => dir.join(path),
        _ => path.to_owned(),
    };
    Ok(Obstacle::Grid(Arc::new(GridMap::load(&file, &resolved, unknown)?)))
}

impl ObstacleRaw {
    /// Resolves the box form and validates, naming fields under `field`; a map's relative
    /// path is taken relative to `base` (the current directory when `None`).
    pub(crate) fn resolve(self, field: &str, base: Option<&Path>) -> Result<Obstacle, WorldError> {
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
            ObstacleRaw::Map { file, unknown } => return load_map(file, unknown, base, field),
        };
        o.validate(field)?;
        Ok(o)
    }
}

impl TryFrom<ObstacleRaw> for Obstacle {
    type Error = WorldError;

    fn try_from(raw: ObstacleRaw) -> Result<Obstacle, WorldError> {
        raw.resolve("obstacle", None)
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
            Obstacle::Grid(map) => {
                ObstacleRaw::Map { file: map.file().map(str::to_owned), unknown: map.unknown() }
            }
        }
    }
}
