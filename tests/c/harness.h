/*
 * What the C programs of tests/c share: the FMU's shared library opened with dlopen(), its
 * functions looked up with dlsym() and typed through the prototypes of the cbindgen header
 * halfcar_fmi2.h, and the count of calls that did not return the status they must.
 */
#ifndef HALFCAR_TESTS_HARNESS_H
#define HALFCAR_TESTS_HARNESS_H

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "halfcar_fmi2.h"

static void *lib;
static int failures;

/* dlopen(path), or exit status 2 with the reason. */
static void open_library(const char *path) {
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen(%s): %s\n", path, dlerror());
        exit(2);
    }
}

static void *sym(const char *name) {
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "dlsym(%s): %s\n", name, dlerror());
        exit(2);
    }
    return p;
}

/* p_<name>: the library's function <name>, with the header's prototype. */
#define LOAD(name) __typeof__(name) *p_##name = (__typeof__(name) *)sym(#name)

static const char *status_name(fmi2Status s) {
    switch (s) {
    case fmi2OK: return "OK";
    case fmi2Warning: return "Warning";
    case fmi2Discard: return "Discard";
    case fmi2Error: return "Error";
    case fmi2Fatal: return "Fatal";
    case fmi2Pending: return "Pending";
    default: return "?";
    }
}

static void expect(const char *what, fmi2Status status, fmi2Status wanted) {
    if (status != wanted) {
        fprintf(stderr, "%s returned %s (%d), expected %s\n", what, status_name(status), (int)status,
                status_name(wanted));
        failures++;
    }
}

/* A call that must succeed, and one that must be refused. */
#define OK(call) expect(#call, call, fmi2OK)
#define REFUSED(call) expect(#call, call, fmi2Error)

#endif
