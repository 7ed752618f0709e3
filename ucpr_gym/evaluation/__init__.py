"""One evaluation loop for every policy, and the statistics and reports of its results."""
