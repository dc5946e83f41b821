"""The computation: the analysis model, inverse dynamics, the extensor mechanism and the
tendon-force optimisation, joint reactions, muscles, capability, the pipeline, replay."""
