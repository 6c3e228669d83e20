//! `RsPath`: a sequence of at most five arcs and straights, with sampling and kinematics.

use std::fmt;

use crate::solver::{Candidate, MAX_SEGMENTS};
use crate::{Gear, Pose, RsError, Segment, SegmentKind, advance};

/// A Reeds-Shepp (or Dubins) path for turning radius ρ: up to five segments with signed
/// metric lengths (the sign is the gear).
///
/// The segments are those of the word the path solves, in order; a segment that the optimum
/// does not need has length exactly `0.0` and is kept, so that [`RsPath::word`] names one of
/// the 48 words. The path is relative: it starts wherever it is driven from.
///
/// Stored inline (no heap allocation), `Copy`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RsPath {
    segs: [Segment; MAX_SEGMENTS],
    n: u8,
    word: [u8; MAX_SEGMENTS],
    rho: f64,
    length: f64,
}

/// One sample of a path: where the car is after driving `s` metres along it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathSample {
    /// Arc length driven from the start, metres (unsigned, counting both gears).
    pub s: f64,
    /// The pose reached.
    pub pose: Pose,
    /// The gear of the segment being driven at `s` (the last segment's at the end).
    pub gear: Gear,
    /// Steering curvature of that segment, 1/m, left positive, the same in both gears (the
    /// `curvature` argument of [`advance`]).
    pub curvature: f64,
}

const PAD: Segment = Segment { kind: SegmentKind::Straight, length: 0.0 };

impl RsPath {
    /// Builds a path from a solver candidate (normalised lengths) for radius `rho`.
    pub(crate) fn from_candidate(c: &Candidate, rho: f64) -> RsPath {
        let mut segs = [PAD; MAX_SEGMENTS];
        let mut word = [b'S'; MAX_SEGMENTS];
        let letters = c.word.as_bytes();
        let n = letters.len().min(MAX_SEGMENTS);
        for i in 0..n {
            let kind = match letters[i] {
                b'L' => SegmentKind::Left,
                b'R' => SegmentKind::Right,
                _ => SegmentKind::Straight,
            };
            // Adding 0.0 turns -0.0 into +0.0, so that a zero segment prints as `+0`.
            let l = c.lens[i] * rho + 0.0;
            segs[i] = Segment { kind, length: l };
            word[i] = letters[i];
        }
        // The length is the solver's, scaled once, so that it equals the length-only answer.
        RsPath { segs, n: n as u8, word, rho, length: c.len * rho }
    }

    /// A path from explicit segments (1 to 5 of them, finite lengths) for radius `rho`.
    ///
    /// Nothing checks that the segments form an optimal word; this is for driving and
    /// sampling arbitrary arc-and-straight sequences with the same tools.
    pub fn from_segments(rho: f64, segments: &[Segment]) -> Result<RsPath, RsError> {
        if !(rho.is_finite() && rho > 0.0) {
            return Err(RsError::InvalidRadius { rho });
        }
        if segments.is_empty() || segments.len() > MAX_SEGMENTS {
            return Err(RsError::SegmentCount { count: segments.len(), max: MAX_SEGMENTS });
        }
        let mut segs = [PAD; MAX_SEGMENTS];
        let mut word = [b'S'; MAX_SEGMENTS];
        let mut length = 0.0;
        for (i, s) in segments.iter().enumerate() {
            if !s.length.is_finite() {
                return Err(RsError::NonFiniteSegment { index: i, length: s.length });
            }
            segs[i] = Segment { kind: s.kind, length: s.length + 0.0 };
            word[i] = s.kind.letter() as u8;
            length += s.length.abs();
        }
        Ok(RsPath { segs, n: segments.len() as u8, word, rho, length })
    }

    /// The segments, in driving order, with signed metric lengths.
    #[must_use]
    pub fn segments(&self) -> &[Segment] {
        &self.segs[..usize::from(self.n)]
    }

    /// Total length in metres: the sum of the absolute segment lengths (to within 5e-12 ρ,
    /// the rounding noise set to zero in the segments). For a path from
    /// [`ReedsShepp::shortest_path`](crate::ReedsShepp::shortest_path) it equals
    /// [`ReedsShepp::distance`](crate::ReedsShepp::distance) to within 1e-12 · (ρ + length):
    /// where two words tie that closely, the one with fewer gear changes is returned.
    #[must_use]
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The turning radius the path was built for.
    #[must_use]
    pub fn rho(&self) -> f64 {
        self.rho
    }

    /// The word's letters, one per segment, e.g. `"LSR"` or `"LRSLR"`.
    #[must_use]
    pub fn word(&self) -> &str {
        std::str::from_utf8(&self.word[..usize::from(self.n)]).unwrap_or("")
    }

    /// Number of gear changes between consecutive segments of non-zero length.
    #[must_use]
    pub fn gear_switches(&self) -> usize {
        let mut last: Option<Gear> = None;
        let mut switches = 0;
        for seg in self.segments().iter().filter(|s| s.length != 0.0) {
            let g = seg.gear();
            if last.is_some_and(|l| l != g) {
                switches += 1;
            }
            last = Some(g);
        }
        switches
    }

    /// The same curve driven from its end back to its start: segments in reverse order with
    /// negated lengths (every gear flips). `p.reversed().end(&p.end(&a))` is `a`.
    #[must_use]
    pub fn reversed(&self) -> RsPath {
        let mut out = *self;
        let n = usize::from(self.n);
        for i in 0..n {
            let s = self.segs[n - 1 - i];
            out.segs[i] = Segment { kind: s.kind, length: -s.length + 0.0 };
            out.word[i] = self.word[n - 1 - i];
        }
        out
    }

    /// Drives the whole path from `start` and returns the pose reached.
    #[must_use]
    pub fn end(&self, start: &Pose) -> Pose {
        self.segments()
            .iter()
            .fold(*start, |p, seg| advance(&p, seg.kind.curvature(self.rho), seg.length))
    }

    /// The pose after driving `s` metres (unsigned arc length) from `start`; `s` is clamped
    /// to `[0, length]`, and a NaN `s` gives the start.
    #[must_use]
    pub fn pose_at(&self, start: &Pose, s: f64) -> Pose {
        if s.is_nan() || s <= 0.0 {
            return *start;
        }
        let mut p = *start;
        let mut left = s;
        for seg in self.segments() {
            let k = seg.kind.curvature(self.rho);
            let len = seg.length.abs();
            if left < len {
                return advance(&p, k, left.copysign(seg.length));
            }
            p = advance(&p, k, seg.length);
            left -= len;
        }
        p
    }

    /// Samples the path from `start` every `step` metres of arc length: at `s = 0, step,
    /// 2·step, …` and always at the end, `s = length`. Each sample carries the gear and the
    /// steering curvature of the segment being driven there.
    ///
    /// A `step` that is not finite and positive yields the two end samples only; a path of
    /// length zero yields the single sample `s = 0`.
    #[must_use]
    pub fn sample(&self, start: &Pose, step: f64) -> Vec<PathSample> {
        // An invalid step becomes the largest one, which leaves only s = 0 and the end.
        let step = if step.is_finite() && step > 0.0 { step } else { f64::MAX };
        let count = (self.length / step).floor();
        let mut out = Vec::with_capacity(count.min(1e7) as usize + 2);
        let mut seg_start = *start;
        let mut seg_s0 = 0.0;
        let mut k: u64 = 0;
        let mut last = (Gear::Forward, 0.0);
        for seg in self.segments().iter().filter(|s| s.length != 0.0) {
            let curvature = seg.kind.curvature(self.rho);
            let gear = seg.gear();
            let len = seg.length.abs();
            loop {
                let s = k as f64 * step;
                if s >= seg_s0 + len || s >= self.length {
                    break;
                }
                let d = (s - seg_s0).max(0.0);
                let pose = advance(&seg_start, curvature, d.copysign(seg.length));
                out.push(PathSample { s, pose, gear, curvature });
                k += 1;
            }
            seg_start = advance(&seg_start, curvature, seg.length);
            seg_s0 += len;
            last = (gear, curvature);
        }
        out.push(PathSample { s: self.length, pose: seg_start, gear: last.0, curvature: last.1 });
        out
    }
}

impl fmt::Display for RsPath {
    /// Segments as `L+0.52 S-1.2 R+0.3`: kind, gear, metric length, at full precision, or
    /// with the given precision (`{:.2}`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, seg) in self.segments().iter().enumerate() {
            if i > 0 {
                f.write_str(" ")?;
            }
            let sign = if seg.length < 0.0 { '-' } else { '+' };
            let (letter, length) = (seg.kind.letter(), seg.length.abs());
            match f.precision() {
                Some(p) => write!(f, "{letter}{sign}{length:.p$}")?,
                None => write!(f, "{letter}{sign}{length}")?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn path() -> RsPath {
        let segs = [
            Segment { kind: SegmentKind::Left, length: 0.52 },
            Segment { kind: SegmentKind::Straight, length: -1.2 },
            Segment { kind: SegmentKind::Right, length: 0.3 },
        ];
        RsPath::from_segments(1.0, &segs).unwrap()
    }

    #[test]
    fn display_is_kind_gear_length() {
        assert_eq!(path().to_string(), "L+0.52 S-1.2 R+0.3");
        assert_eq!(format!("{:.1}", path()), "L+0.5 S-1.2 R+0.3");
        assert_eq!(format!("{:.3}", path()), "L+0.520 S-1.200 R+0.300");
        assert_eq!(path().word(), "LSR");
        assert_eq!(path().gear_switches(), 2);
        assert!((path().length() - 2.02).abs() < 1e-15);
    }

    #[test]
    fn reversed_returns_to_start() {
        let a = Pose::new(1.0, 2.0, 0.3);
        let p = path();
        let b = p.end(&a);
        let back = p.reversed().end(&b);
        assert!(a.distance(&back) < 1e-12);
        assert_eq!(p.reversed().word(), "RSL");
    }

    #[test]
    fn samples_cover_the_path_and_end_at_the_end() {
        let a = Pose::new(0.0, 0.0, 0.0);
        let p = path();
        let s = p.sample(&a, 0.1);
        assert_eq!(s.first().unwrap().pose, a);
        assert_eq!(s.last().unwrap().pose, p.end(&a));
        assert_eq!(s.len(), 22);
        for w in s.windows(2) {
            assert!(w[1].s > w[0].s && w[1].s - w[0].s <= 0.1 + 1e-12);
            let q = p.pose_at(&a, w[1].s);
            assert!(q.distance(&w[1].pose) < 1e-12);
        }
        assert_eq!(s[10].gear, Gear::Backward);
        assert_eq!(s[10].curvature, 0.0);
        assert_eq!(p.sample(&a, f64::NAN).len(), 2);
    }

    #[test]
    fn from_segments_rejects_bad_input() {
        let e = RsPath::from_segments(0.0, &[]).unwrap_err();
        assert!(matches!(e, RsError::InvalidRadius { .. }));
        let e = RsPath::from_segments(1.0, &[]).unwrap_err();
        assert!(matches!(e, RsError::SegmentCount { count: 0, .. }));
        let bad = [Segment { kind: SegmentKind::Left, length: f64::NAN }];
        let e = RsPath::from_segments(1.0, &bad).unwrap_err();
        assert!(matches!(e, RsError::NonFiniteSegment { index: 0, .. }));
    }
}
