//! Every row of `shared/reference/reeds_shepp.csv` must match its optimal length.

use std::path::PathBuf;

use rs_curves::{Pose, ReedsShepp};

/// Where the reference table is: `$C2G_REFERENCE_DIR/reeds_shepp.csv`, or `shared/` beside
/// the repository (where CI puts it).
fn reference_csv() -> PathBuf {
    match std::env::var_os("C2G_REFERENCE_DIR") {
        Some(dir) => PathBuf::from(dir).join("reeds_shepp.csv"),
        None => PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/reference/reeds_shepp.csv"
        )),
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
            "the reference table {} cannot be read ({e}); put shared/ beside the repository \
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

#[test]
fn every_reference_row_has_the_optimal_length_and_reaches_its_goal() {
    let rows = load();
    assert!(rows.len() > 8000, "the reference table should hold 8,048 rows, got {}", rows.len());
    let mut worst = (0.0f64, 0usize);
    let mut worst_end = 0.0f64;
    let mut failures = Vec::new();
    let mut shorter = Vec::new();
    for r in &rows {
        let rs = ReedsShepp::new(r.rho).unwrap();
        let d = rs.distance(&r.a, &r.b).unwrap();
        let p = rs.shortest_path(&r.a, &r.b).unwrap();
        let err = (d - r.length).abs();
        let tol = 1e-9 * r.length.max(1.0);
        let end = p.end(&r.a);
        let scale = r.rho.max(p.length()).max(1.0);
        let pos = end.distance(&r.b) / scale;
        let head = rs_curves::normalize_angle(end.theta - r.b.theta).abs();
        let reaches = pos <= 1e-9 && head <= 1e-9;
        if d < r.length - tol && reaches && p.length() == d {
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
        if err > tol || p.length() != d {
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
    // Known: line 5749 (sh_202.csv), 1.3e-6 shorter. More would point at a solver bug.
    assert!(
        shorter.len() <= 1,
        "unexpectedly many rows beat the reference:\n{}",
        shorter.join("\n")
    );
    assert!(failures.is_empty(), "{} rows fail:\n{}", failures.len(), failures.join("\n"));
}
