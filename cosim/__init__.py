"""vsensor.cosim: building the FMUs, the fmpy co-simulation master, scenarios, faults and metrics."""
