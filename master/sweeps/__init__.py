"""Parameter sweeps: sweep files, uncertain inputs, local worker pools and Dask clusters, metrics
of recorded time series, comparison with stored references.  Imports the core and fmutools."""
