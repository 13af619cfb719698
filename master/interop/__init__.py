"""What other tools need: a scenario exported as an SSP package, an FMU checked with fmpy's and
the project's rules, the environment a C host needs for a pythonfmu FMU.  Imports the core."""
