/*
 * call_order.c - every FMI 2.0 co-simulation function called in every state an instance can be
 * put in, checked against the standard's calling sequence (FMI 2.0.4, section 4.2.4).
 *
 * For each (function, state) pair a new instance of the FMU is driven into the state, the
 * function is called once with valid arguments, and its status is compared with what the
 * standard allows there: a call out of order must return fmi2Error and say so through the
 * logger; a call in order returns what it means (fmi2OK; fmi2Discard for a status the FMU cannot
 * give). Then every function is called with a NULL instance (fmi2Error, never a crash), and the
 * two statuses a master asks after a refused step are checked for their values. The
 * states: instantiated, initialization mode, step complete, step failed (a refused step),
 * terminated, error (initialisation refused). fmi2DoStep is never asynchronous here, so there is
 * no stepInProgress or stepCanceled; fatal needs an instance that cannot be rebuilt.
 *
 * Build: cc -std=c99 -Wall -Wextra -pedantic -I <FMI 2.0 headers> -o call_order call_order.c -ldl
 *
 * Usage: call_order FMU_DIR MODEL_IDENTIFIER GUID VR_STEP VR_SECTIONS VR_INPUT
 *
 *   FMU_DIR       the unzipped Line FMU
 *   VR_STEP       value reference of its Real communication_step
 *   VR_SECTIONS   of its Integer sections (set to -1 to reach the error state)
 *   VR_INPUT      of a Real input (a.p)
 *
 * The Line has no Boolean or String variable: those four functions are called with none (n = 0).
 *
 * Output: one line per pair, "function state: status (expected ...)", then
 * "pairs P, mismatches M, null-instance calls N". Exit status 0 when M is 0, 1 otherwise, 2 for
 * wrong arguments or an FMU that does not load.
 */

#define _XOPEN_SOURCE 700

#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"

enum { INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR_STATE, STATES };
static const char *STATE_NAMES[STATES] = {"instantiated", "initialization mode", "step complete", "step failed",
                                          "terminated", "error"};
#define S(x) (1 << (x))
#define ANY (S(INSTANTIATED) | S(INITIALIZATION) | S(STEP_COMPLETE) | S(STEP_FAILED) | S(TERMINATED) | S(ERROR_STATE))
#define READABLE (S(INITIALIZATION) | S(STEP_COMPLETE) | S(STEP_FAILED) | S(TERMINATED) | S(ERROR_STATE))
#define WRITABLE (S(INSTANTIATED) | S(INITIALIZATION) | S(STEP_COMPLETE))
#define STATUS (S(STEP_COMPLETE) | S(STEP_FAILED) | S(TERMINATED))
static const char *STATUS_NAMES[] = {"fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending"};

static struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetDebugLoggingTYPE *setDebugLogging;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2GetRealTYPE *getReal;
    fmi2GetIntegerTYPE *getInteger;
    fmi2GetBooleanTYPE *getBoolean;
    fmi2GetStringTYPE *getString;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetBooleanTYPE *setBoolean;
    fmi2SetStringTYPE *setString;
    fmi2GetFMUstateTYPE *getFMUstate;
    fmi2SetFMUstateTYPE *setFMUstate;
    fmi2FreeFMUstateTYPE *freeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *serializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *serializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *deSerializeFMUstate;
    fmi2GetDirectionalDerivativeTYPE *getDirectionalDerivative;
    fmi2SetRealInputDerivativesTYPE *setRealInputDerivatives;
    fmi2GetRealOutputDerivativesTYPE *getRealOutputDerivatives;
    fmi2DoStepTYPE *doStep;
    fmi2CancelStepTYPE *cancelStep;
    fmi2GetStatusTYPE *getStatus;
    fmi2GetRealStatusTYPE *getRealStatus;
    fmi2GetIntegerStatusTYPE *getIntegerStatus;
    fmi2GetBooleanStatusTYPE *getBooleanStatus;
    fmi2GetStringStatusTYPE *getStringStatus;
} f;

static const char *NAMES[] = {"fmi2Instantiate", "fmi2FreeInstance", "fmi2SetDebugLogging", "fmi2SetupExperiment",
                              "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset",
                              "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal",
                              "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate",
                              "fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize",
                              "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative",
                              "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep",
                              "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
                              "fmi2GetBooleanStatus", "fmi2GetStringStatus"};

static char location[4200];
static const char *identifier, *guid;
static fmi2ValueReference vr_step, vr_sections, vr_input;
static int errors_logged = 0;
static fmi2Byte serialized[1 << 20]; /* the saved state, serialised (fmi2DeSerializeFMUstate's input) */
static size_t serialized_size = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    (void)name;
    (void)category;
    (void)message;
    if (status == fmi2Error) errors_logged++;
}

static const fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

/* A new instance driven into `state`; its step in *step. NULL if that fails (reported). */
static fmi2Component in_state(int state, fmi2Real *step) {
    fmi2Component c = f.instantiate("probe", fmi2CoSimulation, guid, location, &CALLBACKS, fmi2False, fmi2False);
    fmi2Integer bad = -1;
    int ok = c != NULL;
    *step = 0.0;
    if (ok && state == ERROR_STATE) ok = f.setInteger(c, &vr_sections, 1, &bad) == fmi2OK;
    if (ok && state >= INITIALIZATION) ok = f.setupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK;
    if (ok && state >= INITIALIZATION) ok = f.enterInitializationMode(c) == fmi2OK;
    if (ok && state >= INITIALIZATION) ok = f.getReal(c, &vr_step, 1, step) == fmi2OK;
    if (ok && state == ERROR_STATE) return f.exitInitializationMode(c) == fmi2Error ? c : NULL;
    if (ok && state >= STEP_COMPLETE) ok = f.exitInitializationMode(c) == fmi2OK;
    if (ok && state == STEP_FAILED) ok = f.doStep(c, 0.0, *step, fmi2True) == fmi2OK; /* then a step that */
    if (ok && state == STEP_FAILED) ok = f.doStep(c, *step, *step * 1.5, fmi2True) == fmi2Discard; /* changes */
    if (ok && state == TERMINATED) ok = f.terminate(c) == fmi2OK;
    if (!ok) fprintf(stderr, "cannot put an instance into the state '%s'\n", STATE_NAMES[state]);
    return ok ? c : NULL;
}

/* Call function number `fn` on c (in `state`, its step `step`, `saved` a state of it); its status. */
static fmi2Status call(int fn, fmi2Component c, fmi2Real step, fmi2FMUstate saved) {
    fmi2Real real = 1e6, out[1];
    fmi2Integer integer = 4, iout[1], order = 1;
    fmi2Boolean boolean = fmi2False, bout[1];
    fmi2String string = "", sout[1];
    fmi2Status status;
    fmi2FMUstate state = NULL;
    fmi2Byte buffer[1 << 16];
    size_t size = 0;
    switch (fn) {
    case 1: f.freeInstance(c); return fmi2OK;
    case 2: return f.setDebugLogging(c, fmi2False, 0, NULL);
    case 3: return f.setupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    case 4: return f.enterInitializationMode(c);
    case 5: return f.exitInitializationMode(c);
    case 6: return f.terminate(c);
    case 7: return f.reset(c);
    case 8: return f.getReal(c, &vr_step, 1, out);
    case 9: return f.getInteger(c, &vr_sections, 1, iout);
    case 10: return f.getBoolean(c, NULL, 0, bout);
    case 11: return f.getString(c, NULL, 0, sout);
    case 12: return f.setReal(c, &vr_input, 1, &real);
    case 13: return f.setInteger(c, &vr_sections, 1, &integer);
    case 14: return f.setBoolean(c, NULL, 0, &boolean);
    case 15: return f.setString(c, NULL, 0, &string);
    case 16:
        status = f.getFMUstate(c, &state);
        if (state != NULL) f.freeFMUstate(c, &state);
        return status;
    case 17: return f.setFMUstate(c, saved);
    case 18:
        state = NULL;
        return f.freeFMUstate(c, &state);
    case 19: return f.serializedFMUstateSize(c, saved, &size);
    case 20: return f.serializeFMUstate(c, saved, buffer, sizeof buffer);
    case 21:
        status = f.deSerializeFMUstate(c, serialized, serialized_size, &state);
        if (state != NULL) f.freeFMUstate(c, &state);
        return status;
    case 22: return f.getDirectionalDerivative(c, &vr_step, 1, &vr_input, 1, &real, out);
    case 23: return f.setRealInputDerivatives(c, &vr_input, 1, &order, &real);
    case 24: return f.getRealOutputDerivatives(c, &vr_step, 1, &order, out);
    case 25: return f.doStep(c, 0.0, step, fmi2True);
    case 26: return f.cancelStep(c);
    case 27: return f.getStatus(c, fmi2DoStepStatus, &status);
    case 28: return f.getRealStatus(c, fmi2LastSuccessfulTime, out);
    case 29: return f.getIntegerStatus(c, fmi2DoStepStatus, iout);
    case 30: return f.getBooleanStatus(c, fmi2Terminated, bout);
    case 31: return f.getStringStatus(c, fmi2PendingStatus, sout);
    default: return fmi2Fatal;
    }
}

/* The states function number `fn` may be called in, and its status there. */
static int allowed(int fn, fmi2Status *expected) {
    static const int STATES_OF[] = {0, ANY, ANY, S(INSTANTIATED), S(INSTANTIATED), S(INITIALIZATION),
                                    S(STEP_COMPLETE) | S(STEP_FAILED), ANY, READABLE, READABLE, READABLE, READABLE,
                                    WRITABLE, WRITABLE, WRITABLE, WRITABLE, ANY, ANY, ANY, ANY, ANY, ANY,
                                    0, 0, 0, S(STEP_COMPLETE), 0, STATUS, STATUS, STATUS, STATUS, STATUS};
    *expected = (fn == 27 || fn == 29 || fn == 31) ? fmi2Discard : fmi2OK;
    return STATES_OF[fn];
}

static void *symbol(void *library, const char *name) {
    void *p = dlsym(library, name);
    if (p == NULL) {
        fprintf(stderr, "the FMU has no %s\n", name);
        exit(2);
    }
    return p;
}

static void load(const char *folder) {
    char path[4200];
    void *lib, **slots = (void **)&f;
    size_t i;
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", folder, identifier);
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        fprintf(stderr, "cannot load %s: %s\n", path, dlerror());
        exit(2);
    }
    for (i = 0; i < sizeof NAMES / sizeof NAMES[0]; i++) slots[i] = symbol(lib, NAMES[i]);
    snprintf(location, sizeof location, "file://%s/resources", folder);
}

/* What fmi2GetRealStatus(fmi2LastSuccessfulTime) and fmi2GetBooleanStatus(fmi2Terminated) say
 * after a step taken and after a step refused: the end of the step taken, and whether one was
 * refused. The number of wrong answers. */
static int status_values(void) {
    fmi2Real step, time = -1.0;
    fmi2Boolean stop = fmi2True;
    int wrong = 0;
    fmi2Component c = in_state(STEP_FAILED, &step);
    if (c == NULL || f.getRealStatus(c, fmi2LastSuccessfulTime, &time) != fmi2OK || time != step ||
        f.getBooleanStatus(c, fmi2Terminated, &stop) != fmi2OK || stop != fmi2True) {
        printf("after a refused step: last successful time %.17g (expected %.17g), terminated %d (expected 1)"
               "  MISMATCH\n", time, step, (int)stop);
        wrong++;
    }
    if (c != NULL) f.freeInstance(c);
    c = in_state(STEP_COMPLETE, &step);
    if (c == NULL || f.doStep(c, 0.0, step, fmi2True) != fmi2OK ||
        f.getRealStatus(c, fmi2LastSuccessfulTime, &time) != fmi2OK || time != step ||
        f.getBooleanStatus(c, fmi2Terminated, &stop) != fmi2OK || stop != fmi2False) {
        printf("after a step: last successful time %.17g (expected %.17g), terminated %d (expected 0)  MISMATCH\n",
               time, step, (int)stop);
        wrong++;
    }
    if (c != NULL) f.freeInstance(c);
    return wrong;
}

/* Every function with a NULL instance: fmi2Error (fmi2FreeInstance: nothing). */
static int null_calls(fmi2FMUstate saved) {
    int fn, wrong = 0;
    for (fn = 1; fn < (int)(sizeof NAMES / sizeof NAMES[0]); fn++) {
        fmi2Status status = call(fn, NULL, 1e-4, saved);
        if (fn != 1 && status != fmi2Error) {
            printf("%s with no instance: %s (expected fmi2Error)\n", NAMES[fn], STATUS_NAMES[status]);
            wrong++;
        }
    }
    return wrong;
}

int main(int argc, char **argv) {
    int fn, state, pairs = 0, wrong = 0, nulls;
    fmi2Real step;
    fmi2FMUstate saved = NULL;
    fmi2Component keeper;
    if (argc != 7) {
        fprintf(stderr, "usage: call_order FMU_DIR MODEL_IDENTIFIER GUID VR_STEP VR_SECTIONS VR_INPUT\n");
        return 2;
    }
    identifier = argv[2];
    guid = argv[3];
    vr_step = (fmi2ValueReference)strtoul(argv[4], NULL, 10);
    vr_sections = (fmi2ValueReference)strtoul(argv[5], NULL, 10);
    vr_input = (fmi2ValueReference)strtoul(argv[6], NULL, 10);
    load(argv[1]);
    keeper = in_state(STEP_COMPLETE, &step); /* its state is the one every fmi2SetFMUstate sets */
    if (keeper == NULL || f.getFMUstate(keeper, &saved) != fmi2OK ||
        f.serializedFMUstateSize(keeper, saved, &serialized_size) != fmi2OK || serialized_size > sizeof serialized ||
        f.serializeFMUstate(keeper, saved, serialized, serialized_size) != fmi2OK) {
        fprintf(stderr, "cannot save and serialise a state of the FMU\n");
        return 2;
    }
    for (fn = 1; fn < (int)(sizeof NAMES / sizeof NAMES[0]); fn++) {
        for (state = 0; state < STATES; state++) {
            fmi2Status expected, status;
            int in_order = allowed(fn, &expected) & S(state), logged;
            fmi2Component c = in_state(state, &step);
            if (c == NULL) return 2;
            logged = errors_logged;
            status = call(fn, c, step, saved);
            if (!in_order) expected = fmi2Error;
            pairs++;
            printf("%s %s: %s (expected %s)%s\n", NAMES[fn], STATE_NAMES[state], STATUS_NAMES[status],
                   STATUS_NAMES[expected], status == expected ? "" : "  MISMATCH");
            if (status != expected) wrong++;
            if (!in_order && errors_logged == logged) {
                printf("%s %s: refused without a message  MISMATCH\n", NAMES[fn], STATE_NAMES[state]);
                wrong++;
            }
            if (fn != 1) f.freeInstance(c);
        }
    }
    nulls = null_calls(saved);
    wrong += status_values();
    f.freeFMUstate(keeper, &saved);
    f.freeInstance(keeper);
    printf("pairs %d, mismatches %d, null-instance calls %d wrong\n", pairs, wrong, nulls);
    return wrong || nulls ? 1 : 0;
}
