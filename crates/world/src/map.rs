//! Occupancy-grid maps in the ROS `map_server` format: a YAML file naming a PGM or PNG
//! image, read exactly as ROS 2's `nav2_map_server` (`map_io.cpp`) reads it, and turned
//! once into merged rectangles for the exact checker and boundary runs for point clouds.

use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use crate::bounds::Bounds;
use crate::error::WorldError;

/// The most cells a map may have (8192 × 8192); larger maps fail with their size before any
/// pixel buffer is allocated.
pub const MAX_MAP_CELLS: u64 = 1 << 26;

/// The largest map YAML file read (1 MiB): a map's YAML is a few lines.
const MAX_YAML_BYTES: u64 = 1 << 20;
/// The largest image file read (1 GiB).
const MAX_IMAGE_BYTES: u64 = 1 << 30;

/// Reads at most `limit` bytes of `path`; a longer file (or a device that never ends) is an
/// error naming it.
fn read_capped(path: &Path, limit: u64, field: &str) -> Result<Vec<u8>, WorldError> {
    use std::io::Read;
    let io = |source| WorldError::Io { path: path.to_owned(), source };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(WorldError::Map {
            path: path.to_owned(),
            field: field.to_owned(),
            reason: format!("the file is larger than {limit} bytes"),
        });
    }
    Ok(bytes)
}

/// The ROS occupancy value of an occupied cell.
pub const OCCUPIED: i8 = 100;
/// The ROS occupancy value of a free cell.
pub const FREE: i8 = 0;
/// The ROS occupancy value of an unknown cell.
pub const UNKNOWN: i8 = -1;

/// How `map_server` turns a pixel into an occupancy value (the YAML's `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapMode {
    /// Occupied (100), free (0) or unknown (−1) by the two thresholds (the default).
    #[default]
    Trinary,
    /// As trinary, but values between the thresholds scale to 0–100 and a pixel that is not
    /// fully opaque is unknown.
    Scale,
    /// The pixel's grey value is the occupancy (0–100; anything else is unknown).
    Raw,
}

/// What unknown cells (−1) are for the collision checker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UnknownCells {
    /// Unknown cells block the car (the default: never plan through unseen space).
    #[default]
    Occupied,
    /// Unknown cells are free.
    Free,
}

/// The fields of a `map_server` YAML file, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct MapYaml {
    /// The image file, as written in the YAML.
    pub image: String,
    /// Metres per cell (> 0).
    pub resolution: f64,
    /// The pose `[x, y, yaw]` of the lower-left pixel's lower-left corner (yaw must be 0).
    pub origin: [f64; 3],
    /// Whether white means occupied.
    pub negate: bool,
    /// Occupancy above which a cell is occupied.
    pub occupied_thresh: f64,
    /// Occupancy below which a cell is free.
    pub free_thresh: f64,
    /// The pixel interpretation.
    pub mode: MapMode,
}

/// `negate` is an integer or a boolean in the wild; ROS accepts both.
#[derive(Deserialize)]
#[serde(untagged)]
enum IntOrBool {
    Int(i64),
    Bool(bool),
}

#[derive(Deserialize)]
struct YamlRaw {
    image: Option<String>,
    resolution: Option<f64>,
    origin: Option<Vec<f64>>,
    negate: Option<IntOrBool>,
    occupied_thresh: Option<f64>,
    free_thresh: Option<f64>,
    mode: Option<String>,
}

impl MapYaml {
    /// Parses and checks the YAML text of the map file `path` (named in errors). Like
    /// `map_server`, keys it does not know are ignored; `mode` defaults to `trinary`.
    pub fn parse(text: &str, path: &Path) -> Result<MapYaml, WorldError> {
        let bad = |field: &str, reason: String| WorldError::Map {
            path: path.to_owned(),
            field: field.to_owned(),
            reason,
        };
        let raw: YamlRaw =
            serde_norway::from_str(text).map_err(|e| bad("", format!("not a map YAML: {e}")))?;
        let need = |field: &str| bad(field, "is missing".into());
        let image = raw.image.ok_or_else(|| need("image"))?;
        if image.is_empty() {
            return Err(bad("image", "is empty".into()));
        }
        let resolution = raw.resolution.ok_or_else(|| need("resolution"))?;
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(bad("resolution", format!("{resolution} must be finite and > 0")));
        }
        let origin = raw.origin.ok_or_else(|| need("origin"))?;
        let &[ox, oy, yaw] = origin.as_slice() else {
            return Err(bad("origin", format!("needs 3 values [x, y, yaw], got {}", origin.len())));
        };
        for (i, v) in [ox, oy, yaw].iter().enumerate() {
            if !v.is_finite() {
                return Err(bad(&format!("origin[{i}]"), format!("{v} must be finite")));
            }
        }
        if yaw != 0.0 {
            return Err(bad(
                "origin[2]",
                format!("yaw {yaw}: rotated maps are not supported (rotate the image instead)"),
            ));
        }
        let negate = match raw.negate.ok_or_else(|| need("negate"))? {
            IntOrBool::Int(i) => i != 0,
            IntOrBool::Bool(b) => b,
        };
        let occupied_thresh = raw.occupied_thresh.ok_or_else(|| need("occupied_thresh"))?;
        let free_thresh = raw.free_thresh.ok_or_else(|| need("free_thresh"))?;
        for (name, v) in [("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(bad(name, format!("{v} must be in [0, 1]")));
            }
        }
        if free_thresh >= occupied_thresh {
            return Err(bad(
                "free_thresh",
                format!("{free_thresh} must be below occupied_thresh {occupied_thresh}"),
            ));
        }
        let mode = match raw.mode.as_deref() {
            None | Some("trinary") => MapMode::Trinary,
            Some("scale") => MapMode::Scale,
            Some("raw") => MapMode::Raw,
            Some(other) => {
                return Err(bad("mode", format!("`{other}`: expected trinary, scale or raw")));
            }
        };
        Ok(MapYaml {
            image,
            resolution,
            origin: [ox, oy, yaw],
            negate,
            occupied_thresh,
            free_thresh,
            mode,
        })
    }

    /// The occupancy value `map_server` gives a pixel whose colour channels sum to
    /// `sum` quantums over `channels` channels (alpha included in trinary mode), with full
    /// scale `max`, and that is opaque or not. A line-by-line port of `nav2_map_server`.
    fn value(&self, sum: f64, channels: f64, max: f64, opaque: bool) -> i8 {
        let shade = sum / channels / max;
        let occ = if self.negate { shade } else { 1.0 - shade };
        match self.mode {
            MapMode::Trinary => {
                if self.occupied_thresh < occ {
                    OCCUPIED
                } else if occ < self.free_thresh {
                    FREE
                } else {
                    UNKNOWN
                }
            }
            MapMode::Scale => {
                if !opaque {
                    UNKNOWN
                } else if self.occupied_thresh < occ {
                    OCCUPIED
                } else if occ < self.free_thresh {
                    FREE
                } else {
                    let v = ((occ - self.free_thresh) / (self.occupied_thresh - self.free_thresh)
                        * 100.0)
                        .round_ties_even();
                    v.clamp(0.0, 100.0) as i8
                }
            }
            MapMode::Raw => {
                let v = (shade * 255.0).round();
                if (0.0..=100.0).contains(&v) { v as i8 } else { UNKNOWN }
            }
        }
    }
}

/// An occupancy grid: ROS occupancy values (−1 unknown, 0 free … 100 occupied), row 0 at the
/// bottom (`y` up), cell `(ix, iy)` covering `[ox + ix·res, ox + (ix+1)·res] × [oy + iy·res,
/// oy + (iy+1)·res]`.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    width: usize,
    height: usize,
    resolution: f64,
    origin: [f64; 2],
    cells: Vec<i8>,
}

impl OccupancyGrid {
    /// A grid from its cells (row-major, row 0 at the bottom); checks the sizes, the
    /// resolution and the origin.
    pub fn new(
        width: usize,
        height: usize,
        resolution: f64,
        origin: [f64; 2],
        cells: Vec<i8>,
    ) -> Result<OccupancyGrid, WorldError> {
        WorldError::positive(|| "map.resolution".into(), resolution)?;
        WorldError::finite(|| "map.origin[0]".into(), origin[0])?;
        WorldError::finite(|| "map.origin[1]".into(), origin[1])?;
        if width == 0 || height == 0 || (width as u64).saturating_mul(height as u64) > MAX_MAP_CELLS
        {
            return Err(WorldError::MapTooLarge {
                path: PathBuf::new(),
                width: width as u64,
                height: height as u64,
                max_cells: MAX_MAP_CELLS,
            });
        }
        if cells.len() != width * height {
            return Err(WorldError::InvalidValue {
                field: "map.cells".into(),
                value: cells.len() as f64,
                expected: "width × height values",
            });
        }
        if let Some(v) = cells.iter().find(|&&v| !(UNKNOWN..=OCCUPIED).contains(&v)) {
            return Err(WorldError::InvalidValue {
                field: "map.cells".into(),
                value: f64::from(*v),
                expected: "an occupancy value in -1..=100",
            });
        }
        let g = OccupancyGrid { width, height, resolution, origin, cells };
        g.extent_checked()?;
        Ok(g)
    }

    /// Reads a `map_server` YAML file and its image (PGM or PNG, 8 or 16 bits, grey, grey +
    /// alpha, RGB or RGBA), with the image path relative to the YAML file.
    pub fn load_ros(yaml: impl AsRef<Path>) -> Result<(OccupancyGrid, MapYaml), WorldError> {
        let yaml = yaml.as_ref();
        let bytes = read_capped(yaml, MAX_YAML_BYTES, "")?;
        let text = String::from_utf8(bytes).map_err(|_| WorldError::Map {
            path: yaml.to_owned(),
            field: String::new(),
            reason: "not UTF-8 text".into(),
        })?;
        let meta = MapYaml::parse(&text, yaml)?;
        let image_path = match Path::new(&meta.image) {
            p if p.is_absolute() => p.to_owned(),
            p => yaml.parent().unwrap_or(Path::new("")).join(p),
        };
        // A missing or unreadable image names the YAML's `image` key as well as the file.
        let grid = OccupancyGrid::from_image(&image_path, &meta).map_err(|e| match e {
            WorldError::Io { path, source } => WorldError::Map {
                path: yaml.to_owned(),
                field: "image".into(),
                reason: format!("cannot read `{}`: {source}", path.display()),
            },
            e => e,
        })?;
        Ok((grid, meta))
    }

    /// Decodes the image at `path` as `map_server` does with the YAML's settings.
    pub fn from_image(path: &Path, meta: &MapYaml) -> Result<OccupancyGrid, WorldError> {
        let bytes = read_capped(path, MAX_IMAGE_BYTES, "image")?;
        OccupancyGrid::from_image_bytes(&bytes, meta, path)
    }

    /// Decodes an image file's bytes (PGM or PNG, told apart by their content) as
    /// `map_server` does with the YAML's settings; `path` only names it in errors.
    pub fn from_image_bytes(
        bytes: &[u8],
        meta: &MapYaml,
        path: &Path,
    ) -> Result<OccupancyGrid, WorldError> {
        let bad = |reason: String| WorldError::Map {
            path: path.to_owned(),
            field: "image".into(),
            reason,
        };
        let reader = || {
            image::io::Reader::new(std::io::Cursor::new(bytes))
                .with_guessed_format()
                .map_err(|e| bad(e.to_string()))
        };
        let probe = reader()?;
        // Only the two formats map_server's maps come in, whatever other decoders the
        // `image` crate has compiled in for the rest of the build (plotters enables more).
        match probe.format() {
            Some(image::ImageFormat::Pnm | image::ImageFormat::Png) => {}
            Some(other) => {
                return Err(bad(format!("a {other:?} image: only PGM and PNG are read")));
            }
            None => return Err(bad("not a PGM or PNG image".into())),
        }
        let (w, h) = probe.into_dimensions().map_err(|e| bad(e.to_string()))?;
        if w == 0 || h == 0 || u64::from(w) * u64::from(h) > MAX_MAP_CELLS {
            return Err(WorldError::MapTooLarge {
                path: path.to_owned(),
                width: u64::from(w),
                height: u64::from(h),
                max_cells: MAX_MAP_CELLS,
            });
        }
        let img = reader()?.decode().map_err(|e| bad(e.to_string()))?;
        let (w, h) = (w as usize, h as usize);
        let mut cells = vec![UNKNOWN; w * h];
        let trinary = meta.mode == MapMode::Trinary;
        // Channels: grey counts three times (ImageMagick's R = G = B); alpha joins the average
        // in trinary mode and makes a pixel unknown in scale mode unless it is opaque.
        let mut fill = |get: &dyn Fn(usize, usize) -> ([f64; 3], Option<f64>), max: f64| {
            for y in 0..h {
                let row = (h - 1 - y) * w;
                for x in 0..w {
                    let (rgb, alpha) = get(x, y);
                    let mut sum = rgb[0] + rgb[1] + rgb[2];
                    let mut n = 3.0;
                    if let (true, Some(a)) = (trinary, alpha) {
                        sum += a;
                        n = 4.0;
                    }
                    let opaque = alpha.is_none_or(|a| a == max);
                    cells[row + x] = meta.value(sum, n, max, opaque);
                }
            }
        };
        // 8-bit images as a Q16 ImageMagick sees them: each value times 257.
        let q8 = |v: u8| f64::from(v) * 257.0;
        let q16 = |v: u16| f64::from(v);
        const MAX: f64 = 65535.0;
        use image::DynamicImage as D;
        match &img {
            D::ImageLuma8(b) => {
                // One table for the 256 grey values: the same arithmetic, once per value.
                let table: Vec<i8> =
                    (0..=255u8).map(|g| meta.value(3.0 * q8(g), 3.0, MAX, true)).collect();
                for (y, src) in b.as_raw().chunks_exact(w).enumerate() {
                    let row = (h - 1 - y) * w;
                    for (dst, g) in cells[row..row + w].iter_mut().zip(src) {
                        *dst = table[usize::from(*g)];
                    }
                }
            }
            D::ImageLumaA8(b) => fill(
                &|x, y| {
                    let p = b.get_pixel(x as u32, y as u32).0;
                    ([q8(p[0]); 3], Some(q8(p[1])))
                },
                MAX,
            ),
            D::ImageRgb8(b) => fill(
                &|x, y| {
                    let p = b.get_pixel(x as u32, y as u32).0;
                    ([q8(p[0]), q8(p[1]), q8(p[2])], None)
                },
                MAX,
            ),
            D::ImageRgba8(b) => fill(
                &|x, y| {
                    let p = b.get_pixel(x as u32, y as u32).0;
                    ([q8(p[0]), q8(p[1]), q8(p[2])], Some(q8(p[3])))
                },
                MAX,
            ),
            D::ImageLuma16(b) => fill(
                &|x, y| {
                    let p = b.get_pixel(x as u32, y as u32).0;
                    ([q16(p[0]); 3], None)
                },
                MAX,
            ),
            D::ImageLumaA16(b) => fill(
                &|x, y| {
                    let p = b.get_pixel(x as u32, y as u32).0;
                    ([q16(p[0]); 3], Some(q16(p[1])))
                },
                MAX,
            ),
            D::ImageRgb16(b) => fill(
                &|x, y| {
                    let p = b.get_pixel(x as u32, y as u32).0;
                    ([q16(p[0]), q16(p[1]), q16(p[2])], None)
                },
                MAX,
            ),
            D::ImageRgba16(b) => fill(
                &|x, y| {
                    let p = b.get_pixel(x as u32, y as u32).0;
                    ([q16(p[0]), q16(p[1]), q16(p[2])], Some(q16(p[3])))
                },
                MAX,
            ),
            other => return Err(bad(format!("unsupported pixel type {:?}", other.color()))),
        }
        let g = OccupancyGrid {
            width: w,
            height: h,
            resolution: meta.resolution,
            origin: [meta.origin[0], meta.origin[1]],
            cells,
        };
        g.extent_checked().map_err(|e| bad(e.to_string()))?;
        Ok(g)
    }

    /// Cells along x.
    #[must_use]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Cells along y.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// Metres per cell.
    #[must_use]
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// The lower-left corner of cell (0, 0).
    #[must_use]
    pub fn origin(&self) -> [f64; 2] {
        self.origin
    }

    /// The occupancy values, row-major, row 0 at the bottom.
    #[must_use]
    pub fn cells(&self) -> &[i8] {
        &self.cells
    }

    /// The value of cell `(ix, iy)`, or `None` outside the grid.
    #[must_use]
    pub fn value(&self, ix: usize, iy: usize) -> Option<i8> {
        (ix < self.width && iy < self.height).then(|| self.cells[iy * self.width + ix])
    }

    /// The cell holding the point, or `None` outside the grid.
    #[must_use]
    pub fn cell_at(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let fx = ((p[0] - self.origin[0]) / self.resolution).floor();
        let fy = ((p[1] - self.origin[1]) / self.resolution).floor();
        (fx >= 0.0 && fy >= 0.0 && fx < self.width as f64 && fy < self.height as f64)
            .then_some((fx as usize, fy as usize))
    }

    /// The grid's rectangle.
    #[must_use]
    pub fn extent(&self) -> Bounds {
        let [ox, oy] = self.origin;
        Bounds {
            xmin: ox,
            xmax: ox + self.width as f64 * self.resolution,
            ymin: oy,
            ymax: oy + self.height as f64 * self.resolution,
        }
    }

    fn extent_checked(&self) -> Result<Bounds, WorldError> {
        let b = self.extent();
        b.validate("map extent")?;
        Ok(b)
    }

    /// Corner `(ix, iy)` of the cell lattice in world coordinates.
    #[inline]
    pub(crate) fn corner(&self, ix: u32, iy: u32) -> DVec2 {
        DVec2::new(
            self.origin[0] + f64::from(ix) * self.resolution,
            self.origin[1] + f64::from(iy) * self.resolution,
        )
    }
}

/// A map in a workspace: the grid, where it came from, how unknown cells count, and what the
/// checker and the point cloud use (computed once when the map is made).
#[derive(Debug, Clone)]
pub struct GridMap {
    file: Option<String>,
    resolved: Option<PathBuf>,
    unknown: UnknownCells,
    grid: OccupancyGrid,
    /// Blocked cells merged into rectangles `[x0, y0, x1, y1)` of cell indices: row runs,
    /// stacked while the next row has a run with the same ends.
    rects: Vec<[u32; 4]>,
    /// The blocked region's boundary as maximal axis-aligned runs `[x0, y0, x1, y1]` of
    /// lattice corners.
    boundary: Vec<[u32; 4]>,
}

impl PartialEq for GridMap {
    /// Same file as written, same setting, same cells (the resolved path is not compared).
    fn eq(&self, o: &GridMap) -> bool {
        self.file == o.file && self.unknown == o.unknown && self.grid == o.grid
    }
}

impl GridMap {
    /// Loads a `map_server` YAML file. `file` is the path as the workspace names it (kept for
    /// writing the workspace back); `resolved` is where it is read from.
    pub fn load(file: &str, resolved: &Path, unknown: UnknownCells) -> Result<GridMap, WorldError> {
        let (grid, _) = OccupancyGrid::load_ros(resolved)?;
        let mut m = GridMap::from_grid(grid, unknown);
        m.file = Some(file.to_owned());
        m.resolved = Some(resolved.to_owned());
        Ok(m)
    }

    /// A map from a grid in memory (it has no file, so a workspace holding it cannot be
    /// written as JSON and read back).
    #[must_use]
    pub fn from_grid(grid: OccupancyGrid, unknown: UnknownCells) -> GridMap {
        let blocked: Vec<bool> = grid
            .cells
            .iter()
            .map(|&v| v == OCCUPIED || (v == UNKNOWN && unknown == UnknownCells::Occupied))
            .collect();
        let rects = merge_rectangles(&blocked, grid.width, grid.height);
        let boundary = boundary_runs(&blocked, grid.width, grid.height);
        GridMap { file: None, resolved: None, unknown, grid, rects, boundary }
    }

    /// The file as the workspace names it, if the map came from one.
    #[must_use]
    pub fn file(&self) -> Option<&str> {
        self.file.as_deref()
    }

    /// Where the map was read from.
    #[must_use]
    pub fn resolved_path(&self) -> Option<&Path> {
        self.resolved.as_deref()
    }

    /// How unknown cells count.
    #[must_use]
    pub fn unknown(&self) -> UnknownCells {
        self.unknown
    }

    /// The grid.
    #[must_use]
    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    /// Whether cell `(ix, iy)` blocks the car (occupied, or unknown when unknown cells
    /// count as occupied); `false` outside the grid.
    #[must_use]
    pub fn blocked(&self, ix: usize, iy: usize) -> bool {
        match self.grid.value(ix, iy) {
            Some(OCCUPIED) => true,
            Some(UNKNOWN) => self.unknown == UnknownCells::Occupied,
            _ => false,
        }
    }

    /// How many rectangles the blocked cells were merged into.
    #[must_use]
    pub fn rectangle_count(&self) -> usize {
        self.rects.len()
    }

    /// The blocked cells as closed world rectangles `(min, max)`.
    pub(crate) fn rectangles(&self) -> impl Iterator<Item = (DVec2, DVec2)> + '_ {
        self.rects.iter().map(|r| (self.grid.corner(r[0], r[1]), self.grid.corner(r[2], r[3])))
    }

    /// The blocked region's boundary as world segments.
    pub(crate) fn boundary(&self) -> impl Iterator<Item = (DVec2, DVec2)> + '_ {
        self.boundary.iter().map(|r| (self.grid.corner(r[0], r[1]), self.grid.corner(r[2], r[3])))
    }

    /// The bounding box `[xmin, xmax, ymin, ymax]` of the blocked cells (the grid's extent
    /// when none is blocked).
    #[must_use]
    pub fn blocked_extent(&self) -> [f64; 4] {
        let mut e = [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY];
        for (a, b) in self.rectangles() {
            e = [e[0].min(a.x), e[1].max(b.x), e[2].min(a.y), e[3].max(b.y)];
        }
        if self.rects.is_empty() {
            let b = self.grid.extent();
            e = [b.xmin, b.xmax, b.ymin, b.ymax];
        }
        e
    }
}

/// Row runs of blocked cells, each stacked onto the run above it while the ends match.
fn merge_rectangles(blocked: &[bool], w: usize, h: usize) -> Vec<[u32; 4]> {
    let mut rects: Vec<[u32; 4]> = Vec::new();
    // Runs of the previous row (x0, x1, rectangle), in x order.
    let mut active: Vec<(u32, u32, usize)> = Vec::new();
    let mut next: Vec<(u32, u32, usize)> = Vec::new();
    for (y, row) in blocked.chunks_exact(w).take(h).enumerate() {
        next.clear();
        let mut a = 0;
        let mut x = 0;
        while x < w {
            if !row[x] {
                x += 1;
                continue;
            }
            let x0 = x;
            while x < w && row[x] {
                x += 1;
            }
            let (x0, x1) = (x0 as u32, x as u32);
            while a < active.len() && active[a].0 < x0 {
                a += 1;
            }
            match active.get(a) {
                Some(&(ax0, ax1, r)) if ax0 == x0 && ax1 == x1 => {
                    rects[r][3] = y as u32 + 1;
                    next.push((x0, x1, r));
                    a += 1;
                }
                _ => {
                    rects.push([x0, y as u32, x1, y as u32 + 1]);
                    next.push((x0, x1, rects.len() - 1));
                }
            }
        }
        std::mem::swap(&mut active, &mut next);
    }
    rects
}

/// The edges between blocked and unblocked cells (outside the grid is unblocked), joined
/// into maximal runs along each lattice line.
fn boundary_runs(blocked: &[bool], w: usize, h: usize) -> Vec<[u32; 4]> {
    let at = |x: usize, y: usize| blocked[y * w + x];
    let mut out = Vec::new();
    // Horizontal lattice lines y = 0..=h, between rows y - 1 and y.
    for y in 0..=h {
        let mut start: Option<usize> = None;
        for x in 0..=w {
            let edge = x < w && {
                let below = y > 0 && at(x, y - 1);
                let above = y < h && at(x, y);
                below != above
            };
            match (edge, start) {
                (true, None) => start = Some(x),
                (false, Some(s)) => {
                    out.push([s as u32, y as u32, x as u32, y as u32]);
                    start = None;
                }
                _ => {}
            }
        }
    }
    // Vertical lattice lines x = 0..=w, between columns x - 1 and x, scanned row by row.
    let mut open: Vec<Option<u32>> = vec![None; w + 1];
    for y in 0..=h {
        for (x, slot) in open.iter_mut().enumerate() {
            let edge = y < h && {
                let left = x > 0 && at(x - 1, y);
                let right = x < w && at(x, y);
                left != right
            };
            match (edge, *slot) {
                (true, None) => *slot = Some(y as u32),
                (false, Some(s)) => {
                    out.push([x as u32, s, x as u32, y as u32]);
                    *slot = None;
                }
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn rectangles_cover_exactly_the_blocked_cells() {
        let (w, h) = (7, 5);
        let pattern = [
            "##..###", //
            "##..#..", //
            "...##..", //
            "#######", //
            "#.....#", //
        ];
        // Row 0 of the grid is the bottom line of the picture.
        let blocked: Vec<bool> =
            pattern.iter().rev().flat_map(|r| r.chars().map(|c| c == '#')).collect();
        let rects = merge_rectangles(&blocked, w, h);
        let mut cover = vec![0u8; w * h];
        for r in &rects {
            for y in r[1]..r[3] {
                for x in r[0]..r[2] {
                    cover[y as usize * w + x as usize] += 1;
                }
            }
        }
        for i in 0..w * h {
            assert_eq!(cover[i], u8::from(blocked[i]), "cell {i}");
        }
        let runs = boundary_runs(&blocked, w, h);
        let total: u32 = runs.iter().map(|r| (r[2] - r[0]) + (r[3] - r[1])).sum();
        // Perimeter by counting cell sides that face an unblocked neighbour or the outside.
        let mut sides = 0;
        for y in 0..h {
            for x in 0..w {
                if blocked[y * w + x] {
                    let nb = |dx: i64, dy: i64| {
                        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                        nx >= 0
                            && ny >= 0
                            && nx < w as i64
                            && ny < h as i64
                            && blocked[ny as usize * w + nx as usize]
                    };
                    sides += [(1, 0), (-1, 0), (0, 1), (0, -1)]
                        .iter()
                        .filter(|(dx, dy)| !nb(*dx, *dy))
                        .count();
                }
            }
        }
        assert_eq!(total as usize, sides);
    }
}
