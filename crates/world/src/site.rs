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

use crate::checker::CollisionChecker;
use crate::error::{WorldError, join};
use crate::footprint::Footprint;
use crate::obstacle::Obstacle;
use crate::workspace::{Workspace, load_site_file};

/// The most rectangles a site's maps may merge into (20,000). A site stores its base inline
/// in every workspace it draws, so each workspace of its dataset carries them all (as JSON
/// in each shard's header, about 70 bytes a rectangle: 1.4 MB per workspace at the limit,
/// and the collision checker and the generator's spacing tests visit them per draw);
/// [`SiteConfig::load`] refuses a map beyond it with the count
/// ([`WorldError::TooManyRectangles`]) rather than write an unbounded dataset.
pub const MAX_SITE_RECTANGLES: usize = 20_000;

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
///
/// **The base file** is a workspace JSON or RON file ([`Workspace`]: `bounds`, `obstacles`,
/// and optionally a ROS `map_server` `map`), which may also give the site's `bays` (the
/// same rows as here) and its `entrance` (`[x, y, θ]`, a plain array), so that one file
/// describes the whole site:
///
/// ```json
/// {"name": "lot", "map": "parking_lot.yaml",
///  "bays": [{"first": [15.05, 2.8], "step": [10.0, 0.0], "count": 2, "size": [2.5, 5.0], "heading": -1.5707963267948966}],
///  "entrance": [2.0, 8.8, 0.0]}
/// ```
///
/// **Precedence:** a value the profile gives wins over the file's, key by key: non-empty
/// `bays` in the profile replace the file's bays as a whole (rows are not merged), and an
/// `entrance` in the profile replaces the file's. The file describes the site; a profile
/// that names it is one experiment on it and may try other bays or another entrance
/// without editing the file that problems and other profiles share. Once loaded, `bays`
/// and `entrance` hold the values in force, so that a profile's data fingerprint covers
/// them wherever they came from, and errors name the file when the value came from it.
///
/// **Maps:** a base that names a map is stored inline: its blocked cells (occupied ones,
/// and unknown ones unless the map says `"unknown": "free"`) become the merged rectangles
/// the checker tests a map as, as [`Obstacle::Aabb`] boxes in the map's place
/// ([`Workspace::inline_maps`]), so every drawn workspace, and so every dataset, is
/// self-contained and does not depend on the image once generated. Without `bounds` the
/// base's bounds are the grid's extent. The point cloud of the inline boxes samples the
/// blocked region's outer boundary, as the map's does. At most [`MAX_SITE_RECTANGLES`]
/// rectangles.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiteConfig {
    /// The base workspace: a workspace JSON or RON file (bounds, obstacles, optionally a
    /// map; optionally the site's `bays` and `entrance`), relative to the folder of the file
    /// that names it (the profile). Its bounds are the generator's bounds; its robot is
    /// replaced by the generator's.
    pub file: PathBuf,
    /// The parking bays, row by row (default none: the base file's, if it gives any).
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
    /// entrance-to-bay problems); default none: the base file's, if it gives one.
    #[serde(default)]
    pub entrance: Option<[f64; 3]>,
    /// The base workspace once read ([`crate::GeneratorConfig::load_site`]).
    #[serde(skip)]
    base: Option<Arc<Workspace>>,
    /// Where the values in force came from, once read.
    #[serde(skip)]
    loaded: Loaded,
}

/// What [`SiteConfig::load`] found in the base file.
#[derive(Debug, Clone, Default)]
struct Loaded {
    /// The maps the base named (as written), now inline.
    maps: Vec<String>,
    /// Whether `bays` came from the file.
    bays_from_file: bool,
    /// Whether `entrance` came from the file.
    entrance_from_file: bool,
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
            loaded: Loaded::default(),
        }
    }

    /// Reads the base workspace from `file`, relative to `dir`: its maps become inline
    /// boxes, and the `bays` and `entrance` it gives are taken where the profile gives none
    /// (see [`SiteConfig`] on precedence).
    ///
    /// # Errors
    /// [`WorldError::SiteFile`] around the file's own load errors (a missing file or map
    /// image, a bad map, an unknown key, a bad obstacle) and around
    /// [`WorldError::TooManyRectangles`] for a map beyond [`MAX_SITE_RECTANGLES`].
    pub fn load(&mut self, dir: &Path) -> Result<(), WorldError> {
        let path = dir.join(&self.file);
        let in_file = |source| WorldError::SiteFile {
            field: "site.file".into(),
            path: path.clone(),
            source: Box::new(source),
        };
        let f = load_site_file(&path).map_err(in_file)?;
        let maps = f
            .workspace
            .obstacles
            .iter()
            .filter_map(|o| match o {
                Obstacle::Grid(m) => Some(m.file().unwrap_or_default().to_owned()),
                _ => None,
            })
            .collect();
        let ws = f.workspace.inline_maps(MAX_SITE_RECTANGLES).map_err(in_file)?;
        let mut loaded = Loaded { maps, ..Loaded::default() };
        if self.bays.is_empty() && !f.bays.is_empty() {
            self.bays = f.bays;
            loaded.bays_from_file = true;
        }
        if self.entrance.is_none() && f.entrance.is_some() {
            self.entrance = f.entrance;
            loaded.entrance_from_file = true;
        }
        self.loaded = loaded;
        self.base = Some(Arc::new(ws));
        Ok(())
    }

    /// The maps the base file named (as written there), now stored inline in the base;
    /// empty for a base drawn with boxes, discs and polygons only.
    #[must_use]
    pub fn base_maps(&self) -> &[String] {
        &self.loaded.maps
    }

    /// The prefix of a field that came from the base file (`site.file(lot.json).bays`) or
    /// from the profile (`site.bays`).
    fn source_field(&self, field: &str, name: &str, from_file: bool) -> String {
        if from_file {
            join(field, &format!("file({}).{name}", self.file.display()))
        } else {
            join(field, name)
        }
    }

    /// Sets the base workspace directly (instead of [`SiteConfig::load`]; a map in it
    /// stays a map).
    pub fn set_base(&mut self, base: Workspace) {
        self.base = Some(Arc::new(base));
        self.loaded = Loaded::default();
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

    /// Checks every value, naming fields under `field` (e.g. `site`; a value that came
    /// from the base file is named `site.file(lot.json).bays[2]`): the base is loaded, bays
    /// have positive sizes and lie in the base's bounds, a car parked in the middle of each
    /// bay (`car`, along the bay's heading) touches none of the base's obstacles (occupied
    /// or unknown map cells included) and stays in the bounds, `parked` is an ordered range
    /// in [0, 1], the car and the jitter are finite and non-negative (the car positive),
    /// and the entrance point lies in the bounds and on no obstacle.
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
        let bays_field = self.source_field(field, "bays", self.loaded.bays_from_file);
        for (k, r) in self.bays.iter().enumerate() {
            let f = |name: &str| format!("{bays_field}[{k}].{name}");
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
        let bays = self.bays();
        for (i, bay) in bays.iter().enumerate() {
            if !b.contains(bay.center) {
                return Err(WorldError::ImpossibleGenerator {
                    field: bays_field.clone(),
                    reason: format!(
                        "bay {i}'s centre {:?} lies outside the base's bounds {:?}",
                        bay.center,
                        [b.xmin, b.xmax, b.ymin, b.ymax]
                    ),
                });
            }
        }
        if !bays.is_empty() {
            // A car parked in the middle of each bay, checked exactly against the base.
            let car = Footprint::Rectangle {
                length: self.car[0],
                width: self.car[1],
                ref_to_center: 0.0,
            };
            let ck = CollisionChecker::new(&Workspace { robot: car, ..base.clone() }, 1.0)?;
            for (i, bay) in bays.iter().enumerate() {
                let pose = Pose::new(bay.center[0], bay.center[1], bay.heading);
                if !ck.pose_free(&pose) {
                    return Err(WorldError::ImpossibleGenerator {
                        field: bays_field.clone(),
                        reason: format!(
                            "bay {i} (centre {:?}, heading {}): a {} m × {} m car parked in it would overlap the base's obstacles (an occupied or unknown cell of a map, or a listed obstacle) or leave the bounds; mark only bays that are free",
                            bay.center, bay.heading, self.car[0], self.car[1]
                        ),
                    });
                }
            }
        }
        if let Some(e) = self.entrance {
            let ef = self.source_field(field, "entrance", self.loaded.entrance_from_file);
            for v in e {
                WorldError::finite(|| ef.clone(), v)?;
            }
            if !b.contains([e[0], e[1]]) {
                return Err(WorldError::ImpossibleGenerator {
                    field: ef,
                    reason: format!("{e:?} lies outside the base's bounds"),
                });
            }
            let point = Workspace { robot: Footprint::Point, ..base.clone() };
            if !CollisionChecker::new(&point, 1.0)?.pose_free(&Pose::new(e[0], e[1], e[2])) {
                return Err(WorldError::ImpossibleGenerator {
                    field: ef,
                    reason: format!(
                        "{e:?} lies on the base's obstacles (an occupied or unknown cell of a map, or a listed obstacle)"
                    ),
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
