"""flapcosim: FMI 2.0 co-simulation of an electromechanical flap actuation system."""

__version__ = "0.1.0"
