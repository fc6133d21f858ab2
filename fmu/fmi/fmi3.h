/* fmi3.h -- the FMI 3.0 co-simulation interface as the standard's text describes
 * it (Functional Mock-up Interface 3.0, chapters 2 and 4: the types, the status
 * codes, the callbacks and the functions of the common and co-simulation
 * interfaces), written for hydrotherm's FMU and its test importer.  The names
 * and argument orders are the standard's, the text is this project's. */
#ifndef HT_FMI3_H
#define HT_FMI3_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef void* fmi3Instance;
typedef void* fmi3InstanceEnvironment;
typedef void* fmi3FMUState;
typedef uint32_t fmi3ValueReference;
typedef float fmi3Float32;
typedef double fmi3Float64;
typedef int8_t fmi3Int8;
typedef uint8_t fmi3UInt8;
typedef int16_t fmi3Int16;
typedef uint16_t fmi3UInt16;
typedef int32_t fmi3Int32;
typedef uint32_t fmi3UInt32;
typedef int64_t fmi3Int64;
typedef uint64_t fmi3UInt64;
typedef bool fmi3Boolean;
typedef char fmi3Char;
typedef const fmi3Char* fmi3String;
typedef uint8_t fmi3Byte;
typedef const fmi3Byte* fmi3Binary;
typedef bool fmi3Clock;

typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef enum { fmi3Independent, fmi3Constant, fmi3Fixed, fmi3Tunable, fmi3Discrete, fmi3Dependent } fmi3DependencyKind;
typedef enum { fmi3IntervalNotYetKnown, fmi3IntervalUnchanged, fmi3IntervalChanged } fmi3IntervalQualifier;

typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment env, fmi3Status status,
                                       fmi3String category, fmi3String message);
typedef void (*fmi3IntermediateUpdateCallback)(
    fmi3InstanceEnvironment env, fmi3Float64 intermediateUpdateTime,
    fmi3Boolean intermediateVariableSetRequested, fmi3Boolean intermediateVariableGetAllowed,
    fmi3Boolean intermediateStepFinished, fmi3Boolean canReturnEarly,
    fmi3Boolean* earlyReturnRequested, fmi3Float64* earlyReturnTime);
typedef void (*fmi3ClockUpdateCallback)(fmi3InstanceEnvironment env);
typedef void (*fmi3LockPreemptionCallback)(void);
typedef void (*fmi3UnlockPreemptionCallback)(void);

/* The getters and setters of the scalar types: X(TYPE NAME, C TYPE). */
#define HT_FMI3_SCALARS(X)                                                                  \
  X(Float32, fmi3Float32) X(Float64, fmi3Float64) X(Int8, fmi3Int8) X(UInt8, fmi3UInt8)     \
  X(Int16, fmi3Int16) X(UInt16, fmi3UInt16) X(Int32, fmi3Int32) X(UInt32, fmi3UInt32)       \
  X(Int64, fmi3Int64) X(UInt64, fmi3UInt64) X(Boolean, fmi3Boolean) X(String, fmi3String)

/* The functions the co-simulation FMU exports and the test importer uses:
 * X(NAME, RETURN, PARAMETERS). */
#define HT_FMI3_FUNCTIONS(X)                                                                  \
  X(fmi3GetVersion, const char*, (void))                                                      \
  X(fmi3SetDebugLogging, fmi3Status,                                                          \
    (fmi3Instance i, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[]))\
  X(fmi3InstantiateCoSimulation, fmi3Instance,                                                \
    (fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,         \
     fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,                   \
     fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],\
     size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,      \
     fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate))   \
  X(fmi3FreeInstance, void, (fmi3Instance i))                                                 \
  X(fmi3EnterInitializationMode, fmi3Status,                                                  \
    (fmi3Instance i, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,                     \
     fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime))               \
  X(fmi3ExitInitializationMode, fmi3Status, (fmi3Instance i))                                 \
  X(fmi3Terminate, fmi3Status, (fmi3Instance i))                                              \
  X(fmi3Reset, fmi3Status, (fmi3Instance i))                                                  \
  X(fmi3GetFloat64, fmi3Status,                                                               \
    (fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],         \
     size_t nValues))                                                                         \
  X(fmi3SetFloat64, fmi3Status,                                                               \
    (fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],   \
     size_t nValues))                                                                         \
  X(fmi3SetBoolean, fmi3Status,                                                               \
    (fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],   \
     size_t nValues))                                                                         \
  X(fmi3GetFMUState, fmi3Status, (fmi3Instance i, fmi3FMUState * state))                      \
  X(fmi3SetFMUState, fmi3Status, (fmi3Instance i, fmi3FMUState state))                        \
  X(fmi3FreeFMUState, fmi3Status, (fmi3Instance i, fmi3FMUState * state))                     \
  X(fmi3SerializedFMUStateSize, fmi3Status, (fmi3Instance i, fmi3FMUState state, size_t * size))\
  X(fmi3SerializeFMUState, fmi3Status,                                                        \
    (fmi3Instance i, fmi3FMUState state, fmi3Byte serializedState[], size_t size))            \
  X(fmi3DeserializeFMUState, fmi3Status,                                                      \
    (fmi3Instance i, const fmi3Byte serializedState[], size_t size, fmi3FMUState* state))     \
  X(fmi3DoStep, fmi3Status,                                                                   \
    (fmi3Instance i, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,\
     fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean* eventHandlingNeeded,          \
     fmi3Boolean* terminateSimulation, fmi3Boolean* earlyReturn,                              \
     fmi3Float64* lastSuccessfulTime))

#define HT_FMI3_TYPEDEF(name, ret, args) typedef ret name##TYPE args;
HT_FMI3_FUNCTIONS(HT_FMI3_TYPEDEF)
#undef HT_FMI3_TYPEDEF

#ifdef __cplusplus
}
#endif

#endif /* HT_FMI3_H */
