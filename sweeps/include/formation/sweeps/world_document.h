// A YAML document as a plain value tree that remembers the line each node
// came from, edited by paths, and written back as YAML text in which every
// node sits on its original line. A strict parser reading that text (the
// world parser, ParseWorld) therefore reports the base file's own lines.
// Aliases are expanded on reading, so editing one copy of an anchored map
// (`sensor: *lidar`) never changes another.
//
// Paths name nodes from the document's root: keys separated by dots, each
// optionally followed by list selectors in brackets:
//   robots[*].sensor.latency        every element of `robots`
//   robots[2].pose                  the third element
//   robots[name=r2].place.l         the elements whose `name` is `r2`
//   robots[sensor].sensor.noise     the elements that have a `sensor` key
// A missing map key along a path is created (so new keys such as
// `robots[*].disturbance.v` can be set); a selector that matches no element,
// a list selector on something that is not a list, or a key below a scalar
// selects nothing, which SetPath reports.
#pragma once

#include <string>
#include <vector>

namespace formation {

struct DocEntry;

struct DocNode {
  enum class Kind { kNull, kScalar, kList, kMap };
  Kind kind = Kind::kNull;
  std::string scalar;             // kScalar: the text as written (unquoted)
  std::vector<DocNode> items;     // kList
  std::vector<DocEntry> entries;  // kMap, in document order
  int line = 0;                   // 1-based line in its source (0: unknown)

  static DocNode Scalar(std::string text, int line = 0);
  const DocNode* Find(const std::string& key) const;  // kMap only; null if absent
  bool operator==(const DocNode& other) const;        // content only, lines ignored
};

struct DocEntry {
  std::string key;
  int key_line = 0;
  DocNode value;
};

// Parses YAML text; throws WorldError "SOURCE:LINE: not valid YAML: ...".
// Only scalar keys are accepted, each once per map. Aliases are expanded
// within a budget (kMaxExpandedNodes, kMaxExpandedBytes of
// formation/worlds/input.h); beyond it the error names the anchor.
DocNode ParseDocument(const std::string& text, const std::string& source);

// YAML text (flow style, every scalar double-quoted) that yaml-cpp reads back
// into the same tree with each node on its recorded line, as far as document
// order allows: a node recorded earlier than the text written so far (an
// expanded alias, say) goes on the current line.
std::string ToLinePreservingYaml(const DocNode& node);

// Compact one-line flow YAML, for labels and fingerprints:
// `{type: first_order, variant: published}`, `[0, 0.1, 0]`, `0.05`.
std::string ToFlowYaml(const DocNode& node);

// A parsed path (see the header comment). Parse throws std::invalid_argument
// saying what is wrong with the text.
struct DocPath {
  struct Selector {
    enum class Kind { kAll, kIndex, kMatch, kHas };
    Kind kind = Kind::kAll;
    std::size_t index = 0;
    std::string key, value;
  };
  struct Segment {
    std::string key;
    std::vector<Selector> selectors;
  };
  std::string text;
  std::vector<Segment> segments;

  static DocPath Parse(const std::string& text);
};

// Replaces every node `path` selects with a copy of `value`, whose nodes all
// take the replaced node's line (for a new key, its map's line), so errors in
// the new value point where it went. Returns how many nodes were replaced
// (>= 1); throws std::invalid_argument naming the step that selects nothing.
int SetPath(DocNode& root, const DocPath& path, const DocNode& value);

}  // namespace formation
