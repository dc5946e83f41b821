"""Fitting the MJCF routes to the excursion model: targets, bone and envelope geometry,
the optimiser, the anatomy checks and the writers of the fitted model."""
