# (filled in by the many_displays benchmark)
