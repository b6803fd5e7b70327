#include "formation/worlds/input.h"

#include <fcntl.h>
#include <muParser.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/exceptions.h>
#include <yaml-cpp/mark.h>
#include <yaml-cpp/parser.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <numbers>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "formation/core/format.h"
#include "formation/worlds/world_file.h"

namespace formation {
namespace {

std::string Bytes(std::size_t n) {
  if (n >= (std::size_t{1} << 20) && n % (std::size_t{1} << 20) == 0) return std::to_string(n >> 20) + " MiB";
  return std::to_string(n) + " bytes";
}

const char* KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

class FileDescriptor {
 public:
  explicit FileDescriptor(int fd) : fd_(fd) {}
  ~FileDescriptor() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

// The event-by-event checks of CheckYamlText.
class StrictYamlChecker : public YAML::EventHandler {
 public:
  explicit StrictYamlChecker(std::string source) : source_(std::move(source)) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnAnchor(const YAML::Mark&, const std::string& name) override { pending_anchor_ = name; }

  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    if (AtKey()) Fail(mark, Path(), "only plain keys are supported (this key is empty)");
    Define(mark, anchor, Size{1, 0}, "");
    Add(mark, Size{1, 0});
    ValueDone();
  }

  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    auto it = anchors_.find(anchor);
    if (it == anchors_.end() || !it->second.complete)
      Fail(mark, Path(), "the alias refers to its own anchor (a cycle)");
    const Anchor& a = it->second;
    if (AtKey()) {
      if (!a.scalar) Fail(mark, Path(), "only plain keys are supported (the alias '*" + a.name + "' is not a value)");
      Key(mark, a.text);
      Add(mark, a.size, &a);
      return;
    }
    Add(mark, a.size, &a);
    ValueDone();
  }

  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                const std::string& value) override {
    if (value.size() > kMaxScalarBytes)
      Fail(mark, Path(), "a value of " + std::to_string(value.size()) +
                                                " bytes is longer than the limit of " +
                                                std::to_string(kMaxScalarBytes) + " bytes");
    const Size size{1, value.size()};
    Define(mark, anchor, size, value, true);
    if (AtKey()) {
      Key(mark, value);
      Add(mark, size);
      return;
    }
    Add(mark, size);
    ValueDone();
  }

  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    Open(mark, anchor, false);
  }
  void OnSequenceEnd() override { Close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    Open(mark, anchor, true);
  }
  void OnMapEnd() override { Close(); }

 private:
  struct Size {
    std::size_t nodes = 0, bytes = 0;
  };
  struct Anchor {
    std::string name;
    int line = 0;
    Size size;
    bool complete = false;
    bool scalar = false;
    std::string text;  // a scalar's, for an alias used as a key
  };
  struct Frame {
    bool map = false;
    bool at_key = true;  // a map: the next node is a key
    std::string path;    // of this container
    std::string key;     // a map: the key of the value being read
    std::size_t index = 0;
    std::unordered_map<std::string, int> keys;  // a map: key -> line
    Size size;                                  // expanded, so far
    YAML::anchor_t anchor = 0;
  };

  static int LineOf(const YAML::Mark& mark) { return mark.line >= 0 ? mark.line + 1 : 0; }

  [[noreturn]] void Fail(const YAML::Mark& mark, const std::string& path, const std::string& what) const {
    throw WorldError(source_ + ":" + std::to_string(LineOf(mark)) + ": " + (path.empty() ? "document" : path) +
                     ": " + what);
  }

  bool AtKey() const { return !frames_.empty() && frames_.back().map && frames_.back().at_key; }

  // The path of the node being read.
  std::string Path() const {
    if (frames_.empty()) return "";
    const Frame& f = frames_.back();
    if (f.map) {
      if (f.at_key) return f.path;
      return f.path.empty() ? f.key : f.path + "." + f.key;
    }
    return f.path + "[" + std::to_string(f.index) + "]";
  }

  void Key(const YAML::Mark& mark, const std::string& key) {
    Frame& f = frames_.back();
    const auto [it, inserted] = f.keys.emplace(key, LineOf(mark));
    f.key = key;
    f.at_key = false;
    if (!inserted)
      Fail(mark, Path(), "the key is given twice in one map (lines " + std::to_string(it->second) + " and " +
                             std::to_string(LineOf(mark)) + "); keep one");
  }

  void ValueDone() {
    if (frames_.empty()) return;
    Frame& f = frames_.back();
    if (f.map) f.at_key = true;
    else ++f.index;
  }

  void Define(const YAML::Mark& mark, YAML::anchor_t anchor, Size size, const std::string& text,
              bool scalar = false) {
    if (anchor == 0) return;
    Anchor& a = anchors_[anchor];
    a.name = pending_anchor_;
    a.line = LineOf(mark);
    a.size = size;
    a.complete = true;
    a.scalar = scalar;
    a.text = text;
  }

  // Adds a node (or an alias's expansion) to the document and its container.
  void Add(const YAML::Mark& mark, Size size, const Anchor* via = nullptr) {
    if (!frames_.empty()) {
      frames_.back().size.nodes += size.nodes;
      frames_.back().size.bytes += size.bytes;
    }
    AddToDocument(mark, size, via);
  }

  // Counts a node in the document's expanded size, within the budget.
  void AddToDocument(const YAML::Mark& mark, Size size, const Anchor* via = nullptr) {
    total_.nodes += size.nodes;
    total_.bytes += size.bytes;
    if (total_.nodes > kMaxExpandedNodes || total_.bytes > kMaxExpandedBytes) {
      const std::string limit = total_.nodes > kMaxExpandedNodes
                                    ? std::to_string(kMaxExpandedNodes) + " nodes"
                                    : Bytes(kMaxExpandedBytes) + " of text";
      if (via)
        Fail(mark, Path(), "expanding the alias '*" + via->name + "' (anchor '&" + via->name + "' at line " +
                               std::to_string(via->line) + ", " + std::to_string(via->size.nodes) +
                               " nodes) makes the document larger than " + limit);
      Fail(mark, Path(), "the document is larger than " + limit);
    }
  }

  void Open(const YAML::Mark& mark, YAML::anchor_t anchor, bool map) {
    if (AtKey()) Fail(mark, Path(), "only plain keys are supported (this key is a list or a map)");
    if (static_cast<int>(frames_.size()) >= kMaxYamlDepth)
      Fail(mark, Path(), "nested more than " + std::to_string(kMaxYamlDepth) + " levels deep");
    Frame f;
    f.map = map;
    f.path = Path();
    f.anchor = anchor;
    f.size = Size{1, 0};
    if (anchor != 0) {
      Anchor& a = anchors_[anchor];
      a.name = pending_anchor_;
      a.line = LineOf(mark);
      a.complete = false;
    }
    AddToDocument(mark, Size{1, 0});  // its container counts it when it closes
    frames_.push_back(std::move(f));
  }

  void Close() {
    Frame f = std::move(frames_.back());
    frames_.pop_back();
    if (f.anchor != 0) {
      Anchor& a = anchors_[f.anchor];
      a.size = f.size;
      a.complete = true;
    }
    if (!frames_.empty()) {
      frames_.back().size.nodes += f.size.nodes;
      frames_.back().size.bytes += f.size.bytes;
    }
    ValueDone();
  }

  std::string source_;
  std::string pending_anchor_;
  std::vector<Frame> frames_;
  std::map<YAML::anchor_t, Anchor> anchors_;
  Size total_;
};

// One muParser per thread: only pi, the arithmetic operators and parentheses.
mu::Parser& ExpressionParser() {
  thread_local mu::Parser parser = [] {
    mu::Parser p;
    p.ClearFun();
    p.ClearConst();
    p.ClearPostfixOprt();
    p.DefineConst("pi", std::numbers::pi);
    return p;
  }();
  return parser;
}

bool IsAllowedExpressionChar(char c) {
  return (c >= '0' && c <= '9') || c == '.' || c == 'e' || c == 'E' || c == 'p' || c == 'i' || c == '+' ||
         c == '-' || c == '*' || c == '/' || c == '^' || c == '(' || c == ')' || c == ' ' || c == '\t';
}

std::string Trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t");
  if (begin == std::string::npos) return "";
  return s.substr(begin, s.find_last_not_of(" \t") - begin + 1);
}

}  // namespace

std::optional<std::string> TryReadInputFile(const std::string& path, std::size_t max_bytes, std::string* why,
                                            InputLinks links) {
  auto fail = [&](const std::string& reason) -> std::optional<std::string> {
    if (why) *why = reason;
    return std::nullopt;
  };
  const bool refuse_links = links == InputLinks::kRefuse;
  const char* const is_link = "it is a symbolic link; refusing to read through it";
  struct stat st {};
  if ((refuse_links ? ::lstat(path.c_str(), &st) : ::stat(path.c_str(), &st)) != 0) return fail(std::strerror(errno));
  if (S_ISLNK(st.st_mode)) return fail(is_link);
  if (!S_ISREG(st.st_mode)) return fail(std::string("it is ") + KindOf(st.st_mode) + ", not a regular file");
  // O_NONBLOCK: should the path have become a FIFO since, opening it does not wait for a writer;
  // O_NOFOLLOW: nor, when links are refused, a link.
  FileDescriptor fd(
      ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY | (refuse_links ? O_NOFOLLOW : 0)));
  if (fd.get() < 0) return fail(refuse_links && errno == ELOOP ? is_link : std::strerror(errno));
  if (::fstat(fd.get(), &st) != 0 || !S_ISREG(st.st_mode))
    return fail(std::string("it is ") + KindOf(st.st_mode) + ", not a regular file");
  const std::string too_large = "it is larger than the limit of " + Bytes(max_bytes);
  if (static_cast<std::uint64_t>(st.st_size) > max_bytes) return fail(too_large);
  std::string text;
  text.resize(std::min<std::size_t>(static_cast<std::size_t>(st.st_size), max_bytes) + 1);
  std::size_t used = 0;
  while (true) {
    if (used == text.size()) {
      if (text.size() > max_bytes) return fail(too_large);  // grew while being read
      text.resize(std::min(text.size() * 2 + 4096, max_bytes + 1));
    }
    const ssize_t n = ::read(fd.get(), text.data() + used, text.size() - used);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail(std::strerror(errno));
    }
    if (n == 0) break;
    used += static_cast<std::size_t>(n);
    if (used > max_bytes) return fail(too_large);
  }
  text.resize(used);
  return text;
}

std::string ReadInputFile(const std::string& path, const std::string& what, std::size_t max_bytes,
                          InputLinks links) {
  std::string why;
  std::optional<std::string> text = TryReadInputFile(path, max_bytes, &why, links);
  if (!text) throw WorldError(path + ": cannot open the " + what + " (" + why + ")");
  return std::move(*text);
}

void CheckYamlText(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  StrictYamlChecker checker(source);
  try {
    YAML::Parser parser(in);
    parser.HandleNextDocument(checker);
  } catch (const YAML::DeepRecursion& e) {
    throw WorldError(source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: nested too deeply");
  } catch (const YAML::Exception& e) {
    throw WorldError(source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
}

std::string Excerpt(const std::string& text) {
  constexpr std::size_t kShown = 40;
  if (text.size() <= kShown) return text;
  return text.substr(0, kShown) + "... (" + std::to_string(text.size()) + " characters)";
}

std::optional<double> ParseNumberText(const std::string& text, std::string* why) {
  auto fail = [&](const std::string& reason) -> std::optional<double> {
    if (why) *why = reason;
    return std::nullopt;
  };
  if (text.size() > kMaxExpressionLength)
    return fail("a number of " + std::to_string(text.size()) + " characters is longer than the limit of " +
                std::to_string(kMaxExpressionLength));
  const std::string t = Trim(text);
  if (t.empty()) return fail("empty");
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (ec == std::errc() && ptr == t.data() + t.size()) return value;
  if (ec == std::errc::result_out_of_range && ptr == t.data() + t.size())
    return fail("the number is beyond the range of a double");
  for (const char c : t)
    if (!IsAllowedExpressionChar(c))
      return fail(std::string("'") + c + "' is not part of a number (an expression may use numbers, pi, + - * / ^ "
                  "and parentheses)");
  // `2pi/3`: a number written against pi multiplies it.
  std::string expression;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] == 'p' && i > 0 && (std::isdigit(static_cast<unsigned char>(t[i - 1])) || t[i - 1] == '.' ||
                                 t[i - 1] == ')'))
      expression.push_back('*');
    expression.push_back(t[i]);
  }
  try {
    mu::Parser& parser = ExpressionParser();
    parser.SetExpr(expression);
    return parser.Eval();
  } catch (const mu::ParserError& e) {
    std::string msg = e.GetMsg();
    if (!msg.empty() && msg.back() == '.') msg.pop_back();
    if (!msg.empty()) msg[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(msg[0])));
    return fail(msg + " (an expression may use numbers, pi, + - * / ^ and parentheses)");
  }
}


std::string PlainNumberText(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e16) return std::to_string(static_cast<long long>(v));
  return FormatNumber(v);
}

std::string Range::Text() const {
  std::string s = zero ? "0 or [" : "[";
  s.append(PlainNumberText(lo)).append(", ").append(PlainNumberText(hi)).append("]");
  return s;
}

std::string IntRange::Text() const {
  std::string s = "[";
  s.append(std::to_string(lo)).append(", ").append(std::to_string(hi)).append("]");
  return s;
}

std::optional<std::int64_t> ParseIntegerText(const std::string& text, const IntRange& range, std::string* why) {
  auto fail = [&](const std::string& reason) -> std::optional<std::int64_t> {
    if (why) *why = reason;
    return std::nullopt;
  };
  const std::string t = Trim(text);
  const bool digits = !t.empty() && t.size() <= 64 &&
                      t.find_first_not_of("0123456789", t[0] == '-' ? 1 : 0) == std::string::npos &&
                      t != "-";
  if (!digits) return fail("expected a whole number in " + range.Text() + ", got '" + Excerpt(text) + "'");
  std::int64_t value = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (ec != std::errc() || ptr != t.data() + t.size() || !range.Contains(value))
    return fail("expected a whole number in " + range.Text() + ", got " + Excerpt(t));
  return value;
}

}  // namespace formation
