"""Recording to rerun and matplotlib figures (the only package that imports rerun)."""
