#include "app/Config.h"

#include "app/FileUtil.h"

#include <mrpt/config/CConfigFileMemory.h>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>
#include <sstream>

namespace dpslam {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// Removes an inline comment: ';' or '#' preceded by whitespace, or '//'.
std::string stripComment(const std::string& v) {
  size_t cut = std::string::npos;
  for (size_t i = 0; i < v.size(); ++i) {
    const bool ws_before = i > 0 && (v[i - 1] == ' ' || v[i - 1] == '\t');
    if (((v[i] == ';' || v[i] == '#') && (i == 0 || ws_before)) ||
        (v[i] == '/' && i + 1 < v.size() && v[i + 1] == '/' && (i == 0 || ws_before))) {
      cut = i;
      break;
    }
  }
  return trim(v.substr(0, cut));
}

}  // namespace

std::string printableMessage(const std::string& text) {
  std::string out;
  out.reserve(std::min(text.size(), kMaxMessageBytes) + 16);
  const auto byte = [&](std::size_t i) { return static_cast<unsigned char>(text[i]); };
  const auto escape = [&](unsigned char b) {
    static const char* hex = "0123456789abcdef";
    out += "\\x";
    out += hex[b >> 4];
    out += hex[b & 15];
  };
  std::size_t i = 0;
  for (; i < text.size() && out.size() < kMaxMessageBytes; ++i) {
    const unsigned char b = byte(i);
    if (b >= 0x20 && b < 0x7f) {
      out += static_cast<char>(b);
      continue;
    }
    // A whole UTF-8 sequence (2-4 bytes, no overlong lead bytes) is kept as it is.
    const std::size_t n = b >= 0xc2 && b <= 0xdf   ? 2
                          : b >= 0xe0 && b <= 0xef ? 3
                          : b >= 0xf0 && b <= 0xf4 ? 4
                                                   : 0;
    bool whole = n > 0 && i + n <= text.size();
    for (std::size_t k = 1; whole && k < n; ++k) whole = (byte(i + k) & 0xc0) == 0x80;
    if (whole) {
      out.append(text, i, n);
      i += n - 1;
    } else {
      escape(b);
    }
  }
  if (i < text.size()) out += " ... (" + std::to_string(text.size()) + " bytes in all)";
  return out;
}

namespace {

/// 'text', cut to 80 characters, for error messages (one line: no control characters).
std::string quoted(const std::string& text) {
  std::string q;
  for (char ch : text.substr(0, 80)) q += (static_cast<unsigned char>(ch) < 0x20) ? '?' : ch;
  return "'" + q + (text.size() > 80 ? "...'" : "'");
}

/// ":LINE: message" (or ": message") from an exception of MRPT's config parser: the innermost
/// message on one line, with the line number MRPT gives as "Line N:".
std::string mrptConfigError(const std::string& what) {
  std::istringstream in(what);
  std::string l, msg;
  while (std::getline(in, l)) {
    l = trim(l);
    if (l.rfind("Message:", 0) == 0) l = trim(l.substr(8));
    if (l.empty() || l[0] == '=' || l.rfind("Location:", 0) == 0 || l.rfind("Call stack", 0) == 0 ||
        l[0] == '[')
      continue;
    msg = l;
    break;
  }
  if (msg.empty()) msg = "cannot parse the config";
  std::string line_no;
  const auto p = msg.find("Line ");
  if (p != std::string::npos) {
    std::size_t e = p + 5;
    while (e < msg.size() && std::isdigit(static_cast<unsigned char>(msg[e]))) ++e;
    if (e > p + 5 && e < msg.size() && msg[e] == ':') {
      line_no = ":" + msg.substr(p + 5, e - p - 5);
      msg = trim(msg.substr(0, p) + msg.substr(e + 1));
    }
  }
  std::string clean;
  for (char ch : msg.substr(0, 200)) clean += (static_cast<unsigned char>(ch) < 0x20) ? '?' : ch;
  return line_no + ": " + clean;
}

/// The largest config file read: far beyond any real config, far below a file that would fill
/// memory (a config is read whole).
constexpr std::size_t kMaxConfigBytes = std::size_t{16} << 20;

// The shortest text that reads back as exactly v (0.1, not 0.10000000000000001).
std::string formatDouble(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

Config::Config() : ini_(std::make_unique<mrpt::config::CConfigFileMemory>()) {}
Config::Config(Config&&) noexcept = default;
Config& Config::operator=(Config&&) noexcept = default;
Config::~Config() = default;

Config Config::fromFile(const std::string& path) {
  const int fd = openRegularFile(path, "config file");
  std::string text;
  char buf[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      throw UserError(path + ": cannot read config file: " + std::strerror(err));
    }
    if (n == 0) break;
    if (text.size() + static_cast<std::size_t>(n) > kMaxConfigBytes) {
      ::close(fd);
      throw UserError(path + ": config file larger than " + std::to_string(kMaxConfigBytes) +
                      " bytes (16 MiB)");
    }
    text.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return fromText(text, path);
}

Config Config::fromText(const std::string& text, const std::string& origin) {
  Config c;
  c.origin_ = origin;
  // Validate the structure ourselves so that a broken line is reported with its number.
  std::istringstream in(text);
  std::string line;
  int n = 0;
  bool in_section = false;
  std::string section;
  // (section, key) -> first line, as this parser reads the file.
  std::map<std::pair<std::string, std::string>, int> keys;
  std::map<std::string, int> section_lines;
  while (std::getline(in, line)) {
    ++n;
    const std::string at = origin + ":" + std::to_string(n) + ": ";
    if (line.size() > kMaxLineBytes)
      throw UserError(at + "line longer than " + std::to_string(kMaxLineBytes) + " bytes (1 MiB)");
    // MRPT expands $eval{...} (a full expression language, loops included) everywhere, even in
    // comments: a config must not be able to run code or hang the program.
    if (line.find("$eval{") != std::string::npos)
      throw UserError(at + "$eval{...} expressions are not supported in dpslam configs");
    // MRPT's parser splits lines at '\r' too, and keeps other control characters in names:
    // allow none (a CRLF line end aside), so both parsers see the same lines.
    const std::string body =
        !line.empty() && line.back() == '\r' ? line.substr(0, line.size() - 1) : line;
    for (const char ch : body)
      if (static_cast<unsigned char>(ch) < 0x20 && ch != '\t')
        throw UserError(at + "control character (byte " +
                        std::to_string(static_cast<unsigned char>(ch)) + ") in the line");
    const std::string t = trim(line);
    if (t.empty() || t[0] == ';' || t[0] == '#' || t.rfind("//", 0) == 0) continue;
    if (t[0] == '[') {
      if (t.back() != ']' || t.size() < 3)
        throw UserError(at + "malformed section header " + quoted(t));
      in_section = true;
      section = trim(t.substr(1, t.size() - 2));
      section_lines.emplace(section, n);
      continue;
    }
    const auto eq = t.find('=');
    if (eq == std::string::npos) throw UserError(at + "expected 'key = value', got " + quoted(t));
    // MRPT joins a line ending in '\' with the next one.
    if (t.back() == '\\')
      throw UserError(at + "a line may not end in '\\' (no line continuations)");
    if (!in_section) throw UserError(at + "key outside any [section]: " + quoted(t));
    const std::string key = trim(t.substr(0, eq));
    // MRPT keeps the last value of a key given twice: the first would be ignored silently.
    const auto [it, first] = keys.emplace(std::make_pair(section, key), n);
    if (!first)
      throw UserError(at + "key " + quoted(key) + " of [" + section + "] given twice (lines " +
                      std::to_string(it->second) + " and " + std::to_string(n) + ")");
  }
  try {
    c.ini_->setContent(text);
  } catch (const std::exception& e) {
    // MRPT's own pass ($env{...}, ${...} substitution) failed; its message spans lines.
    throw UserError(origin + mrptConfigError(e.what()));
  }
  // MRPT preprocesses the text (@define, ${...}, $env{...}) before parsing it; the sections
  // and keys it ends up with must be the ones written, or the checks above and every error
  // message would be about another file than the one MRPT reads.
  std::set<std::pair<std::string, std::string>> mrpt_keys;
  for (const std::string& sec : c.sections()) {
    if (!section_lines.count(sec))
      throw UserError(origin + ": MRPT reads a section " + quoted("[" + sec + "]") +
                      " that is not written as such (@define or ${...} in a header?)");
    for (const std::string& k : c.keys(sec)) {
      if (!keys.count({sec, k}))
        throw UserError(origin + ":" + std::to_string(section_lines[sec]) + ": MRPT reads a key " +
                        quoted(k) + " in [" + sec +
                        "] that is not written as such (@define or ${...} in a key?)");
      mrpt_keys.insert({sec, k});
    }
  }
  for (const auto& [sk, key_line] : keys)
    if (!mrpt_keys.count(sk))
      throw UserError(origin + ":" + std::to_string(key_line) + ": MRPT does not read the key " +
                      quoted(sk.second) + " of [" + sk.first + "] (its name or line is unusual)");
  return c;
}

void Config::applyOverride(const std::string& assignment, bool from_set) {
  const auto dot = assignment.find('.');
  const auto eq = assignment.find('=');
  if (dot == std::string::npos || eq == std::string::npos || dot > eq || dot == 0 || eq == dot + 1)
    throw UserError("--set '" + assignment + "': expected SECTION.key=value");
  // Each value becomes one line of the effective config.ini: a newline in it wrote other keys
  // and sections there (a config that no longer describes the run, or is refused when read
  // back), and fromText refuses any other control character in a line as well.
  for (const char ch : assignment)
    if (static_cast<unsigned char>(ch) < 0x20 && ch != '\t')
      throw UserError("--set " + quoted(assignment) + ": control character (byte " +
                      std::to_string(static_cast<unsigned char>(ch)) +
                      "): a config value is one line");
  // Refused in a file (fromText), so refused here: the effective config.ini must read back.
  if (assignment.find("$eval{") != std::string::npos)
    throw UserError("--set " + quoted(assignment.substr(0, 120)) +
                    ": $eval{...} expressions are not supported in dpslam configs");
  const std::string section = trim(assignment.substr(0, dot));
  const std::string key = trim(assignment.substr(dot + 1, eq - dot - 1));
  const std::string value = trim(assignment.substr(eq + 1));
  ini_->write(section, key, value);
  if (!from_set) {
    overridden_.erase({section, key});
    return;
  }
  // Errors about the value name the --set it came from, not the file (one line, cut short).
  std::string shown;
  for (char ch : assignment.substr(0, 120))
    shown += (static_cast<unsigned char>(ch) < 0x20) ? '?' : ch;
  overridden_[{section, key}] = "--set " + shown + (assignment.size() > 120 ? "..." : "");
}

bool Config::hasSection(const std::string& section) const {
  std::vector<std::string> s;
  ini_->getAllSections(s);
  return std::find(s.begin(), s.end(), section) != s.end();
}

bool Config::has(const std::string& section, const std::string& key) const {
  std::vector<std::string> k;
  ini_->getAllKeys(section, k);
  return std::find(k.begin(), k.end(), key) != k.end();
}

std::string Config::where(const std::string& section, const std::string& key) const {
  const auto o = overridden_.find({section, key});
  if (o != overridden_.end()) return o->second + " [" + section + "] " + key;
  return origin_ + " [" + section + "] " + key;
}

std::string Config::raw(const std::string& section, const std::string& key) const {
  std::string v = stripComment(ini_->read_string(section, key, ""));
  // MRPT expanded every complete ${...} and $env{...}; one left over is broken, and would be
  // expanded (or fail) when the effective config (config.ini) is read again.
  if (v.find("${") != std::string::npos || v.find("$env{") != std::string::npos)
    throw UserError(where(section, key) + ": " + quoted(v) +
                    " holds an unexpanded ${...} or $env{...} (missing '}'?)");
  // A value that ends in '\' before a comment (or given with --set) would end its line in the
  // effective config (config.ini), where MRPT joins it with the next line.
  if (!v.empty() && v.back() == '\\')
    throw UserError(where(section, key) + ": " + quoted(v) + " may not end in '\\'");
  return v;
}

void Config::record(const std::string& section, const std::string& key, const std::string& value) {
  used_[section][key] = value;
}

double Config::getDouble(const std::string& section, const std::string& key, double def, double min,
                         double max) {
  double v = def;
  if (has(section, key)) {
    const std::string s = raw(section, key);
    char* end = nullptr;
    errno = 0;
    v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v))
      throw UserError(where(section, key) + ": '" + s + "' is not a finite number");
  }
  if (v < min || v > max)
    throw UserError(where(section, key) + ": " + formatDouble(v) + " is outside [" +
                    formatDouble(min) + ", " + formatDouble(max) + "]");
  record(section, key, formatDouble(v));
  return v;
}

long Config::getInt(const std::string& section, const std::string& key, long def, long min,
                    long max) {
  long v = def;
  if (has(section, key)) {
    const std::string s = raw(section, key);
    char* end = nullptr;
    errno = 0;
    v = std::strtol(s.c_str(), &end, 10);
    if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE)
      throw UserError(where(section, key) + ": '" + s + "' is not an integer");
  }
  if (v < min || v > max)
    throw UserError(where(section, key) + ": " + std::to_string(v) + " is outside [" +
                    std::to_string(min) + ", " + std::to_string(max) + "]");
  record(section, key, std::to_string(v));
  return v;
}

bool Config::getBool(const std::string& section, const std::string& key, bool def) {
  bool v = def;
  if (has(section, key)) {
    std::string s = raw(section, key);
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char ch) { return std::tolower(ch); });
    if (s == "true" || s == "1" || s == "yes" || s == "on")
      v = true;
    else if (s == "false" || s == "0" || s == "no" || s == "off")
      v = false;
    else
      throw UserError(where(section, key) + ": '" + s + "' is not a boolean (true/false)");
  }
  record(section, key, v ? "true" : "false");
  return v;
}

std::string Config::getString(const std::string& section, const std::string& key,
                              const std::string& def) {
  const std::string v = has(section, key) ? raw(section, key) : def;
  record(section, key, v);
  return v;
}

std::string Config::requireString(const std::string& section, const std::string& key) {
  if (!has(section, key) || raw(section, key).empty())
    throw UserError(where(section, key) + ": required key is missing");
  return getString(section, key, "");
}

std::string Config::getChoice(const std::string& section, const std::string& key,
                              const std::string& def, const std::vector<std::string>& choices) {
  const std::string v = getString(section, key, def);
  if (std::find(choices.begin(), choices.end(), v) == choices.end()) {
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
    throw UserError(where(section, key) + ": '" + v + "' is not one of: " + list);
  }
  return v;
}

std::vector<double> Config::getDoubleList(const std::string& section, const std::string& key,
                                          const std::vector<double>& def) {
  if (!has(section, key)) {
    std::string s;
    for (double d : def) s += (s.empty() ? "" : " ") + formatDouble(d);
    record(section, key, s);
    return def;
  }
  std::string s = raw(section, key);
  std::replace(s.begin(), s.end(), ',', ' ');
  std::istringstream in(s);
  std::vector<double> out;
  std::string tok;
  while (in >> tok) {
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end != tok.c_str() + tok.size() || !std::isfinite(v))
      throw UserError(where(section, key) + ": '" + tok + "' is not a finite number");
    out.push_back(v);
  }
  record(section, key, s);
  return out;
}

void Config::markSectionUsed(const std::string& section) {
  used_sections_.insert(section);
}

void Config::requireAllKeysUsed(const std::vector<std::string>& only) const {
  std::vector<std::string> secs;
  ini_->getAllSections(secs);
  for (const auto& s : secs) {
    if (s.empty()) continue;
    if (!only.empty() && std::find(only.begin(), only.end(), s) == only.end()) continue;
    if (used_sections_.count(s)) continue;
    std::vector<std::string> ks;
    ini_->getAllKeys(s, ks);
    const auto it = used_.find(s);
    for (const auto& k : ks) {
      if (it == used_.end() || !it->second.count(k))
        throw UserError(where(s, k) + ": unknown key (misspelled, or not valid in this section)");
    }
  }
}

std::string Config::effectiveIni() const {
  std::ostringstream os;
  os << "; effective configuration (defaults filled in), from " << origin_ << "\n";
  for (const auto& [section, kv] : used_) {
    os << "\n[" << section << "]\n";
    for (const auto& [k, v] : kv) os << k << " = " << v << "\n";
  }
  for (const auto& s : used_sections_)
    os << "\n"
       << "[" << s << "]\n"
       << sectionText(s);
  return os.str();
}

std::string Config::sectionText(const std::string& section) const {
  std::ostringstream os;
  std::vector<std::string> ks;
  ini_->getAllKeys(section, ks);
  for (const auto& k : ks) os << k << " = " << raw(section, k) << "\n";
  return os.str();
}

std::vector<std::string> Config::sections() const {
  std::vector<std::string> s;
  ini_->getAllSections(s);
  s.erase(std::remove(s.begin(), s.end(), std::string()), s.end());
  return s;
}

std::vector<std::string> Config::keys(const std::string& section) const {
  std::vector<std::string> k;
  ini_->getAllKeys(section, k);
  return k;
}

}  // namespace dpslam
