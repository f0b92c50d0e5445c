"""Open-loop experiments: predict-then-observe on one or several objects, and figures."""
