//! Workspaces and planning problems, their JSON/RON form, and obstacle point clouds.

use glam::DVec2;
use rand::Rng;
use rs_curves::Pose;
use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::bounds::Bounds;
use crate::error::{WorldError, join};
use crate::footprint::Footprint;
use crate::map::UnknownCells;
use crate::obstacle::{Obstacle, ObstacleRaw, load_map};

/// The space a car moves in: bounds, obstacles, and the car's footprint.
///
/// JSON (the `workspace` object of the problem schema):
/// `{"name": "...", "bounds": [xmin, xmax, ymin, ymax], "map": "lot.yaml", "obstacles":
/// [...], "robot": {...}}`. `obstacles` defaults to none and `robot` to a point; unknown keys
/// are errors, and every value is checked on reading (see [`Workspace::validate`]).
///
/// `map` (optional) names a ROS `map_server` YAML file, relative to the file being read
/// ([`Problem::load`], [`Workspace::load`]; the current directory for `from_json_str`), or is
/// `{"file": "lot.yaml", "unknown": "free"}` to let unknown cells be free (they block the
/// car by default). Its blocked cells become obstacle 0, an [`Obstacle::Grid`], before the
/// listed obstacles. Without `bounds`, the grid's extent is the bounds; `bounds` is required
/// when there is no map. Written back, the map is the path as it was given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "WorkspaceRaw", into = "WorkspaceRaw")]
pub struct Workspace {
    /// A label, e.g. `boxes5`.
    pub name: String,
    /// The outer rectangle the whole footprint must stay in.
    pub bounds: Bounds,
    /// The obstacles (closed sets).
    pub obstacles: Vec<Obstacle>,
    /// The car's footprint.
    pub robot: Footprint,
}

impl Workspace {
    /// A workspace with no obstacles and a point robot.
    #[must_use]
    pub fn open(name: impl Into<String>, bounds: Bounds) -> Workspace {
        Workspace { name: name.into(), bounds, obstacles: Vec::new(), robot: Footprint::Point }
    }

    /// Checks the bounds, every obstacle and the footprint, naming fields under `field`
    /// (empty for a top-level workspace, `workspace` inside a problem).
    pub fn validate_at(&self, field: &str) -> Result<(), WorldError> {
        self.bounds.validate(&join(field, "bounds"))?;
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate(&join(field, &format!("obstacles[{i}]")))?;
        }
        self.robot.validate(&join(field, "robot"))
    }

    /// [`Workspace::validate_at`] for a top-level workspace.
    pub fn validate(&self) -> Result<(), WorldError> {
        self.validate_at("")
    }

    /// Parses a workspace from JSON (a map's relative path is relative to the current
    /// directory).
    pub fn from_json_str(s: &str) -> Result<Workspace, WorldError> {
        let raw: WorkspaceRaw = serde_json::from_str(s).map_err(|e| parse_error("JSON", e))?;
        raw.resolve("", None)
    }

    /// Parses a workspace from RON (a map's relative path is relative to the current
    /// directory).
    pub fn from_ron_str(s: &str) -> Result<Workspace, WorldError> {
        let raw: WorkspaceRaw = ron::from_str(s).map_err(|e| parse_error("RON", e))?;
        raw.resolve("", None)
    }

    /// Parses a workspace from JSON, a map's relative path taken relative to `dir`.
    pub fn from_json_str_in(s: &str, dir: &Path) -> Result<Workspace, WorldError> {
        let raw: WorkspaceRaw = serde_json::from_str(s).map_err(|e| parse_error("JSON", e))?;
        raw.resolve("", Some(dir))
    }

    /// Reads a workspace file: RON when the extension is `.ron`, JSON otherwise; a map's
    /// relative path is relative to the file's folder.
    pub fn load(path: impl AsRef<Path>) -> Result<Workspace, WorldError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|source| WorldError::Io { path: path.to_owned(), source })?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let raw: WorkspaceRaw = if is_ron(path) {
            ron::from_str(&text).map_err(|e| parse_error("RON", e))?
        } else {
            serde_json::from_str(&text).map_err(|e| parse_error("JSON", e))?
        };
        raw.resolve("", Some(dir))
    }

    /// The occupancy-grid map, when the workspace has one (obstacle 0).
    #[must_use]
    pub fn map(&self) -> Option<&crate::map::GridMap> {
        match self.obstacles.first() {
            Some(Obstacle::Grid(m)) => Some(m),
            _ => None,
        }
    }

    /// Pretty JSON in the problem schema's `workspace` form.
    #[must_use]
    pub fn to_json_pretty(&self) -> String {
        // Plain numbers, strings and arrays always serialise.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Pretty RON.
    #[must_use]
    pub fn to_ron_pretty(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default()).unwrap_or_default()
    }

    /// `n` points on the obstacles' boundaries, uniform in arc length over all obstacles
    /// together, normalised by the bounds to `[0, 1]²` (the network's input).
    ///
    /// Conventions: boundary points that fall outside the bounds are clamped onto them; a
    /// workspace with no obstacles (or none of positive perimeter) returns `n` points spread
    /// uniformly along the outer bounds instead, so the cloud is never empty. The same `rng`
    /// state gives the same points.
    pub fn point_cloud(&self, n: usize, rng: &mut impl Rng) -> Vec<[f32; 2]> {
        let mut pieces = boundary_pieces(&self.obstacles);
        if pieces.is_empty() {
            let b = &self.bounds;
            let c = [
                DVec2::new(b.xmin, b.ymin),
                DVec2::new(b.xmax, b.ymin),
                DVec2::new(b.xmax, b.ymax),
                DVec2::new(b.xmin, b.ymax),
            ];
            pieces = (0..4).map(|i| Piece::Line(c[i], c[(i + 1) % 4])).collect();
        }
        let mut cumulative = Vec::with_capacity(pieces.len());
        let mut total = 0.0;
        for p in &pieces {
            total += p.length();
            cumulative.push(total);
        }
        let b = &self.bounds;
        (0..n)
            .map(|_| {
                let s = rng.random::<f64>() * total;
                let i = cumulative.partition_point(|c| *c <= s).min(pieces.len() - 1);
                let before = if i == 0 { 0.0 } else { cumulative[i - 1] };
                let p = pieces[i].at(s - before);
                let p = [p.x.clamp(b.xmin, b.xmax), p.y.clamp(b.ymin, b.ymax)];
                let u = b.normalize(p);
                [u[0] as f32, u[1] as f32]
            })
            .collect()
    }
}

/// One piece of an obstacle boundary.
enum Piece {
    Line(DVec2, DVec2),
    Circle(DVec2, f64),
}

impl Piece {
    fn length(&self) -> f64 {
        match self {
            Piece::Line(a, b) => a.distance(*b),
            Piece::Circle(_, r) => std::f64::consts::TAU * r,
        }
    }

    fn at(&self, s: f64) -> DVec2 {
        match self {
            Piece::Line(a, b) => {
                let len = a.distance(*b);
                if len > 0.0 { a.lerp(*b, (s / len).clamp(0.0, 1.0)) } else { *a }
            }
            Piece::Circle(c, r) => {
                let (sn, co) = (s / r).sin_cos();
                *c + DVec2::new(co, sn) * *r
            }
        }
    }
}

fn boundary_pieces(obstacles: &[Obstacle]) -> Vec<Piece> {
    let mut out = Vec::new();
    for o in obstacles {
        match o {
            Obstacle::Circle { center, radius } if *radius > 0.0 => {
                out.push(Piece::Circle(DVec2::from(*center), *radius))
            }
            Obstacle::Grid(map) => out.extend(map.boundary().map(|(a, b)| Piece::Line(a, b))),
            _ => {
                if let Some(v) = o.vertices_unchecked() {
                    for i in 0..v.len() {
                        let (a, b) = (v[i], v[(i + 1) % v.len()]);
                        if a.distance(b) > 0.0 {
                            out.push(Piece::Line(a, b));
                        }
                    }
                }
            }
        }
    }
    out.retain(|p| p.length().is_finite() && p.length() > 0.0);
    out
}

/// The serialised form of a workspace, before validation.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct WorkspaceRaw {
    name: String,
    // Optional keys read and written as their plain value (RON would want `Some(..)`).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "plain_some",
        serialize_with = "plain_value"
    )]
    bounds: Option<[f64; 4]>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "plain_some",
        serialize_with = "plain_value"
    )]
    map: Option<MapRef>,
    #[serde(default)]
    obstacles: Vec<ObstacleRaw>,
    #[serde(default)]
    robot: Footprint,
}

/// A workspace's `map`: the YAML path, or the path with settings.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
enum MapRef {
    File(String),
    Full(MapSettings),
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct MapSettings {
    file: String,
    #[serde(default)]
    unknown: UnknownCells,
}

fn plain_some<'de, D, T>(d: D) -> Result<Option<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    T::deserialize(d).map(Some)
}

fn plain_value<S, T>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error>
where
    S: serde::Serializer,
    T: Serialize,
{
    match v {
        Some(v) => v.serialize(s),
        None => s.serialize_none(),
    }
}

fn is_ron(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("ron"))
}

impl WorkspaceRaw {
    fn resolve(self, field: &str, base: Option<&Path>) -> Result<Workspace, WorldError> {
        let mut obstacles = Vec::with_capacity(self.obstacles.len() + 1);
        if let Some(m) = self.map {
            let (file, unknown) = match m {
                MapRef::File(file) => (file, UnknownCells::default()),
                MapRef::Full(MapSettings { file, unknown }) => (file, unknown),
            };
            obstacles.push(load_map(Some(file), unknown, base, &join(field, "map"))?);
        }
        let bounds = match (self.bounds, obstacles.first()) {
            (Some([xmin, xmax, ymin, ymax]), _) => Bounds { xmin, xmax, ymin, ymax },
            (None, Some(Obstacle::Grid(map))) => map.grid().extent(),
            (None, _) => {
                return Err(WorldError::MissingField {
                    field: join(field, "bounds"),
                    reason: "a workspace without a map needs its bounds [xmin, xmax, ymin, ymax]",
                });
            }
        };
        bounds.validate(&join(field, "bounds"))?;
        for (i, o) in self.obstacles.into_iter().enumerate() {
            obstacles.push(o.resolve(&join(field, &format!("obstacles[{i}]")), base)?);
        }
        self.robot.validate(&join(field, "robot"))?;
        Ok(Workspace { name: self.name, bounds, obstacles, robot: self.robot })
    }
}

impl TryFrom<WorkspaceRaw> for Workspace {
    type Error = WorldError;

    fn try_from(raw: WorkspaceRaw) -> Result<Workspace, WorldError> {
        raw.resolve("", None)
    }
}

impl From<Workspace> for WorkspaceRaw {
    fn from(w: Workspace) -> WorkspaceRaw {
        let mut obstacles = w.obstacles.into_iter().peekable();
        // A map read from a file at position 0 goes back to the `map` key.
        let map = match obstacles.peek() {
            Some(Obstacle::Grid(m)) => m.file().map(|file| {
                if m.unknown() == UnknownCells::default() {
                    MapRef::File(file.to_owned())
                } else {
                    MapRef::Full(MapSettings { file: file.to_owned(), unknown: m.unknown() })
                }
            }),
            _ => None,
        };
        if map.is_some() {
            obstacles.next();
        }
        WorkspaceRaw {
            name: w.name,
            bounds: Some(w.bounds.into()),
            map,
            obstacles: obstacles.map(ObstacleRaw::from).collect(),
            robot: w.robot,
        }
    }
}

/// One planning problem: a workspace, a start and a goal pose, and the turning radius.
///
/// JSON (`shared/reference/problems/README.md`):
/// `{"name": "...", "workspace": {...}, "start": [x, y, theta], "goal": [x, y, theta],
/// "rho": 1.0}`. Unknown keys are errors; headings are normalised to `(-π, π]` on reading.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ProblemRaw", into = "ProblemRaw")]
pub struct Problem {
    /// A label, e.g. `boxes5`.
    pub name: String,
    /// Where the car moves.
    pub workspace: Workspace,
    /// Start pose.
    pub start: Pose,
    /// Goal pose.
    pub goal: Pose,
    /// Minimum turning radius (> 0), metres.
    pub rho: f64,
}

impl Problem {
    /// Checks the workspace, both poses and ρ, naming fields as in the JSON.
    pub fn validate(&self) -> Result<(), WorldError> {
        self.workspace.validate_at("workspace")?;
        check_pose("start", [self.start.x, self.start.y, self.start.theta])?;
        check_pose("goal", [self.goal.x, self.goal.y, self.goal.theta])?;
        WorldError::positive(|| "rho".into(), self.rho)?;
        Ok(())
    }

    /// Parses a problem from JSON.
    pub fn from_json_str(s: &str) -> Result<Problem, WorldError> {
        let raw: ProblemRaw = serde_json::from_str(s).map_err(|e| parse_error("JSON", e))?;
        raw.resolve(None)
    }

    /// Parses a problem from RON.
    pub fn from_ron_str(s: &str) -> Result<Problem, WorldError> {
        let raw: ProblemRaw = ron::from_str(s).map_err(|e| parse_error("RON", e))?;
        raw.resolve(None)
    }

    /// Parses a problem from JSON, a map's relative path taken relative to `dir`.
    pub fn from_json_str_in(s: &str, dir: &Path) -> Result<Problem, WorldError> {
        let raw: ProblemRaw = serde_json::from_str(s).map_err(|e| parse_error("JSON", e))?;
        raw.resolve(Some(dir))
    }

    /// Reads a problem file: RON when the extension is `.ron`, JSON otherwise. A map's
    /// relative path is relative to the file's folder.
    pub fn load(path: impl AsRef<Path>) -> Result<Problem, WorldError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|source| WorldError::Io { path: path.to_owned(), source })?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let raw: ProblemRaw = if is_ron(path) {
            ron::from_str(&text).map_err(|e| parse_error("RON", e))?
        } else {
            serde_json::from_str(&text).map_err(|e| parse_error("JSON", e))?
        };
        raw.resolve(Some(dir))
    }

    /// Pretty JSON in the problem schema.
    #[must_use]
    pub fn to_json_pretty(&self) -> String {
        // Plain numbers, strings and arrays always serialise.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Pretty RON.
    #[must_use]
    pub fn to_ron_pretty(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default()).unwrap_or_default()
    }
}

fn check_pose(field: &str, p: [f64; 3]) -> Result<Pose, WorldError> {
    for (i, v) in p.iter().enumerate() {
        WorldError::finite(|| format!("{field}[{i}]"), *v)?;
    }
    Ok(Pose::new(p[0], p[1], p[2]))
}

fn parse_error(format: &'static str, e: impl std::fmt::Display) -> WorldError {
    WorldError::Parse { format, message: e.to_string() }
}

/// The serialised form of a problem, before validation.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ProblemRaw {
    name: String,
    workspace: WorkspaceRaw,
    start: [f64; 3],
    goal: [f64; 3],
    rho: f64,
}

impl ProblemRaw {
    fn resolve(self, base: Option<&Path>) -> Result<Problem, WorldError> {
        let workspace = self.workspace.resolve("workspace", base)?;
        let start = check_pose("start", self.start)?;
        let goal = check_pose("goal", self.goal)?;
        let rho = WorldError::positive(|| "rho".into(), self.rho)?;
        Ok(Problem { name: self.name, workspace, start, goal, rho })
    }
}

impl TryFrom<ProblemRaw> for Problem {
    type Error = WorldError;

    fn try_from(raw: ProblemRaw) -> Result<Problem, WorldError> {
        raw.resolve(None)
    }
}

impl From<Problem> for ProblemRaw {
    fn from(p: Problem) -> ProblemRaw {
        ProblemRaw {
            name: p.name,
            workspace: p.workspace.into(),
            start: [p.start.x, p.start.y, p.start.theta],
            goal: [p.goal.x, p.goal.y, p.goal.theta],
            rho: p.rho,
        }
    }
}
