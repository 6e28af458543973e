"""Reading runs and sweeps, drawing the paper's curves and writing the results table."""

from torchrl_saev.reporting.curves import (
    PAPER_FIGURES,
    Curve,
    compute_curves,
    group_runs,
    interpolate,
    mean_curve,
    paper_figures,
    plot_curves,
    save_figure,
)
from torchrl_saev.reporting.runs import (
    METHOD_ORDER,
    ReportError,
    Run,
    find_runs,
    format_steps,
    load_run,
    method_label,
    read_scores,
)
from torchrl_saev.reporting.table import (
    MethodSummary,
    markdown_table,
    normalised_auc,
    score_at,
    steps_to_threshold,
    summarise_runs,
)

__all__ = [
    "METHOD_ORDER",
    "PAPER_FIGURES",
    "Curve",
    "MethodSummary",
    "ReportError",
    "Run",
    "compute_curves",
    "find_runs",
    "format_steps",
    "group_runs",
    "interpolate",
    "load_run",
    "markdown_table",
    "mean_curve",
    "method_label",
    "normalised_auc",
    "paper_figures",
    "plot_curves",
    "read_scores",
    "save_figure",
    "score_at",
    "steps_to_threshold",
    "summarise_runs",
]
