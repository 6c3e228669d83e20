//! Draws the example parking lot as a ROS `map_server` map and writes its planning problems:
//! `docs/examples/parking_lot.{pgm,yaml}`, `parking_entrance_to_bay.json` and
//! `parking_bay_to_bay.json`.
//!
//! Run: `cargo run -p world --example parking_lot [OUT_DIR]` (default `docs/examples`). The
//! drawing is fixed (no randomness), so the files are the same bytes every time.
//!
//! The lot is 40 m × 30 m at 10 cm per cell: a 0.3 m curb all round with a 6 m entrance on
//! the west side, three rows of eleven 2.5 m × 5 m bays (one along the south curb, a double
//! row in the middle split by a 0.4 m island curb, with planters at both ends) and 7 m
//! aisles. Parked cars (4.4 m × 1.8 m) fill most bays. The car: 4.5 m × 1.8 m, reference
//! point on the rear axle 1.0 m ahead of the rear bumper, ρ = 5 m.

use std::path::{Path, PathBuf};

const RES: f64 = 0.1;
const W: usize = 400;
const H: usize = 300;
const FREE: u8 = 254;
const OCC: u8 = 0;

const BAY_W: f64 = 2.5;
const BAY_D: f64 = 5.0;
const BAYS: usize = 11;
const X0: f64 = 6.3;
/// The rows' lower edges: south row, middle row B (faces south), middle row C (faces north).
const ROW_A: f64 = 0.3;
const ROW_B: f64 = 12.3;
const ROW_C: f64 = 17.7;
/// Empty bays per row.
const EMPTY_A: [usize; 2] = [3, 7];
const EMPTY_B: [usize; 3] = [2, 5, 8];
const EMPTY_C: [usize; 2] = [4, 9];

struct Canvas(Vec<u8>);

impl Canvas {
    /// Fills the cells whose centres lie in `[x0, x1] × [y0, y1]` (metres).
    fn fill(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        for iy in 0..H {
            let y = (iy as f64 + 0.5) * RES;
            if y < y0 || y > y1 {
                continue;
            }
            for ix in 0..W {
                let x = (ix as f64 + 0.5) * RES;
                if x >= x0 && x <= x1 {
                    // Image rows run top down.
                    self.0[(H - 1 - iy) * W + ix] = OCC;
                }
            }
        }
    }

    /// A parked car in bay `i` of the row starting at `y_row`, centred in the bay.
    fn car(&mut self, i: usize, y_row: f64) {
        let cx = X0 + (i as f64 + 0.5) * BAY_W;
        let cy = y_row + 0.5 * BAY_D;
        self.fill(cx - 0.9, cy - 2.2, cx + 0.9, cy + 2.2);
    }
}

fn draw() -> Vec<u8> {
    let mut c = Canvas(vec![FREE; W * H]);
    let (w, h) = (W as f64 * RES, H as f64 * RES);
    // Curbs, with the entrance in the west curb between y = 5.8 and 11.8.
    c.fill(0.0, 0.0, w, 0.3);
    c.fill(0.0, h - 0.3, w, h);
    c.fill(w - 0.3, 0.0, w, h);
    c.fill(0.0, 0.0, 0.3, 5.8);
    c.fill(0.0, 11.8, 0.3, h);
    // The middle double row: island curb and planters at both ends.
    let x_end = X0 + BAYS as f64 * BAY_W;
    c.fill(X0, ROW_B + BAY_D, x_end, ROW_C);
    c.fill(X0 - 1.0, ROW_B, X0, ROW_C + BAY_D);
    c.fill(x_end, ROW_B, x_end + 1.0, ROW_C + BAY_D);
    for i in 0..BAYS {
        if !EMPTY_A.contains(&i) {
            c.car(i, ROW_A);
        }
        if !EMPTY_B.contains(&i) {
            c.car(i, ROW_B);
        }
        if !EMPTY_C.contains(&i) {
            c.car(i, ROW_C);
        }
    }
    c.0
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename.
fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}

fn problem(name: &str, start: [f64; 3], goal: [f64; 3]) -> String {
    format!(
        r#"{{
  "name": "{name}",
  "workspace": {{
    "name": "parking_lot",
    "map": "parking_lot.yaml",
    "robot": {{"type": "rectangle", "length": 4.5, "width": 1.8, "ref_to_center": 1.25}}
  }},
  "start": [{}, {}, {}],
  "goal": [{}, {}, {}],
  "rho": 5.0
}}
"#,
        start[0], start[1], start[2], goal[0], goal[1], goal[2]
    )
}

fn main() -> std::io::Result<()> {
    let out = std::env::args().nth(1).map_or_else(
        || PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/examples")),
        PathBuf::from,
    );
    std::fs::create_dir_all(&out)?;
    let mut pgm = format!("P5\n# CREATOR: c2g parking_lot example {RES:.3} m/pix\n{W} {H}\n255\n")
        .into_bytes();
    pgm.extend_from_slice(&draw());
    write_atomic(&out.join("parking_lot.pgm"), &pgm)?;
    write_atomic(
        &out.join("parking_lot.yaml"),
        b"image: parking_lot.pgm\nresolution: 0.100000\norigin: [0.000000, 0.000000, 0.000000]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n",
    )?;
    let half_pi = std::f64::consts::FRAC_PI_2;
    // Bay centres along x; a car parked nose-in has its rear axle 1.3 m into the bay.
    let bay_x = |i: usize| X0 + (i as f64 + 0.5) * BAY_W;
    // From the entrance, heading east, into empty bay 5 of row B (nose first, north).
    write_atomic(
        &out.join("parking_entrance_to_bay.json"),
        problem("parking_entrance_to_bay", [2.0, 8.8, 0.0], [bay_x(5), ROW_B + 1.3, half_pi])
            .as_bytes(),
    )?;
    // Out of empty bay 3 of the south row (parked nose-in, facing south) into bay 4 of row C
    // (nose first, south).
    write_atomic(
        &out.join("parking_bay_to_bay.json"),
        problem(
            "parking_bay_to_bay",
            [bay_x(3), ROW_A + BAY_D - 1.3, -half_pi],
            [bay_x(4), ROW_C + BAY_D - 1.3, -half_pi],
        )
        .as_bytes(),
    )?;
    println!("wrote the parking lot into {}", out.display());
    Ok(())
}
