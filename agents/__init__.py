"""Scripts: the demo (and, later, training and evaluation). Each has main(argv=None)."""
