"""The project's own FMUs: the pythonfmu builder, the build cache, the unit table and the numba
cache shipped into each FMU.  The bottom layer: it imports nothing else of flapcosim."""
