"""The finger: tendon routes, the MJCF builder, loading the model, subject scaling, the
fingertip load's elements, the paper's excursion model and the moment-arm readings."""
