// A plugin with the version symbol but no registration entry.
#include "formation/controllers/law_registry.h"

extern "C" __attribute__((visibility("default"))) int formation_law_abi_version() { return FORMATION_LAW_ABI_VERSION; }
