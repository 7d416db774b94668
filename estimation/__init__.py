"""Car state estimation and trajectory prediction (pure numpy/scipy/filterpy)."""
