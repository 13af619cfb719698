/* n first-order decays with array variables, as an FMI 3.0 FMU with both interfaces (co-simulation
 * and Model Exchange), written for the master's tests: x' = -k .* x + u, x(0) = x0, each an array of
 * n elements, n a structural parameter.  Co-simulation steps with the exact solution for u held over
 * the step; Model Exchange gives the derivatives.  Outputs: x, y = x + u (feed-through from u),
 * m[i,j] = i x[j] (2 x n: the row-major order of the elements), twice = 2 ids (Int32).
 * Value references: 1 n (UInt64 structural parameter), 2 k, 3 x0 (Float64 parameters [n]), 4 x,
 * 5 der(x), 6 u (input [n]), 7 y [n], 8 m [2,n], 9 ids (Int32 parameter [2]), 10 twice (Int32
 * output [2]), 0 time.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3PlatformTypes.h"

typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);

#define N 3
typedef struct {
    double time, k[N], x0[N], x[N], u[N];
    int ids[2];
} D;

#define EXPORT __attribute__((visibility("default")))

static double *array(D *d, fmi3ValueReference vr) {
    switch (vr) { case 2: return d->k; case 3: return d->x0; case 4: return d->x; case 6: return d->u; default: return NULL; }
}

EXPORT const char *fmi3GetVersion(void) { return "3.0"; }
EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cats[]) { return fmi3OK; }

static D *create(void) {
    D *d = calloc(1, sizeof(D));
    if (!d) return NULL;
    for (int i = 0; i < N; i++) { d->k[i] = i + 1; d->x0[i] = 1; }
    d->ids[0] = 7; d->ids[1] = 8;
    return d;
}
EXPORT fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res, fmi3Boolean visible,
        fmi3Boolean logging, fmi3Boolean eventMode, fmi3Boolean earlyReturn, const fmi3ValueReference req[], size_t nreq,
        fmi3InstanceEnvironment env, fmi3LogMessageCallback log, void *intermediate) { return create(); }
EXPORT fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res, fmi3Boolean visible,
        fmi3Boolean logging, fmi3InstanceEnvironment env, fmi3LogMessageCallback log) { return create(); }
EXPORT void fmi3FreeInstance(fmi3Instance c) { free(c); }
EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolDef, fmi3Float64 tol, fmi3Float64 start,
                                              fmi3Boolean stopDef, fmi3Float64 stop) {
    ((D *)c)->time = start; return fmi3OK;
}
EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    D *d = c; memcpy(d->x, d->x0, sizeof d->x); return fmi3OK;
}
EXPORT fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
EXPORT fmi3Status fmi3Reset(fmi3Instance c) { D *d = create(); if (!d) return fmi3Error; memcpy(c, d, sizeof(D)); free(d); return fmi3OK; }

/* the values of each array in vr[], one after the other, as FMI 3.0 serialises them */
EXPORT fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[], size_t nv) {
    D *d = c; size_t at = 0;
    for (size_t i = 0; i < n; i++) {
        double *a = array(d, vr[i]);
        if (a) { if (at + N > nv) return fmi3Error; memcpy(v + at, a, sizeof(double) * N); at += N; }
        else if (vr[i] == 0) { if (at + 1 > nv) return fmi3Error; v[at++] = d->time; }
        else if (vr[i] == 5 || vr[i] == 7) {
            if (at + N > nv) return fmi3Error;
            for (int j = 0; j < N; j++) v[at++] = vr[i] == 5 ? -d->k[j] * d->x[j] + d->u[j] : d->x[j] + d->u[j];
        } else if (vr[i] == 8) {
            if (at + 2 * N > nv) return fmi3Error;
            for (int r = 1; r <= 2; r++) for (int j = 0; j < N; j++) v[at++] = r * d->x[j];
        } else return fmi3Error;
    }
    return at == nv ? fmi3OK : fmi3Error;
}
EXPORT fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[], size_t nv) {
    D *d = c; size_t at = 0;
    for (size_t i = 0; i < n; i++) {
        double *a = array(d, vr[i]);
        if (!a || vr[i] == 4 || at + N > nv) return fmi3Error;
        memcpy(a, v + at, sizeof(double) * N); at += N;
    }
    return at == nv ? fmi3OK : fmi3Error;
}
EXPORT fmi3Status fmi3GetUInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3UInt64 v[], size_t nv) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 1 || nv != n) return fmi3Error; v[i] = N; }
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Int32 v[], size_t nv) {
    D *d = c; size_t at = 0;
    for (size_t i = 0; i < n; i++) {
        if ((vr[i] != 9 && vr[i] != 10) || at + 2 > nv) return fmi3Error;
        for (int j = 0; j < 2; j++) v[at++] = (vr[i] == 10 ? 2 : 1) * d->ids[j];
    }
    return at == nv ? fmi3OK : fmi3Error;
}
EXPORT fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Int32 v[], size_t nv) {
    if (n != 1 || vr[0] != 9 || nv != 2) return fmi3Error;
    ((D *)c)->ids[0] = v[0]; ((D *)c)->ids[1] = v[1];
    return fmi3OK;
}

/* co-simulation: the exact solution with u held */
EXPORT fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noPrior, fmi3Boolean *eventNeeded,
                             fmi3Boolean *terminate, fmi3Boolean *early, fmi3Float64 *last) {
    D *d = c;
    for (int j = 0; j < N; j++) {
        double e = exp(-d->k[j] * h);
        d->x[j] = d->x[j] * e + d->u[j] / d->k[j] * (1 - e);
    }
    d->time = t + h;
    *eventNeeded = *terminate = *early = fmi3False; *last = t + h;
    return fmi3OK;
}

/* Model Exchange */
EXPORT fmi3Status fmi3EnterEventMode(fmi3Instance c) { return fmi3OK; }
EXPORT fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needed, fmi3Boolean *terminate, fmi3Boolean *nominals,
        fmi3Boolean *values, fmi3Boolean *nextDefined, fmi3Float64 *next) {
    *needed = *terminate = *nominals = *values = *nextDefined = fmi3False; *next = 0;
    return fmi3OK;
}
EXPORT fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { return fmi3OK; }
EXPORT fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noPrior, fmi3Boolean *enter, fmi3Boolean *terminate) {
    *enter = *terminate = fmi3False; return fmi3OK;
}
EXPORT fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { ((D *)c)->time = t; return fmi3OK; }
EXPORT fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) {
    if (n != N) return fmi3Error;
    memcpy(((D *)c)->x, x, sizeof(double) * N);
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    if (n != N) return fmi3Error;
    memcpy(x, ((D *)c)->x, sizeof(double) * N);
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t n) {
    D *d = c; if (n != N) return fmi3Error;
    for (int j = 0; j < N; j++) dx[j] = -d->k[j] * d->x[j] + d->u[j];
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t n) { return n ? fmi3Error : fmi3OK; }
EXPORT fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
    for (size_t j = 0; j < n; j++) x[j] = 1; return fmi3OK;
}
EXPORT fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) { *n = 0; return fmi3OK; }
EXPORT fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) { *n = N; return fmi3OK; }

EXPORT fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *st) {
    D *copy = *st ? *st : malloc(sizeof(D));
    if (!copy) return fmi3Error;
    memcpy(copy, c, sizeof(D)); *st = copy; return fmi3OK;
}
EXPORT fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState st) { memcpy(c, st, sizeof(D)); return fmi3OK; }
EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *st) { free(*st); *st = NULL; return fmi3OK; }
EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState st, size_t *size) { *size = sizeof(D); return fmi3OK; }
EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState st, fmi3Byte b[], size_t size) {
    if (size < sizeof(D)) return fmi3Error;
    memcpy(b, st, sizeof(D)); return fmi3OK;
}
EXPORT fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte b[], size_t size, fmi3FMUState *st) {
    if (size != sizeof(D)) return fmi3Error;
    D *copy = malloc(sizeof(D)); if (!copy) return fmi3Error;
    memcpy(copy, b, sizeof(D)); *st = copy; return fmi3OK;
}

/* not this FMU's: fmi3Error (fmpy binds every fmi3 function) */
EXPORT int fmi3InstantiateScheduledExecution(void) { return fmi3Error; }
EXPORT int fmi3GetFloat32(void) { return fmi3Error; }
EXPORT int fmi3SetFloat32(void) { return fmi3Error; }
EXPORT int fmi3GetInt8(void) { return fmi3Error; }
EXPORT int fmi3GetUInt8(void) { return fmi3Error; }
EXPORT int fmi3GetInt16(void) { return fmi3Error; }
EXPORT int fmi3GetUInt16(void) { return fmi3Error; }
EXPORT int fmi3GetUInt32(void) { return fmi3Error; }
EXPORT int fmi3GetInt64(void) { return fmi3Error; }
EXPORT int fmi3GetBoolean(void) { return fmi3Error; }
EXPORT int fmi3GetString(void) { return fmi3Error; }
EXPORT int fmi3GetBinary(void) { return fmi3Error; }
EXPORT int fmi3GetClock(void) { return fmi3Error; }
EXPORT int fmi3SetInt8(void) { return fmi3Error; }
EXPORT int fmi3SetUInt8(void) { return fmi3Error; }
EXPORT int fmi3SetInt16(void) { return fmi3Error; }
EXPORT int fmi3SetUInt16(void) { return fmi3Error; }
EXPORT int fmi3SetUInt32(void) { return fmi3Error; }
EXPORT int fmi3SetInt64(void) { return fmi3Error; }
EXPORT int fmi3SetUInt64(void) { return fmi3Error; }
EXPORT int fmi3SetBoolean(void) { return fmi3Error; }
EXPORT int fmi3SetString(void) { return fmi3Error; }
EXPORT int fmi3SetBinary(void) { return fmi3Error; }
EXPORT int fmi3SetClock(void) { return fmi3Error; }
EXPORT int fmi3GetNumberOfVariableDependencies(void) { return fmi3Error; }
EXPORT int fmi3GetVariableDependencies(void) { return fmi3Error; }
EXPORT int fmi3GetDirectionalDerivative(void) { return fmi3Error; }
EXPORT int fmi3GetAdjointDerivative(void) { return fmi3Error; }
EXPORT int fmi3EnterConfigurationMode(void) { return fmi3Error; }
EXPORT int fmi3ExitConfigurationMode(void) { return fmi3Error; }
EXPORT int fmi3GetIntervalDecimal(void) { return fmi3Error; }
EXPORT int fmi3GetIntervalFraction(void) { return fmi3Error; }
EXPORT int fmi3GetShiftDecimal(void) { return fmi3Error; }
EXPORT int fmi3GetShiftFraction(void) { return fmi3Error; }
EXPORT int fmi3SetIntervalDecimal(void) { return fmi3Error; }
EXPORT int fmi3SetIntervalFraction(void) { return fmi3Error; }
EXPORT int fmi3SetShiftDecimal(void) { return fmi3Error; }
EXPORT int fmi3SetShiftFraction(void) { return fmi3Error; }
EXPORT int fmi3EvaluateDiscreteStates(void) { return fmi3Error; }
EXPORT int fmi3EnterStepMode(void) { return fmi3Error; }
EXPORT int fmi3GetOutputDerivatives(void) { return fmi3Error; }
EXPORT int fmi3ActivateModelPartition(void) { return fmi3Error; }
