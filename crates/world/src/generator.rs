//! Seeded random workspaces: the open, five-obstacle and cluttered presets and their knobs.

use parry2d_f64::query;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};
use std::path::Path;

use crate::bounds::Bounds;
use crate::error::{WorldError, join};
use crate::footprint::Footprint;
use crate::obstacle::Obstacle;
use crate::site::{SiteConfig, SiteDraw};
use crate::workspace::Workspace;

/// Relative weights of the obstacle kinds a generator draws (need not sum to 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ObstacleMix {
    /// Axis-aligned boxes (default 1).
    pub boxes: f64,
    /// Boxes at a random angle (default 1).
    pub rotated_boxes: f64,
    /// Discs (default 1).
    pub discs: f64,
    /// Convex polygons of 5 to 8 vertices (default 1).
    pub polygons: f64,
}

impl Default for ObstacleMix {
    fn default() -> ObstacleMix {
        ObstacleMix { boxes: 1.0, rotated_boxes: 1.0, discs: 1.0, polygons: 1.0 }
    }
}

impl ObstacleMix {
    /// Axis-aligned boxes only.
    #[must_use]
    pub fn boxes_only() -> ObstacleMix {
        ObstacleMix { boxes: 1.0, rotated_boxes: 0.0, discs: 0.0, polygons: 0.0 }
    }

    fn weights(&self) -> [f64; 4] {
        [self.boxes, self.rotated_boxes, self.discs, self.polygons]
    }
}

/// How to draw a random workspace. Every field has a default (those of
/// [`GeneratorConfig::open`]), so a RON profile names only what it changes; unknown fields
/// are errors.
///
/// Each obstacle gets an *extent* drawn uniformly from `size`: the long side of a box, the
/// diameter of a disc, the long diameter of a polygon. Boxes and polygons are then squashed
/// across by a ratio drawn from `[1, aspect]`. Obstacles are placed uniformly, wholly inside
/// the bounds less `margin`, and at least `gap` apart from each other (exact convex
/// distances, through parry2d); a draw that does not fit is retried up to `max_tries` times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeneratorConfig {
    /// Workspace names are `{name}-{seed}` (default `open`).
    pub name: String,
    /// Outer rectangle (default `[0, 10, 0, 10]`).
    pub bounds: Bounds,
    /// Car footprint written into each workspace (default point).
    pub robot: Footprint,
    /// Inclusive range of the obstacle count (default `[0, 0]`).
    pub count: [u32; 2],
    /// Inclusive range of obstacle extents in metres (default `[1.0, 2.5]`).
    pub size: [f64; 2],
    /// Largest long-to-short side ratio of boxes and polygons, ≥ 1 (default 3).
    pub aspect: f64,
    /// Obstacle kind weights (default all four equally).
    pub mix: ObstacleMix,
    /// Smallest distance between two obstacles, metres; with 0 they may touch or overlap
    /// (default 0.3).
    pub gap: f64,
    /// Smallest distance from an obstacle to the bounds, metres (default 0).
    pub margin: f64,
    /// Placement attempts per obstacle before giving up (default 1000).
    pub max_tries: u32,
    /// A real site to draw on instead of an empty rectangle (default none): its base
    /// workspace's obstacles, cars parked in its bays, then this generator's random
    /// obstacles (`count`, `size`, `mix`, `gap` from everything placed before), all inside
    /// the base's bounds, which `bounds` must equal. Left out when none, so profiles without
    /// a site serialise, and draw, exactly as before sites existed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub site: Option<SiteConfig>,
}

impl Default for GeneratorConfig {
    fn default() -> GeneratorConfig {
        GeneratorConfig::open()
    }
}

impl GeneratorConfig {
    /// No obstacles: the free-space experiments.
    #[must_use]
    pub fn open() -> GeneratorConfig {
        GeneratorConfig {
            name: "open".into(),
            bounds: Bounds::default(),
            robot: Footprint::Point,
            count: [0, 0],
            size: [1.0, 2.5],
            aspect: 3.0,
            mix: ObstacleMix::default(),
            gap: 0.3,
            margin: 0.0,
            max_tries: 1000,
            site: None,
        }
    }

    /// Five axis-aligned boxes of 1 to 3 m, at least 0.5 m apart (the paper's five-obstacle
    /// map, and `boxes5` of the reference problems).
    #[must_use]
    pub fn five_obstacles() -> GeneratorConfig {
        GeneratorConfig {
            name: "five".into(),
            count: [5, 5],
            size: [1.0, 3.0],
            mix: ObstacleMix::boxes_only(),
            gap: 0.5,
            ..GeneratorConfig::open()
        }
    }

    /// 8 to 16 obstacles of 0.5 to 2 m of all four kinds, at least 0.3 m apart.
    #[must_use]
    pub fn cluttered() -> GeneratorConfig {
        GeneratorConfig {
            name: "cluttered".into(),
            count: [8, 16],
            size: [0.5, 2.0],
            ..GeneratorConfig::open()
        }
    }

    /// A preset by name: `open`, `five` (or `five_obstacles`), `cluttered`.
    pub fn preset(name: &str) -> Result<GeneratorConfig, WorldError> {
        match name {
            "open" => Ok(GeneratorConfig::open()),
            "five" | "five_obstacles" => Ok(GeneratorConfig::five_obstacles()),
            "cluttered" => Ok(GeneratorConfig::cluttered()),
            _ => Err(WorldError::ImpossibleGenerator {
                field: "preset".into(),
                reason: format!("unknown preset `{name}`; known: open, five, cluttered"),
            }),
        }
    }

    /// Checks that the settings can produce a workspace at all.
    pub fn validate(&self) -> Result<(), WorldError> {
        let impossible = |field: &str, reason: String| WorldError::ImpossibleGenerator {
            field: field.into(),
            reason,
        };
        self.bounds.validate("bounds")?;
        self.robot.validate("robot")?;
        if self.count[0] > self.count[1] {
            return Err(WorldError::InvertedRange {
                field: "count".into(),
                min: f64::from(self.count[0]),
                max: f64::from(self.count[1]),
            });
        }
        WorldError::non_negative(|| "margin".into(), self.margin)?;
        WorldError::non_negative(|| "gap".into(), self.gap)?;
        if !(self.aspect.is_finite() && self.aspect >= 1.0) {
            return Err(WorldError::InvalidValue {
                field: "aspect".into(),
                value: self.aspect,
                expected: "finite and >= 1",
            });
        }
        if let Some(site) = &self.site {
            site.validate("site")?;
            if let Some(base) = site.base()
                && base.bounds != self.bounds
            {
                let b = base.bounds;
                return Err(impossible(
                    "bounds",
                    format!(
                        "the site's bounds are {:?}: set `bounds` to them (the network normalises by them)",
                        [b.xmin, b.xmax, b.ymin, b.ymax]
                    ),
                ));
            }
        }
        if self.count[1] == 0 {
            return Ok(());
        }
        WorldError::positive(|| "size[0]".into(), self.size[0])?;
        WorldError::positive(|| "size[1]".into(), self.size[1])?;
        if self.size[0] > self.size[1] {
            return Err(WorldError::InvertedRange {
                field: "size".into(),
                min: self.size[0],
                max: self.size[1],
            });
        }
        let room = self.bounds.width().min(self.bounds.height()) - 2.0 * self.margin;
        if self.size[1] > room {
            return Err(impossible(
                "size",
                format!(
                    "the largest extent {} does not fit in the bounds' shorter side less twice the margin ({room})",
                    self.size[1]
                ),
            ));
        }
        let w = self.mix.weights();
        for (name, v) in ["boxes", "rotated_boxes", "discs", "polygons"].iter().zip(w) {
            WorldError::non_negative(|| join("mix", name), v)?;
        }
        if w.iter().sum::<f64>() <= 0.0 {
            return Err(impossible("mix", "every kind has weight 0".into()));
        }
        if self.max_tries == 0 {
            return Err(impossible("max_tries", "must be at least 1".into()));
        }
        Ok(())
    }

    /// Draws the workspace for `seed`: the same configuration and seed give the same
    /// workspace on every machine. With a [`SiteConfig`], the site's draw
    /// ([`GeneratorConfig::generate_site`]).
    pub fn generate(&self, seed: u64) -> Result<Workspace, WorldError> {
        if self.site.is_some() {
            return self.generate_site(seed).map(|d| d.workspace);
        }
        self.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let count = rng.random_range(self.count[0]..=self.count[1]) as usize;
        let mut obstacles: Vec<Obstacle> = Vec::with_capacity(count);
        self.place(&mut rng, count, &mut obstacles, Vec::with_capacity(count))?;
        Ok(Workspace {
            name: format!("{}-{seed}", self.name),
            bounds: self.bounds,
            obstacles,
            robot: self.robot,
        })
    }

    /// Draws the workspace for `seed` on the site: the base's obstacles, the parked cars,
    /// then `count` random obstacles at least `gap` from everything before them; with the
    /// bays left empty.
    ///
    /// # Errors
    /// [`WorldError::MissingField`] without a site (or with its base not loaded), the
    /// validation errors, and [`WorldError::PlacementFailed`].
    pub fn generate_site(&self, seed: u64) -> Result<SiteDraw, WorldError> {
        self.validate()?;
        let missing = || WorldError::MissingField {
            field: "site".into(),
            reason: "generate_site needs a site with its base loaded",
        };
        let site = self.site.as_ref().ok_or_else(missing)?;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mut obstacles, empty_bays) = site.park(&mut rng).ok_or_else(missing)?;
        let placed =
            obstacles.iter().map(Obstacle::to_parry).collect::<Result<Vec<_>, WorldError>>()?;
        let count = rng.random_range(self.count[0]..=self.count[1]) as usize;
        self.place(&mut rng, count, &mut obstacles, placed)?;
        let workspace = Workspace {
            name: format!("{}-{seed}", self.name),
            bounds: self.bounds,
            obstacles,
            robot: self.robot,
        };
        Ok(SiteDraw { workspace, empty_bays })
    }

    /// Places `count` random obstacles into `obstacles`, each at least `gap` from those in
    /// `placed` (the parry shapes of everything placed so far).
    fn place(
        &self,
        rng: &mut ChaCha8Rng,
        count: usize,
        obstacles: &mut Vec<Obstacle>,
        mut placed: Vec<(parry2d_f64::math::Pose, parry2d_f64::shape::SharedShape)>,
    ) -> Result<(), WorldError> {
        let b = &self.bounds;
        let room = [
            b.xmin + self.margin,
            b.xmax - self.margin,
            b.ymin + self.margin,
            b.ymax - self.margin,
        ];
        for index in 0..count {
            let mut done = false;
            for _ in 0..self.max_tries {
                let Some(o) = self.draw(rng, room) else { continue };
                let Ok(shape) = o.to_parry() else { continue };
                let apart = placed.iter().all(
                    |other: &(parry2d_f64::math::Pose, parry2d_f64::shape::SharedShape)| {
                        query::distance(&shape.0, shape.1.as_ref(), &other.0, other.1.as_ref())
                            .is_ok_and(|d| d.distance >= self.gap)
                    },
                );
                if apart {
                    obstacles.push(o);
                    placed.push(shape);
                    done = true;
                    break;
                }
            }
            if !done {
                return Err(WorldError::PlacementFailed { index, count, tries: self.max_tries });
            }
        }
        Ok(())
    }

    /// Reads the site's base workspace, if there is a site, relative to `dir` (the folder of
    /// the profile that names it).
    ///
    /// # Errors
    /// As [`SiteConfig::load`].
    pub fn load_site(&mut self, dir: &Path) -> Result<(), WorldError> {
        match &mut self.site {
            Some(site) => site.load(dir),
            None => Ok(()),
        }
    }

    /// Whether every workspace drawn is obstacle-free (no site and no random obstacles).
    #[must_use]
    pub fn is_obstacle_free(&self) -> bool {
        self.count == [0, 0] && self.site.is_none()
    }

    /// One obstacle drawn inside `room` (`[xmin, xmax, ymin, ymax]`), or `None` when the
    /// drawn extent does not fit.
    fn draw(&self, rng: &mut ChaCha8Rng, room: [f64; 4]) -> Option<Obstacle> {
        let extent = rng.random_range(self.size[0]..=self.size[1]);
        let squash = rng.random_range(1.0..=self.aspect);
        let w = self.mix.weights();
        let mut pick = rng.random::<f64>() * w.iter().sum::<f64>();
        let mut kind = 3;
        for (i, wi) in w.iter().enumerate() {
            if pick < *wi {
                kind = i;
                break;
            }
            pick -= wi;
        }
        // Local outline about the origin, then a uniform placement of its bounding box.
        let local = match kind {
            0 => {
                let (sx, sy) = if rng.random::<bool>() {
                    (extent, extent / squash)
                } else {
                    (extent / squash, extent)
                };
                Local::Aabb(sx, sy)
            }
            1 => Local::Box(extent, extent / squash, rng.random::<f64>() * PI),
            2 => Local::Disc(0.5 * extent),
            _ => {
                let k = rng.random_range(5..=8_usize);
                let (a, bb) = (0.5 * extent, 0.5 * extent / squash);
                let phase = rng.random::<f64>() * TAU;
                let rot = rng.random::<f64>() * PI;
                let (rs, rc) = rot.sin_cos();
                let pts = (0..k)
                    .map(|i| {
                        // Jittered, evenly spread angles on an ellipse give a strictly convex polygon.
                        let t = phase + (i as f64 + rng.random_range(-0.3..0.3)) * TAU / k as f64;
                        let (s, c) = t.sin_cos();
                        let (x, y) = (a * c, bb * s);
                        [rc * x - rs * y, rs * x + rc * y]
                    })
                    .collect();
                Local::Polygon(pts)
            }
        };
        let (hx, hy) = local.half_extent();
        let (x0, x1) = (room[0] + hx, room[1] - hx);
        let (y0, y1) = (room[2] + hy, room[3] - hy);
        if x0 > x1 || y0 > y1 {
            return None;
        }
        let cx = rng.random_range(x0..=x1);
        let cy = rng.random_range(y0..=y1);
        Some(local.place(cx, cy))
    }
}

/// An obstacle outline centred on the origin (its bounding box's centre).
enum Local {
    Aabb(f64, f64),
    Box(f64, f64, f64),
    Disc(f64),
    Polygon(Vec<[f64; 2]>),
}

impl Local {
    /// Half the bounding box's sides.
    fn half_extent(&self) -> (f64, f64) {
        match self {
            Local::Aabb(sx, sy) => (0.5 * sx, 0.5 * sy),
            Local::Box(sx, sy, a) => {
                let (s, c) = a.sin_cos();
                (0.5 * (sx * c.abs() + sy * s.abs()), 0.5 * (sx * s.abs() + sy * c.abs()))
            }
            Local::Disc(r) => (*r, *r),
            Local::Polygon(p) => {
                let (lo, hi) = poly_box(p);
                (0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1]))
            }
        }
    }

    fn place(self, cx: f64, cy: f64) -> Obstacle {
        match self {
            Local::Aabb(sx, sy) => Obstacle::Aabb {
                min: [cx - 0.5 * sx, cy - 0.5 * sy],
                max: [cx + 0.5 * sx, cy + 0.5 * sy],
            },
            Local::Box(sx, sy, angle) => Obstacle::Box { center: [cx, cy], size: [sx, sy], angle },
            Local::Disc(r) => Obstacle::Circle { center: [cx, cy], radius: r },
            Local::Polygon(p) => {
                let (lo, hi) = poly_box(&p);
                let (ox, oy) = (cx - 0.5 * (lo[0] + hi[0]), cy - 0.5 * (lo[1] + hi[1]));
                Obstacle::Polygon {
                    points: p.into_iter().map(|q| [q[0] + ox, q[1] + oy]).collect(),
                }
            }
        }
    }
}

fn poly_box(p: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    p.iter().fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(lo, hi), q| {
        ([lo[0].min(q[0]), lo[1].min(q[1])], [hi[0].max(q[0]), hi[1].max(q[1])])
    })
}
