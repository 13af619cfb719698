"""One study built on the master: the paper's cases, tables, claims, figures, report, the
monolithic reference and the co-simulation error study.  Imports the core, sweeps, fmutools and
the physics packages flapcosim.ema and flapcosim.linkage."""
