// Temporary probe: a suite of problems with the lazy c2g search, the cost blended toward RS.
#![allow(missing_docs, clippy::unwrap_used)]
use planner::{CostToGo, NetworkCost, Planner, PlannerConfig, RsCost};
use rs_curves::{Pose, ReedsShepp};

struct Blend {
    net: NetworkCost,
    rs: ReedsShepp,
    goal: Pose,
    alpha: f64,
    scratch: Vec<f64>,
}
impl CostToGo for Blend {
    fn name(&self) -> &str {
        "blend"
    }
    fn rho(&self) -> Option<f64> {
        self.net.rho()
    }
    fn set_goal(&mut self, g: &Pose) {
        self.goal = *g;
        self.net.set_goal(g);
    }
    fn costs(&mut self, q: &[Pose], out: &mut [f64]) {
        self.net.costs(q, out);
        self.scratch.resize(q.len(), 0.0);
        self.rs.distances_to(q, &self.goal, &mut self.scratch).unwrap();
        for (o, r) in out.iter_mut().zip(&self.scratch) {
            *o = if self.alpha >= 10.0 {
                r.max(*o - (self.alpha - 10.0))
            } else if self.alpha > 1.5 {
                r.max(*o * (self.alpha - 1.0))
            } else {
                r + self.alpha * (*o - r)
            };
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let model = hof_net::Model::load(std::path::Path::new(&args[1])).unwrap();
    let weight: f64 = args.get(3).map_or(1.5, |s| s.parse().unwrap());
    let mut files: Vec<_> =
        std::fs::read_dir(&args[2]).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    let problems: Vec<world::Problem> = files
        .iter()
        .map(|f| world::Problem::from_json_str(&std::fs::read_to_string(f).unwrap()).unwrap())
        .collect();
    let reps: usize = std::env::var("REPS").map_or(5, |r| r.parse().unwrap());
    let refine: usize = std::env::var("REFINE").map_or(0, |r| r.parse().unwrap());
    let cfg = PlannerConfig {
        search_refine: refine,
        search_lazy_batch: std::env::var("BATCH").map_or(8, |b| b.parse().unwrap()),
        search_expansions: 5000,
        search_first: true,
        search_weight: weight,
        ..Default::default()
    };
    let mut rows = Vec::new();
    let alphas: Vec<f64> = std::env::var("ALPHAS")
        .unwrap_or("-1,1".into())
        .split(',')
        .map(|a| a.parse().unwrap())
        .collect();
    for alpha in alphas {
        let mut total = 0.0;
        let mut times = Vec::new();
        let mut evals = 0;
        for p in &problems {
            let checker = world::CollisionChecker::new(&p.workspace, p.rho).unwrap();
            let mut pl = Planner::new(cfg.clone(), p.rho).unwrap();
            let mut best = f64::INFINITY;
            let mut len = 0.0;
            if alpha < 0.0 {
                let mut c = RsCost::new(p.rho).unwrap();
                for _ in 0..reps {
                    let t = pl.plan(&checker, &mut c, &p.start, &p.goal).unwrap();
                    best = best.min(t.planning_time_s);
                    len = t.length();
                    evals += t.cost_evaluations;
                }
            } else {
                let net = NetworkCost::new(&model, &p.workspace, p.rho).unwrap();
                let mut c = Blend {
                    net,
                    rs: ReedsShepp::new(p.rho).unwrap(),
                    goal: p.goal,
                    alpha,
                    scratch: vec![],
                };
                for _ in 0..reps {
                    let t = pl.plan(&checker, &mut c, &p.start, &p.goal).unwrap();
                    best = best.min(t.planning_time_s);
                    len = t.length();
                    evals += t.cost_evaluations;
                }
            }
            total += len;
            if std::env::var("PER").is_ok() {
                eprintln!("{alpha} {} {len:.4}", p.name);
            }
            times.push(best);
        }
        times.sort_by(f64::total_cmp);
        let n = times.len();
        let median =
            if n % 2 == 1 { times[n / 2] } else { 0.5 * (times[n / 2 - 1] + times[n / 2]) };
        let mean = times.iter().sum::<f64>() / n as f64;
        rows.push(format!(
            "{:>6} total {total:8.3} median {:7.1} us mean {:7.1} us evals/rep {}",
            if alpha < 0.0 { "rs".into() } else { format!("a={alpha}") },
            median * 1e6,
            mean * 1e6,
            evals / reps as u64
        ));
    }
    for r in rows {
        println!("{r}");
    }
}
