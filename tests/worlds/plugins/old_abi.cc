// A plugin built for another law ABI version (the loader must refuse it).
#include "formation/controllers/law_registry.h"

extern "C" __attribute__((visibility("default"))) int formation_law_abi_version() { return 0; }
extern "C" __attribute__((visibility("default"))) void formation_register_laws(formation::LawRegistry&) {}
