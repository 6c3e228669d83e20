//! tree-sampler (being built).
