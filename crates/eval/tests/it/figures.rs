//! Every figure type renders to a non-empty SVG and PNG.

use eval::*;

fn check(files: &FigureFiles) {
    for p in [&files.svg, &files.png] {
        let len = std::fs::metadata(p).unwrap().len();
        assert!(len > 1000, "{} is only {len} bytes", p.display());
    }
    let svg = std::fs::read_to_string(&files.svg).unwrap();
    assert!(svg.contains("<svg") && svg.contains("</svg>"));
}

fn boxes() -> Vec<Shape> {
    vec![
        Shape::Polygon(vec![[2.0, 2.0], [3.0, 2.0], [3.0, 6.0], [2.0, 6.0]]),
        Shape::Circle { center: [7.0, 7.0], radius: 1.0 },
    ]
}

#[test]
fn all_figure_kinds_render() {
    let tmp = crate::tmp("figs");
    let dir = tmp.0.clone();
    let n = 40;
    let panel = |gx: f64, gy: f64| HeatPanel {
        title: format!("goal ({gx}, {gy}, 0)"),
        bounds: [0.0, 10.0, 0.0, 10.0],
        nx: n,
        ny: n,
        values: (0..n * n)
            .map(|k| {
                let (i, j) = ((k % n) as f64 + 0.5, (k / n) as f64 + 0.5);
                let (x, y) = (i * 10.0 / n as f64, j * 10.0 / n as f64);
                if (2.0..3.0).contains(&x) && (2.0..6.0).contains(&y) {
                    f64::NAN
                } else {
                    (x - gx).hypot(y - gy)
                }
            })
            .collect(),
        shapes: boxes(),
        goal: Some([gx, gy, 0.0]),
    };
    let heat = HeatmapFigure {
        title: "cost-to-go at θ = 0".into(),
        panels: vec![panel(5.0, 5.0), panel(2.0, 8.0), panel(8.0, 3.0)],
        cols: 3,
        vmax: None,
    };
    check(&write_heatmaps(&heat, &dir, "heat").unwrap());

    let hist = HistogramFigure {
        title: "ratio c2g / Euclid".into(),
        x_label: "ratio".into(),
        edges: (0..=10).map(|k| 1.0 + 0.2 * f64::from(k)).collect(),
        series: vec![
            ("uniform".into(), vec![90.0, 30.0, 10.0, 5.0, 2.0, 1.0, 1.0, 0.0, 0.0, 0.0]),
            ("adaptive".into(), vec![30.0, 20.0, 15.0, 12.0, 10.0, 8.0, 6.0, 4.0, 3.0, 2.0]),
        ],
    };
    check(&write_histogram(&hist, &dir, "hist").unwrap());

    let path = |label: &str, bend: f64| DrawnPath {
        label: label.into(),
        poses: (0..=50)
            .map(|k| {
                let t = f64::from(k) / 50.0;
                [1.0 + 8.0 * t, 1.0 + 8.0 * t + bend * (t * std::f64::consts::PI).sin(), 0.8]
            })
            .collect(),
    };
    let traj = TrajectoryFigure {
        title: "trajectories".into(),
        panels: vec![TrajectoryPanel {
            title: "problem 0".into(),
            bounds: [0.0, 10.0, 0.0, 10.0],
            shapes: boxes(),
            footprint: vec![[-0.2, -0.2], [0.6, -0.2], [0.6, 0.2], [-0.2, 0.2]],
            start: [1.0, 1.0, 0.0],
            goal: [9.0, 9.0, 1.57],
            paths: vec![path("RRT", 2.0), path("RRT*", 0.5), path("c2g (adaptive)", 0.0)],
        }],
        cols: 1,
    };
    check(&write_trajectories(&traj, &dir, "traj").unwrap());
    // A 40 × 30 m site gets a panel about 4:3 wide, not a square that stretches it.
    let mut site = traj.clone();
    if let Some(p) = site.panels.first_mut() {
        p.bounds = [0.0, 40.0, 0.0, 30.0];
    }
    let files = write_trajectories(&site, &dir, "traj-site").unwrap();
    check(&files);
    let png = std::fs::read(&files.png).unwrap();
    let dim = |at: usize| u32::from_be_bytes([png[at], png[at + 1], png[at + 2], png[at + 3]]);
    let (square_w, site_w) = (380, dim(16));
    assert_eq!(site_w, 60 + (320.0_f64 * 4.0 / 3.0).round() as u32, "width {site_w}");
    assert!(site_w > square_w);

    for log_y in [false, true] {
        let bars = BarFigure {
            title: "time".into(),
            y_label: "seconds".into(),
            categories: vec!["free".into(), "five obstacles".into(), "cluttered".into()],
            series: vec![
                ("RRT".into(), vec![Some(0.5), Some(3.3), Some(2.0)]),
                ("c2g (adaptive)".into(), vec![Some(0.02), Some(0.029), None]),
                ("RRT*".into(), vec![Some(1.0), Some(11.4), Some(5.0)]),
            ],
            log_y,
        };
        check(&write_bars(&bars, &dir, &format!("bars-{log_y}")).unwrap());
    }
}
