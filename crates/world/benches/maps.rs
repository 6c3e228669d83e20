//! Occupancy-grid maps and non-convex polygons: loading a 2,000 × 2,000 map at 5 cm (YAML +
//! PGM to a ready checker), pose and arc checks on it, and pose and arc checks among
//! non-convex polygons.
//!
//! Run: `cargo bench -p world --bench maps`. Wall-clock times: on a shared, loaded machine
//! they include time spent waiting for a core.

use criterion::{Criterion, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rs_curves::Pose;
use std::f64::consts::PI;
use std::hint::black_box;
use std::path::PathBuf;
use world::{Bounds, CollisionChecker, Footprint, Obstacle, Workspace};

const N: usize = 2000;
const RES: f64 = 0.05;

/// A 100 m × 100 m warehouse at 5 cm: outer walls, 12 rows of shelving with aisles, 400
/// random pallets, diagonal walls (staircases of cells), sensor specks, and an unknown band.
fn write_map() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("world-bench-map");
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let mut px = vec![254u8; N * N];
    let mut set = |x: usize, y: usize, v: u8| {
        if x < N && y < N {
            px[(N - 1 - y) * N + x] = v;
        }
    };
    let fill =
        |x0: f64, y0: f64, x1: f64, y1: f64, v: u8, set: &mut dyn FnMut(usize, usize, u8)| {
            for y in (y0 / RES) as usize..(y1 / RES) as usize {
                for x in (x0 / RES) as usize..(x1 / RES) as usize {
                    set(x, y, v);
                }
            }
        };
    for (x0, y0, x1, y1) in [
        (0.0, 0.0, 100.0, 0.3),
        (0.0, 99.7, 100.0, 100.0),
        (0.0, 0.0, 0.3, 100.0),
        (99.7, 0.0, 100.0, 100.0),
    ] {
        fill(x0, y0, x1, y1, 0, &mut set);
    }
    for row in 0..12 {
        let y = 8.0 + 7.0 * f64::from(row);
        for seg in 0..4 {
            let x = 5.0 + 23.0 * f64::from(seg);
            fill(x, y, x + 19.0, y + 1.2, 0, &mut set);
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..400 {
        let (x, y) = (rng.random_range(1.0..98.0), rng.random_range(1.0..98.0));
        let (w, h) = (rng.random_range(0.3..1.5), rng.random_range(0.3..1.5));
        fill(x, y, x + w, y + h, 0, &mut set);
    }
    for k in 0..600 {
        // Two diagonal walls, 3 cells thick.
        for t in 0..3 {
            set(200 + k + t, 1200 + k, 0);
            set(1800 - k + t, 300 + k, 0);
        }
    }
    for _ in 0..3000 {
        let (x, y) = (rng.random_range(0..N), rng.random_range(0..N));
        set(x, y, 0);
    }
    fill(80.0, 2.0, 99.0, 5.0, 205, &mut set);
    let mut bytes =
        format!("P5\n# CREATOR: map_saver.cpp {RES:.3} m/pix\n{N} {N}\n255\n").into_bytes();
    bytes.extend_from_slice(&px);
    std::fs::write(dir.join("warehouse.pgm"), bytes).unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(
        dir.join("warehouse.yaml"),
        "image: warehouse.pgm\nresolution: 0.050000\norigin: [0.000000, 0.000000, 0.000000]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n\n",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let ws = dir.join("warehouse.json");
    std::fs::write(&ws, r#"{"name": "warehouse", "map": "warehouse.yaml"}"#)
        .unwrap_or_else(|e| panic!("{e}"));
    ws
}

fn footprints() -> [(&'static str, Footprint); 3] {
    [
        ("point", Footprint::Point),
        ("disc", Footprint::Disc { radius: 0.3 }),
        ("rect", Footprint::Rectangle { length: 0.8, width: 0.4, ref_to_center: 0.2 }),
    ]
}

fn grid(c: &mut Criterion) {
    let path = write_map();
    let mut g = c.benchmark_group("grid_2000x2000");
    g.sample_size(10);
    g.bench_function("load_yaml_pgm", |b| {
        b.iter(|| black_box(Workspace::load(&path).unwrap_or_else(|e| panic!("{e}"))))
    });
    let ws = Workspace::load(&path).unwrap_or_else(|e| panic!("{e}"));
    g.bench_function("checker_new", |b| {
        b.iter(|| black_box(CollisionChecker::new(&ws, 1.0).unwrap_or_else(|e| panic!("{e}"))))
    });
    g.bench_function("load_and_checker_new", |b| {
        b.iter(|| {
            let ws = Workspace::load(&path).unwrap_or_else(|e| panic!("{e}"));
            black_box(CollisionChecker::new(&ws, 1.0).unwrap_or_else(|e| panic!("{e}")))
        })
    });
    g.finish();
    if let Some(m) = ws.map() {
        eprintln!("grid_2000x2000: {} rectangles", m.rectangle_count());
    }
    bench_checks(c, "grid_2000x2000", &ws);
}

fn bench_checks(c: &mut Criterion, name: &str, ws: &Workspace) {
    let b = ws.bounds;
    let mut g = c.benchmark_group(format!("{name}_queries"));
    for (fname, fp) in footprints() {
        let ws = Workspace { robot: fp, ..ws.clone() };
        let checker = CollisionChecker::new(&ws, 1.0).unwrap_or_else(|e| panic!("{e}"));
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let poses: Vec<Pose> = (0..1024)
            .map(|_| {
                Pose::new(
                    rng.random_range(b.xmin..b.xmax),
                    rng.random_range(b.ymin..b.ymax),
                    rng.random_range(-PI..PI),
                )
            })
            .collect();
        let mut i = 0;
        g.bench_function(format!("pose_{fname}"), |bch| {
            bch.iter(|| {
                i = (i + 1) & 1023;
                black_box(checker.pose_free(black_box(&poses[i])))
            })
        });
        // Arcs of up to 2 m from free poses, half of them left or right turns at ρ = 1.
        let arcs: Vec<(Pose, f64, f64)> = (0..1024)
            .map(|_| {
                let p = checker.sample_free(&mut rng, 100_000).unwrap_or(Pose::new(5.0, 5.0, 0.0));
                let k = [0.0, 1.0, -1.0, 0.0][rng.random_range(0..4)];
                (p, k, rng.random_range(-2.0..2.0))
            })
            .collect();
        let free = arcs.iter().filter(|(p, k, s)| checker.arc_free(p, *k, *s)).count();
        eprintln!("{name}/{fname}: {free} of {} arcs free", arcs.len());
        let mut i = 0;
        g.bench_function(format!("arc_{fname}"), |bch| {
            bch.iter(|| {
                i = (i + 1) & 1023;
                let (p, k, s) = &arcs[i];
                black_box(checker.arc_free(p, *k, *s))
            })
        });
    }
    g.finish();
}

/// Twelve non-convex polygons (combs and stars of 10–24 vertices) on the 10 m square.
fn polygons(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut obstacles = Vec::new();
    for k in 0..12 {
        let (cx, cy) = (1.5 + 2.4 * f64::from(k % 4), 1.5 + 3.3 * f64::from(k / 4));
        let n = rng.random_range(10..25);
        let points: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let a = f64::from(i) / f64::from(n) * std::f64::consts::TAU;
                let r = if i % 2 == 0 {
                    rng.random_range(0.7..1.0)
                } else {
                    rng.random_range(0.2..0.5)
                };
                [cx + r * a.cos(), cy + r * a.sin()]
            })
            .collect();
        obstacles.push(Obstacle::Polygon { points });
    }
    let ws = Workspace {
        name: "stars".into(),
        bounds: Bounds::default(),
        obstacles,
        robot: Footprint::Point,
    };
    bench_checks(c, "nonconvex_12", &ws);
}

criterion_group!(benches, grid, polygons);
criterion_main!(benches);
