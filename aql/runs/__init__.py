"""Running the protocol: one seed, many seeds, sweeps over maps and readings."""
