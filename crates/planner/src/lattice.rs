//! What the c2g planner's best-first search and Hybrid A* share: the control lattice, the
//! search node with its parent link, the deterministic open-list entry, and the walk from a
//! node back to the start.

use std::cmp::Ordering;

use rs_curves::Pose;

use crate::Control;
use crate::trajectory::Arc;

/// A cell of (x, y, θ): discretised position and heading.
pub(crate) type Cell = (i64, i64, i64);

/// The cell of `q` for square position cells of side `size` and `bins` heading bins over a
/// full turn.
pub(crate) fn cell(size: f64, bins: u32, q: &Pose) -> Cell {
    let turn = (q.theta + std::f64::consts::PI) / std::f64::consts::TAU;
    let h = (turn * f64::from(bins)).floor() as i64;
    ((q.x / size).floor() as i64, (q.y / size).floor() as i64, h.rem_euclid(i64::from(bins)))
}

/// Parent index of the root node: no node has it, so `nodes.get(NO_PARENT)` is `None`.
pub(crate) const NO_PARENT: usize = usize::MAX;

/// The lattice of controls for turning radius `rho`: for every length of `lengths` (metres,
/// tried longest first), every gear (forward, then reverse where `reverse`), and
/// `curvature_levels` curvatures evenly spaced over `[-1/ρ, 1/ρ]` with exact endpoints and an
/// exact zero (`curvature_levels` odd and at least 3).
pub(crate) fn controls(
    curvature_levels: usize,
    lengths: &[f64],
    reverse: bool,
    rho: f64,
) -> Vec<Control> {
    let n = curvature_levels;
    let gears: &[f64] = if reverse { &[1.0, -1.0] } else { &[1.0] };
    let mut lengths = lengths.to_vec();
    // Longest steps first: exact ties then go to progress.
    lengths.sort_by(|a, b| b.total_cmp(a));
    let mut out = Vec::with_capacity(n * gears.len() * lengths.len());
    for &len in &lengths {
        for &gear in gears {
            for i in 0..n {
                let c = (2.0 * i as f64 - (n - 1) as f64) / (n - 1).max(1) as f64;
                out.push(Control { curvature: c / rho, length: gear * len });
            }
        }
    }
    out
}

/// One search node.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node {
    /// The pose reached.
    pub(crate) pose: Pose,
    /// Cost from the start: the length driven for the c2g search, the penalised cost for
    /// Hybrid A*.
    pub(crate) g: f64,
    /// Cost-to-go (heuristic) of `pose`.
    pub(crate) h: f64,
    /// Index of the node this one was reached from; `NO_PARENT` for the start.
    pub(crate) parent: usize,
    /// Curvature of the control from the parent.
    pub(crate) curvature: f64,
    /// Signed length of the control from the parent (0 for the start).
    pub(crate) length: f64,
    /// Controls from the start.
    pub(crate) depth: usize,
}

impl Node {
    /// The start node at `pose` with cost-to-go `h`.
    pub(crate) fn root(pose: Pose, h: f64) -> Node {
        Node { pose, g: 0.0, h, parent: NO_PARENT, curvature: 0.0, length: 0.0, depth: 0 }
    }
}

/// An open-list entry: `BinaryHeap` pops the greatest, so the order is reversed — lowest
/// priority first, and on equal priorities the node created first (its index is its
/// insertion order), which makes the search deterministic.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Open {
    pub(crate) f: f64,
    pub(crate) node: usize,
}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        other.f.total_cmp(&self.f).then_with(|| other.node.cmp(&self.node))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl PartialEq for Open {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Open {}

/// Fills `arcs` with the arcs from the start to node `index`, in driving order.
pub(crate) fn chain(nodes: &[Node], index: usize, arcs: &mut Vec<Arc>) {
    arcs.clear();
    let mut k = index;
    // Parents are created before their children, so the walk ends at the root.
    while let Some(n) = nodes.get(k) {
        let Some(parent) = nodes.get(n.parent) else { break };
        arcs.push(Arc { start: parent.pose, curvature: n.curvature, length: n.length });
        k = n.parent;
    }
    arcs.reverse();
}
