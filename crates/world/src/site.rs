//! Sites: one real workspace (a parking lot, a yard) read from a file, with marked parking
//! bays, from which a generator draws many training workspaces by parking cars in the bays
//! (and, through [`crate::GeneratorConfig`]'s random obstacles, boxes in the free space).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rs_curves::Pose;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{WorldError, join};
use crate::footprint::Footprint;
use crate::obstacle::Obstacle;
use crate::workspace::Workspace;

/// A row of equal parking bays: `count` bays whose centres start at `first` and advance by
/// `step`, each `size[0]` wide (across the parked car) and `size[1]` deep (along it). A car
/// parked nose-in points along `heading` (radians): for a row whose aisle lies to the north,
/// `heading` is −π/2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BayRow {
    /// Centre of the first bay, metres.
    pub first: [f64; 2],
    /// From one bay's centre to the next one's, metres.
    pub step: [f64; 2],
    /// Number of bays in the row (≥ 1).
    pub count: u32,
    /// Width across and depth along the parked car, metres.
    pub size: [f64; 2],
    /// Heading of a car parked nose-in, radians.
    pub heading: f64,
}

/// One parking bay: its centre, its nose-in heading and its size (width, depth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bay {
    /// The bay's centre, metres.
    pub center: [f64; 2],
    /// Heading of a car parked nose-in, radians.
    pub heading: f64,
    /// Width across and depth along the parked car, metres.
    pub size: [f64; 2],
}

impl Bay {
    /// The reference pose of a car with `footprint` parked centred in the bay, nose-in or,
    /// with `reversed`, backed in (heading turned by π). The footprint's centre lies on the
    /// bay's centre, so a rectangle's reference point (the rear axle) sits `ref_to_center`
    /// behind it.
    #[must_use]
    pub fn pose(&self, footprint: &Footprint, reversed: bool) -> Pose {
        let heading = if reversed { self.heading + PI } else { self.heading };
        let back = match *footprint {
            Footprint::Rectangle { ref_to_center, .. } => ref_to_center,
            Footprint::Point | Footprint::Disc { .. } => 0.0,
        };
        let (s, c) = heading.sin_cos();
        Pose::new(self.center[0] - back * c, self.center[1] - back * s, heading)
    }
}

fn default_car() -> [f64; 2] {
    [4.4, 1.8]
}

fn default_jitter() -> [f64; 3] {
    [0.1, 0.2, 0.03]
}

/// The `site` of a [`crate::GeneratorConfig`]: a base workspace file, the bays marked on it,
/// and how full the generator parks them. Every workspace the generator draws is the base's
/// obstacles, then one car per occupied bay (an [`Obstacle::Box`] of `car`, in bay order),
/// then the generator's random obstacles.
///
/// RON, in a profile's `workspaces` section:
///
/// ```ron
/// site: (
///     file: "parking_site.json",
///     bays: [(first: (8.35, 2.8), step: (2.7, 0.0), count: 10, size: (2.7, 5.0), heading: -1.5707963267948966)],
///     parked: (0.3, 0.8),
///     entrance: Some((2.0, 8.8, 0.0)),
/// )
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiteConfig {
    /// The base workspace: a workspace JSON or RON file (bounds, obstacles of any form but a
    /// map), relative to the folder of the file that names it (the profile).
    /// Its bounds are the generator's bounds; its robot is replaced by the generator's.
    pub file: PathBuf,
    /// The parking bays, row by row (default none).
    #[serde(default)]
    pub bays: Vec<BayRow>,
    /// The share of bays that hold a parked car: each workspace draws a share uniformly in
    /// this range, then parks each bay with that probability (default `[0, 0]`, none).
    #[serde(default)]
    pub parked: [f64; 2],
    /// Length and width of a parked car, metres (default `[4.4, 1.8]`).
    #[serde(default = "default_car")]
    pub car: [f64; 2],
    /// How far a parked car may sit off its bay's centre: across and along the bay (metres)
    /// and turned (radians), each uniform in ± the value (default `[0.1, 0.2, 0.03]`).
    #[serde(default = "default_jitter")]
    pub jitter: [f64; 3],
    /// The entrance pose `[x, y, θ]` where arriving cars start (the evaluation's
    /// entrance-to-bay problems); default none.
    #[serde(default)]
    pub entrance: Option<[f64; 3]>,
    /// The base workspace once read ([`crate::GeneratorConfig::load_site`]).
    #[serde(skip)]
    base: Option<Arc<Workspace>>,
}

impl PartialEq for SiteConfig {
    /// Two sites are equal when their settings are (the base's contents follow the file).
    fn eq(&self, other: &SiteConfig) -> bool {
        self.file == other.file
            && self.bays == other.bays
            && self.parked == other.parked
            && self.car == other.car
            && self.jitter == other.jitter
            && self.entrance == other.entrance
    }
}

/// A workspace drawn on a site, with the bays left empty.
#[derive(Debug, Clone, PartialEq)]
pub struct SiteDraw {
    /// The workspace: the base's obstacles, the parked cars, the random obstacles.
    pub workspace: Workspace,
    /// Indices into [`SiteConfig::bays`]'s bays (in row order) that hold no parked car.
    pub empty_bays: Vec<usize>,
}

impl SiteConfig {
    /// A site on the base workspace `file` with no bays (set the public fields to add them).
    #[must_use]
    pub fn new(file: impl Into<PathBuf>) -> SiteConfig {
        SiteConfig {
            file: file.into(),
            bays: Vec::new(),
            parked: [0.0, 0.0],
            car: default_car(),
            jitter: default_jitter(),
            entrance: None,
            base: None,
        }
    }

    /// Reads the base workspace from `file`, relative to `dir`.
    ///
    /// # Errors
    /// The workspace's own load errors, and [`WorldError::ImpossibleGenerator`] for a base
    /// that names a map (datasets store each workspace's geometry inline, and a map would
    /// be stored as its path).
    pub fn load(&mut self, dir: &Path) -> Result<(), WorldError> {
        let path = dir.join(&self.file);
        let ws = Workspace::load(&path)?;
        if ws.map().is_some() {
            return Err(WorldError::ImpossibleGenerator {
                field: "site.file".into(),
                reason: format!(
                    "`{}` names a map; a site's base must give its obstacles inline (boxes, discs, polygons)",
                    path.display()
                ),
            });
        }
        self.base = Some(Arc::new(ws));
        Ok(())
    }

    /// Sets the base workspace directly (instead of [`SiteConfig::load`]).
    pub fn set_base(&mut self, base: Workspace) {
        self.base = Some(Arc::new(base));
    }

    /// The base workspace, once loaded.
    #[must_use]
    pub fn base(&self) -> Option<&Workspace> {
        self.base.as_deref()
    }

    /// Every bay, row after row.
    #[must_use]
    pub fn bays(&self) -> Vec<Bay> {
        self.bays
            .iter()
            .flat_map(|r| {
                (0..r.count).map(move |i| Bay {
                    center: [
                        r.first[0] + f64::from(i) * r.step[0],
                        r.first[1] + f64::from(i) * r.step[1],
                    ],
                    heading: r.heading,
                    size: r.size,
                })
            })
            .collect()
    }

    /// The entrance pose, if the site has one.
    #[must_use]
    pub fn entrance(&self) -> Option<Pose> {
        self.entrance.map(|e| Pose::new(e[0], e[1], e[2]))
    }

    /// Checks every value, naming fields under `field` (e.g. `site`): the base is loaded,
    /// bays have positive sizes and lie in the base's bounds, `parked` is an ordered range
    /// in [0, 1], the car and the jitter are finite and non-negative (the car positive).
    ///
    /// # Errors
    /// [`WorldError::MissingField`], [`WorldError::InvalidValue`],
    /// [`WorldError::InvertedRange`] or [`WorldError::ImpossibleGenerator`], naming the field.
    pub fn validate(&self, field: &str) -> Result<(), WorldError> {
        let Some(base) = self.base() else {
            return Err(WorldError::MissingField {
                field: join(field, "file"),
                reason: "the site's base workspace is not loaded (GeneratorConfig::load_site)",
            });
        };
        let b = base.bounds;
        for (k, r) in self.bays.iter().enumerate() {
            let f = |name: &str| join(field, &format!("bays[{k}].{name}"));
            for (i, v) in r.first.iter().chain(&r.step).enumerate() {
                WorldError::finite(|| f(if i < 2 { "first" } else { "step" }), *v)?;
            }
            WorldError::positive(|| f("size[0]"), r.size[0])?;
            WorldError::positive(|| f("size[1]"), r.size[1])?;
            WorldError::finite(|| f("heading"), r.heading)?;
            if r.count == 0 {
                return Err(WorldError::ImpossibleGenerator {
                    field: f("count"),
                    reason: "a row holds at least one bay".into(),
                });
            }
        }
        for (i, bay) in self.bays().iter().enumerate() {
            if !b.contains(bay.center) {
                return Err(WorldError::ImpossibleGenerator {
                    field: join(field, "bays"),
                    reason: format!(
                        "bay {i}'s centre {:?} lies outside the base's bounds {:?}",
                        bay.center,
                        [b.xmin, b.xmax, b.ymin, b.ymax]
                    ),
                });
            }
        }
        for (i, v) in self.parked.iter().enumerate() {
            if !(0.0..=1.0).contains(v) {
                return Err(WorldError::InvalidValue {
                    field: join(field, &format!("parked[{i}]")),
                    value: *v,
                    expected: "a share in [0, 1]",
                });
            }
        }
        if self.parked[0] > self.parked[1] {
            return Err(WorldError::InvertedRange {
                field: join(field, "parked"),
                min: self.parked[0],
                max: self.parked[1],
            });
        }
        WorldError::positive(|| join(field, "car[0]"), self.car[0])?;
        WorldError::positive(|| join(field, "car[1]"), self.car[1])?;
        for (i, v) in self.jitter.iter().enumerate() {
            WorldError::non_negative(|| join(field, &format!("jitter[{i}]")), *v)?;
        }
        if let Some(e) = self.entrance {
            for v in e {
                WorldError::finite(|| join(field, "entrance"), v)?;
            }
            if !b.contains([e[0], e[1]]) {
                return Err(WorldError::ImpossibleGenerator {
                    field: join(field, "entrance"),
                    reason: format!("{e:?} lies outside the base's bounds"),
                });
            }
        }
        Ok(())
    }

    /// The base's obstacles and the parked cars of one draw from `rng`, with the empty bays.
    /// Returns `None` when the base is not loaded.
    pub(crate) fn park(&self, rng: &mut ChaCha8Rng) -> Option<(Vec<Obstacle>, Vec<usize>)> {
        let base = self.base()?;
        let mut obstacles = base.obstacles.clone();
        let mut empty = Vec::new();
        let share = if self.parked[1] > self.parked[0] {
            rng.random_range(self.parked[0]..=self.parked[1])
        } else {
            self.parked[0]
        };
        let wobble =
            |rng: &mut ChaCha8Rng, v: f64| if v > 0.0 { rng.random_range(-v..=v) } else { 0.0 };
        for (i, bay) in self.bays().iter().enumerate() {
            if rng.random::<f64>() >= share {
                empty.push(i);
                continue;
            }
            let across = wobble(rng, self.jitter[0]);
            let along = wobble(rng, self.jitter[1]);
            let turn = wobble(rng, self.jitter[2]);
            let (s, c) = bay.heading.sin_cos();
            obstacles.push(Obstacle::Box {
                center: [
                    bay.center[0] + along * c - across * s,
                    bay.center[1] + along * s + across * c,
                ],
                size: self.car,
                angle: bay.heading + turn,
            });
        }
        Some((obstacles, empty))
    }
}
