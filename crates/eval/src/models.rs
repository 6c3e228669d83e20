//! A trained hof-net model as a [`CostModel`]: its generated function for a workspace
//! becomes the planner's `NetworkCost`; the workspaces of an evaluation get theirs from one
//! pass over the head ([`CostModel::prepare`]).

use std::path::{Path, PathBuf};

use hof_net::{C2gFunction, HeadKind, Model};
use planner::{CostToGo, NetworkCost};
use world::Workspace;

use crate::EvalError;
use crate::planners::{CostModel, Prepared};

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
        let function = self.function(workspace, rho)?;
        Ok(Box::new(NetworkCost::from_function(function, rho)))
    }

    /// Every workspace's function from one pass over the head (`Model::functions`), each
    /// the same bits as [`HofModel::function`] makes for it alone; each call copies it.
    fn prepare<'a>(
        &'a self,
        workspaces: &[&'a Workspace],
        rho: f64,
    ) -> Result<Vec<Prepared<'a>>, EvalError> {
        let functions =
            self.model.functions(workspaces, rho).map_err(|e| EvalError::upstream("hof-net", e))?;
        Ok(functions
            .into_iter()
            .map(|f| {
                Box::new(move || -> Result<Box<dyn CostToGo + Send>, EvalError> {
                    Ok(Box::new(NetworkCost::from_function(f.clone(), rho)))
                }) as Prepared<'a>
            })
            .collect())
    }
}
