/* A counter with Integer, Boolean and Enumeration outputs and inputs, as an FMI 2.0
 * co-simulation FMU in C, so that the SSP tests can exercise the discrete connection
 * transformations (integer, boolean and enumeration mappings).
 *
 *   count = floor((t - t0) / period), odd = count is odd, mode = 1 + count mod 3 (Mode: Off, Low, High)
 *   *_seen = the value the matching input had when the last step started
 *   level = count_seen + 0.5 odd_seen + 10 mode_seen   (a Real summary of what it saw)
 *
 * Value references: 0 period (Real parameter), 1 count, 2 odd, 3 mode (outputs), 4 count_in,
 * 5 odd_in, 6 mode_in (inputs), 7 count_seen, 8 odd_seen, 9 mode_seen, 10 level (outputs).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"

typedef struct {
    double period, t0, time, level;
    int count, odd, mode, count_in, odd_in, mode_in, count_seen, odd_seen, mode_seen, initialized;
    fmi2CallbackFunctions cb;
    char name[128];
} Counter;

static fmi2Status bad(Counter *c, const char *msg) {
    if (c && c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Error, "logStatusError", msg);
    return fmi2Error;
}

static void outputs(Counter *c) {
    c->count = (int)floor((c->time - c->t0) / c->period + 1e-9);
    c->odd = c->count % 2 == 1;
    c->mode = 1 + c->count % 3;
    c->level = c->count_seen + 0.5 * c->odd_seen + 10.0 * c->mode_seen;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) { return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    if (type != fmi2CoSimulation) return NULL;
    Counter *c = calloc(1, sizeof(Counter));
    if (!c) return NULL;
    c->period = 0.1; c->mode_in = 1; c->mode_seen = 1;
    if (cb) c->cb = *cb;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "counter");
    return c;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    Counter *k = c; k->t0 = k->time = start; return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { outputs(c); return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Counter *k = c;
    if (!(k->period > 0)) return bad(k, "period must be positive");
    k->initialized = 1; outputs(k); return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { return bad(c, "no reset"); }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Counter *k = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) v[i] = k->period;
        else if (vr[i] == 10) v[i] = k->level;
        else return bad(k, "not a Real variable");
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Counter *k = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0 && !k->initialized) k->period = v[i];
        else return bad(k, "Real variable cannot be set");
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Counter *k = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case 1: v[i] = k->count; break;
        case 3: v[i] = k->mode; break;
        case 4: v[i] = k->count_in; break;
        case 6: v[i] = k->mode_in; break;
        case 7: v[i] = k->count_seen; break;
        case 9: v[i] = k->mode_seen; break;
        default: return bad(k, "not an Integer or Enumeration variable");
        }
    }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Counter *k = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 4) k->count_in = v[i];
        else if (vr[i] == 6 && v[i] >= 1 && v[i] <= 3) k->mode_in = v[i];
        else return bad(k, "Integer variable cannot be set to that");
    }
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    Counter *k = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 2) v[i] = k->odd;
        else if (vr[i] == 5) v[i] = k->odd_in;
        else if (vr[i] == 8) v[i] = k->odd_seen;
        else return bad(k, "not a Boolean variable");
    }
    return fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    Counter *k = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 5) k->odd_in = v[i] != 0;
        else return bad(k, "Boolean variable cannot be set");
    }
    return fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? bad(c, "no String variables") : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return n ? bad(c, "no String variables") : fmi2OK; }

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return bad(c, "no FMU state"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return bad(c, "no FMU state"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { return bad(c, "no FMU state"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { return bad(c, "no FMU state"); }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return bad(c, "no FMU state"); }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { return bad(c, "no FMU state"); }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[]) {
    return bad(c, "no directional derivatives");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[]) { return bad(c, "not supported"); }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[]) { return bad(c, "not supported"); }

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
    Counter *k = c;
    if (!k->initialized) return bad(k, "doStep before initialisation");
    k->count_seen = k->count_in; k->odd_seen = k->odd_in; k->mode_seen = k->mode_in;
    k->time = t + h;
    outputs(k);
    return fmi2OK;
}
fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { return fmi2Discard; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s == fmi2LastSuccessfulTime) { *v = ((Counter *)c)->time; return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) { return fmi2Discard; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { return fmi2Discard; }
