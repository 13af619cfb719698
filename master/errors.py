"""The two kinds of failure a user sees, and the exit codes they map to."""


class FlapcosimError(Exception):
    """Base of the errors the CLI reports as one line, without a traceback."""

    exit_code = 1


class InputError(FlapcosimError, ValueError):
    """Bad input: usage, scenario file, FMU file, connections (exit code 2).

    `problems` holds every problem found, one line each; str() is the first.
    """

    exit_code = 2

    def __init__(self, *problems: str):
        self.problems = list(problems)
        super().__init__(self.problems[0] if self.problems else "bad input")


class SimulationError(FlapcosimError, RuntimeError):
    """The simulation failed: an FMU returned Error/Fatal/Discard, or a value is not finite (exit 1).

    `time` is the simulation time at which it happened.
    """

    exit_code = 1

    def __init__(self, message: str, time: float | None = None):
        self.time = time
        super().__init__(message)
