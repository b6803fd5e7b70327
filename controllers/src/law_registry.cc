#include "formation/controllers/law_registry.h"

#include <map>
#include <stdexcept>

#include "formation/controllers/desai_law.h"
#include "formation/controllers/distance_gradient_law.h"
#include "formation/controllers/first_order_law.h"
#include "formation/controllers/second_order_law.h"

namespace formation {
namespace {

class ProgramLaws final : public LawRegistry {
 public:
  ProgramLaws() {
    // The shipped laws: one line each.
    Add(FirstOrderLawInfo());
    Add(SecondOrderLawInfo());
    Add(DesaiLawInfo());
    Add(DistanceGradientLawInfo());
  }
  void Add(LawInfo law) override {
    if (law.name.empty()) throw std::invalid_argument("a law needs a name");
    if (!law.read) throw std::invalid_argument("law '" + law.name + "' has no reader");
    const std::string name = law.name;
    if (!laws_.emplace(name, std::move(law)).second)
      throw std::invalid_argument("law '" + name + "' is registered twice");
  }
  const LawInfo* Find(const std::string& name) const {
    auto it = laws_.find(name);
    return it == laws_.end() ? nullptr : &it->second;
  }
  std::string Names() const {
    std::string s;
    for (const auto& [name, law] : laws_) s += (s.empty() ? "" : ", ") + name;
    return s;
  }

 private:
  std::map<std::string, LawInfo> laws_;
};

ProgramLaws& Program() {
  static ProgramLaws laws;
  return laws;
}

}  // namespace

LawRegistry& Laws() { return Program(); }
void RegisterLaw(LawInfo law) { Program().Add(std::move(law)); }
const LawInfo* FindLaw(const std::string& name) { return Program().Find(name); }
std::string KnownLaws() { return Program().Names(); }

}  // namespace formation
