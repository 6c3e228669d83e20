//! Scratch.
#![allow(clippy::unwrap_used, missing_docs)]
use planner::*;
use rs_curves::ReedsShepp;
use world::{CollisionChecker, Problem};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let p: Problem = serde_json::from_str(&std::fs::read_to_string(&args[1]).unwrap()).unwrap();
    let model = hof_net::Model::load(std::path::Path::new(&args[2])).unwrap();
    let checker = CollisionChecker::new(&p.workspace, p.rho).unwrap();
    let mut net = NetworkCost::new(&model, &p.workspace, p.rho).unwrap();
    let rs = ReedsShepp::new(p.rho).unwrap();
    let cfg = PlannerConfig {
        expand_every: args.get(3).map_or(1, |s| s.parse().unwrap()),
        ..Default::default()
    };
    let mut pl = Planner::new(cfg, p.rho).unwrap();
    let t = pl.plan(&checker, &mut net, &p.start, &p.goal);
    match t {
        Ok(t) => {
            net.set_goal(&p.goal);
            for a in t.arcs.iter().take(t.steps) {
                let mut c = [0.0];
                net.costs(&[a.end()], &mut c);
                println!(
                    "{:6.3} {:6.3} {:6.3}  k {:5.2} l {:5.2}  net {:6.3} rs {:6.3}",
                    a.end().x,
                    a.end().y,
                    a.end().theta,
                    a.curvature,
                    a.length,
                    c[0],
                    rs.distance(&a.end(), &p.goal).unwrap()
                );
            }
            println!("len {} steps {} {:?}", t.length, t.steps, t.finish);
        }
        Err(e) => println!("{e}"),
    }
}
