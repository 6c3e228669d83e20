//! The parking suite (beyond the paper): held-out workspaces drawn on the profile's site
//! (`workspaces.site`, with seeds never used in training or validation), and in each of them
//! bay-to-bay problems (from one empty bay to another) and entrance-to-bay problems (from the
//! site's entrance into an empty bay). Each car is parked nose-in or backed in, at random.

use rand::Rng;
use rs_curves::{Pose, ReedsShepp};
use serde::{Deserialize, Serialize};
use world::{CollisionChecker, SiteConfig};

use crate::seeds::{derive_seed, rng_for};
use crate::suite::{SuiteContext, SuiteKind, SuiteProblem};
use crate::{EvalConfig, EvalError};

/// Draws tried per problem before the suite gives up.
const MAX_DRAWS: usize = 1000;

/// The `eval.parking` section: how many held-out site workspaces, and how many problems of
/// each kind in each. The default (no workspaces) leaves the suite out, and is left out of
/// the serialised profile.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ParkingSuite {
    /// Held-out workspaces drawn on the site. Default 0 (no parking suite).
    pub workspaces: usize,
    /// Bay-to-bay problems per workspace. Default 2.
    pub bay_to_bay: usize,
    /// Entrance-to-bay problems per workspace (the site needs an `entrance`). Default 1.
    pub entrance_to_bay: usize,
}

impl Default for ParkingSuite {
    fn default() -> ParkingSuite {
        ParkingSuite { workspaces: 0, bay_to_bay: 2, entrance_to_bay: 1 }
    }
}

impl ParkingSuite {
    /// Whether the suite is off (no workspaces): then the section is not serialised.
    #[must_use]
    pub fn is_off(&self) -> bool {
        self.workspaces == 0
    }

    /// The number of problems the suite holds.
    #[must_use]
    pub fn problem_count(&self) -> usize {
        self.workspaces * (self.bay_to_bay + self.entrance_to_bay)
    }
}

fn suite_error(reason: String) -> EvalError {
    EvalError::Suite { suite: SuiteKind::Parking.as_str().into(), reason }
}

/// The parking suite's problems (none when `eval.parking.workspaces` is 0).
pub(crate) fn parking(
    cfg: &EvalConfig,
    ctx: &SuiteContext,
    rs: &ReedsShepp,
) -> Result<Vec<SuiteProblem>, EvalError> {
    let pc = &cfg.parking;
    if pc.is_off() {
        return Ok(Vec::new());
    }
    let Some(site) = ctx.generator.site.as_ref() else {
        return Err(suite_error(
            "eval.parking needs a site in the profile's `workspaces` section".into(),
        ));
    };
    let entrance = site.entrance();
    if pc.entrance_to_bay > 0 && entrance.is_none() {
        return Err(suite_error("entrance-to-bay problems need `workspaces.site.entrance`".into()));
    }
    let bays = site.bays();
    let robot = ctx.generator.robot;
    let mut out = Vec::new();
    let mut index = 0u64;
    for w in 0..pc.workspaces {
        let seed = loop {
            let s = derive_seed(cfg.seed, "parking_workspace", index);
            index += 1;
            if !ctx.excluded_seeds.contains(&s) {
                break s;
            }
        };
        let draw =
            ctx.generator.generate_site(seed).map_err(|e| EvalError::upstream("world", e))?;
        let mut ws = draw.workspace;
        ws.name = format!("eval-parking-{w:03}");
        let ck =
            CollisionChecker::new(&ws, ctx.rho).map_err(|e| EvalError::upstream("world", e))?;
        // The free parking poses of the empty bays, nose-in and backed in.
        let poses: Vec<Pose> = draw
            .empty_bays
            .iter()
            .filter_map(|&i| bays.get(i))
            .flat_map(|b| [b.pose(&robot, false), b.pose(&robot, true)])
            .filter(|p| ck.pose_free(p))
            .collect();
        let kinds = (0..pc.bay_to_bay)
            .map(|k| (k, false))
            .chain((0..pc.entrance_to_bay).map(|k| (k, true)));
        for (k, from_entrance) in kinds {
            let tag = if from_entrance { "entrance" } else { "bay" };
            let mut rng = rng_for(cfg.seed, &format!("parking_{tag}"), (w * 1000 + k) as u64);
            let (start, goal) =
                pick(&poses, entrance.filter(|_| from_entrance), &ck, &mut rng, cfg, ctx, site)?;
            out.push(SuiteProblem::new(
                rs,
                format!("parking-{w:03}-{tag}-{k}"),
                &ws,
                (start, goal),
                Some(seed),
            )?);
        }
    }
    Ok(out)
}

/// A start (the entrance when given, else a bay pose) and a goal bay pose in another bay, at
/// least `min_separation_rho` ρ apart.
fn pick(
    poses: &[Pose],
    entrance: Option<Pose>,
    ck: &CollisionChecker,
    rng: &mut impl Rng,
    cfg: &EvalConfig,
    ctx: &SuiteContext,
    site: &SiteConfig,
) -> Result<(Pose, Pose), EvalError> {
    if let Some(e) = entrance
        && !ck.pose_free(&e)
    {
        return Err(suite_error(format!(
            "the entrance {:?} of site `{}` is not free for the car",
            site.entrance,
            site.file.display()
        )));
    }
    let min_sep = cfg.min_separation_rho * ctx.rho;
    if !poses.is_empty() {
        for _ in 0..MAX_DRAWS {
            let goal = poses.get(rng.random_range(0..poses.len()));
            let start = entrance.or_else(|| poses.get(rng.random_range(0..poses.len())).copied());
            if let (Some(start), Some(goal)) = (start, goal.copied())
                && start.distance(&goal) >= min_sep
            {
                return Ok((start, goal));
            }
        }
    }
    Err(suite_error(format!(
        "no pair of free bay poses {min_sep} m apart in {MAX_DRAWS} draws ({} free bay poses); \
         lower `workspaces.site.parked` or `eval.min_separation_rho`",
        poses.len()
    )))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::{SuiteContext, build_suites};
    use std::collections::BTreeSet;
    use world::GeneratorConfig;

    /// The parking profile's generator (the site beside the profiles in `datasets/`).
    fn parking_generator() -> GeneratorConfig {
        let text = "(name: \"parking\", bounds: (0.0, 40.0, 0.0, 30.0),
          robot: (type: \"rectangle\", length: 4.5, width: 1.8, ref_to_center: 1.25),
          site: Some((file: \"parking_site.json\",
            bays: [(first: (9.35, 2.8), step: (2.7, 0.0), count: 9, size: (2.7, 5.0), heading: -1.5707963267948966),
                   (first: (9.35, 14.8), step: (2.7, 0.0), count: 9, size: (2.7, 5.0), heading: 1.5707963267948966),
                   (first: (9.35, 20.2), step: (2.7, 0.0), count: 9, size: (2.7, 5.0), heading: -1.5707963267948966)],
            parked: (0.2, 0.8), entrance: Some((2.5, 8.8, 0.0)))))";
        let mut g: GeneratorConfig = ron::from_str(text).unwrap();
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../datasets");
        g.load_site(&dir).unwrap();
        g
    }

    fn config(workspaces: usize) -> EvalConfig {
        EvalConfig {
            free_problems: 0,
            five_obstacle_problems: 0,
            cluttered_workspaces: 0,
            hard_problems: 0,
            parking: ParkingSuite { workspaces, bay_to_bay: 2, entrance_to_bay: 1 },
            ..EvalConfig::default()
        }
    }

    #[test]
    fn parking_problems_start_and_end_free_in_bays_on_unseen_draws() {
        let generator = parking_generator();
        let first = derive_seed(EvalConfig::default().seed, "parking_workspace", 0);
        let ctx = SuiteContext {
            generator: generator.clone(),
            rho: 5.0,
            excluded_seeds: BTreeSet::from([first]),
        };
        let suites = build_suites(&config(3), &ctx).unwrap();
        assert_eq!(suites.len(), 1);
        let s = &suites[0];
        assert_eq!(s.kind, SuiteKind::Parking);
        assert_eq!(s.problems.len(), 9);
        assert_eq!(suites, build_suites(&config(3), &ctx).unwrap(), "not deterministic");
        let site = generator.site.as_ref().unwrap();
        let entrance = site.entrance().unwrap();
        let bays = site.bays();
        let in_a_bay = |p: &Pose| {
            bays.iter().any(|b| {
                [false, true].iter().any(|&r| {
                    let q = b.pose(&generator.robot, r);
                    q.distance(p) < 1e-9 && (q.theta - p.theta).abs() < 1e-9
                })
            })
        };
        for sp in &s.problems {
            let p = &sp.problem;
            assert_ne!(sp.workspace_seed, Some(first), "an excluded seed was used");
            let ck = CollisionChecker::new(&p.workspace, p.rho).unwrap();
            assert!(ck.pose_free(&p.start) && ck.pose_free(&p.goal), "{}", p.name);
            assert!(in_a_bay(&p.goal), "{}: goal {:?} is in no bay", p.name, p.goal);
            if p.name.contains("entrance") {
                assert_eq!(p.start, entrance, "{}", p.name);
            } else {
                assert!(in_a_bay(&p.start), "{}: start {:?} is in no bay", p.name, p.start);
            }
            assert!(p.start.distance(&p.goal) >= 10.0 - 1e-9);
            assert!(sp.rs_length >= p.start.distance(&p.goal));
        }
    }

    /// The map-based site `docs/examples/parking_lot_site.json` (the example lot map, its
    /// seven empty bays and its entrance in the file): its suite's problems are free, in its
    /// bays, on workspaces that carry the map inline.
    #[test]
    fn a_map_based_site_gives_a_parking_suite() {
        let text = "(name: \"lot\", bounds: (0.0, 40.0, 0.0, 30.0),
          robot: (type: \"rectangle\", length: 4.5, width: 1.8, ref_to_center: 1.25),
          site: Some((file: \"parking_lot_site.json\", parked: (0.0, 0.4))))";
        let mut generator: GeneratorConfig = ron::from_str(text).unwrap();
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples");
        generator.load_site(&dir).unwrap();
        let ctx = SuiteContext {
            generator: generator.clone(),
            rho: 5.0,
            excluded_seeds: BTreeSet::new(),
        };
        let suites = build_suites(&config(2), &ctx).unwrap();
        let s = &suites[0];
        assert_eq!(s.problems.len(), 6);
        let site = generator.site.as_ref().unwrap();
        assert_eq!(site.bays().len(), 7);
        for sp in &s.problems {
            let p = &sp.problem;
            assert!(p.workspace.map().is_none(), "{}: the map is not inline", p.name);
            let ck = CollisionChecker::new(&p.workspace, p.rho).unwrap();
            assert!(ck.pose_free(&p.start) && ck.pose_free(&p.goal), "{}", p.name);
            if p.name.contains("entrance") {
                assert_eq!(Some(p.start), site.entrance(), "{}", p.name);
            }
        }
    }

    #[test]
    fn no_parking_suite_by_default_and_none_without_a_site() {
        assert!(EvalConfig::default().parking.is_off());
        let text = ron::to_string(&EvalConfig::default()).unwrap();
        assert!(!text.contains("parking"), "{text}");
        let ctx = SuiteContext {
            generator: GeneratorConfig::open(),
            rho: 1.0,
            excluded_seeds: BTreeSet::new(),
        };
        let e = build_suites(&config(1), &ctx).unwrap_err();
        assert!(e.to_string().contains("needs a site"), "{e}");
    }
}
