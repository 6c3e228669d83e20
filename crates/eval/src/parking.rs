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
        return Err(suite_error(
            "entrance-to-bay problems need `workspaces.site.entrance`".into(),
        ));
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
        let ck = CollisionChecker::new(&ws, ctx.rho).map_err(|e| EvalError::upstream("world", e))?;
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
            out.push(SuiteProblem {
                rs_length: rs.distance(&start, &goal).map_err(|e| EvalError::upstream("rs-curves", e))?,
                problem: world::Problem {
                    name: format!("parking-{w:03}-{tag}-{k}"),
                    workspace: ws.clone(),
                    start,
                    goal,
                    rho: ctx.rho,
                },
                workspace_seed: Some(seed),
            });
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
