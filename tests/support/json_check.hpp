// A strict JSON syntax check (RFC 8259: objects, arrays, strings with escapes, numbers, true,
// false, null), for the tests that a JSON output file parses. It validates, it builds nothing.
#pragma once

#include <cctype>
#include <cstddef>
#include <string>

namespace sluice::testing {

class JsonCheck {
 public:
  /// Whether `text` is exactly one JSON value (surrounded by white space only).
  static bool valid(const std::string& text) {
    JsonCheck c(text);
    c.space();
    if (!c.value()) return false;
    c.space();
    return c.i_ == text.size();
  }

 private:
  explicit JsonCheck(const std::string& s) : s_(s) {}
  [[nodiscard]] bool more() const { return i_ < s_.size(); }
  [[nodiscard]] char at() const { return more() ? s_[i_] : '\0'; }
  void space() {
    while (more() && (at() == ' ' || at() == '\n' || at() == '\t' || at() == '\r')) ++i_;
  }
  bool literal(const char* w) {
    const std::string word(w);
    if (s_.compare(i_, word.size(), word) != 0) return false;
    i_ += word.size();
    return true;
  }
  bool digits() {
    const std::size_t b = i_;
    while (more() && std::isdigit(static_cast<unsigned char>(at()))) ++i_;
    return i_ > b;
  }
  bool number() {
    if (at() == '-') ++i_;
    if (at() == '0') ++i_;
    else if (!digits()) return false;
    if (at() == '.') {
      ++i_;
      if (!digits()) return false;
    }
    if (at() == 'e' || at() == 'E') {
      ++i_;
      if (at() == '+' || at() == '-') ++i_;
      if (!digits()) return false;
    }
    return true;
  }
  bool string() {
    if (at() != '"') return false;
    for (++i_; more(); ++i_) {
      const char c = at();
      if (c == '"') {
        ++i_;
        return true;
      }
      if (static_cast<unsigned char>(c) < 0x20) return false;
      if (c == '\\') {
        ++i_;
        const char e = at();
        if (e == 'u') {
          for (int k = 0; k < 4; ++k) {
            ++i_;
            if (!std::isxdigit(static_cast<unsigned char>(at()))) return false;
          }
        } else if (std::string("\"\\/bfnrt").find(e) == std::string::npos || e == '\0') {
          return false;
        }
      }
    }
    return false;
  }
  template <class Item>
  bool sequence(char close, Item item) {
    ++i_;
    space();
    if (at() == close) {
      ++i_;
      return true;
    }
    for (;;) {
      space();
      if (!item()) return false;
      space();
      if (at() == close) {
        ++i_;
        return true;
      }
      if (at() != ',') return false;
      ++i_;
    }
  }
  bool value() {
    if (++depth_ > 64) return false;
    bool ok = false;
    switch (at()) {
      case '{':
        ok = sequence('}', [this] {
          if (!string()) return false;
          space();
          if (at() != ':') return false;
          ++i_;
          space();
          return value();
        });
        break;
      case '[': ok = sequence(']', [this] { return value(); }); break;
      case '"': ok = string(); break;
      case 't': ok = literal("true"); break;
      case 'f': ok = literal("false"); break;
      case 'n': ok = literal("null"); break;
      default: ok = number();
    }
    --depth_;
    return ok;
  }

  const std::string& s_;
  std::size_t i_ = 0;
  int depth_ = 0;
};

}  // namespace sluice::testing
