"""The calibration report's figure and report section for a run directory."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ocgp.io.rundir import RunDir

__all__ = ["calibration_section"]


def calibration_section(rundir: RunDir, summaries: Mapping[str, Mapping[str, Any]],
                        name: str = "calibration.png") -> tuple[str, str, str]:
    """Draw the reliability diagram of ``summaries`` (model -> calibration summary) into
    ``rundir`` and return its report section ``(title, file, caption)``."""
    from ocgp.viz.calibration import plot_reliability

    rundir.save_figure(plot_reliability(summaries), name)
    lines = []
    for model, s in summaries.items():
        if s.get("n"):
            nlpd = "none" if s.get("nlpd") is None else f"{s['nlpd']:.2f}"
            lines.append(f"{model}: {s['n']} observations, 1-sigma coverage "
                         f"{s['coverage_1sigma']:.3f} (nominal 0.683), 2-sigma "
                         f"{s['coverage_2sigma']:.3f} (nominal 0.954), NLPD {nlpd}")
        else:
            lines.append(f"{model}: no observation near an object")
    return ("Calibration of the predictive uncertainty", name,
            "Each observation the model learnt near an object (within its interaction "
            "radius), scored against the prediction made just before it was learnt. "
            "The curve is the share of observations inside each central predictive "
            "interval; below the diagonal the model is over-confident. " + "; ".join(lines)
            + ".")
