/* fmi2.h -- the FMI 2.0 co-simulation interface as the standard's text describes
 * it (Functional Mock-up Interface 2.0, chapters 2 and 4: the types, the
 * status codes, the callbacks and the functions an FMU exports), written for
 * hydrotherm's FMU and its test importer.  Only what they use; the names and
 * argument orders are the standard's, the text is this project's. */
#ifndef HT_FMI2_H
#define HT_FMI2_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* 2.1.2 platform-dependent types ("default" platform) */
typedef void* fmi2Component;
typedef void* fmi2ComponentEnvironment;
typedef void* fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char* fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0

/* 2.1.3 status */
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
/* 4.2.3 status kinds asked by fmi2Get*Status */
typedef enum {
  fmi2DoStepStatus,
  fmi2PendingStatus,
  fmi2LastSuccessfulTime,
  fmi2Terminated
} fmi2StatusKind;

/* 2.1.5 callbacks the environment hands to fmi2Instantiate */
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment env, fmi2String instanceName,
                                   fmi2Status status, fmi2String category, fmi2String message, ...);
typedef void* (*fmi2CallbackAllocateMemory)(size_t nobj, size_t size);
typedef void (*fmi2CallbackFreeMemory)(void* obj);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment env, fmi2Status status);
typedef struct {
  const fmi2CallbackLogger logger;
  const fmi2CallbackAllocateMemory allocateMemory;
  const fmi2CallbackFreeMemory freeMemory;
  const fmi2StepFinished stepFinished;
  const fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

/* The functions, as the environment finds them by name (dlsym): one X per
 * function, X(NAME, RETURN, PARAMETERS).  The FMU defines them; the importer
 * declares pointers of these types. */
#define HT_FMI2_FUNCTIONS(X)                                                                  \
  X(fmi2GetTypesPlatform, const char*, (void))                                                \
  X(fmi2GetVersion, const char*, (void))                                                      \
  X(fmi2SetDebugLogging, fmi2Status,                                                          \
    (fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]))\
  X(fmi2Instantiate, fmi2Component,                                                           \
    (fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,                           \
     fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,                  \
     fmi2Boolean visible, fmi2Boolean loggingOn))                                             \
  X(fmi2FreeInstance, void, (fmi2Component c))                                                \
  X(fmi2SetupExperiment, fmi2Status,                                                          \
    (fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,   \
     fmi2Boolean stopTimeDefined, fmi2Real stopTime))                                         \
  X(fmi2EnterInitializationMode, fmi2Status, (fmi2Component c))                               \
  X(fmi2ExitInitializationMode, fmi2Status, (fmi2Component c))                                \
  X(fmi2Terminate, fmi2Status, (fmi2Component c))                                             \
  X(fmi2Reset, fmi2Status, (fmi2Component c))                                                 \
  X(fmi2GetReal, fmi2Status,                                                                  \
    (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]))           \
  X(fmi2GetInteger, fmi2Status,                                                               \
    (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]))        \
  X(fmi2GetBoolean, fmi2Status,                                                               \
    (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]))        \
  X(fmi2GetString, fmi2Status,                                                                \
    (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]))         \
  X(fmi2SetReal, fmi2Status,                                                                  \
    (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]))     \
  X(fmi2SetInteger, fmi2Status,                                                               \
    (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]))  \
  X(fmi2SetBoolean, fmi2Status,                                                               \
    (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]))  \
  X(fmi2SetString, fmi2Status,                                                                \
    (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]))   \
  X(fmi2GetFMUstate, fmi2Status, (fmi2Component c, fmi2FMUstate * state))                     \
  X(fmi2SetFMUstate, fmi2Status, (fmi2Component c, fmi2FMUstate state))                       \
  X(fmi2FreeFMUstate, fmi2Status, (fmi2Component c, fmi2FMUstate * state))                    \
  X(fmi2SerializedFMUstateSize, fmi2Status,                                                   \
    (fmi2Component c, fmi2FMUstate state, size_t * size))                                     \
  X(fmi2SerializeFMUstate, fmi2Status,                                                        \
    (fmi2Component c, fmi2FMUstate state, fmi2Byte serializedState[], size_t size))           \
  X(fmi2DeSerializeFMUstate, fmi2Status,                                                      \
    (fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate* state))    \
  X(fmi2GetDirectionalDerivative, fmi2Status,                                                 \
    (fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,               \
     const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[],          \
     fmi2Real dvUnknown[]))                                                                   \
  X(fmi2SetRealInputDerivatives, fmi2Status,                                                  \
    (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],   \
     const fmi2Real value[]))                                                                 \
  X(fmi2GetRealOutputDerivatives, fmi2Status,                                                 \
    (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],   \
     fmi2Real value[]))                                                                       \
  X(fmi2DoStep, fmi2Status,                                                                   \
    (fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,     \
     fmi2Boolean noSetFMUStatePriorToCurrentPoint))                                           \
  X(fmi2CancelStep, fmi2Status, (fmi2Component c))                                            \
  X(fmi2GetStatus, fmi2Status, (fmi2Component c, const fmi2StatusKind s, fmi2Status* value))  \
  X(fmi2GetRealStatus, fmi2Status, (fmi2Component c, const fmi2StatusKind s, fmi2Real* value))\
  X(fmi2GetIntegerStatus, fmi2Status,                                                         \
    (fmi2Component c, const fmi2StatusKind s, fmi2Integer* value))                            \
  X(fmi2GetBooleanStatus, fmi2Status,                                                         \
    (fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value))                            \
  X(fmi2GetStringStatus, fmi2Status, (fmi2Component c, const fmi2StatusKind s, fmi2String* value))

/* The function types: fmi2DoStepTYPE, ... */
#define HT_FMI2_TYPEDEF(name, ret, args) typedef ret name##TYPE args;
HT_FMI2_FUNCTIONS(HT_FMI2_TYPEDEF)
#undef HT_FMI2_TYPEDEF

#ifdef __cplusplus
}
#endif

#endif /* HT_FMI2_H */
