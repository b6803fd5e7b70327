#include "formation/sweeps/world_document.h"

#include <yaml-cpp/yaml.h>

#include <cctype>
#include <charconv>
#include <stdexcept>

#include "formation/worlds/input.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

constexpr int kMaxDepth = kMaxYamlDepth;

int LineOf(const YAML::Node& node) { return node.Mark().line >= 0 ? node.Mark().line + 1 : 0; }

DocNode FromYaml(const YAML::Node& node, const std::string& source, int depth) {
  if (depth > kMaxDepth) throw WorldError(source + ":" + std::to_string(LineOf(node)) + ": nested too deeply");
  DocNode out;
  out.line = LineOf(node);
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      out.kind = DocNode::Kind::kScalar;
      out.scalar = node.Scalar();
      break;
    case YAML::NodeType::Sequence:
      out.kind = DocNode::Kind::kList;
      for (const YAML::Node& item : node) out.items.push_back(FromYaml(item, source, depth + 1));
      break;
    case YAML::NodeType::Map:
      out.kind = DocNode::Kind::kMap;
      for (auto it = node.begin(); it != node.end(); ++it) {
        if (!it->first.IsScalar())
          throw WorldError(source + ":" + std::to_string(LineOf(it->first)) + ": only plain keys are supported");
        out.entries.push_back({it->first.Scalar(), LineOf(it->first), FromYaml(it->second, source, depth + 1)});
      }
      break;
    default:
      out.kind = DocNode::Kind::kNull;
  }
  return out;
}

void AppendQuoted(std::string& out, const std::string& s) {
  static const char* kHex = "0123456789ABCDEF";
  out.push_back('"');
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out.push_back('\\');
      out.push_back(ch);
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c < 0x20 || c == 0x7f) {
      out += "\\x";
      out.push_back(kHex[c >> 4]);
      out.push_back(kHex[c & 15]);
    } else {
      out.push_back(ch);
    }
  }
  out.push_back('"');
}

class LineEmitter {
 public:
  std::string Emit(const DocNode& root) {
    if (root.kind == DocNode::Kind::kNull) return "";
    Node(root);
    out_.push_back('\n');
    return std::move(out_);
  }

 private:
  void MoveTo(int line) {
    if (line <= line_) return;
    out_.append(static_cast<std::size_t>(line - line_), '\n');
    out_.push_back(' ');  // flow content continues indented
    line_ = line;
  }
  void Node(const DocNode& n) {
    MoveTo(n.line);
    switch (n.kind) {
      case DocNode::Kind::kNull:
        out_ += "null";
        break;
      case DocNode::Kind::kScalar:
        AppendQuoted(out_, n.scalar);
        break;
      case DocNode::Kind::kList:
        out_.push_back('[');
        for (std::size_t i = 0; i < n.items.size(); ++i) {
          if (i) out_ += ", ";
          Node(n.items[i]);
        }
        out_.push_back(']');
        break;
      case DocNode::Kind::kMap:
        out_.push_back('{');
        for (std::size_t i = 0; i < n.entries.size(); ++i) {
          if (i) out_ += ", ";
          MoveTo(n.entries[i].key_line);  // an implicit key stays on one line with its ':'
          AppendQuoted(out_, n.entries[i].key);
          out_ += ": ";
          Node(n.entries[i].value);
        }
        out_.push_back('}');
        break;
    }
  }

  std::string out_;
  int line_ = 1;
};

bool PlainSafe(const std::string& s) {
  if (s.empty() || s.front() == ' ' || s.back() == ' ' || s.front() == '*' || s.front() == '&') return false;
  if (s == "null" || s == "Null" || s == "NULL" || s == "~") return false;  // would read back as null
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (!(std::isalnum(c) || c == '_' || c == '.' || c == '+' || c == '-' || c == '*' || c == '/' || c == ' '))
      return false;
  }
  return true;
}

void AppendFlow(std::string& out, const DocNode& n) {
  switch (n.kind) {
    case DocNode::Kind::kNull:
      out += "null";
      break;
    case DocNode::Kind::kScalar:
      if (PlainSafe(n.scalar)) out += n.scalar;
      else AppendQuoted(out, n.scalar);
      break;
    case DocNode::Kind::kList:
      out.push_back('[');
      for (std::size_t i = 0; i < n.items.size(); ++i) {
        if (i) out += ", ";
        AppendFlow(out, n.items[i]);
      }
      out.push_back(']');
      break;
    case DocNode::Kind::kMap:
      out.push_back('{');
      for (std::size_t i = 0; i < n.entries.size(); ++i) {
        if (i) out += ", ";
        if (PlainSafe(n.entries[i].key)) out += n.entries[i].key;
        else AppendQuoted(out, n.entries[i].key);
        out += ": ";
        AppendFlow(out, n.entries[i].value);
      }
      out.push_back('}');
      break;
  }
}

void SetLines(DocNode& n, int line) {
  n.line = line;
  for (DocNode& item : n.items) SetLines(item, line);
  for (DocEntry& e : n.entries) {
    e.key_line = line;
    SetLines(e.value, line);
  }
}

const char* KindName(DocNode::Kind kind) {
  switch (kind) {
    case DocNode::Kind::kNull: return "empty";
    case DocNode::Kind::kScalar: return "a value";
    case DocNode::Kind::kList: return "a list";
    case DocNode::Kind::kMap: return "a map";
  }
  return "?";
}

std::string SelectorText(const DocPath::Selector& s) {
  switch (s.kind) {
    case DocPath::Selector::Kind::kAll: return "[*]";
    case DocPath::Selector::Kind::kIndex: return "[" + std::to_string(s.index) + "]";
    case DocPath::Selector::Kind::kMatch: return "[" + s.key + "=" + s.value + "]";
    case DocPath::Selector::Kind::kHas: return "[" + s.key + "]";
  }
  return "";
}

// What the elements of a list hold under `key`, for "selects nothing" messages.
std::string ValuesUnder(const DocNode& list, const std::string& key) {
  std::string values;
  for (const DocNode& item : list.items) {
    const DocNode* v = item.kind == DocNode::Kind::kMap ? item.Find(key) : nullptr;
    if (v && v->kind == DocNode::Kind::kScalar) values += (values.empty() ? "" : ", ") + v->scalar;
  }
  return values.empty() ? "none has one" : values;
}

std::string Trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t");
  if (begin == std::string::npos) return "";
  return s.substr(begin, s.find_last_not_of(" \t") - begin + 1);
}

}  // namespace

DocNode DocNode::Scalar(std::string text, int line) {
  DocNode n;
  n.kind = Kind::kScalar;
  n.scalar = std::move(text);
  n.line = line;
  return n;
}

const DocNode* DocNode::Find(const std::string& key) const {
  for (const DocEntry& e : entries)
    if (e.key == key) return &e.value;
  return nullptr;
}

bool DocNode::operator==(const DocNode& other) const {
  if (kind != other.kind || scalar != other.scalar || items != other.items ||
      entries.size() != other.entries.size())
    return false;
  for (std::size_t i = 0; i < entries.size(); ++i)
    if (entries[i].key != other.entries[i].key || !(entries[i].value == other.entries[i].value)) return false;
  return true;
}

DocNode ParseDocument(const std::string& text, const std::string& source) {
  CheckYamlText(text, source);  // duplicate keys, long scalars, depth and the aliases' expanded size
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw WorldError(source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  return FromYaml(root, source, 0);
}

std::string ToLinePreservingYaml(const DocNode& node) { return LineEmitter().Emit(node); }

std::string ToFlowYaml(const DocNode& node) {
  std::string out;
  AppendFlow(out, node);
  return out;
}

DocPath DocPath::Parse(const std::string& text) {
  DocPath path;
  path.text = text;
  auto fail = [&](const std::string& what) {
    throw std::invalid_argument("bad path '" + text + "': " + what);
  };
  std::size_t i = 0;
  const std::size_t n = text.size();
  if (n == 0) fail("empty");
  while (i < n) {
    Segment seg;
    while (i < n && text[i] != '.' && text[i] != '[') {
      if (text[i] == ']' || std::isspace(static_cast<unsigned char>(text[i]))) fail("unexpected '" + std::string(1, text[i]) + "'");
      seg.key.push_back(text[i++]);
    }
    if (seg.key.empty()) fail("a key is missing before '" + (i < n ? std::string(1, text[i]) : std::string("end")) + "'");
    while (i < n && text[i] == '[') {
      const std::size_t close = text.find(']', i);
      if (close == std::string::npos) fail("'[' without ']'");
      const std::string inside = Trim(text.substr(i + 1, close - i - 1));
      Selector s;
      if (inside.empty()) fail("empty selector '[]' (use [*], [N], [key=value] or [key])");
      if (inside == "*") {
        s.kind = Selector::Kind::kAll;
      } else if (inside.find_first_not_of("0123456789") == std::string::npos) {
        s.kind = Selector::Kind::kIndex;
        const auto [end, ec] = std::from_chars(inside.data(), inside.data() + inside.size(), s.index);
        if (ec != std::errc() || end != inside.data() + inside.size())
          fail("index [" + inside.substr(0, 24) + (inside.size() > 24 ? "..." : "") + "] is too large");
      } else if (const auto eq = inside.find('='); eq != std::string::npos) {
        s.kind = Selector::Kind::kMatch;
        s.key = Trim(inside.substr(0, eq));
        s.value = Trim(inside.substr(eq + 1));
        if (s.key.empty()) fail("selector '[" + inside + "]' has no key before '='");
      } else {
        s.kind = Selector::Kind::kHas;
        s.key = inside;
      }
      seg.selectors.push_back(s);
      i = close + 1;
    }
    path.segments.push_back(std::move(seg));
    if (i < n) {
      if (text[i] != '.') fail("expected '.' or '[' after ']'");
      if (++i == n) fail("ends with '.'");
    }
  }
  return path;
}

int SetPath(DocNode& root, const DocPath& path, const DocNode& value) {
  struct Target {
    DocNode* node;
    std::string where;  // e.g. robots[1].sensor
  };
  auto nothing = [&](const std::string& why) -> std::invalid_argument {
    return std::invalid_argument("'" + path.text + "' selects nothing: " + why);
  };
  std::vector<Target> current = {{&root, ""}};
  for (std::size_t s = 0; s < path.segments.size(); ++s) {
    const DocPath::Segment& seg = path.segments[s];
    std::vector<Target> next;
    for (Target& t : current) {
      const std::string where = t.where.empty() ? seg.key : t.where + "." + seg.key;
      if (t.node->kind == DocNode::Kind::kNull) t.node->kind = DocNode::Kind::kMap;  // created on the way
      if (t.node->kind != DocNode::Kind::kMap)
        throw nothing("'" + (t.where.empty() ? std::string("the document") : t.where) + "' is " +
                      KindName(t.node->kind) + ", not a map with key '" + seg.key + "'");
      DocNode* child = nullptr;
      for (DocEntry& e : t.node->entries)
        if (e.key == seg.key) child = &e.value;
      if (!child) {
        if (!seg.selectors.empty())
          throw nothing("'" + where + "' is not in the base world (a list selector needs an existing list)");
        // New keys go first, on their map's line, so the text keeps its line order.
        DocEntry entry{seg.key, t.node->line, DocNode{}};
        entry.value.line = t.node->line;
        t.node->entries.insert(t.node->entries.begin(), std::move(entry));
        child = &t.node->entries.front().value;
      }
      std::vector<Target> selected = {{child, where}};
      for (const DocPath::Selector& sel : seg.selectors) {
        std::vector<Target> narrowed;
        for (Target& list : selected) {
          if (list.node->kind != DocNode::Kind::kList)
            throw nothing("'" + list.where + "' is " + KindName(list.node->kind) + ", not a list to select " +
                          SelectorText(sel) + " from");
          for (std::size_t k = 0; k < list.node->items.size(); ++k) {
            DocNode& item = list.node->items[k];
            bool take = false;
            switch (sel.kind) {
              case DocPath::Selector::Kind::kAll: take = true; break;
              case DocPath::Selector::Kind::kIndex: take = k == sel.index; break;
              case DocPath::Selector::Kind::kMatch: {
                const DocNode* v = item.kind == DocNode::Kind::kMap ? item.Find(sel.key) : nullptr;
                take = v && v->kind == DocNode::Kind::kScalar && v->scalar == sel.value;
                break;
              }
              case DocPath::Selector::Kind::kHas:
                take = item.kind == DocNode::Kind::kMap && item.Find(sel.key) != nullptr;
                break;
            }
            if (take) narrowed.push_back({&item, list.where + "[" + std::to_string(k) + "]"});
          }
          if (narrowed.empty() && selected.size() == 1) {
            switch (sel.kind) {
              case DocPath::Selector::Kind::kAll:
                throw nothing("'" + list.where + "' is an empty list");
              case DocPath::Selector::Kind::kIndex:
                throw nothing("'" + list.where + "' has " + std::to_string(list.node->items.size()) + " elements");
              case DocPath::Selector::Kind::kMatch:
                throw nothing("no element of '" + list.where + "' has " + sel.key + " = " + sel.value + " (" +
                              sel.key + ": " + ValuesUnder(*list.node, sel.key) + ")");
              case DocPath::Selector::Kind::kHas:
                throw nothing("no element of '" + list.where + "' has a key '" + sel.key + "'");
            }
          }
        }
        if (narrowed.empty()) throw nothing("no element matches " + SelectorText(sel) + " below '" + where + "'");
        selected = std::move(narrowed);
      }
      next.insert(next.end(), selected.begin(), selected.end());
    }
    current = std::move(next);
  }
  for (Target& t : current) {
    const int line = t.node->line;
    *t.node = value;
    SetLines(*t.node, line);
  }
  return static_cast<int>(current.size());
}

}  // namespace formation
