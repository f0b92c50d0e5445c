"""One planning episode: config, models, planner, limits, files, figures, report."""
