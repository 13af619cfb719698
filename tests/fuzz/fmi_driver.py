"""Child process of the FMI fuzzing tests: runs FMI call sequences on one FMU with fmpy.

    python fmi_driver.py FMU

Reads one JSON sequence per line from stdin: a list of calls [name, *args].  Each sequence gets
a new instance (fmi2Instantiate ... fmi2FreeInstance; the library stays loaded).  Replies one
JSON line per sequence: for each call [status, messages logged during it].  If an FMU call
crashes the process or hangs, the parent sees it: that is what the tests look for.
"""

import json
import os
import sys

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)


def main(path):
    md = read_model_description(path)
    unzipped = extract(path)
    variables = sorted((v for v in md.modelVariables if v.type == "Real"), key=lambda v: v.name)
    log = []

    def logger(env, instance, status, category, message):
        log.append(message.decode(errors="replace"))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    reply = sys.stdout
    sys.stdout = sys.stderr  # whatever the FMU prints stays out of the replies
    print(json.dumps({"variables": [[v.name, v.causality, v.variability] for v in variables]}), file=reply,
          flush=True)
    n = 0
    for line in sys.stdin:
        n += 1
        f = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=f"fuzz{n}")
        f.instantiate(loggingOn=True, callbacks=callbacks)
        states, results = [], []
        for name, *args in json.loads(line):
            log.clear()
            status = 0
            try:
                if name == "setupExperiment":
                    f.setupExperiment(startTime=args[0], stopTime=args[1])
                elif name == "setReal":
                    f.setReal([variables[args[0] % len(variables)].valueReference], [args[1]])
                elif name == "getReal":
                    value = f.getReal([variables[args[0] % len(variables)].valueReference])[0]
                    status = 0 if isinstance(value, float) else -1
                elif name == "doStep":
                    f.doStep(currentCommunicationPoint=args[0], communicationStepSize=args[1])
                elif name == "getFMUstate":
                    states.append(f.getFMUstate())
                elif name == "setFMUstate":
                    if states:
                        f.setFMUstate(states[-1])
                else:
                    getattr(f, name)()
            except FMICallException as e:
                status = e.status
            results.append([status, list(log)])
        f.fmi2FreeInstance(f.component)
        print(json.dumps(results), file=reply, flush=True)


if __name__ == "__main__":
    main(sys.argv[1])
    sys.stdout.flush()
    os._exit(0)  # no interpreter teardown with pythonfmu FMUs loaded (tests/conftest.py)
