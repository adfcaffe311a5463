"""vsensor.cosim: building the FMUs, the fmpy co-simulation master, the vehicle loop and its
scenarios (:mod:`.scenarios`), faults and metrics."""
