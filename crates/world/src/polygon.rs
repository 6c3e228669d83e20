//! Simple polygons: validation (finite, no repeated points, no self-intersection), winding,
//! and the split into convex pieces that the exact checker tests.
//!
//! A polygon obstacle may be any simple polygon in either winding. It is checked once: its
//! outline must not repeat a point, double back on itself, touch or cross itself, or have
//! zero area. Collinear vertices are dropped. The outline is then ear-clipped into triangles
//! and neighbouring triangles are merged while the union stays convex (Hertel–Mehlhorn), so
//! that the checker keeps its exact convex tests: the closed polygon is the union of the
//! closed pieces, and a footprint meets it exactly when it meets one of them.

use glam::DVec2;
use std::collections::HashMap;

use crate::error::WorldError;
use crate::geom::{cross, segments_intersect};

/// Relative size of a cross product below which three vertices count as collinear.
const COLLINEAR: f64 = 1e-12;

/// A validated simple polygon: its outline counter-clockwise (collinear vertices dropped).
#[derive(Debug, Clone)]
pub(crate) struct SimplePolygon {
    pub outline: Vec<DVec2>,
}

/// Checks that `points` is a simple polygon and returns it counter-clockwise.
pub(crate) fn simple_ccw(points: &[[f64; 2]], field: &str) -> Result<SimplePolygon, WorldError> {
    if points.len() < 3 {
        return Err(WorldError::TooFewPoints { field: field.to_owned(), count: points.len() });
    }
    for (i, p) in points.iter().enumerate() {
        WorldError::finite(|| format!("{field}[{i}][0]"), p[0])?;
        WorldError::finite(|| format!("{field}[{i}][1]"), p[1])?;
    }
    let bad = |index: usize, reason: String| WorldError::BadPolygon {
        field: field.to_owned(),
        index,
        point: points.get(index).copied().unwrap_or([0.0; 2]),
        reason,
    };
    let v: Vec<DVec2> = points.iter().map(|p| DVec2::from(*p)).collect();
    let k = v.len();
    for i in 0..k {
        if v[i] == v[(i + 1) % k] {
            return Err(bad((i + 1) % k, "it repeats the previous point".into()));
        }
    }
    // Drop collinear vertices; a vertex where the outline turns straight back is an error.
    let mut keep: Vec<usize> = Vec::with_capacity(k);
    let mut doubles_back = None;
    for i in 0..k {
        let (a, b, c) = (v[(i + k - 1) % k], v[i], v[(i + 1) % k]);
        let (e1, e2) = (b - a, c - b);
        let turn = cross(e1, e2);
        if turn.abs() <= COLLINEAR * e1.length() * e2.length() {
            if e1.dot(e2) < 0.0 {
                doubles_back = doubles_back.or(Some(i));
            }
            continue;
        }
        keep.push(i);
    }
    if keep.len() < 3 {
        return Err(bad(0, "the polygon has zero area".into()));
    }
    if let Some(i) = doubles_back {
        return Err(bad(i, "the outline doubles back on itself there".into()));
    }
    check_simple(&v, &keep).map_err(|(i, j)| {
        bad(
            keep[i],
            format!(
                "its edge from point {} crosses or touches the edge from point {}",
                keep[i], keep[j]
            ),
        )
    })?;
    let mut outline: Vec<DVec2> = keep.iter().map(|&i| v[i]).collect();
    let area2: f64 =
        (0..outline.len()).map(|i| cross(outline[i], outline[(i + 1) % outline.len()])).sum();
    let scale = outline.iter().fold(0.0_f64, |m, p| m.max(p.abs().max_element())).max(1.0);
    if area2.abs() <= 1e-12 * scale * scale || !area2.is_finite() {
        return Err(bad(0, "the polygon has zero area".into()));
    }
    if area2 < 0.0 {
        outline.reverse();
    }
    Ok(SimplePolygon { outline })
}

/// Finds two non-adjacent edges of the outline `v[keep[..]]` that share a point, as
/// positions in `keep`. A sweep over x keeps it near-linear for ordinary outlines.
fn check_simple(v: &[DVec2], keep: &[usize]) -> Result<(), (usize, usize)> {
    let n = keep.len();
    let edge = |i: usize| (v[keep[i]], v[keep[(i + 1) % n]]);
    let mut order: Vec<usize> = (0..n).collect();
    let minx = |i: usize| {
        let (a, b) = edge(i);
        a.x.min(b.x)
    };
    order.sort_by(|&i, &j| minx(i).total_cmp(&minx(j)));
    for (pos, &i) in order.iter().enumerate() {
        let (a, b) = edge(i);
        let (x1, y0, y1) = (a.x.max(b.x), a.y.min(b.y), a.y.max(b.y));
        for &j in &order[pos + 1..] {
            let (c, d) = edge(j);
            if c.x.min(d.x) > x1 {
                break;
            }
            let adjacent = (i + 1) % n == j || (j + 1) % n == i;
            if adjacent || c.y.max(d.y) < y0 || c.y.min(d.y) > y1 {
                continue;
            }
            if segments_intersect(a, b, c, d) {
                return Err((i.min(j), i.max(j)));
            }
        }
    }
    Ok(())
}

impl SimplePolygon {
    /// Whether the outline is already convex (every turn to the left).
    pub fn is_convex(&self) -> bool {
        let v = &self.outline;
        let k = v.len();
        (0..k).all(|i| cross(v[(i + 1) % k] - v[i], v[(i + 2) % k] - v[(i + 1) % k]) > 0.0)
    }

    /// Convex pieces, each counter-clockwise, whose union is the closed polygon. `None` when
    /// rounding defeats the ear clipping (the caller reports it).
    pub fn convex_pieces(&self) -> Option<Vec<Vec<DVec2>>> {
        if self.is_convex() {
            return Some(vec![self.outline.clone()]);
        }
        let triangles = ear_clip(&self.outline)?;
        Some(merge(&self.outline, triangles))
    }
}

/// Ear clipping of a simple counter-clockwise outline without collinear vertices: triangles
/// as indices into `v`.
///
/// Only vertices that are reflex (or straight) in the outline can lie inside a candidate
/// ear: clipping an ear only narrows its neighbours' angles, so a convex vertex stays convex.
fn ear_clip(v: &[DVec2]) -> Option<Vec<[usize; 3]>> {
    let n = v.len();
    let mut reflex: Vec<usize> = (0..n)
        .filter(|&i| cross(v[i] - v[(i + n - 1) % n], v[(i + 1) % n] - v[i]) <= 0.0)
        .collect();
    let mut alive = vec![true; n];
    let mut idx: Vec<usize> = (0..n).collect();
    let mut out = Vec::with_capacity(v.len().saturating_sub(2));
    let mut guard = 0usize;
    let limit = v.len() * v.len() + 16;
    let mut i = 0usize;
    while idx.len() > 3 {
        guard += 1;
        if guard > limit {
            return None;
        }
        let m = idx.len();
        let (ia, ib, ic) = (idx[(i + m - 1) % m], idx[i % m], idx[(i + 1) % m]);
        let (a, b, c) = (v[ia], v[ib], v[ic]);
        let turn = cross(b - a, c - b);
        if turn.abs() <= COLLINEAR * (b - a).length() * (c - b).length() {
            // A straight vertex left behind by earlier clips: drop it, no area lost.
            if (b - a).dot(c - b) > 0.0 {
                idx.remove(i % m);
                alive[ib] = false;
                continue;
            }
        }
        let is_ear = turn > 0.0
            && reflex.iter().all(|&j| {
                !alive[j] || j == ia || j == ib || j == ic || !in_triangle(v[j], a, b, c)
            });
        if is_ear {
            out.push([ia, ib, ic]);
            idx.remove(i % m);
            alive[ib] = false;
            if guard.is_multiple_of(64) {
                reflex.retain(|&j| alive[j]);
            }
            // Step back so the neighbour that just became convex is tried next.
            i = (i + idx.len() - 1) % idx.len();
        } else {
            i = (i + 1) % m;
        }
    }
    let (a, b, c) = (v[idx[0]], v[idx[1]], v[idx[2]]);
    if cross(b - a, c - b) > 0.0 {
        out.push([idx[0], idx[1], idx[2]]);
    }
    Some(out)
}

/// Whether `p` lies in the closed counter-clockwise triangle `a`, `b`, `c`.
fn in_triangle(p: DVec2, a: DVec2, b: DVec2, c: DVec2) -> bool {
    cross(b - a, p - a) >= 0.0 && cross(c - b, p - b) >= 0.0 && cross(a - c, p - c) >= 0.0
}

/// Hertel–Mehlhorn: removes diagonals between pieces while the union stays convex.
fn merge(v: &[DVec2], triangles: Vec<[usize; 3]>) -> Vec<Vec<DVec2>> {
    let mut pieces: Vec<Option<Vec<usize>>> =
        triangles.into_iter().map(|t| Some(t.to_vec())).collect();
    let mut owner: HashMap<(usize, usize), usize> = HashMap::new();
    for (p, piece) in pieces.iter().enumerate() {
        if let Some(piece) = piece {
            for e in edges(piece) {
                owner.insert(e, p);
            }
        }
    }
    let mut diagonals: Vec<(usize, usize)> =
        owner.keys().copied().filter(|&(a, b)| a < b && owner.contains_key(&(b, a))).collect();
    diagonals.sort_unstable();
    for (a, b) in diagonals {
        let (Some(&p), Some(&q)) = (owner.get(&(a, b)), owner.get(&(b, a))) else { continue };
        if p == q {
            continue;
        }
        let (Some(pp), Some(qq)) = (pieces[p].as_ref(), pieces[q].as_ref()) else { continue };
        // p runs …a, b…; q runs …b, a…. Joined: b, (p from b to a), then q's inner points.
        let pr = rotate_to(pp, b);
        let qr = rotate_to(qq, a);
        // pr = [b, …, a], qr = [a, …, b].
        let mut joined: Vec<usize> = pr.clone();
        joined.extend_from_slice(&qr[1..qr.len() - 1]);
        let Some(joined) = convex_cleanup(v, joined) else { continue };
        for e in edges(pp).chain(edges(qq)) {
            owner.remove(&e);
        }
        for e in edges(&joined) {
            owner.insert(e, p);
        }
        pieces[p] = Some(joined);
        pieces[q] = None;
    }
    pieces.into_iter().flatten().map(|p| p.into_iter().map(|i| v[i]).collect()).collect()
}

/// The piece's directed edges.
fn edges(piece: &[usize]) -> impl Iterator<Item = (usize, usize)> + '_ {
    let k = piece.len();
    (0..k).map(move |i| (piece[i], piece[(i + 1) % k]))
}

/// The piece's vertex cycle starting at vertex `start` (which it holds).
fn rotate_to(piece: &[usize], start: usize) -> Vec<usize> {
    let at = piece.iter().position(|&i| i == start).unwrap_or(0);
    piece[at..].iter().chain(&piece[..at]).copied().collect()
}

/// The cycle with straight vertices dropped, or `None` when it turns right anywhere.
fn convex_cleanup(v: &[DVec2], cycle: Vec<usize>) -> Option<Vec<usize>> {
    let k = cycle.len();
    let mut out = Vec::with_capacity(k);
    for i in 0..k {
        let (a, b, c) = (v[cycle[(i + k - 1) % k]], v[cycle[i]], v[cycle[(i + 1) % k]]);
        let (e1, e2) = (b - a, c - b);
        let turn = cross(e1, e2);
        if turn > COLLINEAR * e1.length() * e2.length() {
            out.push(cycle[i]);
        } else if turn < -COLLINEAR * e1.length() * e2.length() || e1.dot(e2) <= 0.0 {
            return None;
        }
    }
    (out.len() >= 3).then_some(out)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn area(p: &[DVec2]) -> f64 {
        0.5 * (0..p.len()).map(|i| cross(p[i], p[(i + 1) % p.len()])).sum::<f64>()
    }

    #[test]
    fn l_shape_splits_into_two_convex_pieces() {
        let pts = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]];
        let poly = simple_ccw(&pts, "p").unwrap();
        let pieces = poly.convex_pieces().unwrap();
        assert_eq!(pieces.len(), 2);
        let total: f64 = pieces.iter().map(|p| area(p)).sum();
        assert!((total - 3.0).abs() < 1e-12);
        // Clockwise input gives the same outline area.
        let mut cw = pts;
        cw.reverse();
        let poly = simple_ccw(&cw, "p").unwrap();
        assert!((area(&poly.outline) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn big_comb_and_star_pieces_are_convex_and_keep_the_area() {
        // 100 teeth: 402 vertices.
        let mut pts = vec![[0.0, 0.0], [199.0, 0.0]];
        for t in (0..100).rev() {
            let x = 2.0 * f64::from(t);
            pts.extend([[x + 1.0, 3.0], [x, 3.0]]);
            if t > 0 {
                pts.extend([[x, 1.0], [x - 1.0, 1.0]]);
            }
        }
        let mut star = Vec::new();
        for i in 0..300 {
            let a = f64::from(i) / 300.0 * std::f64::consts::TAU;
            let r = if i % 2 == 0 { 2.0 } else { 0.7 + 0.2 * (f64::from(i) * 0.37).sin() };
            star.push([r * a.cos(), r * a.sin()]);
        }
        for (pts, want) in [(pts, 199.0 + 100.0 * 2.0), (star, f64::NAN)] {
            let poly = simple_ccw(&pts, "p").unwrap();
            let pieces = poly.convex_pieces().unwrap();
            let total: f64 = pieces.iter().map(|p| area(p)).sum();
            let outline = area(&poly.outline);
            assert!((total - outline).abs() < 1e-9 * outline, "{total} vs {outline}");
            assert!(want.is_nan() || (outline - want).abs() < 1e-9, "{outline}");
            for p in &pieces {
                let k = p.len();
                assert!((0..k).all(|i| {
                    cross(p[(i + 1) % k] - p[i], p[(i + 2) % k] - p[(i + 1) % k]) > 0.0
                }));
            }
        }
    }

    #[test]
    fn comb_pieces_cover_the_area() {
        // A comb of five teeth on a 9 x 1 base: area 9 + 5 * 2.
        let mut pts = vec![[0.0, 0.0], [9.0, 0.0]];
        for t in (0..5).rev() {
            let x = 2.0 * f64::from(t);
            pts.extend([[x + 1.0, 3.0], [x, 3.0]]);
            if t > 0 {
                pts.extend([[x, 1.0], [x - 1.0, 1.0]]);
            }
        }
        let poly = simple_ccw(&pts, "p").unwrap();
        let pieces = poly.convex_pieces().unwrap();
        let total: f64 = pieces.iter().map(|p| area(p)).sum();
        assert!((total - 19.0).abs() < 1e-9, "{total}");
        assert!(pieces.len() <= 2 * 5 + 1, "{} pieces", pieces.len());
        for p in &pieces {
            let k = p.len();
            assert!(
                (0..k).all(|i| cross(p[(i + 1) % k] - p[i], p[(i + 2) % k] - p[(i + 1) % k]) > 0.0)
            );
        }
    }
}
