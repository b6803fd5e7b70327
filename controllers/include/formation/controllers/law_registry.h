// Formation laws by the name world files use (`controller: {type: NAME}`).
// A law registers a reader: given the keys of its `controller:` map, it reads
// its own gains (through LawKeys, so unknown keys and bad values keep their
// file:line errors) and returns a LawConfig that declares its adaptive-state
// names and builds one Controller per link. The shipped laws use the same
// registry; a law of one's own registers in a test, a program, or a plugin
// loaded with the world file's `plugins:` key (FORMATION_LAW_PLUGIN below).
// How to write one: docs/extending.md.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "formation/controllers/controller.h"

namespace formation {

// The valid values of a law's numeric key: [lo, hi], and 0 too when `zero`.
struct KeyRange {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool zero = false;
};

// The keys of one `controller:` map, read strictly: every value is checked
// against its range, every failure names the file, line and key, and a key
// the law never reads is an error once its reader returns.
class LawKeys {
 public:
  virtual ~LawKeys() = default;
  virtual bool Has(const std::string& key) const = 0;
  virtual double Number(const std::string& key, double fallback, const KeyRange& range) = 0;
  // Two numbers, or one number applied to both ([1, 2] or 3).
  virtual Eigen::Vector2d Pair(const std::string& key, const Eigen::Vector2d& fallback, const KeyRange& range) = 0;
  // Exactly `count` numbers, each in `range`.
  virtual std::vector<double> Numbers(const std::string& key, std::size_t count, const KeyRange& range) = 0;
  virtual std::string String(const std::string& key, const std::string& fallback) = 0;
  virtual bool Bool(const std::string& key, bool fallback) = 0;
  // "file:line: controller.key: what", as a WorldError.
  [[noreturn]] virtual void Fail(const std::string& key, const std::string& what) const = 0;
};

// What a law is built for: one link of the formation.
struct LinkContext {
  FormationKind kind = FormationKind::kLPsi;
  // (l, psi) for l-psi, (l13, l23) for l-l, one distance per neighbour for a
  // graph link (between reference points C, m).
  FormationVector desired;
  double d = 0.0;                   // the follower's sensor offset, m
  std::vector<double> neighbour_d;  // graph links: each neighbour's own offset d, m, in target order
  int num_targets() const { return kind == FormationKind::kLPsi ? 1 : kind == FormationKind::kLL ? 2 : static_cast<int>(neighbour_d.size()); }
};

// A law's gains as read from one `controller:` map; immutable, shared by
// every run of a sweep that uses it.
class LawConfig {
 public:
  virtual ~LawConfig() = default;
  // The variant label for logs and summaries ("lyapunov", "mapped"); may be empty.
  virtual std::string variant() const { return {}; }
  // Names of the adaptive parameters, in the order of ControllerState::adaptive
  // (at most ControllerState::kMaxAdaptive); logged as FOLLOWER.NAME columns.
  virtual std::vector<std::string> AdaptiveNames() const { return {}; }
  // Throws std::invalid_argument naming the field on a value or link it cannot keep.
  virtual std::unique_ptr<Controller> Make(const LinkContext& link) const = 0;
};

using LawReader = std::function<std::shared_ptr<const LawConfig>(LawKeys& keys)>;

struct LawInfo {
  std::string name;         // the world file's `type:`
  std::string description;  // one line, for listings
  LawReader read;
};

// Where laws are registered. A plugin's entry function receives the
// program's registry.
class LawRegistry {
 public:
  virtual ~LawRegistry() = default;
  // Throws std::invalid_argument if the name is empty or already registered.
  virtual void Add(LawInfo law) = 0;
};

// The program's registry, holding the shipped laws from the start.
LawRegistry& Laws();
// Registers a law in the program's registry (Laws().Add).
void RegisterLaw(LawInfo law);
// The registered law of that name, or null.
const LawInfo* FindLaw(const std::string& name);
// Every registered name, sorted: "desai, first_order, ...".
std::string KnownLaws();

// The plugin interface. A shared library that `formation run` loads exports
//   extern "C" int formation_law_abi_version();            // FORMATION_LAW_ABI_VERSION
//   extern "C" void formation_register_laws(LawRegistry&);
// FORMATION_LAW_PLUGIN(function) defines both. A plugin registers through
// the registry it is handed, not RegisterLaw (it links its own copy of this
// library, whose Laws() is not the program's). The version changes whenever
// this header, controller.h, law_api.h, formation_model.h or core/ change
// in a way a compiled law would notice.
inline constexpr int kLawAbiVersion = 2;
#define FORMATION_LAW_ABI_VERSION 2
#define FORMATION_LAW_PLUGIN(register_function)                                                      \
  extern "C" __attribute__((visibility("default"))) int formation_law_abi_version() {                \
    return FORMATION_LAW_ABI_VERSION;                                                                \
  }                                                                                                  \
  extern "C" __attribute__((visibility("default"))) void formation_register_laws(                    \
      ::formation::LawRegistry& registry) {                                                          \
    register_function(registry);                                                                     \
  }

}  // namespace formation
