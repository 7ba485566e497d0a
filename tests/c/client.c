/*
 * A small real C client of the HalfCar FMI 2.0 co-simulation ABI.
 *
 *   client <path/to/HalfCar.so> <GUID>
 *
 * Loads the shared library with dlopen(), looks every function up with dlsym() (typed through
 * the prototypes of the cbindgen header halfcar_fmi2.h), instantiates "c_client" as
 * co-simulation, runs the default bump scenario from t = 0 to 3.1 s with communication steps of
 * 1e-3 s, and prints
 *
 *   x_b <value at t = 3.1 s>
 *   peak_abs_x_b <max |x_b| over the samples t = 0, 1e-3, ..., 3.1>
 *
 * Exit status 0 only if every FMI call returned fmi2OK (and instantiate returned non-NULL).
 */
#include "harness.h"

/* Value reference of x_b: its 0-based position in modelDescription/HalfCar.xml. */
#define VR_X_B 28u

#define STEP 1e-3
#define N_STEPS 3100 /* 3.1 s */

static void logger(fmi2ComponentEnvironment env, fmi2String instanceName, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list args;
    (void)env;
    printf("[%s] %s %s: ", instanceName ? instanceName : "(null)", status_name(status),
           category ? category : "(null)");
    va_start(args, message);
    vprintf(message ? message : "(null)", args);
    va_end(args);
    printf("\n");
    fflush(stdout);
}

static fmi2Real abs_real(fmi2Real x) { return x < 0.0 ? -x : x; }

static void *alloc_mem(size_t nobj, size_t size) { return calloc(nobj, size); }
static void free_mem(void *obj) { free(obj); }

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s <HalfCar.so> <GUID>\n", argv[0]);
        return 2;
    }
    open_library(argv[1]);

    LOAD(fmi2GetVersion);
    LOAD(fmi2GetTypesPlatform);
    LOAD(fmi2Instantiate);
    LOAD(fmi2SetupExperiment);
    LOAD(fmi2EnterInitializationMode);
    LOAD(fmi2ExitInitializationMode);
    LOAD(fmi2DoStep);
    LOAD(fmi2GetReal);
    LOAD(fmi2Terminate);
    LOAD(fmi2FreeInstance);

    printf("fmi2GetVersion: %s, fmi2GetTypesPlatform: %s\n", p_fmi2GetVersion(),
           p_fmi2GetTypesPlatform());

    fmi2CallbackFunctions callbacks = {0};
    callbacks.logger = logger;
    callbacks.allocateMemory = alloc_mem;
    callbacks.freeMemory = free_mem;
    callbacks.stepFinished = NULL;
    callbacks.componentEnvironment = NULL;

    fmi2Component c = p_fmi2Instantiate("c_client", fmi2CoSimulation, argv[2], "", &callbacks,
                                        fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "fmi2Instantiate returned NULL\n");
        dlclose(lib);
        return 1;
    }

    OK(p_fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 10.0));
    OK(p_fmi2EnterInitializationMode(c));
    OK(p_fmi2ExitInitializationMode(c));

    const fmi2ValueReference vr[1] = {VR_X_B};
    fmi2Real x_b = 0.0, peak = 0.0;
    OK(p_fmi2GetReal(c, vr, 1, &x_b));
    peak = abs_real(x_b);
    for (int k = 0; k < N_STEPS && failures == 0; k++) {
        OK(p_fmi2DoStep(c, k * STEP, STEP, fmi2True));
        OK(p_fmi2GetReal(c, vr, 1, &x_b));
        if (abs_real(x_b) > peak) peak = abs_real(x_b);
    }
    printf("x_b %.17g\n", x_b);
    printf("peak_abs_x_b %.17g\n", peak);

    OK(p_fmi2Terminate(c));
    p_fmi2FreeInstance(c);
    dlclose(lib);
    return failures == 0 ? 0 : 1;
}
