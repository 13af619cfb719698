/* A first-order lag as an FMI 2.0 co-simulation FMU written in C, so that the
 * master's tests run an FMU that pythonfmu did not build.
 *
 *   T y' = u - y,   exact step for u held over the step:
 *   y(t+h) = u + (y(t) - u) exp(-h/T)
 *
 * Value references: 0 T (parameter), 1 y0 (parameter), 2 u (input), 3 y (output),
 * 4 end_at, 5 discard_at (parameters for the master's tests, < 0: never): a step starting at
 * or after end_at returns fmi2Discard and reports fmi2Terminated (the FMU ends the simulation,
 * FMI 2.0 section 4.2.3); one starting at or after discard_at returns fmi2Discard without it.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

typedef struct {
    double T, y0, u, y, time, end_at, discard_at;
    int initialized, terminated;
    fmi2CallbackFunctions cb;
    char name[128];
} Lag;

#define NVARS 4

static fmi2Status bad(Lag *c, const char *msg) {
    if (c && c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->name, fmi2Error, "logStatusError", msg);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) { return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    if (type != fmi2CoSimulation) return NULL;
    Lag *c = calloc(1, sizeof(Lag));
    if (!c) return NULL;
    c->T = 0.1; c->y0 = 0.0; c->end_at = -1; c->discard_at = -1;
    if (cb) c->cb = *cb;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "lag");
    return c;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop) {
    ((Lag *)c)->time = start; return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { Lag *l = c; l->y = l->y0; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Lag *l = c;
    if (!(l->T > 0)) return bad(l, "T must be positive");
    l->initialized = 1; return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) {
    Lag *l = c; l->T = 0.1; l->y0 = 0; l->u = 0; l->y = 0; l->end_at = -1; l->discard_at = -1;
    l->initialized = 0; l->terminated = 0; return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Lag *l = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case 0: v[i] = l->T; break;
        case 1: v[i] = l->y0; break;
        case 2: v[i] = l->u; break;
        case 3: v[i] = l->y; break;
        case 4: v[i] = l->end_at; break;
        case 5: v[i] = l->discard_at; break;
        default: return bad(l, "unknown value reference");
        }
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Lag *l = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case 0: l->T = v[i]; break;
        case 1: l->y0 = v[i]; break;
        case 2: l->u = v[i]; break;
        case 4: l->end_at = v[i]; break;
        case 5: l->discard_at = v[i]; break;
        default: return bad(l, "variable cannot be set");
        }
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { return n ? bad(c, "no Integer variables") : fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { return n ? bad(c, "no Boolean variables") : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return n ? bad(c, "no String variables") : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { return n ? bad(c, "no Integer variables") : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { return n ? bad(c, "no Boolean variables") : fmi2OK; }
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
    Lag *l = c;
    if (!l->initialized) return bad(l, "doStep before initialisation");
    if (!(h > 0)) return bad(l, "non-positive step");
    if (l->end_at >= 0 && t >= l->end_at) { l->terminated = 1; return fmi2Discard; }
    if (l->discard_at >= 0 && t >= l->discard_at) return fmi2Discard;
    l->y = l->u + (l->y - l->u) * exp(-h / l->T);
    l->time = t + h;
    return fmi2OK;
}
fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { return fmi2Discard; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    if (s == fmi2LastSuccessfulTime) { *v = ((Lag *)c)->time; return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    if (s == fmi2Terminated) { *v = ((Lag *)c)->terminated; return fmi2OK; }
    return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { return fmi2Discard; }
