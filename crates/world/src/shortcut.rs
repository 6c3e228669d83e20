//! Shortcuts along a driven path: the shortest chain from its first waypoint to its last,
//! each piece either the path itself between two consecutive waypoints or a collision-free
//! Reeds-Shepp curve between any two. The tree sampler shortens its detour labels with it,
//! and the planner its trajectories.
//!
//! The dynamic programme visits the waypoints in order. For waypoint `j` it keeps the
//! cheapest way there: along the path from `j - 1`, or by an RS curve from an earlier
//! waypoint `i`, whose cost is the best way to `i` plus the curve's length. The straight-line
//! distance and the heading turn bound an RS length from below, so most `i` are ruled out
//! without solving a word; of those left, only the `checks_per_waypoint` cheapest are
//! collision-checked. Every
//! piece is an exact, checked curve, so the chain is drivable and no longer than the path.

use rs_curves::{Pose, ReedsShepp, RsError, RsPath};

use crate::CollisionChecker;

/// Relative gain a shortcut must make over the way it replaces.
const GAIN: f64 = 1e-9;

/// One piece of a [`shortest_chain`]: from waypoint `from` to waypoint `to`.
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    /// Index of the waypoint it starts at.
    pub from: usize,
    /// Index of the waypoint it ends at.
    pub to: usize,
    /// The Reeds-Shepp curve it drives, or `None` for the path itself (then
    /// `to == from + 1`).
    pub curve: Option<RsPath>,
}

/// The shortest chain of pieces from `poses[0]` to the last of `poses`, in order, where
/// `poses` are waypoints along a collision-free path and `at[k]` is the arc length driven
/// along it up to `poses[k]` (non-decreasing, as long as `poses`).
///
/// The chain's length is `at[last]` at worst (no shortcut found) and every RS piece is
/// collision-free under `checker`. Costs up to `n²/2` cheap lower bounds (the straight-line
/// distance and the heading turn), as many RS lengths (in one batch per waypoint)
/// as they let through, and `checks_per_waypoint` RS paths and checks per waypoint. Empty
/// for fewer than two waypoints or slices of different lengths. Allocates seven tables the
/// size of `poses`, whatever it finds.
pub fn shortest_chain(
    rs: &ReedsShepp,
    checker: &CollisionChecker,
    poses: &[Pose],
    at: &[f64],
    checks_per_waypoint: usize,
) -> Result<Vec<Piece>, RsError> {
    shortest_chain_with_tail(rs, checker, poses, at, checks_per_waypoint, poses.len())
}

/// [`shortest_chain`] for a path whose waypoints from index `shortest_from` on lie along
/// one shortest Reeds-Shepp path (a planner's exact finish): a part of a shortest path is
/// a shortest path, so no RS curve between two of them can be shorter, and the chain tries
/// none. `shortest_from` at or past the last waypoint tries every pair.
pub fn shortest_chain_with_tail(
    rs: &ReedsShepp,
    checker: &CollisionChecker,
    poses: &[Pose],
    at: &[f64],
    checks_per_waypoint: usize,
    shortest_from: usize,
) -> Result<Vec<Piece>, RsError> {
    let m = poses.len();
    if m < 2 || at.len() != m {
        return Ok(Vec::new());
    }
    // best[j]: length of the shortest chain to waypoint j; how[j]: the waypoint it comes
    // from and, for a shortcut, its curve.
    let mut best = vec![0.0f64; m];
    let mut how: Vec<(usize, Option<RsPath>)> = vec![(0, None); m];
    let mut candidates: Vec<(f64, usize)> = Vec::with_capacity(m);
    // The waypoints the lower bound lets through for one target (with their best way),
    // and their RS distances to it, computed in one batch.
    let (mut near, mut froms) = (Vec::with_capacity(m), Vec::with_capacity(m));
    let mut lengths = Vec::with_capacity(m);
    let along = |k: usize| at.get(k).copied().unwrap_or(0.0);
    let rho = rs.rho();
    for (j, target) in poses.iter().enumerate().skip(1) {
        let fallback =
            best.get(j - 1).copied().unwrap_or(f64::INFINITY) + (along(j) - along(j - 1));
        near.clear();
        froms.clear();
        let sources = j.saturating_sub(1).min(shortest_from);
        for (i, (from, &bi)) in poses.iter().zip(&best).enumerate().take(sources) {
            if bi + lower_bound(from, target, rho) < fallback * (1.0 - GAIN) {
                near.push((i, bi));
                froms.push(*from);
            }
        }
        lengths.clear();
        lengths.resize(froms.len(), f64::INFINITY);
        // A failed pair is reported as `distance` would report it, not by its batch index.
        rs.distances_to(&froms, target, &mut lengths).map_err(|e| match e {
            RsError::Pair { source, .. } => *source,
            other => other,
        })?;
        candidates.clear();
        for (&(i, bi), &d) in near.iter().zip(&lengths) {
            let via = bi + d;
            if via < fallback * (1.0 - GAIN) {
                candidates.push((via, i));
            }
        }
        candidates.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut chosen = (fallback, (j - 1, None));
        for &(_, i) in candidates.iter().take(checks_per_waypoint) {
            let (Some(from), Some(&bi)) = (poses.get(i), best.get(i)) else { continue };
            let path = rs.shortest_path(from, target)?;
            if checker.path_free(from, &path) {
                chosen = (bi + path.length(), (i, Some(path)));
                break;
            }
        }
        if let (Some(b), Some(h)) = (best.get_mut(j), how.get_mut(j)) {
            *b = chosen.0;
            *h = chosen.1;
        }
    }
    let mut pieces = Vec::with_capacity(m - 1);
    let mut j = m - 1;
    while j > 0 {
        let Some((i, curve)) = how.get(j) else { break };
        pieces.push(Piece { from: *i, to: j, curve: *curve });
        j = *i;
    }
    pieces.reverse();
    Ok(pieces)
}

/// A lower bound on the RS distance from `a` to `b`, cheap to compute: the straight-line
/// distance, and the turn that the heading change needs at curvature 1 / ρ.
fn lower_bound(a: &Pose, b: &Pose, rho: f64) -> f64 {
    let turn = rs_curves::normalize_angle(b.theta - a.theta).abs();
    a.distance(b).max(rho * turn)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::indexing_slicing)]

    use super::*;
    use crate::{Bounds, Obstacle, Workspace};

    /// A detour round a wall in small steps: the chain keeps to free curves, joins up end to
    /// end, and is shorter than the path but not shorter than the RS distance.
    #[test]
    fn the_chain_is_free_joined_and_between_the_rs_distance_and_the_path() {
        let mut ws =
            Workspace::open("wall", Bounds { xmin: 0.0, xmax: 12.0, ymin: 0.0, ymax: 8.0 });
        ws.obstacles.push(Obstacle::Aabb { min: [5.0, 0.0], max: [6.0, 5.0] });
        let rs = ReedsShepp::new(1.0).unwrap();
        let checker = CollisionChecker::new(&ws, 1.0).unwrap();
        // An arch over the wall from (2, 1) to (9, 1), its headings wobbling about the
        // tangent.
        let poses: Vec<Pose> = (0..12)
            .map(|k| {
                let t = f64::from(k) / 11.0;
                let (x, y) = (2.0 + 7.0 * t, 1.0 + 5.4 * (std::f64::consts::PI * t).sin());
                let tangent =
                    (5.4 * std::f64::consts::PI * (std::f64::consts::PI * t).cos()).atan2(7.0);
                let wobble = if k % 2 == 0 { 0.25 } else { -0.25 };
                Pose::new(x, y, tangent + wobble)
            })
            .collect();
        let mut at = vec![0.0];
        for w in poses.windows(2) {
            let path = rs.shortest_path(&w[0], &w[1]).unwrap();
            assert!(checker.path_free(&w[0], &path));
            at.push(at.last().unwrap() + path.length());
        }
        let pieces = shortest_chain(&rs, &checker, &poses, &at, 6).unwrap();
        assert_eq!(pieces.first().unwrap().from, 0);
        assert_eq!(pieces.last().unwrap().to, poses.len() - 1);
        let mut len = 0.0;
        for (k, p) in pieces.iter().enumerate() {
            if k > 0 {
                assert_eq!(pieces[k - 1].to, p.from);
            }
            len += match &p.curve {
                Some(c) => {
                    assert!(checker.path_free(&poses[p.from], c));
                    c.length()
                }
                None => {
                    assert_eq!(p.to, p.from + 1);
                    at[p.to] - at[p.from]
                }
            };
        }
        let rs_len = rs.distance(&poses[0], poses.last().unwrap()).unwrap();
        assert!(pieces.iter().any(|p| p.curve.is_some()));
        assert!(len < 0.97 * at.last().unwrap() && len >= rs_len, "{len} of {at:?}, RS {rs_len}");
        // No checks allowed: the path itself, piece by piece.
        let none = shortest_chain(&rs, &checker, &poses, &at, 0).unwrap();
        assert_eq!(none.len(), poses.len() - 1);
        assert!(none.iter().all(|p| p.curve.is_none() && p.to == p.from + 1));
        // Too few waypoints, or lengths of another size: nothing to do.
        assert!(shortest_chain(&rs, &checker, &poses[..1], &at[..1], 6).unwrap().is_empty());
        assert!(shortest_chain(&rs, &checker, &poses, &at[..3], 6).unwrap().is_empty());
    }

    /// Waypoints that end along one shortest RS path: skipping the pairs on it finds the
    /// same chain, with fewer candidates.
    #[test]
    fn a_shortest_tail_is_not_cut_and_the_chain_is_the_same() {
        let ws = Workspace::open("open", Bounds { xmin: -5.0, xmax: 20.0, ymin: -8.0, ymax: 8.0 });
        let rs = ReedsShepp::new(1.0).unwrap();
        let checker = CollisionChecker::new(&ws, 1.0).unwrap();
        // A zig-zag of eight steps, then the shortest path to a goal far ahead, cut into
        // 0.5 m parts.
        let mut poses = vec![Pose::new(0.0, 0.0, 0.0)];
        let mut at = vec![0.0];
        for k in 0..8 {
            let last = *poses.last().unwrap();
            let turn = if k % 2 == 0 { 0.6 } else { -0.6 };
            poses.push(rs_curves::advance(&last, turn, 0.5));
            at.push(at.last().unwrap() + 0.5);
        }
        let from = *poses.last().unwrap();
        let finish = rs.shortest_path(&from, &Pose::new(15.0, 3.0, 1.0)).unwrap();
        let tail = poses.len() - 1;
        let parts = (finish.length() / 0.5).ceil() as usize;
        for k in 1..=parts {
            let s = finish.length() * k as f64 / parts as f64;
            poses.push(finish.pose_at(&from, s));
            at.push(at[tail] + s);
        }
        let total = |pieces: &[Piece]| -> f64 {
            pieces
                .iter()
                .map(|p| p.curve.as_ref().map_or(at[p.to] - at[p.from], RsPath::length))
                .sum()
        };
        let all = shortest_chain(&rs, &checker, &poses, &at, 64).unwrap();
        let skipping = shortest_chain_with_tail(&rs, &checker, &poses, &at, 64, tail).unwrap();
        assert!(all.iter().any(|p| p.curve.is_some()), "the zig-zag is cut");
        assert!((total(&all) - total(&skipping)).abs() < 1e-9, "{all:?} against {skipping:?}");
        assert!(total(&skipping) < at.last().unwrap() - 0.01);
        // No pair on the tail is tried, so no piece starts there but the path itself.
        assert!(skipping.iter().all(|p| p.from < tail || p.curve.is_none()));
        // The tail from the first waypoint: nothing to cut.
        let none = shortest_chain_with_tail(&rs, &checker, &poses, &at, 64, 0).unwrap();
        assert!(none.iter().all(|p| p.curve.is_none()));
    }
}
