//! A rooted tree of poses whose edges are Reeds-Shepp curves: costs, parents, children and
//! the rewiring that RRT* needs.

use rs_curves::Pose;

/// Marks "no parent" in the parent array.
const NONE: u32 = u32::MAX;

/// A tree of poses rooted at vertex 0. Every edge is a collision-free Reeds-Shepp curve from
/// the parent to the child; its length is stored, and a vertex's cost is the sum of the edge
/// lengths on its branch from the root.
#[derive(Debug, Clone)]
pub struct Tree {
    poses: Vec<Pose>,
    parent: Vec<u32>,
    edge: Vec<f64>,
    cost: Vec<f64>,
    children: Vec<Vec<u32>>,
}

impl Tree {
    /// A tree holding only its root.
    #[must_use]
    pub fn new(root: Pose) -> Tree {
        Tree {
            poses: vec![root],
            parent: vec![NONE],
            edge: vec![0.0],
            cost: vec![0.0],
            children: vec![Vec::new()],
        }
    }

    /// Number of vertices, the root included.
    #[must_use]
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Always false: a tree holds at least its root.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// The root pose.
    #[must_use]
    pub fn root(&self) -> Pose {
        self.poses.first().copied().unwrap_or(Pose { x: 0.0, y: 0.0, theta: 0.0 })
    }

    /// All vertex poses; index = vertex id.
    #[must_use]
    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    /// The pose of vertex `v`, if it exists.
    #[must_use]
    pub fn pose(&self, v: usize) -> Option<Pose> {
        self.poses.get(v).copied()
    }

    /// The parent of vertex `v` (`None` for the root or an unknown id).
    #[must_use]
    pub fn parent(&self, v: usize) -> Option<usize> {
        match self.parent.get(v) {
            Some(&p) if p != NONE => Some(p as usize),
            _ => None,
        }
    }

    /// The cost (branch length from the root) of vertex `v`; infinite for an unknown id.
    #[must_use]
    pub fn cost(&self, v: usize) -> f64 {
        self.cost.get(v).copied().unwrap_or(f64::INFINITY)
    }

    /// The length of the edge from `v`'s parent to `v` (0 for the root).
    #[must_use]
    pub fn edge_length(&self, v: usize) -> f64 {
        self.edge.get(v).copied().unwrap_or(0.0)
    }

    /// The children of vertex `v`.
    #[must_use]
    pub fn children(&self, v: usize) -> &[u32] {
        self.children.get(v).map_or(&[], Vec::as_slice)
    }

    /// The vertices from the root to `v`, both included (empty for an unknown id).
    #[must_use]
    pub fn branch(&self, v: usize) -> Vec<usize> {
        let mut out = Vec::new();
        if v >= self.len() {
            return out;
        }
        let mut cur = Some(v);
        while let Some(c) = cur {
            out.push(c);
            // A tree has no cycles; the bound guards against a corrupted one anyway.
            if out.len() > self.len() {
                break;
            }
            cur = self.parent(c);
        }
        out.reverse();
        out
    }

    /// Number of edges between the root and every vertex, computed in one pass.
    #[must_use]
    pub fn depths(&self) -> Vec<u32> {
        let mut depth = vec![0u32; self.len()];
        let mut stack = vec![0u32];
        while let Some(v) = stack.pop() {
            let d = depth.get(v as usize).copied().unwrap_or(0);
            for &c in self.children(v as usize) {
                if let Some(slot) = depth.get_mut(c as usize) {
                    *slot = d + 1;
                }
                stack.push(c);
            }
        }
        depth
    }

    /// Adds `pose` as a child of `parent` through an edge of length `edge`; returns its id.
    pub(crate) fn push(&mut self, pose: Pose, parent: usize, edge: f64) -> usize {
        let id = self.poses.len();
        let cost = self.cost(parent) + edge;
        self.poses.push(pose);
        self.parent.push(parent as u32);
        self.edge.push(edge);
        self.cost.push(cost);
        self.children.push(Vec::new());
        if let Some(ch) = self.children.get_mut(parent) {
            ch.push(id as u32);
        }
        id
    }

    /// Makes `new_parent` the parent of `v` through an edge of length `edge`, and lowers
    /// the cost of `v`'s whole subtree accordingly. The caller guarantees that `new_parent`
    /// is not in `v`'s subtree (a strict cost decrease implies it).
    pub(crate) fn reparent(
        &mut self,
        v: usize,
        new_parent: usize,
        edge: f64,
        stack: &mut Vec<u32>,
    ) {
        self.relink(v, new_parent, edge);
        let delta = self.cost(new_parent) + edge - self.cost(v);
        stack.clear();
        stack.push(v as u32);
        while let Some(u) = stack.pop() {
            if let Some(c) = self.cost.get_mut(u as usize) {
                *c += delta;
            }
            stack.extend_from_slice(self.children(u as usize));
        }
    }

    /// Makes `new_parent` the parent of `v` through an edge of length `edge`, leaving the
    /// costs as they were: the caller refreshes them ([`Tree::refresh_costs`]) once it is
    /// done. The caller guarantees that `new_parent` is not in `v`'s subtree.
    pub(crate) fn relink(&mut self, v: usize, new_parent: usize, edge: f64) {
        if let Some(old) = self.parent(v)
            && let Some(ch) = self.children.get_mut(old)
            && let Some(pos) = ch.iter().position(|&c| c as usize == v)
        {
            ch.swap_remove(pos);
        }
        if let Some(p) = self.parent.get_mut(v) {
            *p = new_parent as u32;
        }
        if let Some(e) = self.edge.get_mut(v) {
            *e = edge;
        }
        if let Some(ch) = self.children.get_mut(new_parent) {
            ch.push(v as u32);
        }
    }

    /// Recomputes every cost from the root as the sum of edge lengths, in the order of the
    /// branch, so that costs carry no drift from repeated rewiring.
    pub(crate) fn refresh_costs(&mut self) {
        let mut stack = vec![0u32];
        while let Some(v) = stack.pop() {
            let base = self.cost(v as usize);
            let kids = self.children.get(v as usize).cloned().unwrap_or_default();
            for c in kids {
                let e = self.edge_length(c as usize);
                if let Some(slot) = self.cost.get_mut(c as usize) {
                    *slot = base + e;
                }
                stack.push(c);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reparent_moves_the_subtree_cost() {
        let p = |x: f64| Pose::new(x, 0.0, 0.0);
        let mut t = Tree::new(p(0.0));
        let a = t.push(p(1.0), 0, 5.0);
        let b = t.push(p(2.0), a, 1.0);
        let c = t.push(p(3.0), b, 1.0);
        let d = t.push(p(1.5), 0, 1.5);
        let mut stack = Vec::new();
        t.reparent(b, d, 0.5, &mut stack);
        assert_eq!(t.parent(b), Some(d));
        assert_eq!(t.cost(b), 2.0);
        assert_eq!(t.cost(c), 3.0);
        assert!(t.children(a).is_empty());
        assert_eq!(t.branch(c), vec![0, d, b, c]);
        assert_eq!(t.depths(), vec![0, 1, 2, 3, 1]);
        t.refresh_costs();
        assert_eq!(t.cost(c), 3.0);
    }
}
