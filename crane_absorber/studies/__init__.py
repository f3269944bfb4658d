"""Studies: steady state, maps, continuation, broadband, design, descent, wind heading."""
