"""The computation: the analysis model, inverse dynamics, the extensor mechanism and the
tendon-force optimisation (its criteria and solvers), joint reactions, muscles, capability, the pipeline, replay."""
