/* A staircase as an FMI 3.0 co-simulation FMU, written for the master's tests: y = k step after the
 * k-th event at t = k T, x' = y (exact within a step: y is constant between events), with a
 * variable of each of the FMI 3.0 types the master reads.  Value references: 0 x (Float64 output),
 * 1 y (Float64 output), 2 T (Float64 parameter), 3 step (Float32 parameter), 4 events (Int32
 * output), 5 frozen (Boolean parameter: no steps), 6 label (String parameter), 7 end_at (Float64
 * parameter: a step reaching it ends the simulation, < 0 never), 8 time (independent), 9 handled
 * (Int32 output: the events handled in event mode), 10 rogue (Boolean parameter: return early at an
 * event even when the master did not allow it), 11 crash_at (Float64 parameter, s) and 12 crash_in
 * (Int32 parameter: 1 fmi3DoStep, 2 fmi3GetFloat64, 3 fmi3GetInt32): the call in which it crashes
 * (SIGSEGV) once its time reaches crash_at, for the isolation tests.
 *
 * Instantiated with eventModeUsed and earlyReturnAllowed (stairs3_events.xml declares hasEventMode),
 * it returns early at each event inside a step with eventHandlingNeeded, and the staircase steps up
 * in fmi3UpdateDiscreteStates; otherwise it handles its events inside fmi3DoStep.
 *
 * The functions the master does not call (Model Exchange, clocks, other integer types...) are
 * stubs that return fmi3Error: fmpy binds every fmi3 function when it loads a library.
 */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi3PlatformTypes.h"

typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);

typedef struct {
    double x, y, T, end_at, time, crash_at;
    float step;
    int events, frozen, terminated, event_mode, early_allowed, pending, handled, rogue, crash_in;
    char label[64];
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} S;

#define EXPORT __attribute__((visibility("default")))

static fmi3Status bad(S *s, const char *msg) {
    if (s && s->log) s->log(s->env, fmi3Error, "logStatusError", msg);
    return fmi3Error;
}

EXPORT const char *fmi3GetVersion(void) { return "3.0"; }
EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cats[]) { return fmi3OK; }

EXPORT fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res, fmi3Boolean visible,
        fmi3Boolean logging, fmi3Boolean eventMode, fmi3Boolean earlyReturn, const fmi3ValueReference req[], size_t nreq,
        fmi3InstanceEnvironment env, fmi3LogMessageCallback log, void *intermediate) {
    S *s = calloc(1, sizeof(S));
    if (!s) return NULL;
    s->T = 0.13; s->step = 1.0f; s->end_at = -1; s->env = env; s->log = log;
    s->event_mode = eventMode; s->early_allowed = earlyReturn; s->crash_at = -1;
    return s;
}
EXPORT void fmi3FreeInstance(fmi3Instance c) { free(c); }
EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolDef, fmi3Float64 tol, fmi3Float64 start,
                                              fmi3Boolean stopDef, fmi3Float64 stop) {
    ((S *)c)->time = start; return fmi3OK;
}
EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { return fmi3OK; }
EXPORT fmi3Status fmi3Terminate(fmi3Instance c) { return fmi3OK; }
EXPORT fmi3Status fmi3Reset(fmi3Instance c) {
    S *s = c; s->x = s->y = 0; s->events = 0; s->terminated = 0; s->T = 0.13; s->step = 1.0f; s->end_at = -1;
    s->pending = s->handled = s->rogue = s->crash_in = 0; s->crash_at = -1;
    return fmi3OK;
}

static double *real(S *s, fmi3ValueReference vr) {
    switch (vr) { case 0: return &s->x; case 1: return &s->y; case 2: return &s->T; case 7: return &s->end_at;
                  case 8: return &s->time; case 11: return &s->crash_at; default: return NULL; }
}
static void crash(S *s, int in) { if (s->crash_in == in && s->crash_at >= 0 && s->time >= s->crash_at - 1e-12) raise(SIGSEGV); }
EXPORT fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float64 v[], size_t nv) {
    crash(c, 2);
    for (size_t i = 0; i < n; i++) { double *p = real(c, vr[i]); if (!p) return bad(c, "bad Float64 reference"); v[i] = *p; }
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float64 v[], size_t nv) {
    for (size_t i = 0; i < n; i++) {
        double *p = real(c, vr[i]);
        if (!p || vr[i] < 2) return bad(c, "not a settable Float64");
        *p = v[i];
    }
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetFloat32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Float32 v[], size_t nv) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 3) return bad(c, "bad Float32 reference"); v[i] = ((S *)c)->step; }
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetFloat32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Float32 v[], size_t nv) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 3) return bad(c, "bad Float32 reference"); ((S *)c)->step = v[i]; }
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Int32 v[], size_t nv) {
    crash(c, 3);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 4 && vr[i] != 9 && vr[i] != 12) return bad(c, "bad Int32 reference");
        v[i] = vr[i] == 4 ? ((S *)c)->events : vr[i] == 9 ? ((S *)c)->handled : ((S *)c)->crash_in;
    }
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Int32 v[], size_t nv) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 12) return bad(c, "not a settable Int32"); ((S *)c)->crash_in = v[i]; }
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3Boolean v[], size_t nv) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 5 && vr[i] != 10) return bad(c, "bad Boolean reference");
        v[i] = vr[i] == 5 ? ((S *)c)->frozen : ((S *)c)->rogue;
    }
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3Boolean v[], size_t nv) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 5 && vr[i] != 10) return bad(c, "bad Boolean reference");
        if (vr[i] == 5) ((S *)c)->frozen = v[i]; else ((S *)c)->rogue = v[i];
    }
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t n, fmi3String v[], size_t nv) {
    for (size_t i = 0; i < n; i++) { if (vr[i] != 6) return bad(c, "bad String reference"); v[i] = ((S *)c)->label; }
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t n, const fmi3String v[], size_t nv) {
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 6) return bad(c, "bad String reference");
        snprintf(((S *)c)->label, sizeof ((S *)c)->label, "%s", v[i] ? v[i] : "");
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noPrior, fmi3Boolean *eventNeeded,
                             fmi3Boolean *terminate, fmi3Boolean *early, fmi3Float64 *last) {
    S *s = c;
    double t_end = t + h;
    *eventNeeded = fmi3False; *early = fmi3False; *terminate = fmi3False;
    s->time = t;
    if (s->pending) return bad(s, "fmi3DoStep with an event not handled");
    s->time = t;
    crash(s, 1);
    while (s->time < t_end) {
        double next = (s->events + 1) * s->T, tn = t_end;
        if (!s->frozen && next < tn + 1e-9 * h) tn = next < tn ? next : tn;  /* an event within rounding of the end */
        s->x += (tn - s->time) * s->y;
        s->time = tn;
        if (!s->frozen && tn >= next - 1e-9 * h) {
            int inside = tn < t_end - 1e-9 * h;
            if (s->event_mode) {  /* the master's event mode steps the staircase (fmi3UpdateDiscreteStates) */
                s->pending = 1; *eventNeeded = fmi3True;
                if (inside && s->early_allowed) { *early = fmi3True; *last = tn; return fmi3OK; }
                if (inside) return bad(s, "an event inside the step, and no early return allowed");
                break;
            }
            s->events++; s->y = s->events * (double)s->step;
            if (inside && s->rogue) { *early = fmi3True; *last = tn; return fmi3OK; }  /* against the standard */
        }
        if (tn >= t_end) break;
    }
    s->time = t_end;
    *last = t_end;
    if (s->end_at >= 0 && t_end >= s->end_at - 1e-12) { *terminate = fmi3True; s->terminated = 1; }
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *st) {
    S *copy = *st ? *st : malloc(sizeof(S));
    if (!copy) return bad(c, "out of memory");
    memcpy(copy, c, sizeof(S)); *st = copy; return fmi3OK;
}
EXPORT fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState st) { memcpy(c, st, sizeof(S)); return fmi3OK; }
EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *st) { free(*st); *st = NULL; return fmi3OK; }
EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState st, size_t *size) { *size = sizeof(S); return fmi3OK; }
EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState st, fmi3Byte b[], size_t size) {
    if (size < sizeof(S)) return bad(c, "buffer too small");
    memcpy(b, st, sizeof(S)); return fmi3OK;
}
EXPORT fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte b[], size_t size, fmi3FMUState *st) {
    if (size != sizeof(S)) return bad(c, "wrong size");
    S *copy = malloc(sizeof(S)); if (!copy) return bad(c, "out of memory");
    memcpy(copy, b, sizeof(S)); *st = copy; return fmi3OK;
}

/* not this FMU's: fmi3Error */
EXPORT int fmi3InstantiateModelExchange(void) { return fmi3Error; }
EXPORT int fmi3InstantiateScheduledExecution(void) { return fmi3Error; }
EXPORT fmi3Status fmi3EnterEventMode(fmi3Instance c) { return ((S *)c)->event_mode ? fmi3OK : bad(c, "no event mode"); }
EXPORT fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needed, fmi3Boolean *terminate,
        fmi3Boolean *nominals, fmi3Boolean *values, fmi3Boolean *nextDefined, fmi3Float64 *next) {
    S *s = c;
    *needed = *terminate = *nominals = *nextDefined = fmi3False; *next = 0; *values = s->pending;
    if (s->pending) { s->pending = 0; s->events++; s->handled++; s->y = s->events * (double)s->step; }
    return fmi3OK;
}
EXPORT fmi3Status fmi3EnterStepMode(fmi3Instance c) { return ((S *)c)->pending ? bad(c, "an event not handled") : fmi3OK; }
EXPORT int fmi3GetInt8(void) { return fmi3Error; }
EXPORT int fmi3GetUInt8(void) { return fmi3Error; }
EXPORT int fmi3GetInt16(void) { return fmi3Error; }
EXPORT int fmi3GetUInt16(void) { return fmi3Error; }
EXPORT int fmi3GetUInt32(void) { return fmi3Error; }
EXPORT int fmi3GetInt64(void) { return fmi3Error; }
EXPORT int fmi3GetUInt64(void) { return fmi3Error; }
EXPORT int fmi3GetBinary(void) { return fmi3Error; }
EXPORT int fmi3GetClock(void) { return fmi3Error; }
EXPORT int fmi3SetInt8(void) { return fmi3Error; }
EXPORT int fmi3SetUInt8(void) { return fmi3Error; }
EXPORT int fmi3SetInt16(void) { return fmi3Error; }
EXPORT int fmi3SetUInt16(void) { return fmi3Error; }
EXPORT int fmi3SetUInt32(void) { return fmi3Error; }
EXPORT int fmi3SetInt64(void) { return fmi3Error; }
EXPORT int fmi3SetUInt64(void) { return fmi3Error; }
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
EXPORT int fmi3EnterContinuousTimeMode(void) { return fmi3Error; }
EXPORT int fmi3CompletedIntegratorStep(void) { return fmi3Error; }
EXPORT int fmi3SetTime(void) { return fmi3Error; }
EXPORT int fmi3SetContinuousStates(void) { return fmi3Error; }
EXPORT int fmi3GetContinuousStateDerivatives(void) { return fmi3Error; }
EXPORT int fmi3GetEventIndicators(void) { return fmi3Error; }
EXPORT int fmi3GetContinuousStates(void) { return fmi3Error; }
EXPORT int fmi3GetNominalsOfContinuousStates(void) { return fmi3Error; }
EXPORT int fmi3GetNumberOfEventIndicators(void) { return fmi3Error; }
EXPORT int fmi3GetNumberOfContinuousStates(void) { return fmi3Error; }
EXPORT int fmi3GetOutputDerivatives(void) { return fmi3Error; }
EXPORT int fmi3ActivateModelPartition(void) { return fmi3Error; }
