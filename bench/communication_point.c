/* One FMU's communication points through its C ABI, the way a co-simulation master calls them:
 * fmi2SetReal(inputs) + fmi2DoStep(h) + fmi2GetReal(outputs), the inputs changing every step.
 * bench/callgrind.py runs it under valgrind --tool=callgrind for two step counts and divides the
 * difference of the instruction counts by the difference of the steps: the cost of one point,
 * without the set-up.
 *
 * usage: communication_point LIBRARY GUID STEP STEPS INPUT_VRS OUTPUT_VRS [SET_VR=VALUE ...]
 *        (value references comma-separated, "-" for none; the SET_VR=VALUE parameters are set
 *        before initialization: VR=VALUE a Real, VR:i=VALUE an Integer, bVR=VALUE a Boolean (0 or
 *        1); rVR=VALUE:RATE sets the
 *        Real input VR to VALUE with the input derivative RATE at every point, after the other
 *        inputs, so that a ramp through a switching surface repeats inside every step) */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
typedef struct {
    void (*logger)(void *, const char *, fmi2Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, fmi2Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*instantiate_t)(const char *, int, const char *, const char *, const fmi2CallbackFunctions *, int, int);
typedef fmi2Status (*setup_t)(fmi2Component, int, double, double, int, double);
typedef fmi2Status (*component_t)(fmi2Component);
typedef fmi2Status (*set_real_t)(fmi2Component, const fmi2ValueReference *, size_t, const double *);
typedef fmi2Status (*set_integer_t)(fmi2Component, const fmi2ValueReference *, size_t, const int *);
typedef fmi2Status (*set_boolean_t)(fmi2Component, const fmi2ValueReference *, size_t, const int *);
typedef fmi2Status (*set_derivatives_t)(fmi2Component, const fmi2ValueReference *, size_t, const int *, const double *);
typedef fmi2Status (*get_real_t)(fmi2Component, const fmi2ValueReference *, size_t, double *);
typedef fmi2Status (*do_step_t)(fmi2Component, double, double, int);
typedef void (*free_t)(fmi2Component);

static void logger(void *env, const char *name, fmi2Status status, const char *category, const char *message, ...) {
    (void)env;
    fprintf(stderr, "%s [%d] %s: %s\n", name, status, category, message);
}

static size_t parse_list(const char *text, fmi2ValueReference *out, size_t max) {
    size_t n = 0;
    char *copy = strdup(text), *save = NULL;
    for (char *token = strtok_r(copy, ",", &save); token && n < max; token = strtok_r(NULL, ",", &save)) {
        out[n++] = (fmi2ValueReference)strtoul(token, NULL, 10);
    }
    free(copy);
    return n;
}

static void *symbol(void *library, const char *name) {
    void *f = dlsym(library, name);
    if (!f) {
        fprintf(stderr, "missing %s\n", name);
        exit(2);
    }
    return f;
}

int main(int argc, char **argv) {
    if (argc < 7) {
        fprintf(stderr, "usage: %s LIBRARY GUID STEP STEPS INPUT_VRS OUTPUT_VRS [VR=VALUE ...]\n", argv[0]);
        return 2;
    }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "%s\n", dlerror());
        return 2;
    }
    double step = atof(argv[3]);
    long steps = atol(argv[4]);
    fmi2ValueReference inputs[64], outputs[64];
    size_t n_in = strcmp(argv[5], "-") ? parse_list(argv[5], inputs, 64) : 0;
    size_t n_out = parse_list(argv[6], outputs, 64);
    double in[64] = {0}, out[64];

    instantiate_t instantiate = (instantiate_t)symbol(library, "fmi2Instantiate");
    setup_t setup = (setup_t)symbol(library, "fmi2SetupExperiment");
    component_t enter = (component_t)symbol(library, "fmi2EnterInitializationMode");
    component_t exit_init = (component_t)symbol(library, "fmi2ExitInitializationMode");
    set_real_t set_real = (set_real_t)symbol(library, "fmi2SetReal");
    set_integer_t set_integer = (set_integer_t)symbol(library, "fmi2SetInteger");
    set_boolean_t set_boolean = (set_boolean_t)symbol(library, "fmi2SetBoolean");
    set_derivatives_t set_derivatives = (set_derivatives_t)symbol(library, "fmi2SetRealInputDerivatives");
    fmi2ValueReference ramp_vr = 0;
    double ramp_value = 0.0, ramp_rate = 0.0;
    int ramp = 0, order = 1;
    get_real_t get_real = (get_real_t)symbol(library, "fmi2GetReal");
    do_step_t do_step = (do_step_t)symbol(library, "fmi2DoStep");
    free_t free_instance = (free_t)symbol(library, "fmi2FreeInstance");

    fmi2CallbackFunctions callbacks = {logger, NULL, NULL, NULL, NULL};
    fmi2Component c = instantiate("bench", 1, argv[2], "", &callbacks, 0, 0);
    if (!c || setup(c, 0, 0.0, 0.0, 0, 0.0) || enter(c)) return 1;
    for (int i = 7; i < argc; i++) {
        const char *arg = argv[i];
        char kind = (arg[0] == 'b' || arg[0] == 'r') ? arg[0] : 0;
        char *end = NULL;
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(kind ? arg + 1 : arg, &end, 10);
        char *equals = strchr(arg, '=');
        if (!kind && end && strncmp(end, ":i=", 3) == 0) {
            int value = atoi(end + 3);
            if (set_integer(c, &vr, 1, &value)) return 1;
            continue;
        }
        double value = equals ? atof(equals + 1) : 0.0;
        if (kind == 'b') {
            int flag = value != 0.0;
            if (set_boolean(c, &vr, 1, &flag)) return 1;
        } else if (kind == 'r') {
            char *colon = equals ? strchr(equals, ':') : NULL;
            ramp = 1;
            ramp_vr = vr;
            ramp_value = value;
            ramp_rate = colon ? atof(colon + 1) : 0.0;
        } else if (set_real(c, &vr, 1, &value)) {
            return 1;
        }
    }
    if (exit_init(c)) return 1;
    double checksum = 0.0, t = 0.0;
    for (long k = 0; k < steps; k++) {
        for (size_t i = 0; i < n_in; i++) in[i] = 1e-4 * (double)((k + i) % 17);
        if (n_in && set_real(c, inputs, n_in, in)) return 1;
        if (ramp && (set_real(c, &ramp_vr, 1, &ramp_value) || set_derivatives(c, &ramp_vr, 1, &order, &ramp_rate))) return 1;
        if (do_step(c, t, step, 1)) return 1;
        t += step;
        if (get_real(c, outputs, n_out, out)) return 1;
        checksum += out[0];
    }
    printf("%.17g\n", checksum);
    free_instance(c);
    dlclose(library);
    return 0;
}
