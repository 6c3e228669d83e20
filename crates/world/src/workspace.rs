//! Workspaces and planning problems, their JSON/RON form, and obstacle point clouds.

use glam::DVec2;
use rand::Rng;
use rs_curves::Pose;
use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::bounds::Bounds;
use crate::error::{WorldError, join};
use crate::footprint::Footprint;
use crate::obstacle::{Obstacle, ObstacleRaw};

/// The space a car moves in: bounds, obstacles, and the car's footprint.
///
/// JSON (the `workspace` object of the problem schema):
/// `{"name": "...", "bounds": [xmin, xmax, ymin, ymax], "obstacles": [...], "robot": {...}}`.
/// `obstacles` defaults to none and `robot` to a point; unknown keys are errors, and every
/// value is checked on reading (see [`Workspace::validate`]).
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

    /// Parses a workspace from JSON.
    pub fn from_json_str(s: &str) -> Result<Workspace, WorldError> {
        let raw: WorkspaceRaw = serde_json::from_str(s).map_err(|e| parse_error("JSON", e))?;
        raw.resolve("")
    }

    /// Parses a workspace from RON.
    pub fn from_ron_str(s: &str) -> Result<Workspace, WorldError> {
        let raw: WorkspaceRaw = ron::from_str(s).map_err(|e| parse_error("RON", e))?;
        raw.resolve("")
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
    bounds: [f64; 4],
    #[serde(default)]
    obstacles: Vec<ObstacleRaw>,
    #[serde(default)]
    robot: Footprint,
}

impl WorkspaceRaw {
    fn resolve(self, field: &str) -> Result<Workspace, WorldError> {
        let [xmin, xmax, ymin, ymax] = self.bounds;
        let bounds = Bounds { xmin, xmax, ymin, ymax };
        bounds.validate(&join(field, "bounds"))?;
        let obstacles = self
            .obstacles
            .into_iter()
            .enumerate()
            .map(|(i, o)| o.resolve(&join(field, &format!("obstacles[{i}]"))))
            .collect::<Result<Vec<_>, _>>()?;
        self.robot.validate(&join(field, "robot"))?;
        Ok(Workspace { name: self.name, bounds, obstacles, robot: self.robot })
    }
}

impl TryFrom<WorkspaceRaw> for Workspace {
    type Error = WorldError;

    fn try_from(raw: WorkspaceRaw) -> Result<Workspace, WorldError> {
        raw.resolve("")
    }
}

impl From<Workspace> for WorkspaceRaw {
    fn from(w: Workspace) -> WorkspaceRaw {
        WorkspaceRaw {
            name: w.name,
            bounds: w.bounds.into(),
            obstacles: w.obstacles.into_iter().map(ObstacleRaw::from).collect(),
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
        raw.resolve()
    }

    /// Parses a problem from RON.
    pub fn from_ron_str(s: &str) -> Result<Problem, WorldError> {
        let raw: ProblemRaw = ron::from_str(s).map_err(|e| parse_error("RON", e))?;
        raw.resolve()
    }

    /// Reads a problem file: RON when the extension is `.ron`, JSON otherwise.
    pub fn load(path: impl AsRef<Path>) -> Result<Problem, WorldError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|source| WorldError::Io { path: path.to_owned(), source })?;
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("ron")) {
            Problem::from_ron_str(&text)
        } else {
            Problem::from_json_str(&text)
        }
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
    fn resolve(self) -> Result<Problem, WorldError> {
        let workspace = self.workspace.resolve("workspace")?;
        let start = check_pose("start", self.start)?;
        let goal = check_pose("goal", self.goal)?;
        let rho = WorldError::positive(|| "rho".into(), self.rho)?;
        Ok(Problem { name: self.name, workspace, start, goal, rho })
    }
}

impl TryFrom<ProblemRaw> for Problem {
    type Error = WorldError;

    fn try_from(raw: ProblemRaw) -> Result<Problem, WorldError> {
        raw.resolve()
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
