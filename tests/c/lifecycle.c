/*
 * The whole life of one FMU through its C ABI, for a memory checker (valgrind memcheck):
 *
 *   lifecycle <FMU.so> <GUID> <resource URI> <inputs> <outputs> <states> <model exchange 0|1> <steps>
 *
 * <inputs>, <outputs>: comma-separated value references ("-" for none); <states>: the number of
 * continuous states. Co-Simulation: instantiate, set up, initialize, set inputs and their
 * derivatives, step, read outputs and output derivatives, take an FMU state, serialize it,
 * de-serialize it, restore both, free one, a few refused calls (their messages are logged),
 * reset, restore the other, step, terminate, free. Model Exchange (when offered): initialize,
 * event mode, continuous-time mode, states, derivatives, nominals, time, an integrator step, an
 * FMU state, terminate, free.
 *
 * Exit status 0 if every call that must succeed returned fmi2OK and every refused one fmi2Error.
 */
#include <string.h>

#include "harness.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    (void)name;
    (void)category;
    (void)message;
    (void)status;
}

static size_t parse_list(const char *text, fmi2ValueReference *out, size_t capacity) {
    size_t n = 0;
    if (strcmp(text, "-") == 0) return 0;
    const char *p = text;
    while (*p && n < capacity) {
        out[n++] = (fmi2ValueReference)strtoul(p, (char **)&p, 10);
        if (*p == ',') p++;
    }
    return n;
}

int main(int argc, char **argv) {
    if (argc != 9) {
        fprintf(stderr, "usage: %s <FMU.so> <GUID> <resources> <inputs> <outputs> <states> <me> <steps>\n", argv[0]);
        return 2;
    }
    const char *guid = argv[2], *resources = argv[3];
    fmi2ValueReference inputs[64], outputs[64];
    size_t ni = parse_list(argv[4], inputs, 64), no = parse_list(argv[5], outputs, 64);
    size_t nx = (size_t)atoi(argv[6]);
    int model_exchange = atoi(argv[7]);
    int steps = atoi(argv[8]);
    open_library(argv[1]);
    LOAD(fmi2Instantiate);
    LOAD(fmi2FreeInstance);
    LOAD(fmi2SetupExperiment);
    LOAD(fmi2EnterInitializationMode);
    LOAD(fmi2ExitInitializationMode);
    LOAD(fmi2Terminate);
    LOAD(fmi2Reset);
    LOAD(fmi2SetReal);
    LOAD(fmi2GetReal);
    LOAD(fmi2SetRealInputDerivatives);
    LOAD(fmi2GetRealOutputDerivatives);
    LOAD(fmi2DoStep);
    LOAD(fmi2GetFMUstate);
    LOAD(fmi2SetFMUstate);
    LOAD(fmi2FreeFMUstate);
    LOAD(fmi2SerializedFMUstateSize);
    LOAD(fmi2SerializeFMUstate);
    LOAD(fmi2DeSerializeFMUstate);
    LOAD(fmi2EnterEventMode);
    LOAD(fmi2NewDiscreteStates);
    LOAD(fmi2EnterContinuousTimeMode);
    LOAD(fmi2CompletedIntegratorStep);
    LOAD(fmi2SetTime);
    LOAD(fmi2SetContinuousStates);
    LOAD(fmi2GetDerivatives);
    LOAD(fmi2GetContinuousStates);
    LOAD(fmi2GetNominalsOfContinuousStates);

    fmi2CallbackFunctions callbacks = {0};
    callbacks.logger = logger;
    fmi2Real u[64], y[64], rates[64];
    fmi2Integer orders[64];
    for (size_t i = 0; i < 64; i++) {
        u[i] = 1e-3 * (double)(i + 1);
        rates[i] = 1e-2;
        orders[i] = 1;
    }
    const double h = 1e-3;

    /* ---- Co-Simulation */
    fmi2Component c = p_fmi2Instantiate("memcheck", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate (CS) returned NULL\n");
        return 1;
    }
    OK(p_fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    OK(p_fmi2EnterInitializationMode(c));
    OK(p_fmi2ExitInitializationMode(c));
    double t = 0.0;
    for (int k = 0; k < steps; k++) {
        if (ni) OK(p_fmi2SetReal(c, inputs, ni, u));
        if (ni) OK(p_fmi2SetRealInputDerivatives(c, inputs, ni, orders, rates));
        OK(p_fmi2DoStep(c, t, h, fmi2True));
        t += h;
        OK(p_fmi2GetReal(c, outputs, no, y));
        OK(p_fmi2GetRealOutputDerivatives(c, outputs, no, orders, y));
    }
    fmi2FMUstate state = NULL, restored = NULL;
    OK(p_fmi2GetFMUstate(c, &state));
    OK(p_fmi2GetFMUstate(c, &state)); /* overwritten in place */
    size_t size = 0;
    OK(p_fmi2SerializedFMUstateSize(c, state, &size));
    fmi2Byte *bytes = malloc(size);
    OK(p_fmi2SerializeFMUstate(c, state, bytes, size));
    OK(p_fmi2DeSerializeFMUstate(c, bytes, size, &restored));
    OK(p_fmi2DeSerializeFMUstate(c, bytes, size, &restored)); /* the old one freed */
    OK(p_fmi2SetFMUstate(c, state));
    OK(p_fmi2SetFMUstate(c, restored));
    bytes[size / 2] ^= 1;
    fmi2FMUstate corrupted = NULL;
    REFUSED(p_fmi2DeSerializeFMUstate(c, bytes, size, &corrupted));
    free(bytes);
    OK(p_fmi2FreeFMUstate(c, &restored));
    /* refused calls: each logs its reason */
    REFUSED(p_fmi2DoStep(c, t + 1.0, h, fmi2True));
    REFUSED(p_fmi2EnterEventMode(c));
    fmi2ValueReference unknown = 100000;
    REFUSED(p_fmi2GetReal(c, &unknown, 1, y));
    /* the state outlives a reset, brings the instance back without a second initialization (an
       H-infinity synthesis under valgrind is most of the run) and is freed with the instance */
    OK(p_fmi2Reset(c));
    OK(p_fmi2SetFMUstate(c, state));
    OK(p_fmi2DoStep(c, t, h, fmi2True));
    OK(p_fmi2Terminate(c));
    p_fmi2FreeInstance(c);
    p_fmi2FreeInstance(c); /* a second free is ignored */

    /* ---- Model Exchange */
    if (model_exchange) {
        fmi2Real x[64], dx[64];
        fmi2Boolean enter = 0, stop = 0;
        fmi2EventInfo info;
        fmi2Component m = p_fmi2Instantiate("memcheck", fmi2ModelExchange, guid, resources, &callbacks, fmi2False, fmi2True);
        if (!m) {
            fprintf(stderr, "fmi2Instantiate (ME) returned NULL\n");
            return 1;
        }
        OK(p_fmi2SetupExperiment(m, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        OK(p_fmi2EnterInitializationMode(m));
        OK(p_fmi2GetContinuousStates(m, x, nx));
        OK(p_fmi2ExitInitializationMode(m));
        OK(p_fmi2NewDiscreteStates(m, &info));
        OK(p_fmi2EnterContinuousTimeMode(m));
        OK(p_fmi2GetNominalsOfContinuousStates(m, x, nx));
        for (int k = 0; k < steps; k++) {
            OK(p_fmi2GetContinuousStates(m, x, nx));
            OK(p_fmi2GetDerivatives(m, dx, nx));
            for (size_t i = 0; i < nx; i++) x[i] += h * dx[i] + 1e-6;
            OK(p_fmi2SetTime(m, (k + 1) * h));
            if (ni) OK(p_fmi2SetReal(m, inputs, ni, u));
            OK(p_fmi2SetContinuousStates(m, x, nx));
            OK(p_fmi2CompletedIntegratorStep(m, fmi2True, &enter, &stop));
            OK(p_fmi2GetReal(m, outputs, no, y));
        }
        fmi2FMUstate me_state = NULL;
        OK(p_fmi2GetFMUstate(m, &me_state));
        REFUSED(p_fmi2DoStep(m, 0.0, h, fmi2True));
        OK(p_fmi2EnterEventMode(m));
        OK(p_fmi2Terminate(m));
        OK(p_fmi2Reset(m));
        p_fmi2FreeInstance(m);
    }
    dlclose(lib);
    return failures == 0 ? 0 : 1;
}
