# (filled in by the sync benchmark)
