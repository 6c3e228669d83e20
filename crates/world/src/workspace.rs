//! Workspaces and planning problems, their JSON/RON form, and obstacle point clouds.

use glam::DVec2;
use rand::Rng;
use rs_curves::Pose;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

use crate::bounds::Bounds;
use crate::error::{WorldError, join};
use crate::footprint::Footprint;
use crate::map::UnknownCells;
use crate::obstacle::{Obstacle, ObstacleRaw, load_map};
use crate::site::BayRow;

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
        let (raw, dir): (WorkspaceRaw, _) = read_file(path.as_ref())?;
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

    /// The workspace with every map obstacle replaced, in its place, by the axis-aligned
    /// boxes ([`Obstacle::Aabb`]) that the map's blocked cells were merged into (the same
    /// rectangles the collision checker tests the map as); bounds, the other obstacles and
    /// the robot are kept. The result names no file, so it serialises self-contained, and
    /// its point cloud samples the same boundary as the map's (see
    /// [`Workspace::point_cloud`]). A workspace without a map comes back unchanged.
    ///
    /// # Errors
    /// [`WorldError::TooManyRectangles`] when the maps give more than `max_rectangles`
    /// rectangles in all.
    pub fn inline_maps(&self, max_rectangles: usize) -> Result<Workspace, WorldError> {
        let mut total = 0usize;
        let mut obstacles = Vec::with_capacity(self.obstacles.len());
        for o in &self.obstacles {
            let Obstacle::Grid(map) = o else {
                obstacles.push(o.clone());
                continue;
            };
            total = total.saturating_add(map.rectangle_count());
            if total > max_rectangles {
                let path = map.resolved_path().or(map.file().map(Path::new));
                return Err(WorldError::TooManyRectangles {
                    path: path.unwrap_or(Path::new("")).to_owned(),
                    rectangles: total,
                    max: max_rectangles,
                });
            }
            obstacles.extend(
                map.rectangles().map(|(a, b)| Obstacle::Aabb { min: [a.x, a.y], max: [b.x, b.y] }),
            );
        }
        Ok(Workspace { obstacles, ..self.clone() })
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
    /// Where two axis-aligned boxes ([`Obstacle::Aabb`]) touch face to face, the shared
    /// stretch lies inside their union and is not sampled, and where two of them have an edge
    /// on the same line facing the same way, the common stretch counts once (for the earlier
    /// box): boxes that tile a region, such as a map's merged cells
    /// ([`Workspace::inline_maps`]), give the region's outer boundary, as the map does.
    /// Boxes that overlap otherwise keep their whole outlines, and an untouched box its four
    /// edges as before.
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
pub(crate) enum Piece {
    Line(DVec2, DVec2),
    Circle(DVec2, f64),
}

impl Piece {
    pub(crate) fn length(&self) -> f64 {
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

pub(crate) fn boundary_pieces(obstacles: &[Obstacle]) -> Vec<Piece> {
    let mut out = Vec::new();
    let faces = Faces::new(obstacles);
    for (k, o) in obstacles.iter().enumerate() {
        match o {
            Obstacle::Aabb { min, max } if faces.touched(k) => {
                faces.exposed(k, *min, *max, &mut out)
            }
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

/// The edges of the axis-aligned boxes, grouped by the line they lie on (horizontal or
/// vertical, and its exact coordinate) and by the side they face, each group sorted by its
/// lower end, to find where boxes touch.
struct Faces {
    lines: HashMap<(bool, u64), [FaceList; 2]>,
    /// Per obstacle: whether another box has an edge on one of its edges' lines.
    touched: Vec<bool>,
}

/// Edges on one line facing one way: `(lo, hi, obstacle)` sorted by `lo`, with the running
/// maximum of `hi` (non-decreasing, so a binary search finds the first that reaches past a
/// point).
#[derive(Default)]
struct FaceList {
    edges: Vec<(f64, f64, usize)>,
    reach: Vec<f64>,
}

/// One edge of an axis-aligned box: its line (horizontal or not, and the coordinate across
/// it), the side it faces (1 for up or right), its extent along the line, and whether the
/// outline runs along it in decreasing order.
struct BoxEdge {
    horizontal: bool,
    at: f64,
    side: usize,
    span: [f64; 2],
    reversed: bool,
}

/// The four edges of an axis-aligned box in outline order (bottom, right, top, left).
fn box_edges(min: [f64; 2], max: [f64; 2]) -> [BoxEdge; 4] {
    let edge =
        |horizontal, at, side, span, reversed| BoxEdge { horizontal, at, side, span, reversed };
    [
        edge(true, min[1], 0, [min[0], max[0]], false),
        edge(false, max[0], 1, [min[1], max[1]], false),
        edge(true, max[1], 1, [min[0], max[0]], true),
        edge(false, min[0], 0, [min[1], max[1]], true),
    ]
}

/// The key of a line: `-0.0` and `0.0` are the same line.
fn line_key(horizontal: bool, c: f64) -> (bool, u64) {
    (horizontal, (c + 0.0).to_bits())
}

impl Faces {
    fn new(obstacles: &[Obstacle]) -> Faces {
        let mut lines: HashMap<(bool, u64), [FaceList; 2]> = HashMap::new();
        let mut touched = vec![false; obstacles.len()];
        let boxes = obstacles.iter().filter(|o| matches!(o, Obstacle::Aabb { .. })).count();
        if boxes < 2 {
            return Faces { lines, touched };
        }
        for (k, o) in obstacles.iter().enumerate() {
            if let Obstacle::Aabb { min, max } = o {
                for e in box_edges(*min, *max) {
                    let [lo, hi] = e.span;
                    lines.entry(line_key(e.horizontal, e.at)).or_default()[e.side]
                        .edges
                        .push((lo, hi, k));
                }
            }
        }
        for pair in lines.values_mut() {
            let shared = pair[0].edges.len() + pair[1].edges.len() > 1;
            for list in pair.iter_mut() {
                list.edges.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.2.cmp(&b.2)));
                let mut m = f64::NEG_INFINITY;
                list.reach = list
                    .edges
                    .iter()
                    .map(|e| {
                        m = m.max(e.1);
                        m
                    })
                    .collect();
                if shared {
                    for e in &list.edges {
                        touched[e.2] = true;
                    }
                }
            }
        }
        Faces { lines, touched }
    }

    fn touched(&self, k: usize) -> bool {
        self.touched.get(k).copied().unwrap_or(false)
    }

    /// The stretches of box `k`'s outline that no other box covers face to face (and that
    /// no earlier box shares facing the same way), as pieces in outline order.
    fn exposed(&self, k: usize, min: [f64; 2], max: [f64; 2], out: &mut Vec<Piece>) {
        let mut cover: Vec<[f64; 2]> = Vec::new();
        for BoxEdge { horizontal: h, at: c, side, span: [lo, hi], reversed } in box_edges(min, max)
        {
            cover.clear();
            if let Some(pair) = self.lines.get(&line_key(h, c)) {
                for (s, list) in pair.iter().enumerate() {
                    let from = list.reach.partition_point(|r| *r <= lo);
                    for &(a, b, j) in list.edges.get(from..).unwrap_or_default() {
                        if a >= hi {
                            break;
                        }
                        let counts = if s == side { j < k } else { j != k };
                        if counts && b > lo {
                            cover.push([a.max(lo), b.min(hi)]);
                        }
                    }
                }
            }
            cover.sort_by(|a, b| a[0].total_cmp(&b[0]));
            // The gaps of [lo, hi] between the covered stretches, in increasing order.
            let mut free = Vec::new();
            let mut at = lo;
            for [a, b] in &cover {
                if *a > at {
                    free.push([at, *a]);
                }
                at = at.max(*b);
            }
            if at < hi {
                free.push([at, hi]);
            }
            if reversed {
                free.reverse();
            }
            let point = |t: f64| if h { DVec2::new(t, c) } else { DVec2::new(c, t) };
            for [a, b] in free {
                let (a, b) = if reversed { (b, a) } else { (a, b) };
                out.push(Piece::Line(point(a), point(b)));
            }
        }
    }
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

/// Reads and parses a file, RON when its extension is `.ron` and JSON otherwise; returns
/// the value and the file's folder (what relative paths inside it are relative to).
fn read_file<T: serde::de::DeserializeOwned>(path: &Path) -> Result<(T, &Path), WorldError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| WorldError::Io { path: path.to_owned(), source })?;
    let is_ron = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("ron"));
    let value = if is_ron {
        ron::from_str(&text).map_err(|e| parse_error("RON", e))?
    } else {
        serde_json::from_str(&text).map_err(|e| parse_error("JSON", e))?
    };
    Ok((value, path.parent().unwrap_or(Path::new(""))))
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

/// A site's base file: a workspace (as [`WorkspaceRaw`]) that may also carry the site's bays
/// and its entrance.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SiteFileRaw {
    name: String,
    #[serde(default, deserialize_with = "plain_some")]
    bounds: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "plain_some")]
    map: Option<MapRef>,
    #[serde(default)]
    obstacles: Vec<ObstacleRaw>,
    #[serde(default)]
    robot: Footprint,
    #[serde(default)]
    bays: Vec<BayRow>,
    #[serde(default, deserialize_with = "plain_some")]
    entrance: Option<[f64; 3]>,
}

/// A site's base file, read: the workspace (its maps still maps) and the bays and entrance
/// it gives (none when it gives none).
#[derive(Debug)]
pub(crate) struct SiteFile {
    pub(crate) workspace: Workspace,
    pub(crate) bays: Vec<BayRow>,
    pub(crate) entrance: Option<[f64; 3]>,
}

/// Reads a site's base file: a workspace file (RON when the extension is `.ron`, JSON
/// otherwise) with two more optional keys, `bays` and `entrance`; a map's relative path is
/// relative to the file's folder.
pub(crate) fn load_site_file(path: &Path) -> Result<SiteFile, WorldError> {
    let (raw, dir): (SiteFileRaw, _) = read_file(path)?;
    let SiteFileRaw { name, bounds, map, obstacles, robot, bays, entrance } = raw;
    let workspace = WorkspaceRaw { name, bounds, map, obstacles, robot }.resolve("", Some(dir))?;
    Ok(SiteFile { workspace, bays, entrance })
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
        let (raw, dir): (ProblemRaw, _) = read_file(path.as_ref())?;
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use rand::SeedableRng;
    use std::collections::BTreeMap;

    /// Unit lattice edges `(horizontal, ix, iy)` covered by the pieces, with multiplicity.
    fn lattice_edges(
        pieces: &[Piece],
        origin: [f64; 2],
        res: f64,
    ) -> BTreeMap<(bool, i64, i64), u32> {
        let mut out = BTreeMap::new();
        let idx = |v: f64, o: f64| ((v - o) / res).round() as i64;
        for p in pieces {
            let Piece::Line(a, b) = p else { panic!("a map gives only segments") };
            let (ax, ay, bx, by) = (
                idx(a.x, origin[0]),
                idx(a.y, origin[1]),
                idx(b.x, origin[0]),
                idx(b.y, origin[1]),
            );
            assert!(ax == bx || ay == by, "{a} {b} is not axis-aligned");
            let horizontal = ay == by;
            let (lo, hi) =
                if horizontal { (ax.min(bx), ax.max(bx)) } else { (ay.min(by), ay.max(by)) };
            for t in lo..hi {
                let key = if horizontal { (true, t, ay) } else { (false, ax, t) };
                *out.entry(key).or_default() += 1;
            }
        }
        out
    }

    fn example_map(map: &str) -> Workspace {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples");
        Workspace::from_json_str_in(&format!(r#"{{"name": "lot", "map": {map}}}"#), &dir).unwrap()
    }

    #[test]
    fn inline_boxes_give_the_maps_boundary_exactly() {
        for map in
            [r#""parking_lot.yaml""#, r#""lot.yaml""#, r#"{"file": "lot.yaml", "unknown": "free"}"#]
        {
            let mapped = example_map(map);
            let grid = mapped.map().unwrap().clone();
            let inline = mapped.inline_maps(usize::MAX).unwrap();
            assert!(inline.map().is_none());
            assert_eq!(inline.bounds, mapped.bounds);
            assert_eq!(inline.obstacles.len(), grid.rectangle_count(), "{map}");
            assert!(inline.obstacles.iter().all(|o| matches!(o, Obstacle::Aabb { .. })));
            let (origin, res) = (grid.grid().origin(), grid.grid().resolution());
            let from_map = lattice_edges(&boundary_pieces(&mapped.obstacles), origin, res);
            let from_boxes = lattice_edges(&boundary_pieces(&inline.obstacles), origin, res);
            // The same unit edges, each once: the same boundary, so the same distribution
            // of cloud points (uniform in arc length).
            assert!(from_map.values().all(|&n| n == 1), "{map}");
            assert_eq!(from_boxes, from_map, "{map}");
            // Without the face-to-face rule the boxes' outlines would also sample the cuts
            // between merged rectangles, inside the blocked region (700.6 m against the
            // boundary's 690.2 m for the parking lot, which is drawn in rectangles).
            let outlines: f64 = inline.obstacles.iter().map(Obstacle::perimeter).sum();
            let boundary: f64 = boundary_pieces(&inline.obstacles).iter().map(Piece::length).sum();
            assert!(outlines > boundary + 5.0, "{map}: {outlines} vs {boundary}");
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
            let b = inline.bounds;
            for p in inline.point_cloud(2000, &mut rng) {
                let x = (b.xmin + f64::from(p[0]) * b.width() - origin[0]) / res;
                let y = (b.ymin + f64::from(p[1]) * b.height() - origin[1]) / res;
                let near = |v: f64| (v - v.round()).abs() < 1e-3;
                assert!(near(x) || near(y), "{map}: {p:?} is on no lattice line");
            }
        }
    }

    #[test]
    fn face_to_face_boxes_drop_only_the_shared_stretch() {
        let b = |min: [f64; 2], max: [f64; 2]| Obstacle::Aabb { min, max };
        let length =
            |obs: &[Obstacle]| -> f64 { boundary_pieces(obs).iter().map(Piece::length).sum() };
        // Two unit squares side by side: a 2 × 1 outline.
        assert!(
            (length(&[b([0.0, 0.0], [1.0, 1.0]), b([1.0, 0.0], [2.0, 1.0])]) - 6.0).abs() < 1e-12
        );
        // Offset by half: the shared stretch is 0.5 long.
        assert!(
            (length(&[b([0.0, 0.0], [1.0, 1.0]), b([1.0, 0.5], [2.0, 1.5])]) - 7.0).abs() < 1e-12
        );
        // The same box twice counts once; a box on another's edge line without touching it,
        // and overlapping boxes, keep their whole outlines.
        assert!(
            (length(&[b([0.0, 0.0], [1.0, 1.0]), b([0.0, 0.0], [1.0, 1.0])]) - 4.0).abs() < 1e-12
        );
        assert!(
            (length(&[b([0.0, 0.0], [1.0, 1.0]), b([3.0, 0.0], [4.0, 2.0])]) - 10.0).abs() < 1e-12
        );
        assert!(
            (length(&[b([0.0, 0.0], [2.0, 2.0]), b([1.0, 1.0], [3.0, 3.0])]) - 16.0).abs() < 1e-12
        );
        // Untouched boxes keep their pieces exactly (the clouds of existing data).
        let obs = [b([0.0, 0.0], [1.0, 1.0]), b([3.0, 0.0], [4.0, 2.0])];
        let ws = Workspace { obstacles: obs.to_vec(), ..Workspace::open("w", Bounds::default()) };
        let pieces: Vec<(DVec2, DVec2)> = boundary_pieces(&ws.obstacles)
            .into_iter()
            .map(|p| match p {
                Piece::Line(a, b) => (a, b),
                Piece::Circle(..) => panic!(),
            })
            .collect();
        let outline: Vec<(DVec2, DVec2)> = obs
            .iter()
            .flat_map(|o| {
                let v = o.vertices_unchecked().unwrap();
                (0..4).map(move |i| (v[i], v[(i + 1) % 4])).collect::<Vec<_>>()
            })
            .collect();
        assert_eq!(pieces, outline);
    }
}
