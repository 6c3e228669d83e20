//! Every row of the reference table (`tests/data/reeds_shepp.csv`, a copy of
//! `shared/reference/`) must match its optimal length.

use std::path::PathBuf;

use rs_curves::{Pose, ReedsShepp};

/// Where the reference table is: `$C2G_REFERENCE_DIR/reeds_shepp.csv`, else the copy in
/// `tests/data/` (so that a fresh clone anywhere runs this test).
fn reference_csv() -> PathBuf {
    match std::env::var_os("C2G_REFERENCE_DIR") {
        Some(dir) => PathBuf::from(dir).join("reeds_shepp.csv"),
        None => PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/reeds_shepp.csv")),
    }
}

/// One row: start, goal, radius, reference length, and the source family.
struct Row {
    line: usize,
    a: Pose,
    b: Pose,
    rho: f64,
    length: f64,
    family: String,
}

fn load() -> Vec<Row> {
    let path = reference_csv();
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "the reference table {} cannot be read ({e}); restore tests/data/ \
             or set C2G_REFERENCE_DIR to the folder holding reeds_shepp.csv",
            path.display()
        )
    });
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        assert!(f.len() >= 8, "line {}: expected at least 8 fields: {line}", i + 1);
        let v: Vec<f64> = f[..8]
            .iter()
            .map(|s| s.trim().parse().unwrap_or_else(|e| panic!("line {}: {e}: {line}", i + 1)))
            .collect();
        rows.push(Row {
            line: i + 1,
            a: Pose { x: v[0], y: v[1], theta: v[2] },
            b: Pose { x: v[3], y: v[4], theta: v[5] },
            rho: v[6],
            length: v[7],
            family: f.get(8).unwrap_or(&"").to_string(),
        });
    }
    rows
}

/// Rows where the table itself is off by more than the tolerance, with the length of the
/// same optimal word evaluated independently in 50-digit arithmetic (mpmath) from the
/// row's f64 inputs. The goal of line 4036 is a lateral offset of 1e-12 m at ρ = 2.5; the
/// peers computed `acos` of a value within 1e-13 of 1 and lost four digits.
const INDEPENDENTLY_CHECKED: [(usize, f64); 1] = [(4036, 4.471_935_035_925_405e-6)];

#[test]
fn every_reference_row_has_the_optimal_length_and_reaches_its_goal() {
    let rows = load();
    assert!(rows.len() > 8000, "the reference table should hold 8,048 rows, got {}", rows.len());
    let mut worst = (0.0f64, 0usize);
    let mut worst_end = 0.0f64;
    let mut failures = Vec::new();
    let mut shorter = Vec::new();
    let mut overridden = Vec::new();
    for r in &rows {
        let rs = ReedsShepp::new(r.rho).unwrap();
        let d = rs.distance(&r.a, &r.b).unwrap();
        let p = rs.shortest_path(&r.a, &r.b).unwrap();
        let checked = INDEPENDENTLY_CHECKED.iter().find(|(line, _)| *line == r.line);
        let expected = checked.map_or(r.length, |&(_, len)| len);
        if checked.is_some() {
            overridden.push(format!(
                "line {} ({}): {d}, independent value {expected}, table {}",
                r.line, r.family, r.length
            ));
        }
        let err = (d - expected).abs();
        let tol = 1e-9 * expected.max(1.0);
        let end = p.end(&r.a);
        let scale = r.rho.max(p.length()).max(1.0);
        let pos = end.distance(&r.b) / scale;
        let head = rs_curves::normalize_angle(end.theta - r.b.theta).abs();
        let reaches = pos <= 1e-9 && head <= 1e-9;
        let same = (p.length() - d).abs() <= 1e-12 * (r.rho + d);
        if d < expected - tol && reaches && same {
            // A verified path shorter than the table: the table is wrong here, not the solver.
            shorter.push(format!(
                "line {} ({}): {d} ({p}) < reference {}",
                r.line, r.family, r.length
            ));
            continue;
        }
        if err / r.length.max(1.0) > worst.0 {
            worst = (err / r.length.max(1.0), r.line);
        }
        if err > tol || !same {
            failures.push(format!(
                "line {} ({}): distance {d}, path {} ({p}), reference {}",
                r.line,
                r.family,
                p.length(),
                r.length
            ));
        }
        worst_end = worst_end.max(pos).max(head);
        if !reaches {
            failures.push(format!(
                "line {} ({}): path {p} ends at {end:?}, goal {:?}",
                r.line, r.family, r.b
            ));
        }
    }
    println!(
        "reference rows checked: {} ({} compared), max |length - reference| / max(1, reference) \
         = {:.3e} (line {}), max end-pose error / max(1, rho, length) = {worst_end:.3e}",
        rows.len(),
        rows.len() - shorter.len(),
        worst.0,
        worst.1
    );
    println!(
        "rows where a verified path is shorter than the reference (table defects): {}",
        shorter.len()
    );
    for s in &shorter {
        println!("  {s}");
    }
    println!(
        "rows compared with an independent evaluation instead of the table: {}",
        overridden.len()
    );
    for s in &overridden {
        println!("  {s}");
    }
    assert_eq!(overridden.len(), INDEPENDENTLY_CHECKED.len(), "a listed row is missing");
    // Known: line 5749 (sh_202.csv), 1.3e-6 shorter. A 50-digit evaluation of the C|C C
    // formula from the row's f64 inputs gives exact paths of 0.501501950910649 (R- L- R-) and
    // 0.501501950910701 (L- R- L-, ours, whose first arc of -2.1e-13 is cleaned to zero),
    // against 0.5015032195237881 in the table. More such rows would point at a solver bug.
    assert!(
        shorter.len() <= 1,
        "unexpectedly many rows beat the reference:\n{}",
        shorter.join("\n")
    );
    assert!(failures.is_empty(), "{} rows fail:\n{}", failures.len(), failures.join("\n"));
}

/// The batched query on every reference row (the rows of each radius in one batch, in table
/// order) gives bit-for-bit the lengths of the per-pair query.
#[test]
fn batched_distances_are_bit_identical_on_every_reference_row() {
    let rows = load();
    let mut radii: Vec<f64> = rows.iter().map(|r| r.rho).collect();
    radii.sort_by(f64::total_cmp);
    radii.dedup();
    let mut compared = 0;
    for rho in radii {
        let rs = ReedsShepp::new(rho).unwrap();
        let group: Vec<&Row> = rows.iter().filter(|r| r.rho.to_bits() == rho.to_bits()).collect();
        let pairs: Vec<(Pose, Pose)> = group.iter().map(|r| (r.a, r.b)).collect();
        let mut out = vec![0.0; pairs.len()];
        rs.distances(&pairs, &mut out).unwrap();
        for (r, d) in group.iter().zip(&out) {
            let one = rs.distance(&r.a, &r.b).unwrap();
            assert_eq!(d.to_bits(), one.to_bits(), "line {}: batched {d}, single {one}", r.line);
            compared += 1;
        }
    }
    assert_eq!(compared, rows.len());
}
