//! `Trajectory`: what the planner drove, as constant-curvature arcs and dense samples, with
//! its length, gear switches and timing; JSON export and conversion to world's `PlanResult`.

use rs_curves::{Gear, Pose, ReedsShepp, RsPath, advance, normalize_angle};
use serde::{Deserialize, Serialize};
use world::{CollisionChecker, PlanResult, Problem};

use crate::PlanError;

/// One constant-curvature piece of a trajectory: a planner step or a segment of the
/// Reeds-Shepp finish.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Arc {
    /// Pose at the start of the arc.
    pub start: Pose,
    /// Signed curvature, 1/m (left positive).
    pub curvature: f64,
    /// Signed arc length, m (negative in reverse).
    pub length: f64,
}

impl Arc {
    /// Pose at the end of the arc.
    #[must_use]
    pub fn end(&self) -> Pose {
        advance(&self.start, self.curvature, self.length)
    }

    /// The gear this arc is driven in.
    #[must_use]
    pub fn gear(&self) -> Gear {
        Gear::of(self.length)
    }
}

/// One dense sample of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectorySample {
    /// Distance driven from the start (sum of |arc lengths|), m.
    pub s: f64,
    /// The car's pose.
    pub pose: Pose,
    /// Gear of the arc this sample lies on (of the first arc for the start sample).
    pub gear: Gear,
    /// Signed curvature of the arc this sample lies on.
    pub curvature: f64,
}

/// How a successful trajectory reached the goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Finish {
    /// Start and goal coincide: nothing to drive.
    AtStart,
    /// A collision-free exact Reeds-Shepp path from the last planner pose to the goal.
    ReedsShepp {
        /// Its length, m.
        length: f64,
        /// Its word, e.g. `"LSR"`.
        word: String,
        /// Planner steps before it.
        after_steps: usize,
    },
    /// The last planner pose is within the stop tolerances but the Reeds-Shepp finish from
    /// it collides, so the trajectory ends that close to the goal, not on it.
    WithinTolerance {
        /// Distance of the final position from the goal's, m.
        position_error: f64,
        /// Absolute heading difference to the goal, radians.
        heading_error: f64,
    },
}

/// A planned trajectory from start to goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Start pose.
    pub start: Pose,
    /// Goal pose.
    pub goal: Pose,
    /// Turning radius of the car.
    pub rho: f64,
    /// The arcs driven, in order: planner steps, then the Reeds-Shepp finish's segments;
    /// after the shortcut pass, some of them replaced by shortcuts' segments.
    pub arcs: Vec<Arc>,
    /// Dense samples, about `sample_step_rho · ρ` apart, from the start to the end.
    pub samples: Vec<TrajectorySample>,
    /// Total length, the sum of |arc lengths|, m ([`Trajectory::length`]; derived from the
    /// arcs when the trajectory is built, so it is read through the method).
    length: f64,
    /// Number of changes between forward and reverse along the arcs
    /// ([`Trajectory::gear_switches`]).
    gear_switches: u32,
    /// Planner steps (controls chosen by the cost-to-go): the greedy descent's steps, or the
    /// depth in the control lattice of the search node the trajectory finishes from.
    pub steps: usize,
    /// Configurations whose cost-to-go was evaluated (the greedy descent's and, where it
    /// ran, the search's; over every attempt of a fallback chain).
    pub cost_evaluations: u64,
    /// Which mode produced the trajectory: 0 for the paper's greedy descent, otherwise the
    /// nodes the best-first search popped (`PlannerConfig::search_expansions`; at least 1),
    /// in the attempt that succeeded: attempts of a fallback chain that failed first are
    /// not counted. Absent in JSON written before the search existed, and read as 0 there.
    #[serde(default)]
    pub search_expansions: usize,
    /// How many configurations of the `PlannerConfig::fallback` chain failed before the one
    /// that planned this trajectory: 0 where the first succeeded. Absent in JSON written
    /// before fallbacks existed, and read as 0 there.
    #[serde(default)]
    pub fallbacks: usize,
    /// Length that Reeds-Shepp shortcuts took out of the trajectory as planned, m
    /// ([`PlannerConfig::shortcut_checks`](crate::PlannerConfig::shortcut_checks)); 0 where
    /// none was found or shortcuts are off. Absent in JSON written before shortcuts
    /// existed, and read as 0 there.
    #[serde(default)]
    pub shortcut_gain: f64,
    /// How the goal was reached.
    pub finish: Finish,
    /// Wall-clock planning time, s.
    pub planning_time_s: f64,
}

impl Trajectory {
    /// Builds a trajectory from its arcs, filling in samples, length and gear switches.
    pub(crate) fn from_arcs(
        start: Pose,
        goal: Pose,
        rho: f64,
        arcs: Vec<Arc>,
        sample_step: f64,
        steps: usize,
        finish: Finish,
    ) -> Trajectory {
        let length = arcs.iter().map(|a| a.length.abs()).sum();
        let gear_switches = gear_switches(&arcs);
        let samples = densify(&start, &arcs, sample_step);
        Trajectory {
            start,
            goal,
            rho,
            arcs,
            samples,
            length,
            gear_switches,
            steps,
            cost_evaluations: 0,
            search_expansions: 0,
            fallbacks: 0,
            shortcut_gain: 0.0,
            finish,
            planning_time_s: 0.0,
        }
    }

    /// The trajectory with its detours cut short: the shortest chain from the start to the
    /// end of the last arc whose pieces are either arcs as driven or collision-free
    /// Reeds-Shepp curves between waypoints along it (world's
    /// [`shortest_chain`](world::shortest_chain), with at most `checks` collision checks per
    /// waypoint). The waypoints are the poses where arcs meet and, with `spacing` > 0 (m),
    /// poses that cut each arc into equal parts no longer than `spacing` (at most
    /// `MAX_PARTS` an arc), so that a long Reeds-Shepp finish can be left part way; no pair
    /// on the exact finish is tried. Steps, finish and counters stay as they
    /// were; `shortcut_gain` adds the length taken out. Unchanged where no shortcut is
    /// shorter.
    pub(crate) fn shortcut(
        self,
        rs: &ReedsShepp,
        checker: &CollisionChecker,
        checks: usize,
        spacing: f64,
        sample_step: f64,
    ) -> Result<Trajectory, PlanError> {
        // The arcs from `finish_arc` on are the exact finish, one shortest RS path: no
        // shortcut joins two of its poses, and none can shorten a trajectory that is all
        // finish.
        let finish_arc = match &self.finish {
            Finish::ReedsShepp { after_steps, .. } => (*after_steps).min(self.arcs.len()),
            _ => self.arcs.len(),
        };
        if checks == 0 || finish_arc == 0 {
            return Ok(self);
        }
        // The arcs cut into parts, each with the index of the arc it is part of.
        let count = self.arcs.iter().map(|a| parts_of(a.length.abs(), spacing)).sum();
        let mut parts: Vec<(Arc, usize)> = Vec::with_capacity(count);
        for (k, a) in self.arcs.iter().enumerate() {
            let n = parts_of(a.length.abs(), spacing);
            if n == 1 {
                parts.push((*a, k));
                continue;
            }
            let piece = a.length / n as f64;
            let mut at = a.start;
            for _ in 0..n {
                let part = Arc { start: at, curvature: a.curvature, length: piece };
                at = part.end();
                parts.push((part, k));
            }
        }
        if parts.len() < 2 {
            return Ok(self);
        }
        let mut poses = Vec::with_capacity(parts.len() + 1);
        let mut at = Vec::with_capacity(parts.len() + 1);
        let mut s = 0.0;
        for (a, _) in &parts {
            poses.push(a.start);
            at.push(s);
            s += a.length.abs();
        }
        poses.push(self.end());
        at.push(s);
        let shortest_from = parts.iter().take_while(|(_, k)| *k < finish_arc).count();
        let pieces =
            world::shortest_chain_with_tail(rs, checker, &poses, &at, checks, shortest_from)?;
        if pieces.iter().all(|p| p.curve.is_none()) {
            return Ok(self);
        }
        let sizes = pieces.iter().map(|p| p.curve.map_or(1, |c| c.segments().len()));
        let mut arcs: Vec<Arc> = Vec::with_capacity(sizes.sum());
        // The arc that the last one pushed is a part of, while it is one (not a shortcut's).
        let mut open: Option<usize> = None;
        for piece in &pieces {
            match (&piece.curve, poses.get(piece.from)) {
                (Some(curve), Some(from)) => {
                    rs_arcs(from, curve, &mut arcs);
                    open = None;
                }
                _ => {
                    let Some(&(part, k)) = parts.get(piece.from) else { continue };
                    // Parts of one arc driven one after the other go back together, and
                    // all of them are the arc itself (the same bits).
                    match arcs.last_mut() {
                        Some(last) if open == Some(k) => {
                            last.length += part.length;
                            // The run began at the arc's start and this is its last part.
                            let ends = parts.get(piece.to).is_none_or(|&(_, next)| next != k);
                            if let Some(a) =
                                self.arcs.get(k).filter(|a| ends && a.start == last.start)
                            {
                                *last = *a;
                            }
                        }
                        _ => arcs.push(part),
                    }
                    open = Some(k);
                }
            }
        }
        let mut out = Trajectory::from_arcs(
            self.start,
            self.goal,
            self.rho,
            arcs,
            sample_step,
            self.steps,
            self.finish.clone(),
        );
        out.shortcut_gain = self.shortcut_gain + (self.length - out.length).max(0.0);
        out.cost_evaluations = self.cost_evaluations;
        out.search_expansions = self.search_expansions;
        out.fallbacks = self.fallbacks;
        out.planning_time_s = self.planning_time_s;
        Ok(out)
    }

    /// Total length, the sum of |arc lengths|, m (as [`RsPath::length`]).
    #[must_use]
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Number of changes between forward and reverse along the arcs (as
    /// [`RsPath::gear_switches`]).
    #[must_use]
    pub fn gear_switches(&self) -> u32 {
        self.gear_switches
    }

    /// A one-line account for tables: `"119 steps, 39.727 m"` for the greedy descent,
    /// `"17 expansions, 12.566 m"` for the search, with `", after 1 fallback"` where
    /// configurations of a fallback chain failed first.
    #[must_use]
    pub fn summary(&self) -> String {
        let mut s = match self.search_expansions {
            0 => format!("{} steps, {:.3} m", self.steps, self.length),
            n => format!("{n} expansions, {:.3} m", self.length),
        };
        match self.fallbacks {
            0 => {}
            1 => s.push_str(", after 1 fallback"),
            n => s.push_str(&format!(", after {n} fallbacks")),
        }
        s
    }

    /// The final pose (the goal itself after a Reeds-Shepp finish, up to rounding).
    #[must_use]
    pub fn end(&self) -> Pose {
        self.arcs.last().map_or(self.start, Arc::end)
    }

    /// Whether the trajectory ends on the goal (an exact finish, or start = goal).
    #[must_use]
    pub fn reaches_goal_exactly(&self) -> bool {
        !matches!(self.finish, Finish::WithinTolerance { .. })
    }

    /// The trajectory as pretty-printed JSON.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self)
    }

    /// The result record every planner of this project prints: waypoints are the dense
    /// samples as `[x, y, θ]`, iterations the planner steps.
    #[must_use]
    pub fn to_plan_result(&self, problem: &str, planner: &str) -> PlanResult {
        PlanResult {
            problem: problem.to_string(),
            planner: planner.to_string(),
            success: true,
            length: Some(self.length),
            planning_time_s: self.planning_time_s,
            iterations: self.steps as u64,
            waypoints: self.samples.iter().map(|s| [s.pose.x, s.pose.y, s.pose.theta]).collect(),
            failure: None,
            failure_kind: None,
            gear_switches: Some(self.gear_switches),
        }
    }
}

/// The result record of one planner run, successful or not: the failure reason goes into
/// `failure`, and `planning_time_s` is the caller's measured wall-clock time for failures.
#[must_use]
pub fn plan_result(
    problem: &Problem,
    planner: &str,
    outcome: &Result<Trajectory, PlanError>,
    elapsed_s: f64,
) -> PlanResult {
    match outcome {
        Ok(t) => t.to_plan_result(&problem.name, planner),
        Err(e) => PlanResult {
            problem: problem.name.clone(),
            planner: planner.to_string(),
            success: false,
            length: None,
            planning_time_s: elapsed_s,
            iterations: e.steps().unwrap_or(0) as u64,
            waypoints: Vec::new(),
            failure: Some(e.to_string()),
            failure_kind: Some(e.failure_kind()),
            gear_switches: None,
        },
    }
}

/// Converts a Reeds-Shepp path from `start` into arcs.
pub(crate) fn rs_arcs(start: &Pose, path: &RsPath, out: &mut Vec<Arc>) {
    let rho = path.rho();
    let mut pose = *start;
    for seg in path.segments() {
        if seg.length == 0.0 {
            continue;
        }
        let arc = Arc { start: pose, curvature: seg.kind.curvature(rho), length: seg.length };
        pose = arc.end();
        out.push(arc);
    }
}

/// Checks the shortcut pass's settings, shared by both planners' configs: at most 1,024
/// checks a waypoint, and a spacing of 0 or in [0.05, 100] (units of ρ).
pub(crate) fn validate_shortcuts(checks: usize, spacing_rho: f64) -> Result<(), PlanError> {
    let bad = |field, value: String, reason| PlanError::InvalidConfig { field, value, reason };
    if checks > 1024 {
        return Err(bad("shortcut_checks", checks.to_string(), "must be <= 1024"));
    }
    if !(spacing_rho == 0.0 || (0.05..=100.0).contains(&spacing_rho)) {
        return Err(bad(
            "shortcut_spacing_rho",
            spacing_rho.to_string(),
            "must be 0 or in [0.05, 100]",
        ));
    }
    Ok(())
}

/// Into how many equal parts `shortcut` cuts an arc `length` long: the fewest no longer
/// than `spacing` (1 where `spacing` is 0), at most `MAX_PARTS`.
fn parts_of(length: f64, spacing: f64) -> usize {
    if spacing <= 0.0 || length <= spacing {
        return 1;
    }
    let n = (length / spacing).ceil();
    if n.is_finite() { (n as usize).clamp(1, MAX_PARTS) } else { 1 }
}

/// Most parts `shortcut` cuts one arc into.
const MAX_PARTS: usize = 64;

fn gear_switches(arcs: &[Arc]) -> u32 {
    let mut switches = 0;
    let mut last: Option<Gear> = None;
    for a in arcs.iter().filter(|a| a.length != 0.0) {
        let g = a.gear();
        if last.is_some_and(|l| l != g) {
            switches += 1;
        }
        last = Some(g);
    }
    switches
}

fn densify(start: &Pose, arcs: &[Arc], step: f64) -> Vec<TrajectorySample> {
    let first = arcs.first();
    let per_arc = |a: &Arc| ((a.length.abs() / step).ceil() as usize).max(1);
    let mut out = Vec::with_capacity(1 + arcs.iter().map(per_arc).sum::<usize>());
    out.push(TrajectorySample {
        s: 0.0,
        pose: *start,
        gear: first.map_or(Gear::Forward, Arc::gear),
        curvature: first.map_or(0.0, |a| a.curvature),
    });
    let mut s0 = 0.0;
    for a in arcs {
        let len = a.length.abs();
        // At least one sample per arc: its end.
        let n = per_arc(a);
        let gear = a.gear();
        for i in 1..=n {
            let u = len * i as f64 / n as f64;
            let pose = advance(&a.start, a.curvature, gear.sign() * u);
            out.push(TrajectorySample { s: s0 + u, pose, gear, curvature: a.curvature });
        }
        s0 += len;
    }
    out
}

/// Absolute heading difference in `[0, π]`.
pub(crate) fn heading_error(a: f64, b: f64) -> f64 {
    normalize_angle(a - b).abs()
}
