//! Glue between hof-net and the planner: a trained model as a [`CostModel`], and its
//! generated function as the planner's `CostToGo`.

use std::path::{Path, PathBuf};

use hof_net::{C2gFunction, HeadKind, Model};
use planner::CostToGo;
use rs_curves::Pose;
use world::Workspace;

use crate::EvalError;
use crate::planners::CostModel;

/// A trained hof-net model read from its folder.
#[derive(Debug)]
pub struct HofModel {
    model: Model,
    dir: PathBuf,
}

impl HofModel {
    /// Loads `dir` (`model.safetensors` + `model.ron`), with hof-net's checks.
    pub fn load(dir: &Path) -> Result<HofModel, EvalError> {
        let model = Model::load(dir).map_err(|e| EvalError::upstream("hof-net", e))?;
        Ok(HofModel { model, dir: dir.to_path_buf() })
    }

    /// Whether this model has the lower-bound head (cost = RS × (1 + softplus)).
    #[must_use]
    pub fn lower_bound_head(&self) -> bool {
        self.model.config().head == HeadKind::LowerBound
    }

    /// The model's sidecar: architecture, training provenance, steps, validation loss.
    #[must_use]
    pub fn card(&self) -> &hof_net::ModelCard {
        self.model.card()
    }

    /// The folder it was loaded from.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The network's generated function for one workspace.
    pub fn function(&self, workspace: &Workspace, rho: f64) -> Result<C2gFunction, EvalError> {
        self.model.function(workspace, rho).map_err(|e| EvalError::upstream("hof-net", e))
    }
}

impl CostModel for HofModel {
    fn instantiate(
        &self,
        workspace: &Workspace,
        rho: f64,
    ) -> Result<Box<dyn CostToGo + Send>, EvalError> {
        Ok(Box::new(NetworkCost { function: self.function(workspace, rho)?, rho }))
    }
}

/// A generated c2g function as the planner's cost-to-go.
#[derive(Debug, Clone)]
pub struct NetworkCost {
    function: C2gFunction,
    rho: f64,
}

impl NetworkCost {
    /// Wraps a generated function built for turning radius `rho`.
    #[must_use]
    pub fn new(function: C2gFunction, rho: f64) -> NetworkCost {
        NetworkCost { function, rho }
    }
}

impl CostToGo for NetworkCost {
    fn name(&self) -> &str {
        "network"
    }

    fn rho(&self) -> Option<f64> {
        Some(self.rho)
    }

    fn set_goal(&mut self, goal: &Pose) {
        self.function.set_goal(goal);
    }

    fn costs(&mut self, configs: &[Pose], out: &mut [f64]) {
        self.function.costs(configs, out);
    }
}
