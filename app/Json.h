#pragma once
/// A tiny JSON writer for reports (summary.json, eval reports, batch tables).
///
/// Build a value with the constructors, `Json::object()`/`Json::array()`, `set` and `push`, then
/// `dump()` it. Objects keep their keys in insertion order (reports read top to bottom), numbers
/// are written with the shortest text that reads back to the same double, integers exactly, and
/// non-finite numbers (which JSON cannot represent) as `null`.

#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

namespace dpslam {

class Json {
 public:
  enum class Type { Null, Bool, Int, UInt, Double, String, Array, Object };

  Json() = default;  ///< null
  Json(std::nullptr_t) {}
  Json(bool b) : type_(Type::Bool), bool_(b) {}
  Json(double d) : type_(Type::Double), double_(d) {}
  Json(float f) : Json(static_cast<double>(f)) {}
  /// Any integer type (not bool): stored exactly as a signed or unsigned 64-bit value.
  template <class T, std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool> &&
                                          !std::is_same_v<T, char>,
                                      int> = 0>
  Json(T v) {
    if constexpr (std::is_signed_v<T>) {
      type_ = Type::Int;
      int_ = static_cast<int64_t>(v);
    } else {
      type_ = Type::UInt;
      uint_ = static_cast<uint64_t>(v);
    }
  }
  Json(const char* s) : type_(Type::String), string_(s ? s : "") {}
  Json(std::string s) : type_(Type::String), string_(std::move(s)) {}

  static Json object();
  static Json array();
  /// An array of numbers.
  static Json array(const std::vector<double>& values);

  Type type() const { return type_; }
  bool isNull() const { return type_ == Type::Null; }
  bool isObject() const { return type_ == Type::Object; }
  bool isArray() const { return type_ == Type::Array; }

  /// Object: sets `key` (replacing an existing value in place). Turns a null into an object.
  /// Returns *this, so calls chain. Throws std::logic_error on a value of another type.
  Json& set(const std::string& key, Json value);
  /// Array: appends. Turns a null into an array. Returns *this.
  Json& push(Json value);
  /// Object: the value under `key`, inserted as null if absent (turns a null into an object).
  Json& operator[](const std::string& key);
  /// Object: the value under `key`, or nullptr.
  const Json* find(const std::string& key) const;
  /// The number at `key` of an object, NaN if there is none or it is not a number.
  double numberAt(const std::string& key) const;
  /// Object keys, and the values of an object or the items of an array, in order.
  const std::vector<std::string>& keys() const { return keys_; }
  const std::vector<Json>& values() const { return items_; }
  /// Number of array items or object members (0 for scalars).
  std::size_t size() const { return items_.size(); }

  /// The JSON text. `indent` > 0: pretty-printed with that many spaces per level and a final
  /// newline; `indent` == 0: compact, one line, no final newline.
  std::string dump(int indent = 2) const;

  /// Parses JSON text (RFC 8259; numbers become Int/UInt when integral and in range, else
  /// Double). Throws UserError "ORIGIN: offset N: what" on malformed input or trailing data.
  static Json parse(const std::string& text, const std::string& origin);

  /// Scalar accessors. Numbers of any type convert to double; a null reads as NaN. Throw
  /// std::logic_error on a value of another type.
  double asDouble() const;
  bool asBool() const;
  const std::string& asString() const;
  /// Array item / object value i, and object key i (insertion order).
  const Json& at(std::size_t i) const { return items_.at(i); }
  const std::string& keyAt(std::size_t i) const { return keys_.at(i); }

  /// `s` as a quoted, escaped JSON string literal.
  static std::string quote(const std::string& s);
  /// The shortest decimal text that reads back to `v`; "null" if `v` is not finite.
  static std::string number(double v);

 private:
  void write(std::string& out, int indent, int level) const;

  Type type_ = Type::Null;
  bool bool_ = false;
  int64_t int_ = 0;
  uint64_t uint_ = 0;
  double double_ = 0;
  std::string string_;
  std::vector<std::string> keys_;  ///< object keys, parallel to items_
  std::vector<Json> items_;        ///< array items or object values
};

}  // namespace dpslam
