"""What a run says: per-cell metrics with intervals, plots, the HTML report, the paper's tables, compare and the regression gate."""
