#include "formation/robots/urdf.h"

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "formation/robots/shipped.h"
#include "internal/files.h"

namespace formation {
namespace {

namespace fs = std::filesystem;

// Package folders found below a package_path root: at most this deep, and
// this many folders looked at per root.
constexpr int kPackageSearchDepth = 4;
constexpr int kPackageSearchFolders = 20000;
constexpr std::size_t kMaxPackageXmlBytes = 1u << 20;

// urdfdom reports through console_bridge, a process-wide logger: capture its
// error messages (instead of printing them) while one parse runs. urdfdom
// drops an element it cannot parse (a cylinder without a radius, a mass of
// "nan") and carries on; every error it reports is an error here.
class CaptureLog final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_ERROR) return;
    if (std::find(errors_.begin(), errors_.end(), text) == errors_.end()) errors_.push_back(text);
  }
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::vector<std::string> errors_;
};

std::mutex& ParseMutex() {
  static std::mutex m;
  return m;
}

std::string OneLine(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

Pose3 ToPose(const urdf::Pose& p) {
  Pose3 out;
  out.position = {p.position.x, p.position.y, p.position.z};
  out.rotation = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  const double n = out.rotation.norm();
  // A non-finite rotation stays non-finite (RobotModel rejects it).
  if (n > 0.0 || !std::isfinite(n)) out.rotation = Eigen::Quaterniond(out.rotation.coeffs() / n);
  return out;
}

bool StartsWith(const std::string& s, std::string_view prefix) { return s.compare(0, prefix.size(), prefix) == 0; }
bool EndsWith(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : s) {
    if (c == sep) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

std::string JoinList(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// "source:line" (just "source" when the line is unknown).
std::string At(const std::string& source, int line) {
  std::string s = source;
  if (line > 0) {
    s += ':';
    s += std::to_string(line);
  }
  return s;
}

std::string Join(const fs::path& a, const std::string& rel) { return (a / rel).lexically_normal().string(); }

bool IsFolder(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// ---- the text before any XML parser sees it ------------------------------

bool NameChar(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == ':' ||
         static_cast<unsigned char>(c) >= 0x80;
}

// One pass over the text, without recursion: element nesting within
// kMaxXmlDepth (tinyxml recurses per level and overflows the stack on deep
// files), tags balanced (an error at the tag that breaks it, naming the one
// left open), no xacro. Comments, CDATA, declarations and processing
// instructions are skipped as tinyxml skips them.
void ScanXml(const std::string& xml, const std::string& source, const std::string& path) {
  const std::string expand = "this is a xacro file: expand it first with `xacro " +
                             (path.empty() ? std::string("FILE") : path) +
                             " > robot.urdf` (ROS's xacro) and give the .urdf";
  if (const auto nul = xml.find('\0'); nul != std::string::npos)
    throw RobotError(At(source, 1 + static_cast<int>(std::count(xml.begin(), xml.begin() + nul, '\n'))) +
                     ": a NUL byte: not a URDF (XML text)");
  struct Open {
    std::string name;
    int line;
  };
  std::vector<Open> stack;
  int line = 1;
  std::size_t i = 0;
  const std::size_t n = xml.size();
  auto advance_to = [&](std::size_t end) {  // moves i to end, counting lines
    line += static_cast<int>(std::count(xml.begin() + static_cast<std::ptrdiff_t>(i),
                                        xml.begin() + static_cast<std::ptrdiff_t>(std::min(end, n)), '\n'));
    i = std::min(end, n);
  };
  auto skip_past = [&](const char* terminator, const char* what) {
    const std::size_t end = xml.find(terminator, i);
    if (end == std::string::npos) throw RobotError(At(source, line) + ": XML error: " + what + " is never closed");
    advance_to(end + std::strlen(terminator));
  };
  while (i < n) {
    const std::size_t lt = xml.find('<', i);
    if (lt == std::string::npos) break;
    advance_to(lt);
    if (xml.compare(i, 4, "<!--") == 0) {
      skip_past("-->", "the comment opened here");
    } else if (xml.compare(i, 9, "<![CDATA[") == 0) {
      skip_past("]]>", "the CDATA section opened here");
    } else if (xml.compare(i, 2, "<!") == 0 || xml.compare(i, 2, "<?") == 0) {
      skip_past(">", "the declaration opened here");
    } else if (xml.compare(i, 2, "</") == 0) {
      std::size_t e = i + 2;
      while (e < n && NameChar(xml[e])) ++e;
      const std::string name = xml.substr(i + 2, e - i - 2);
      const int at = line;
      skip_past(">", "the end tag opened here");
      if (stack.empty())
        throw RobotError(At(source, at) + ": XML error: </" + name + "> closes nothing (no <" + name + "> is open)");
      if (stack.back().name != name)
        throw RobotError(At(source, at) + ": XML error: </" + name + "> where <" + stack.back().name +
                         "> opened at line " + std::to_string(stack.back().line) + " is still open: close it first");
      stack.pop_back();
    } else if (i + 1 < n && NameChar(xml[i + 1])) {
      std::size_t e = i + 1;
      while (e < n && NameChar(xml[e])) ++e;
      const std::string name = xml.substr(i + 1, e - i - 1);
      const int at = line;
      if (StartsWith(name, "xacro:"))
        throw RobotError(At(source, at) + ": <" + name + "> is a xacro element: " + expand);
      // The tag's end, quoted attribute values skipped.
      char quote = 0;
      bool self_closing = false;
      std::size_t k = e;
      for (; k < n; ++k) {
        const char c = xml[k];
        if (quote) {
          if (c == quote) quote = 0;
          else if (c == '$' && k + 1 < n && (xml[k + 1] == '{' || xml[k + 1] == '('))
            throw RobotError(At(source, at + static_cast<int>(std::count(xml.begin() + static_cast<std::ptrdiff_t>(i),
                                                                         xml.begin() + static_cast<std::ptrdiff_t>(k),
                                                                         '\n'))) +
                             ": a xacro expression ('" + xml.substr(k, 2) + "...') in <" + name + ">: " + expand);
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '>') {
          self_closing = k > e && xml[k - 1] == '/';
          break;
        }
      }
      if (k >= n) throw RobotError(At(source, at) + ": XML error: the tag <" + name + " opened here is never closed");
      advance_to(k + 1);
      if (!self_closing) {
        stack.push_back({name, at});
        if (static_cast<int>(stack.size()) > kMaxXmlDepth)
          throw RobotError(At(source, at) + ": elements nested more than " + std::to_string(kMaxXmlDepth) +
                           " deep (a URDF needs about 6): not a robot description");
      }
    } else {
      advance_to(i + 1);  // a stray '<': tinyxml reports it
    }
  }
  if (!stack.empty())
    throw RobotError(At(source, stack.back().line) + ": XML error: <" + stack.back().name +
                     "> is never closed (the file ends inside it)");
}

// ---- what urdfdom will see, indexed with lines ----------------------------

struct XmlJoint {
  std::string name;
  int line = 0;
  std::string parent, child;  // link names ("" if missing)
};

struct XmlLink {
  std::string name;
  int line = 0;
  std::vector<int> visual_lines, collision_lines;  // in document order
};

// Line numbers of <link> and <joint> elements, in document order.
struct XmlIndex {
  std::vector<XmlLink> links;
  std::vector<XmlJoint> joints;
  int FindLink(const std::string& name) const {
    for (std::size_t i = 0; i < links.size(); ++i)
      if (links[i].name == name) return static_cast<int>(i);
    return -1;
  }
  int LinkLine(const std::string& name) const {
    const int i = FindLink(name);
    return i < 0 ? 0 : links[i].line;
  }
  int JointLine(const std::string& name) const {
    for (const XmlJoint& j : joints)
      if (j.name == name) return j.line;
    return 0;
  }
};

XmlIndex IndexXml(const std::string& xml, const std::string& source) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error())
    throw RobotError(At(source, doc.ErrorRow()) + ": XML error: " + OneLine(doc.ErrorDesc()));
  const TiXmlElement* robot = doc.RootElement();
  if (!robot) throw RobotError(source + ": empty document, expected a <robot> element");
  if (std::string(robot->Value()) != "robot")
    throw RobotError(At(source, robot->Row()) + ": root element is <" + robot->Value() +
                     ">, expected <robot> (not a URDF)");
  XmlIndex index;
  for (const TiXmlElement* e = robot->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string tag = e->Value();
    const char* name = e->Attribute("name");
    if (!name) continue;
    if (tag == "link") {
      XmlLink l{name, e->Row(), {}, {}};
      for (const TiXmlElement* v = e->FirstChildElement("visual"); v; v = v->NextSiblingElement("visual"))
        l.visual_lines.push_back(v->Row());
      for (const TiXmlElement* c = e->FirstChildElement("collision"); c; c = c->NextSiblingElement("collision"))
        l.collision_lines.push_back(c->Row());
      index.links.push_back(std::move(l));
    }
    if (tag == "joint") {
      XmlJoint j{name, e->Row(), "", ""};
      if (const TiXmlElement* p = e->FirstChildElement("parent"))
        if (const char* link = p->Attribute("link")) j.parent = link;
      if (const TiXmlElement* c = e->FirstChildElement("child"))
        if (const char* link = c->Attribute("link")) j.child = link;
      index.joints.push_back(std::move(j));
    }
  }
  return index;
}

// The joints must make the links a tree: each link the child of at most one
// joint, no cycle, one root. Checked here, before urdfdom, which links a
// cycle's links to each other by shared pointers and leaks them.
void CheckTree(const XmlIndex& index, const std::string& source) {
  const int n = static_cast<int>(index.links.size());
  std::vector<int> parent_joint(n, -1);
  std::vector<std::vector<int>> children(n);
  for (int j = 0; j < static_cast<int>(index.joints.size()); ++j) {
    const XmlJoint& joint = index.joints[j];
    const int p = index.FindLink(joint.parent), c = index.FindLink(joint.child);
    if (p < 0 || c < 0) continue;  // urdfdom names the missing link
    const std::string where = At(source, joint.line) + ": joint '" + joint.name + "'";
    if (p == c) throw RobotError(where + ": connects link '" + joint.parent + "' to itself");
    if (parent_joint[c] >= 0) {
      const XmlJoint& first = index.joints[parent_joint[c]];
      throw RobotError(where + ": link '" + joint.child + "' is already the child of joint '" + first.name +
                       "' (line " + std::to_string(first.line) + "): a link has one parent joint (URDF is a tree)");
    }
    parent_joint[c] = j;
    children[p].push_back(c);
  }
  std::vector<int> roots;
  for (int i = 0; i < n; ++i)
    if (parent_joint[i] < 0) roots.push_back(i);
  std::vector<char> reached(n, 0);
  for (int r : roots) {
    std::vector<int> stack{r};
    reached[r] = 1;
    while (!stack.empty()) {
      const int l = stack.back();
      stack.pop_back();
      for (int c : children[l])
        if (!reached[c]) {
          reached[c] = 1;
          stack.push_back(c);
        }
    }
  }
  for (int i = 0; i < n; ++i) {
    if (reached[i]) continue;
    // Not reached from any root: on a cycle, or below one. Walk up to the cycle.
    std::vector<int> seen_at(n, -1), path;
    int l = i;
    while (seen_at[l] < 0) {
      seen_at[l] = static_cast<int>(path.size());
      path.push_back(l);
      l = index.FindLink(index.joints[parent_joint[l]].parent);
    }
    std::string cycle;
    for (std::size_t k = static_cast<std::size_t>(seen_at[l]); k < path.size(); ++k)
      cycle = index.links[path[k]].name + (cycle.empty() ? "" : " -> " + cycle);
    cycle += " -> " + index.links[l].name;
    const XmlJoint& joint = index.joints[parent_joint[l]];
    throw RobotError(At(source, joint.line) + ": joint '" + joint.name + "': the joints form a cycle (" + cycle +
                     "): a URDF is a tree");
  }
}

// The line of the first link or joint a urdfdom message names ("Link [x]",
// "joint 'y'"), and what it is.
std::string Locate(const std::vector<std::string>& messages, const XmlIndex& index, const std::string& source) {
  for (const std::string& m : messages) {
    for (std::size_t open = m.find_first_of("['"); open != std::string::npos; open = m.find_first_of("['", open + 1)) {
      const char close = m[open] == '[' ? ']' : '\'';
      const std::size_t end = m.find(close, open + 1);
      if (end == std::string::npos) break;
      const std::string name = m.substr(open + 1, end - open - 1);
      std::string lower = m.substr(0, open);
      std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
      const bool joint_word = lower.rfind("joint") != std::string::npos &&
                              (lower.rfind("link") == std::string::npos || lower.rfind("joint") > lower.rfind("link"));
      if (joint_word && index.JointLine(name) > 0)
        return At(source, index.JointLine(name)) + ": joint '" + name + "'";
      if (index.LinkLine(name) > 0) return At(source, index.LinkLine(name)) + ": link '" + name + "'";
      if (index.JointLine(name) > 0) return At(source, index.JointLine(name)) + ": joint '" + name + "'";
    }
  }
  return source;
}

// ---- packages -------------------------------------------------------------

// <name> of the package.xml in `folder`, "" if none (or unreadable).
std::string PackageXmlName(const fs::path& folder) {
  const fs::path file = folder / "package.xml";
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return "";
  std::string text;
  try {
    text = internal::ReadRegularFile(file.string(), kMaxPackageXmlBytes, "package.xml");
  } catch (const RobotError&) {
    return "";
  }
  const std::size_t open = text.find("<name>");
  if (open == std::string::npos) return "";
  const std::size_t close = text.find("</name>", open);
  if (close == std::string::npos) return "";
  std::string name = text.substr(open + 6, close - open - 6);
  const auto first = name.find_first_not_of(" \t\r\n");
  const auto last = name.find_last_not_of(" \t\r\n");
  return first == std::string::npos ? "" : name.substr(first, last - first + 1);
}

// Folders below `root` (itself included) holding a package.xml that names
// `name`, as ROS finds packages in a workspace: breadth first, never below a
// package, hidden folders skipped, bounded in depth and count.
std::vector<std::string> FindPackagesBelow(const fs::path& root, const std::string& name) {
  std::vector<std::string> found;
  std::vector<std::pair<fs::path, int>> queue{{root, 0}};
  int visited = 0;
  for (std::size_t q = 0; q < queue.size() && visited < kPackageSearchFolders; ++q, ++visited) {
    const auto [folder, depth] = queue[q];
    std::error_code ec;
    if (fs::is_regular_file(folder / "package.xml", ec)) {
      if (PackageXmlName(folder) == name) found.push_back(folder.lexically_normal().string());
      continue;  // no packages inside packages
    }
    if (depth >= kPackageSearchDepth) continue;
    std::vector<fs::path> subfolders;
    for (fs::directory_iterator it(folder, fs::directory_options::skip_permission_denied, ec), end; !ec && it != end;
         it.increment(ec)) {
      const std::string leaf = it->path().filename().string();
      if (leaf.empty() || leaf[0] == '.') continue;
      std::error_code ec2;
      if (it->is_directory(ec2) && !it->is_symlink(ec2)) subfolders.push_back(it->path());
    }
    std::sort(subfolders.begin(), subfolders.end());  // a stable order, whatever the file system's
    for (const fs::path& s : subfolders) queue.push_back({s, depth + 1});
  }
  return found;
}

struct Candidate {
  std::string path;
  std::string package_dir;  // package:// candidates: the folder the file must stay in
};

struct PackageSearch {
  std::vector<Candidate> candidates;
  std::vector<std::string> places;  // every folder looked at for the package, for messages
  bool package_found = false;       // some folder was the package
};

// The folder of the URDF's own package: the nearest ancestor with a
// package.xml, else the parent of a folder named urdf; "" if neither.
std::string OwnPackage(const std::string& urdf_dir) {
  if (urdf_dir.empty()) return "";
  const fs::path start = fs::absolute(urdf_dir).lexically_normal();
  for (fs::path p = start; !p.empty(); p = p.parent_path()) {
    std::error_code ec;
    if (fs::is_regular_file(p / "package.xml", ec)) return p.string();
    if (p == p.root_path()) break;
  }
  if (start.filename() == "urdf" && start.has_parent_path()) return start.parent_path().string();
  return "";
}

// The shipped packages, or none when the shipped data is not installed (a
// URDF of one's own still loads).
std::vector<std::pair<std::string, std::string>> ShippedPackagesIfFound() {
  try {
    return ShippedPackages();
  } catch (const RobotError&) {
    return {};
  }
}

struct EnvEntries {
  std::vector<std::pair<std::string, std::string>> packages;
  std::vector<std::string> roots;
  std::vector<std::string> ament_prefixes;
};

EnvEntries Environment(const UrdfOptions& options) {
  EnvEntries env;
  if (!options.use_environment) return env;
  if (const char* value = std::getenv("FORMATION_PACKAGE_PATH")) {
    for (const std::string& entry : Split(value, ':')) {
      if (entry.empty()) continue;
      const auto eq = entry.find('=');
      if (eq != std::string::npos) env.packages.emplace_back(entry.substr(0, eq), entry.substr(eq + 1));
      else env.roots.push_back(entry);
    }
  }
  if (const char* value = std::getenv("ROS_PACKAGE_PATH"))
    for (const std::string& entry : Split(value, ':'))
      if (!entry.empty()) env.roots.push_back(entry);
  if (const char* value = std::getenv("AMENT_PREFIX_PATH"))
    for (const std::string& entry : Split(value, ':'))
      if (!entry.empty()) env.ament_prefixes.push_back(entry);
  return env;
}

// Packages found below roots, by (root, name): one URDF's meshes name the
// same few packages many times.
using PackageCache = std::map<std::pair<std::string, std::string>, std::vector<std::string>>;

PackageSearch SearchPackage(const std::string& name, const std::string& rel, const std::string& urdf_dir,
                            const UrdfOptions& options, PackageCache* cache = nullptr) {
  PackageSearch s;
  auto package = [&](const fs::path& dir) {
    const std::string d = dir.lexically_normal().string();
    if (std::find(s.places.begin(), s.places.end(), d) == s.places.end()) s.places.push_back(d);
    if (!IsFolder(dir)) return;
    s.package_found = true;
    const std::string path = Join(dir, rel);
    for (const Candidate& c : s.candidates)
      if (c.path == path) return;
    s.candidates.push_back({path, d});
  };
  auto root = [&](const fs::path& r) {
    package(r / name);
    if (IsFolder(r / name) || !IsFolder(r)) return;  // ROOT/NAME is the package
    const std::pair<std::string, std::string> key{r.string(), name};
    if (cache && cache->count(key)) {
      for (const std::string& p : cache->at(key)) package(p);
      return;
    }
    const std::vector<std::string> found = FindPackagesBelow(r, name);
    if (cache) (*cache)[key] = found;
    for (const std::string& p : found) package(p);
  };
  for (const auto& [pkg, dir] : options.package_path.packages)
    if (pkg == name) package(dir);
  for (const std::string& r : options.package_path.roots) root(r);
  const EnvEntries env = Environment(options);
  for (const auto& [pkg, dir] : env.packages)
    if (pkg == name) package(dir);
  for (const std::string& r : env.roots) root(r);
  for (const std::string& prefix : env.ament_prefixes) package(fs::path(prefix) / "share" / name);
  if (!urdf_dir.empty()) {
    for (fs::path p = fs::absolute(urdf_dir).lexically_normal(); !p.empty(); p = p.parent_path()) {
      std::error_code ec;
      if (p.filename() == name || (fs::is_regular_file(p / "package.xml", ec) && PackageXmlName(p) == name))
        package(p);
      if (p == p.root_path()) break;
    }
  }
  if (options.use_shipped_packages)
    for (const auto& [pkg, dir] : ShippedPackagesIfFound())
      if (pkg == name) package(dir);
  return s;
}

// package://NAME/REL split; false when malformed.
bool SplitPackageUri(const std::string& uri, std::string& name, std::string& rel) {
  constexpr std::string_view kPackage = "package://";
  if (!StartsWith(uri, kPackage)) return false;
  const std::string rest = uri.substr(kPackage.size());
  const auto slash = rest.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == rest.size()) return false;
  name = rest.substr(0, slash);
  rel = rest.substr(slash + 1);
  return true;
}

std::vector<Candidate> Candidates(const std::string& uri, const std::string& urdf_dir, const UrdfOptions& options) {
  std::string name, rel;
  if (SplitPackageUri(uri, name, rel)) return SearchPackage(name, rel, urdf_dir, options).candidates;
  if (StartsWith(uri, "package://")) return {};
  constexpr std::string_view kFile = "file://";
  if (StartsWith(uri, kFile)) return {{fs::path(uri.substr(kFile.size())).lexically_normal().string(), ""}};
  if (fs::path(uri).is_absolute()) return {{fs::path(uri).lexically_normal().string(), ""}};
  return {{Join(urdf_dir.empty() ? fs::current_path() : fs::path(urdf_dir), uri), ""}};
}

struct Resolved {
  std::string path;     // "" when not found
  std::string package;  // package://: the package's folder
  std::string error;    // why not (one line, without the URI's place)
  bool fatal = false;   // not merely missing: malformed, or outside the allowed folders
};

// Finds `uri` and checks it may be read: inside its package (package://) or
// inside the allowed folders (whether the file exists or not).
Resolved Resolve(const std::string& uri, const std::string& urdf_dir, const UrdfOptions& options,
                 const std::vector<std::string>& allowed, const std::vector<std::string>& confine,
                 PackageCache* cache = nullptr) {
  Resolved r;
  std::string name, rel;
  const bool is_package = SplitPackageUri(uri, name, rel);
  if (!is_package && StartsWith(uri, "package://")) {
    r.error = "'" + uri + "' is not a package URI of the form package://NAME/PATH";
    r.fatal = true;
    return r;
  }
  PackageSearch search;
  if (is_package) search = SearchPackage(name, rel, urdf_dir, options, cache);
  const std::vector<Candidate> candidates = is_package ? search.candidates : Candidates(uri, urdf_dir, options);
  if (is_package && !search.package_found) {
    r.error = "'" + uri + "': package '" + name + "' not found (looked for it in: " +
              (search.places.empty() ? std::string("no package folders given") : JoinList(search.places)) +
              "): give its folder with `package_path: [" + name +
              "=DIR]` (or a folder holding it, `package_path: [DIR]`) in the world file, or set "
              "FORMATION_PACKAGE_PATH=" + name + "=DIR";
    return r;
  }
  for (const Candidate& c : candidates) {
    const bool inside = !c.package_dir.empty() ? internal::InsideFolders(c.path, {c.package_dir})
                                               : internal::InsideFolders(c.path, allowed);
    if (!inside) {
      r.error = "'" + uri + "' is " + internal::RealPath(c.path) + ", outside the folders a URDF may read from (" +
                (c.package_dir.empty() ? JoinList(allowed) : "its package, " + c.package_dir) +
                "): move the file there, or allow its folder with `allowed_folders: [DIR]` in the world file "
                "(a folder inside the world's own) or with --allow-folder DIR";
      r.fatal = true;
      return r;
    }
    if (!confine.empty() && !internal::InsideFolders(c.path, confine)) {
      r.error = "'" + uri + "' is " + internal::RealPath(c.path) + ", outside the folders this run may read (" +
                JoinList(confine) + "): allow its folder with --allow-folder DIR";
      r.fatal = true;
      return r;
    }
    std::error_code ec;
    if (!fs::exists(fs::status(c.path, ec))) continue;
    r.path = c.path;
    r.package = c.package_dir;
    return r;
  }
  std::vector<std::string> tried;
  for (const Candidate& c : candidates) tried.push_back(c.path);
  r.error = "'" + uri + "' not found; looked in: " + (tried.empty() ? std::string("(nowhere)") : JoinList(tried));
  return r;
}

// ---- building the model ---------------------------------------------------

class Builder {
 public:
  Builder(const std::string& source, const std::string& base_dir, const UrdfOptions& options)
      : source_(source),
        base_dir_(base_dir),
        options_(options),
        allowed_(AllowedResourceFolders(base_dir, options)),
        confine_(ConfinementRoots(options)) {}

  std::shared_ptr<const RobotModel> Build(const urdf::ModelInterface& m, const XmlIndex& index) {
    std::vector<Link> links;
    std::map<std::string, int> link_index;
    for (const XmlLink& xl : index.links) {
      urdf::LinkConstSharedPtr ul = m.getLink(xl.name);
      if (!ul || link_index.count(xl.name)) continue;
      link_index[xl.name] = static_cast<int>(links.size());
      links.push_back(ConvertLink(m, *ul, xl));
    }
    std::vector<Joint> joints;
    for (const XmlJoint& xj : index.joints) {
      const std::string& name = xj.name;
      const int line = xj.line;
      urdf::JointConstSharedPtr uj = m.getJoint(name);
      if (!uj) continue;
      Joint j;
      j.name = name;
      j.line = line;
      switch (uj->type) {
        case urdf::Joint::REVOLUTE: j.type = JointType::kRevolute; break;
        case urdf::Joint::CONTINUOUS: j.type = JointType::kContinuous; break;
        case urdf::Joint::PRISMATIC: j.type = JointType::kPrismatic; break;
        case urdf::Joint::FLOATING: j.type = JointType::kFloating; break;
        case urdf::Joint::PLANAR: j.type = JointType::kPlanar; break;
        case urdf::Joint::FIXED: j.type = JointType::kFixed; break;
        default: throw RobotError(Where("joint", name, line) + ": unknown joint type");
      }
      auto parent = link_index.find(uj->parent_link_name);
      auto child = link_index.find(uj->child_link_name);
      if (parent == link_index.end() || child == link_index.end())
        throw RobotError(Where("joint", name, line) + ": parent or child link not found");
      j.parent_link = parent->second;
      j.child_link = child->second;
      j.origin = ToPose(uj->parent_to_joint_origin_transform);
      j.axis = {uj->axis.x, uj->axis.y, uj->axis.z};
      if (j.movable() && j.type != JointType::kFloating && j.type != JointType::kPlanar) {
        const double n = j.axis.norm();
        if (!(n > 1e-12) || !std::isfinite(n)) throw RobotError(Where("joint", name, line) + ": axis must be a non-zero vector");
        j.axis /= n;
      }
      if (uj->limits) {
        j.effort = uj->limits->effort;
        j.velocity = uj->limits->velocity;
        if ((j.type == JointType::kRevolute || j.type == JointType::kPrismatic) &&
            uj->limits->lower < uj->limits->upper) {
          j.has_position_limits = true;
          j.lower = uj->limits->lower;
          j.upper = uj->limits->upper;
        }
        if (!(j.effort >= 0.0) || !(j.velocity >= 0.0) || !std::isfinite(j.effort) || !std::isfinite(j.velocity))
          throw RobotError(Where("joint", name, line) + ": <limit> effort and velocity must be finite and >= 0");
      }
      if (uj->dynamics) {
        j.damping = uj->dynamics->damping;
        j.friction = uj->dynamics->friction;
        if (!(j.damping >= 0.0) || !(j.friction >= 0.0) || !std::isfinite(j.damping) || !std::isfinite(j.friction))
          throw RobotError(Where("joint", name, line) + ": <dynamics> damping and friction must be finite and >= 0");
      }
      joints.push_back(j);
    }
    return std::make_shared<const RobotModel>(m.getName(), source_, std::move(links), std::move(joints),
                                              std::move(warnings_));
  }

 private:
  std::string Where(const char* kind, const std::string& name, int line) const {
    return At(source_, line) + ": " + kind + " '" + name + "'";
  }

  // `collision`: the mesh is required (physics) and held to the triangle budget.
  Geometry ConvertGeometry(const urdf::Geometry* g, const std::string& where, bool collision) {
    Geometry out;
    if (!g) throw RobotError(where + ": geometry missing");
    switch (g->type) {
      case urdf::Geometry::BOX: {
        const auto* b = static_cast<const urdf::Box*>(g);
        out.type = GeometryType::kBox;
        out.box_size = {b->dim.x, b->dim.y, b->dim.z};
        if (!(out.box_size.minCoeff() > 0.0) || !out.box_size.allFinite())
          throw RobotError(where + ": box size must be > 0 on every axis");
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto* c = static_cast<const urdf::Cylinder*>(g);
        out.type = GeometryType::kCylinder;
        out.radius = c->radius;
        out.length = c->length;
        if (!(out.radius > 0.0) || !(out.length > 0.0) || !std::isfinite(out.radius) || !std::isfinite(out.length))
          throw RobotError(where + ": cylinder radius and length must be > 0");
        break;
      }
      case urdf::Geometry::SPHERE: {
        const auto* s = static_cast<const urdf::Sphere*>(g);
        out.type = GeometryType::kSphere;
        out.radius = s->radius;
        if (!(out.radius > 0.0) || !std::isfinite(out.radius))
          throw RobotError(where + ": sphere radius must be > 0");
        break;
      }
      case urdf::Geometry::MESH: {
        const auto* m = static_cast<const urdf::Mesh*>(g);
        out.type = GeometryType::kMesh;
        out.mesh_uri = m->filename;
        out.mesh_scale = {m->scale.x, m->scale.y, m->scale.z};
        for (int i = 0; i < 3; ++i)
          if (!(std::abs(out.mesh_scale(i)) >= kMinMeshScale && std::abs(out.mesh_scale(i)) <= kMaxLength))
            throw RobotError(where + ": mesh '" + out.mesh_uri + "' scale " + std::to_string(out.mesh_scale.x()) +
                             " " + std::to_string(out.mesh_scale.y()) + " " + std::to_string(out.mesh_scale.z()) +
                             ": expected finite, non-zero factors");
        const Resolved r = Resolve(out.mesh_uri, base_dir_, options_, allowed_, confine_, &packages_);
        if (r.path.empty()) {
          // Physics needs collision geometry; a visual is only drawn.
          if (collision || r.fatal) throw RobotError(where + ": mesh " + r.error);
          warnings_.push_back(where + ": mesh " + r.error + " (drawn without it)");
          break;
        }
        out.mesh_path = r.path;
        if (!(collision ? options_.load_collision_meshes : options_.load_visual_meshes)) break;
        MeshLoadOptions mo;
        mo.scale = out.mesh_scale;
        mo.max_triangles = collision ? options_.collision_triangle_budget : 0;
        mo.allowed_folders = allowed_;
        if (!r.package.empty()) mo.allowed_folders.push_back(r.package);  // the mesh's companion files
        mo.confine_to = confine_;
        std::ostringstream key_text;
        key_text << std::hexfloat << out.mesh_path << '|' << out.mesh_scale.x() << ',' << out.mesh_scale.y() << ','
                 << out.mesh_scale.z() << '|' << mo.max_triangles;
        const std::string key = key_text.str();
        auto it = cache_.find(key);
        if (it == cache_.end()) {
          try {
            it = cache_.emplace(key, LoadMesh(out.mesh_path, mo)).first;
          } catch (const RobotError& e) {
            throw RobotError(where + ": mesh '" + out.mesh_uri + "': " + e.what());
          }
          const TriangleMesh& mesh = *it->second;
          if (mesh.num_triangles() < mesh.source_triangles)
            warnings_.push_back(where + ": collision mesh '" + out.mesh_uri + "' has " +
                                std::to_string(mesh.source_triangles) + " triangles, simplified to " +
                                std::to_string(mesh.num_triangles()) + " (the budget is " +
                                std::to_string(mo.max_triangles) + "; give a coarser collision mesh to avoid this)");
        }
        out.mesh = it->second;
        break;
      }
      default: throw RobotError(where + ": unknown geometry type");
    }
    return out;
  }

  Link ConvertLink(const urdf::ModelInterface& m, const urdf::Link& ul, const XmlLink& xl) {
    Link l;
    l.name = ul.name;
    l.line = xl.line;
    if (ul.inertial) {
      Inertial in;
      in.mass = ul.inertial->mass;
      in.origin = ToPose(ul.inertial->origin);
      const urdf::Inertial& i = *ul.inertial;
      in.inertia << i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz;
      l.inertial = in;
    }
    for (std::size_t k = 0; k < ul.visual_array.size(); ++k) {
      const urdf::VisualSharedPtr& v = ul.visual_array[k];
      if (!v) continue;
      Visual out;
      out.name = v->name;
      out.line = k < xl.visual_lines.size() ? xl.visual_lines[k] : 0;
      out.origin = ToPose(v->origin);
      out.geometry = ConvertGeometry(v->geometry.get(), Where("link", ul.name, out.line > 0 ? out.line : xl.line) + ": visual",
                                     /*collision=*/false);
      out.material = v->material_name;
      urdf::MaterialConstSharedPtr mat = v->material;
      if (!mat && !v->material_name.empty()) mat = m.getMaterial(v->material_name);
      if (mat) {
        out.texture = mat->texture_filename;
        const bool blank = mat->color.r == 0.0f && mat->color.g == 0.0f && mat->color.b == 0.0f;
        if (!(blank && !mat->texture_filename.empty())) {
          out.has_color = true;
          out.color = {mat->color.r, mat->color.g, mat->color.b, mat->color.a};
        }
      }
      l.visuals.push_back(std::move(out));
    }
    for (std::size_t k = 0; k < ul.collision_array.size(); ++k) {
      const urdf::CollisionSharedPtr& c = ul.collision_array[k];
      if (!c) continue;
      Collision out;
      out.name = c->name;
      out.line = k < xl.collision_lines.size() ? xl.collision_lines[k] : 0;
      out.origin = ToPose(c->origin);
      out.geometry = ConvertGeometry(c->geometry.get(),
                                     Where("link", ul.name, out.line > 0 ? out.line : xl.line) + ": collision",
                                     /*collision=*/true);
      l.collisions.push_back(std::move(out));
    }
    return l;
  }

  std::string source_;
  std::string base_dir_;
  const UrdfOptions& options_;
  std::vector<std::string> allowed_;
  std::vector<std::string> confine_;
  std::map<std::string, std::shared_ptr<const TriangleMesh>> cache_;
  PackageCache packages_;
  std::vector<std::string> warnings_;
};

}  // namespace

std::vector<std::string> ResourceCandidates(const std::string& uri, const std::string& urdf_dir,
                                            const UrdfOptions& options) {
  std::vector<std::string> out;
  for (const Candidate& c : Candidates(uri, urdf_dir, options)) out.push_back(c.path);
  return out;
}

std::vector<std::string> AllowedResourceFolders(const std::string& urdf_dir, const UrdfOptions& options) {
  std::vector<std::string> out;
  auto add = [&out](const std::string& folder) {
    if (folder.empty()) return;
    const std::string real = internal::RealPath(folder);
    if (std::find(out.begin(), out.end(), real) == out.end()) out.push_back(real);
  };
  add(urdf_dir.empty() ? fs::current_path().string() : urdf_dir);
  add(OwnPackage(urdf_dir));
  for (const auto& [name, dir] : options.package_path.packages) add(dir);
  for (const std::string& root : options.package_path.roots) add(root);
  const EnvEntries env = Environment(options);
  for (const auto& [name, dir] : env.packages) add(dir);
  for (const std::string& root : env.roots) add(root);
  for (const std::string& prefix : env.ament_prefixes) add((fs::path(prefix) / "share").string());
  for (const std::string& folder : options.allowed_folders) add(folder);
  if (options.use_shipped_packages && !ShippedPackagesIfFound().empty()) add(ShippedRobotsDir());
  return out;
}

std::vector<std::string> ConfinementRoots(const UrdfOptions& options) {
  std::vector<std::string> out;
  if (options.confine_to.empty()) return out;
  auto add = [&out](const std::string& folder) {
    if (folder.empty()) return;
    const std::string real = internal::RealPath(folder);
    if (std::find(out.begin(), out.end(), real) == out.end()) out.push_back(real);
  };
  for (const std::string& folder : options.confine_to) add(folder);
  const EnvEntries env = Environment(options);
  for (const auto& [name, dir] : env.packages) add(dir);
  for (const std::string& root : env.roots) add(root);
  for (const std::string& prefix : env.ament_prefixes) add((fs::path(prefix) / "share").string());
  if (options.use_shipped_packages && !ShippedPackagesIfFound().empty()) add(ShippedRobotsDir());
  return out;
}

std::string ResolveResource(const std::string& uri, const std::string& urdf_dir, const UrdfOptions& options) {
  const Resolved r =
      Resolve(uri, urdf_dir, options, AllowedResourceFolders(urdf_dir, options), ConfinementRoots(options));
  if (r.path.empty()) throw RobotError(r.error);
  return r.path;
}

std::shared_ptr<const RobotModel> ParseRobotModel(std::string_view urdf_xml, const std::string& base_dir,
                                                  const UrdfOptions& options, const std::string& source) {
  if (urdf_xml.size() > kMaxUrdfBytes)
    throw RobotError(source + ": URDF of " + internal::Bytes(urdf_xml.size()) + " is larger than the limit of " +
                     internal::Bytes(kMaxUrdfBytes));
  const std::string xml(urdf_xml);
  ScanXml(xml, source, source == "<string>" ? "" : source);
  const XmlIndex index = IndexXml(xml, source);
  CheckTree(index, source);
  urdf::ModelInterfaceSharedPtr model;
  std::vector<std::string> errors;
  {
    std::lock_guard<std::mutex> lock(ParseMutex());
    CaptureLog capture;
    console_bridge::useOutputHandler(&capture);
    try {
      // TinyXML steps over a UTF-8 lead byte by its sequence's length, past
      // the terminator when the text ends inside a sequence; NULs after the
      // text keep that read inside the buffer (the parser stops at the first).
      model = urdf::parseURDF(xml + std::string(8, '\0'));
    } catch (const std::exception& e) {
      errors.push_back(e.what());
    }
    console_bridge::restorePreviousOutputHandler();
    for (const std::string& e : capture.errors()) errors.push_back(e);
  }
  if (!model || !errors.empty()) {
    std::string text;
    for (const std::string& e : errors) text += (text.empty() ? "" : "; ") + OneLine(e);
    throw RobotError(Locate(errors, index, source) + ": not a valid URDF: " +
                     (text.empty() ? std::string("urdfdom rejected it") : "urdfdom: " + text));
  }
  Builder builder(source, base_dir, options);
  return builder.Build(*model, index);
}

std::shared_ptr<const RobotModel> LoadRobotModel(const std::string& path, const UrdfOptions& options) {
  if (EndsWith(path, ".xacro"))
    throw RobotError(path + ": this is a xacro file: expand it first with `xacro " + path +
                     " > robot.urdf` (ROS's xacro) and give the .urdf");
  if (const std::vector<std::string> confine = ConfinementRoots(options);
      !confine.empty() && !internal::InsideFolders(path, confine))
    throw RobotError(path + ": URDF outside the folders this run may read (" + JoinList(confine) +
                     "): allow its folder with --allow-folder DIR");
  const std::string text = internal::ReadRegularFile(path, kMaxUrdfBytes, "URDF");
  const fs::path dir = fs::absolute(fs::path(path)).parent_path();
  return ParseRobotModel(text, dir.string(), options, path);
}

}  // namespace formation
