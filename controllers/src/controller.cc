#include "formation/controllers/controller.h"

namespace formation {

std::string_view ToString(ControlStatus status) {
  switch (status) {
    case ControlStatus::kOk: return "ok";
    case ControlStatus::kHold: return "hold";
    case ControlStatus::kHoldNoSample: return "hold_no_sample";
    case ControlStatus::kNearSingular: return "near_singular";
    case ControlStatus::kTooClose: return "too_close";
    case ControlStatus::kNonFinite: return "non_finite";
  }
  return "unknown";
}

}  // namespace formation
