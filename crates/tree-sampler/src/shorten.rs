//! Shorter labels for detour pairs: a same-branch pair's tree branch is shortened by RS
//! shortcuts between poses along it, as a planner's path post-processing would, before its
//! length becomes the pair's cost.
//!
//! A tree branch is an upper bound of the true cost-to-go: RRT* rewires only within its
//! neighbour ball and only between vertices, whose headings were drawn at random. Where the
//! obstacles bend the branch (the pairs the network must learn detours from), it runs a
//! median 8–17 % above a path that Hybrid A* finds. Shortcuts between poses taken along the
//! branch itself, with the headings the branch has there, take the wiggles out.
//!
//! One round: waypoints are placed along the path every `spacing_rho · ρ` (fewer on long
//! paths), and a dynamic programme over them finds the shortest chain of pieces, each either
//! the path itself between two consecutive waypoints or a collision-free RS curve between
//! any two. The next round places its waypoints on that chain. Every piece is an exact,
//! checked curve, so the length stays an upper bound of the true cost-to-go.

use rs_curves::{Pose, ReedsShepp, RsPath};
use serde::{Deserialize, Serialize};
use world::CollisionChecker;

use crate::TreeError;

/// How [`GenConfig::shorten`](crate::GenConfig::shorten) shortens detour labels.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shorten {
    /// Arc length between waypoints, in units of ρ (finite, > 0).
    pub spacing_rho: f64,
    /// Rounds of shortcutting, each over the path the last one left (at least 1).
    pub rounds: usize,
    /// At most this many waypoints a round, the two ends included (at least 2): a long
    /// path gets a wider spacing. The dynamic programme costs up to `n²/2` RS lengths.
    pub max_waypoints: usize,
}

impl Shorten {
    /// Checks every field; the error names the bad one.
    pub(crate) fn validate(&self) -> Result<(), TreeError> {
        if !(self.spacing_rho.is_finite() && self.spacing_rho > 0.0) {
            return Err(TreeError::config(
                "shorten.spacing_rho",
                self.spacing_rho,
                "must be finite and > 0",
            ));
        }
        if self.rounds == 0 {
            return Err(TreeError::config("shorten.rounds", self.rounds, "must be at least 1"));
        }
        if self.max_waypoints < 2 {
            return Err(TreeError::config(
                "shorten.max_waypoints",
                self.max_waypoints,
                "must be at least 2",
            ));
        }
        Ok(())
    }
}

/// Dense samples per waypoint spacing: the geometry the next round places its waypoints on.
const SAMPLES_PER_SPACING: usize = 4;

/// Collision checks a waypoint may spend on its cheapest candidate shortcuts.
const CHECKS_PER_WAYPOINT: usize = 6;

/// Relative gain a shortened branch must make over its tree cost.
const GAIN: f64 = 1e-9;

/// A path as dense poses with the exact arc length driven up to each.
#[derive(Debug, Default)]
struct Dense {
    poses: Vec<Pose>,
    at: Vec<f64>,
}

impl Dense {
    fn length(&self) -> f64 {
        self.at.last().copied().unwrap_or(0.0)
    }

    /// Appends `path` driven from `start` (the last pose held), sampled every `step`, its
    /// last sample replaced by `end` so that the chain meets the next piece exactly.
    fn push_curve(&mut self, start: &Pose, path: &RsPath, step: f64, end: Pose) {
        let base = self.length();
        let samples = path.sample(start, step);
        let n = samples.len();
        for (k, p) in samples.into_iter().enumerate().skip(1) {
            self.poses.push(if k + 1 == n { end } else { p.pose });
            self.at.push(base + p.s);
        }
    }
}

/// The length of the shortest chain that `rounds` of shortcuts find along the tree branch
/// through `chain` (vertex poses, each edge the RS curve from one to the next), or `None`
/// when it does not beat `cost`, the branch's tree cost. A branch whose recomputed edge is
/// not collision-free (a tie between two RS words resolved differently than at growth) is
/// left alone.
pub(crate) fn shorten_branch(
    rs: &ReedsShepp,
    checker: &CollisionChecker,
    cfg: &Shorten,
    chain: &[Pose],
    cost: f64,
) -> Result<Option<f64>, TreeError> {
    let Some(dense) = shortened(rs, checker, cfg, chain)? else { return Ok(None) };
    let len = dense.length();
    Ok((len < cost * (1.0 - GAIN)).then_some(len))
}

/// The shortened path along `chain`, or `None` when a recomputed edge collides.
fn shortened(
    rs: &ReedsShepp,
    checker: &CollisionChecker,
    cfg: &Shorten,
    chain: &[Pose],
) -> Result<Option<Dense>, TreeError> {
    let (Some(&first), true) = (chain.first(), chain.len() >= 2) else { return Ok(None) };
    let step = cfg.spacing_rho * rs.rho() / SAMPLES_PER_SPACING as f64;
    let mut dense = Dense { poses: vec![first], at: vec![0.0] };
    for w in chain.windows(2) {
        let [a, b] = w else { continue };
        let path = rs.shortest_path(a, b)?;
        if !checker.path_free(a, &path) {
            return Ok(None);
        }
        dense.push_curve(a, &path, step, *b);
    }
    for _ in 0..cfg.rounds {
        let before = dense.length();
        dense = round(rs, checker, cfg, &dense, step)?;
        if dense.length() >= before * (1.0 - GAIN) {
            break;
        }
    }
    Ok(Some(dense))
}

/// One round of shortcuts over `dense`; returns the shortest chain found (at worst `dense`
/// itself).
fn round(
    rs: &ReedsShepp,
    checker: &CollisionChecker,
    cfg: &Shorten,
    dense: &Dense,
    step: f64,
) -> Result<Dense, TreeError> {
    let n = dense.poses.len();
    if n < 3 {
        return Ok(Dense { poses: dense.poses.clone(), at: dense.at.clone() });
    }
    // Waypoints: every `stride`-th dense sample, and the last one.
    let wanted = ((dense.length() / (step * SAMPLES_PER_SPACING as f64)).ceil() as usize + 1)
        .clamp(2, cfg.max_waypoints);
    let stride = (n - 1).div_ceil(wanted - 1).max(1);
    let mut way: Vec<usize> = (0..n - 1).step_by(stride).collect();
    way.push(n - 1);
    let pose = |w: usize| dense.poses.get(w).copied().unwrap_or(Pose::new(0.0, 0.0, 0.0));
    let at = |w: usize| dense.at.get(w).copied().unwrap_or(0.0);
    let way_poses: Vec<Pose> = way.iter().map(|&w| pose(w)).collect();
    let way_at: Vec<f64> = way.iter().map(|&w| at(w)).collect();
    let pieces = world::shortest_chain(rs, checker, &way_poses, &way_at, CHECKS_PER_WAYPOINT)?;

    // Rebuild the dense path forwards along the chain.
    let mut out = Dense { poses: vec![pose(0)], at: vec![0.0] };
    for piece in pieces {
        let (Some(&wi), Some(&wj)) = (way.get(piece.from), way.get(piece.to)) else { continue };
        match piece.curve {
            Some(p) => out.push_curve(&pose(wi), &p, step, pose(wj)),
            None => {
                let base = out.length() - at(wi);
                for w in wi + 1..=wj {
                    out.poses.push(pose(w));
                    out.at.push(base + at(w));
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]

    use super::*;
    use world::{Bounds, Obstacle, Workspace};

    /// A wall across the middle of a corridor: the branch drives round it in small wiggly
    /// steps, and the shortened path must stay free, connected, and no longer.
    #[test]
    fn a_shortened_path_is_free_connected_and_shorter() {
        let mut ws =
            Workspace::open("wall", Bounds { xmin: 0.0, xmax: 12.0, ymin: 0.0, ymax: 8.0 });
        ws.obstacles.push(Obstacle::Aabb { min: [5.0, 0.0], max: [6.0, 5.0] });
        let rs = ReedsShepp::new(1.0).unwrap();
        let checker = CollisionChecker::new(&ws, 1.0).unwrap();
        // A zig-zag over the wall: up, across above it, and down, with headings that wobble.
        let chain: Vec<Pose> = [
            (2.0, 1.0, 1.2),
            (2.6, 2.5, 1.9),
            (2.8, 4.0, 1.3),
            (3.5, 5.6, 0.6),
            (4.6, 6.2, -0.2),
            (6.0, 6.4, 0.3),
            (7.2, 5.9, -0.7),
            (8.0, 4.5, -1.4),
            (8.3, 3.0, -1.8),
            (8.8, 1.5, -1.2),
        ]
        .iter()
        .map(|&(x, y, t)| Pose::new(x, y, t))
        .collect();
        let tree_cost: f64 = chain.windows(2).map(|w| rs.distance(&w[0], &w[1]).unwrap()).sum();
        let cfg = Shorten { spacing_rho: 0.5, rounds: 3, max_waypoints: 32 };
        let dense = shortened(&rs, &checker, &cfg, &chain).unwrap().unwrap();
        assert_eq!(dense.poses.first(), chain.first());
        assert_eq!(dense.poses.last(), chain.last());
        let step = cfg.spacing_rho / SAMPLES_PER_SPACING as f64;
        for (w, a) in dense.poses.windows(2).zip(dense.at.windows(2)) {
            assert!(checker.pose_free(&w[1]), "{:?}", w[1]);
            // Consecutive samples are at most one step of arc apart, and the arc length
            // between them is at least their distance.
            let gap = w[0].distance(&w[1]);
            assert!(a[1] - a[0] <= step + 1e-9 && gap <= a[1] - a[0] + 1e-9, "{gap} {a:?}");
        }
        let len = dense.length();
        let rs_len = rs.distance(chain.first().unwrap(), chain.last().unwrap()).unwrap();
        assert!(len < 0.97 * tree_cost && len >= rs_len, "{len} of {tree_cost}, RS {rs_len}");
        assert_eq!(shorten_branch(&rs, &checker, &cfg, &chain, tree_cost).unwrap(), Some(len));
        // Nothing shorter than the RS curve: a free straight pair is not shortened.
        let straight = [Pose::new(1.0, 7.0, 0.0), Pose::new(3.0, 7.0, 0.0)];
        assert_eq!(shorten_branch(&rs, &checker, &cfg, &straight, 2.0).unwrap(), None);
    }
}
