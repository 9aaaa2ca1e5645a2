/*
 * A quarter car (fo-skyhook-2018 eq. (1), (2)) as an FMI 2.0 model-exchange FMU, written by hand for railtune's
 * tests of FMU import: m zm'' = -k_s (z_m - z_r) + F, states d = z_m - z_r and v = zm'. It is an outside model
 * railtune has never seen: its own variable names, value references and parameters.
 */
#include <string.h>

#include "fmi2Functions.h"

enum { VR_M, VR_KS, VR_D, VR_DER_D, VR_V, VR_DER_V, VR_V_TRACK, VR_F, VR_A_BODY, VR_DEFL, N_VR };

static const char GUID[] = "{8c4e810f-3df3-4a00-8276-176fa3c9f000}";

typedef struct {
    double r[N_VR];
    fmi2CallbackFunctions cb;
    double time;
} Model;

static void update(Model *m)
{
    double mass = m->r[VR_M], k = m->r[VR_KS];
    m->r[VR_DER_D] = m->r[VR_V] - m->r[VR_V_TRACK];
    m->r[VR_DER_V] = (-k * m->r[VR_D] + m->r[VR_F]) / mass;
    m->r[VR_A_BODY] = m->r[VR_DER_V];
    m->r[VR_DEFL] = -m->r[VR_D];
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[])
{
    (void)c; (void)on; (void)n; (void)cat;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging)
{
    Model *m;
    (void)name; (void)location; (void)visible; (void)logging;
    if (type != fmi2ModelExchange || strcmp(guid, GUID) != 0) return NULL;
    m = (Model *)cb->allocateMemory(1, sizeof(Model));
    if (m == NULL) return NULL;
    m->cb = *cb;
    m->r[VR_M] = 30e3;
    m->r[VR_KS] = 700e3;
    m->time = 0.0;
    update(m);
    return m;
}

void fmi2FreeInstance(fmi2Component c) { ((Model *)c)->cb.freeMemory(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd,
                               fmi2Real t1)
{
    (void)td; (void)tol; (void)sd; (void)t1;
    ((Model *)c)->time = t0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { update((Model *)c); return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    size_t i;
    update((Model *)c);
    for (i = 0; i < n; ++i) {
        if (vr[i] >= N_VR) return fmi2Error;
        v[i] = ((Model *)c)->r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    size_t i;
    for (i = 0; i < n; ++i) {
        if (vr[i] >= N_VR) return fmi2Error;
        ((Model *)c)->r[vr[i]] = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[])
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[])
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n)
{ (void)c; (void)s; (void)n; return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n)
{ (void)c; (void)s; (void)b; (void)n; return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s)
{ (void)c; (void)s; (void)b; (void)n; return fmi2Error; }

/* d(unknown)/d(known) of the linear model */
static double partial(const Model *m, fmi2ValueReference unknown, fmi2ValueReference known)
{
    double mass = m->r[VR_M], k = m->r[VR_KS];
    switch (unknown) {
    case VR_DER_D: return known == VR_V ? 1.0 : known == VR_V_TRACK ? -1.0 : 0.0;
    case VR_DER_V:
    case VR_A_BODY: return known == VR_D ? -k / mass : known == VR_F ? 1.0 / mass : 0.0;
    case VR_DEFL: return known == VR_D ? -1.0 : 0.0;
    case VR_V: return known == VR_V ? 1.0 : 0.0;
    default: return 0.0;
    }
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknown[], size_t nu,
                                        const fmi2ValueReference known[], size_t nk, const fmi2Real dk[],
                                        fmi2Real du[])
{
    size_t i, j;
    for (i = 0; i < nu; ++i) {
        du[i] = 0.0;
        for (j = 0; j < nk; ++j) du[i] += partial((Model *)c, unknown[i], known[j]) * dk[j];
    }
    return fmi2OK;
}

fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e)
{
    (void)c;
    e->newDiscreteStatesNeeded = fmi2False;
    e->terminateSimulation = fmi2False;
    e->nominalsOfContinuousStatesChanged = fmi2False;
    e->valuesOfContinuousStatesChanged = fmi2False;
    e->nextEventTimeDefined = fmi2False;
    e->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet, fmi2Boolean *enter, fmi2Boolean *stop)
{
    (void)c; (void)noSet;
    *enter = fmi2False;
    *stop = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Model *)c)->time = t; return fmi2OK; }

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n)
{
    if (n != 2) return fmi2Error;
    ((Model *)c)->r[VR_D] = x[0];
    ((Model *)c)->r[VR_V] = x[1];
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n)
{
    if (n != 2) return fmi2Error;
    x[0] = ((Model *)c)->r[VR_D];
    x[1] = ((Model *)c)->r[VR_V];
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t n)
{
    if (n != 2) return fmi2Error;
    update((Model *)c);
    dx[0] = ((Model *)c)->r[VR_DER_D];
    dx[1] = ((Model *)c)->r[VR_DER_V];
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t n) { (void)c; (void)z; return n ? fmi2Error : fmi2OK; }

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n)
{
    size_t i;
    (void)c;
    for (i = 0; i < n; ++i) x[i] = 1.0;
    return fmi2OK;
}
