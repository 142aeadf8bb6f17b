# (filled in by the render benchmark)
