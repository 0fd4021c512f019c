#include "app/Json.h"

#include "app/Config.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace dpslam {

Json Json::object() {
  Json j;
  j.type_ = Type::Object;
  return j;
}

Json Json::array() {
  Json j;
  j.type_ = Type::Array;
  return j;
}

Json Json::array(const std::vector<double>& values) {
  Json j = array();
  for (double v : values) j.push(v);
  return j;
}

Json& Json::set(const std::string& key, Json value) {
  (*this)[key] = std::move(value);
  return *this;
}

double Json::numberAt(const std::string& key) const {
  const Json* v = find(key);
  return v && (v->type() == Type::Int || v->type() == Type::UInt || v->type() == Type::Double)
             ? v->asDouble()
             : std::nan("");
}

Json& Json::push(Json value) {
  if (type_ == Type::Null) type_ = Type::Array;
  if (type_ != Type::Array) throw std::logic_error("Json::push on a value that is not an array");
  items_.push_back(std::move(value));
  return *this;
}

Json& Json::operator[](const std::string& key) {
  if (type_ == Type::Null) type_ = Type::Object;
  if (type_ != Type::Object)
    throw std::logic_error("Json: member '" + key + "' of a value that is not an object");
  for (std::size_t i = 0; i < keys_.size(); ++i)
    if (keys_[i] == key) return items_[i];
  keys_.push_back(key);
  items_.emplace_back();
  return items_.back();
}

const Json* Json::find(const std::string& key) const {
  if (type_ != Type::Object) return nullptr;
  for (std::size_t i = 0; i < keys_.size(); ++i)
    if (keys_[i] == key) return &items_[i];
  return nullptr;
}

std::string Json::quote(const std::string& s) {
  std::string out;
  out.reserve(s.size() + 2);
  out += '"';
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", static_cast<unsigned>(c));
          out += buf;
        } else {
          out += ch;  // UTF-8 bytes pass through unchanged
        }
    }
  }
  out += '"';
  return out;
}

std::string Json::number(double v) {
  if (!std::isfinite(v)) return "null";
  if (v == 0) return std::signbit(v) ? "-0.0" : "0";
  char buf[64];
  // Shortest round-trip representation (C++17 <charconv>).
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, res.ptr);
}

std::string Json::dump(int indent) const {
  std::string out;
  write(out, indent < 0 ? 0 : indent, 0);
  if (indent > 0) out += '\n';
  return out;
}

void Json::write(std::string& out, int indent, int level) const {
  const auto newline = [&](int lvl) {
    if (indent <= 0) return;
    out += '\n';
    out.append(static_cast<std::size_t>(indent * lvl), ' ');
  };
  switch (type_) {
    case Type::Null:
      out += "null";
      return;
    case Type::Bool:
      out += bool_ ? "true" : "false";
      return;
    case Type::Int:
      out += std::to_string(int_);
      return;
    case Type::UInt:
      out += std::to_string(uint_);
      return;
    case Type::Double:
      out += number(double_);
      return;
    case Type::String:
      out += quote(string_);
      return;
    case Type::Array:
    case Type::Object: {
      const bool obj = type_ == Type::Object;
      out += obj ? '{' : '[';
      if (items_.empty()) {
        out += obj ? '}' : ']';
        return;
      }
      for (std::size_t i = 0; i < items_.size(); ++i) {
        if (i) out += ',';
        newline(level + 1);
        if (obj) {
          out += quote(keys_[i]);
          out += indent > 0 ? ": " : ":";
        }
        items_[i].write(out, indent, level + 1);
      }
      newline(level);
      out += obj ? '}' : ']';
      return;
    }
  }
}

double Json::asDouble() const {
  switch (type_) {
    case Type::Int:
      return static_cast<double>(int_);
    case Type::UInt:
      return static_cast<double>(uint_);
    case Type::Double:
      return double_;
    case Type::Null:
      return std::numeric_limits<double>::quiet_NaN();
    default:
      throw std::logic_error("Json: value is not a number");
  }
}

bool Json::asBool() const {
  if (type_ != Type::Bool) throw std::logic_error("Json: value is not a boolean");
  return bool_;
}

const std::string& Json::asString() const {
  if (type_ != Type::String) throw std::logic_error("Json: value is not a string");
  return string_;
}

namespace {

class Parser {
 public:
  Parser(const std::string& text, const std::string& origin) : t_(text), origin_(origin) {}

  Json document() {
    Json v = value(0);
    skipSpace();
    if (i_ != t_.size()) fail("unexpected data after the JSON value");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw UserError(origin_ + ": offset " + std::to_string(i_) + ": " + what);
  }
  void skipSpace() {
    while (i_ < t_.size() && (t_[i_] == ' ' || t_[i_] == '\t' || t_[i_] == '\n' || t_[i_] == '\r'))
      ++i_;
  }
  bool literal(const char* word) {
    const std::size_t n = std::char_traits<char>::length(word);
    if (t_.compare(i_, n, word) != 0) return false;
    i_ += n;
    return true;
  }
  Json value(int depth) {
    if (depth > 200) fail("nesting too deep");
    skipSpace();
    if (i_ >= t_.size()) fail("unexpected end of data");
    const char c = t_[i_];
    if (c == '{') return object(depth);
    if (c == '[') return array(depth);
    if (c == '"') return Json(string());
    if (literal("true")) return Json(true);
    if (literal("false")) return Json(false);
    if (literal("null")) return Json();
    if (c == '-' || (c >= '0' && c <= '9')) return number();
    fail(std::string("unexpected character '") + c + "'");
  }
  Json object(int depth) {
    ++i_;  // '{'
    Json o = Json::object();
    skipSpace();
    if (i_ < t_.size() && t_[i_] == '}') {
      ++i_;
      return o;
    }
    for (;;) {
      skipSpace();
      if (i_ >= t_.size() || t_[i_] != '"') fail("expected a string key");
      const std::string k = string();
      skipSpace();
      if (i_ >= t_.size() || t_[i_] != ':') fail("expected ':'");
      ++i_;
      o.set(k, value(depth + 1));
      skipSpace();
      if (i_ < t_.size() && t_[i_] == ',') {
        ++i_;
        continue;
      }
      if (i_ < t_.size() && t_[i_] == '}') {
        ++i_;
        return o;
      }
      fail("expected ',' or '}'");
    }
  }
  Json array(int depth) {
    ++i_;  // '['
    Json a = Json::array();
    skipSpace();
    if (i_ < t_.size() && t_[i_] == ']') {
      ++i_;
      return a;
    }
    for (;;) {
      a.push(value(depth + 1));
      skipSpace();
      if (i_ < t_.size() && t_[i_] == ',') {
        ++i_;
        continue;
      }
      if (i_ < t_.size() && t_[i_] == ']') {
        ++i_;
        return a;
      }
      fail("expected ',' or ']'");
    }
  }
  static void appendUtf8(std::string& out, unsigned cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }
  unsigned hex4() {
    if (i_ + 4 > t_.size()) fail("truncated \\u escape");
    unsigned v = 0;
    for (int k = 0; k < 4; ++k) {
      const char h = t_[i_++];
      v <<= 4;
      if (h >= '0' && h <= '9')
        v |= static_cast<unsigned>(h - '0');
      else if (h >= 'a' && h <= 'f')
        v |= static_cast<unsigned>(h - 'a' + 10);
      else if (h >= 'A' && h <= 'F')
        v |= static_cast<unsigned>(h - 'A' + 10);
      else
        fail("bad \\u escape");
    }
    return v;
  }
  std::string string() {
    ++i_;  // '"'
    std::string out;
    for (;;) {
      if (i_ >= t_.size()) fail("unterminated string");
      const char c = t_[i_++];
      if (c == '"') return out;
      if (static_cast<unsigned char>(c) < 0x20) fail("control character in a string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (i_ >= t_.size()) fail("unterminated string");
      const char e = t_[i_++];
      switch (e) {
        case '"':
        case '\\':
        case '/':
          out += e;
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          unsigned cp = hex4();
          if (cp >= 0xD800 && cp < 0xDC00) {
            if (!(i_ + 1 < t_.size() && t_[i_] == '\\' && t_[i_ + 1] == 'u'))
              fail("unpaired surrogate");
            i_ += 2;
            const unsigned lo = hex4();
            if (lo < 0xDC00 || lo >= 0xE000) fail("unpaired surrogate");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          appendUtf8(out, cp);
          break;
        }
        default:
          fail(std::string("bad escape '\\") + e + "'");
      }
    }
  }
  Json number() {
    const std::size_t b = i_;
    if (t_[i_] == '-') ++i_;
    const auto digits = [&] {
      const std::size_t s = i_;
      while (i_ < t_.size() && t_[i_] >= '0' && t_[i_] <= '9') ++i_;
      return i_ - s;
    };
    const std::size_t int_start = i_;
    if (digits() == 0) fail("bad number");
    if (t_[int_start] == '0' && i_ - int_start > 1) fail("bad number (leading zero)");
    bool integral = true;
    if (i_ < t_.size() && t_[i_] == '.') {
      ++i_;
      integral = false;
      if (digits() == 0) fail("bad number");
    }
    if (i_ < t_.size() && (t_[i_] == 'e' || t_[i_] == 'E')) {
      ++i_;
      integral = false;
      if (i_ < t_.size() && (t_[i_] == '+' || t_[i_] == '-')) ++i_;
      if (digits() == 0) fail("bad number");
    }
    const std::string s = t_.substr(b, i_ - b);
    if (integral) {
      if (s[0] == '-') {
        int64_t v = 0;
        const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
        if (r.ec == std::errc() && r.ptr == s.data() + s.size()) return Json(v);
      } else {
        uint64_t v = 0;
        const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
        if (r.ec == std::errc() && r.ptr == s.data() + s.size()) return Json(v);
      }
    }
    return Json(std::strtod(s.c_str(), nullptr));
  }

  const std::string& t_;
  const std::string& origin_;
  std::size_t i_ = 0;
};

}  // namespace

Json Json::parse(const std::string& text, const std::string& origin) {
  return Parser(text, origin).document();
}

}  // namespace dpslam
