/* Compiles only if the generated tether.h declares every FMI 2.0 Co-Simulation function
 * exactly as the standard's fmi2Functions.h does (a conflicting redeclaration is an error),
 * and the pointer assignments check that none is missing. */
#include "fmi2Functions.h"
#include "tether.h"

#define CHECK(name) name##TYPE *p_##name = &name; (void)p_##name;

int main(void) {
    CHECK(fmi2GetTypesPlatform) CHECK(fmi2GetVersion) CHECK(fmi2SetDebugLogging)
    CHECK(fmi2Instantiate) CHECK(fmi2FreeInstance) CHECK(fmi2SetupExperiment)
    CHECK(fmi2EnterInitializationMode) CHECK(fmi2ExitInitializationMode) CHECK(fmi2Terminate)
    CHECK(fmi2Reset) CHECK(fmi2GetReal) CHECK(fmi2GetInteger) CHECK(fmi2GetBoolean)
    CHECK(fmi2GetString) CHECK(fmi2SetReal) CHECK(fmi2SetInteger) CHECK(fmi2SetBoolean)
    CHECK(fmi2SetString) CHECK(fmi2GetFMUstate) CHECK(fmi2SetFMUstate) CHECK(fmi2FreeFMUstate)
    CHECK(fmi2SerializedFMUstateSize) CHECK(fmi2SerializeFMUstate) CHECK(fmi2DeSerializeFMUstate)
    CHECK(fmi2GetDirectionalDerivative) CHECK(fmi2SetRealInputDerivatives)
    CHECK(fmi2GetRealOutputDerivatives) CHECK(fmi2DoStep) CHECK(fmi2CancelStep)
    CHECK(fmi2GetStatus) CHECK(fmi2GetRealStatus) CHECK(fmi2GetIntegerStatus)
    CHECK(fmi2GetBooleanStatus) CHECK(fmi2GetStringStatus)
    return 0;
}
