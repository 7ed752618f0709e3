"""The planned path and its reference: the six-segment closed path (eq. 20-22), random paths, the
timed reference, its deviation, peaks and tables."""
