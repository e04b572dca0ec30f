// StateArchive: the state a checkpoint holds, as named arrays in memory ("group/name" paths), so
// that the classes that own state fill and read it without knowing HDF5 (checkpoint.hpp writes
// and reads the file). Doubles are kept bit for bit; counters and flags are uint64; texts are
// strings. A missing or mis-sized entry on reading throws CheckpointError.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace sluice {

/// A checkpoint that cannot be used: unreadable, another format version, or written by another
/// case (the message says what differs).
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct StateArchive {
  // Names are looked up as string views (std::less<>): filling an archive that already holds
  // every entry (the last good state, refilled after every step) allocates nothing.
  std::map<std::string, std::vector<double>, std::less<>> f64;
  std::map<std::string, std::vector<std::uint64_t>, std::less<>> u64;
  std::map<std::string, std::string, std::less<>> text;

  /// The entry `name`, added empty if absent.
  std::vector<double>& f64_slot(std::string_view name) { return slot(f64, name); }
  std::vector<std::uint64_t>& u64_slot(std::string_view name) { return slot(u64, name); }
  std::string& text_slot(std::string_view name) { return slot(text, name); }

  void put(std::string_view name, const std::vector<double>& v) { f64_slot(name) = v; }
  template <class Alloc>
  void put(std::string_view name, const std::vector<double, Alloc>& v) {
    f64_slot(name).assign(v.begin(), v.end());
  }
  void put(std::string_view name, std::initializer_list<double> v) { f64_slot(name).assign(v); }
  void put(std::string_view name, double v) { f64_slot(name).assign(1, v); }
  void put_u(std::string_view name, std::uint64_t v) { u64_slot(name).assign(1, v); }
  void put_u(std::string_view name, std::initializer_list<std::uint64_t> v) { u64_slot(name).assign(v); }
  template <class T>
  void put_u(std::string_view name, const std::vector<T>& v) {
    u64_slot(name).assign(v.begin(), v.end());
  }
  void put_text(std::string_view name, std::string_view v) { text_slot(name).assign(v); }

  /// Removes every entry whose name starts with `prefix`.
  void erase_group(std::string_view prefix) {
    const auto drop = [&](auto& m) {
      for (auto it = m.lower_bound(prefix); it != m.end() && it->first.compare(0, prefix.size(), prefix) == 0;)
        it = m.erase(it);
    };
    drop(f64);
    drop(u64);
    drop(text);
  }

  [[nodiscard]] bool has(std::string_view name) const {
    return f64.find(name) != f64.end() || u64.find(name) != u64.end() || text.find(name) != text.end();
  }
  [[nodiscard]] const std::vector<double>& doubles(const std::string& name) const { return find(f64, name); }
  /// `name` with exactly n values.
  [[nodiscard]] const std::vector<double>& doubles(const std::string& name, std::size_t n) const {
    return sized(doubles(name), name, n);
  }
  [[nodiscard]] double scalar(const std::string& name) const { return doubles(name, 1)[0]; }
  [[nodiscard]] const std::vector<std::uint64_t>& counts(const std::string& name) const { return find(u64, name); }
  [[nodiscard]] const std::vector<std::uint64_t>& counts(const std::string& name, std::size_t n) const {
    return sized(counts(name), name, n);
  }
  [[nodiscard]] std::uint64_t count(const std::string& name) const { return counts(name, 1)[0]; }
  [[nodiscard]] const std::string& string(const std::string& name) const { return find(text, name); }

  /// Copies `name` (n values) into a vector of any element type and allocator.
  template <class V>
  void get(const std::string& name, V& out) const {
    if constexpr (std::is_floating_point_v<typename V::value_type>) {
      const auto& v = doubles(name);
      out.assign(v.begin(), v.end());
    } else {
      const auto& v = counts(name);
      out.resize(v.size());
      for (std::size_t i = 0; i < v.size(); ++i) out[i] = static_cast<typename V::value_type>(v[i]);
    }
  }
  template <class V>
  void get(const std::string& name, V& out, std::size_t n) const {
    get(name, out);
    if (out.size() != n)
      throw CheckpointError(name + ": " + std::to_string(out.size()) + " values, expected " + std::to_string(n));
  }

 private:
  template <class M>
  static typename M::mapped_type& slot(M& m, std::string_view name) {
    auto it = m.find(name);
    if (it == m.end()) it = m.emplace(std::string(name), typename M::mapped_type{}).first;
    return it->second;
  }
  template <class M>
  static const typename M::mapped_type& find(const M& m, const std::string& name) {
    const auto it = m.find(name);
    if (it == m.end()) throw CheckpointError("no entry " + name);
    return it->second;
  }
  template <class V>
  static const V& sized(const V& v, const std::string& name, std::size_t n) {
    if (v.size() != n)
      throw CheckpointError(name + ": " + std::to_string(v.size()) + " values, expected " + std::to_string(n));
    return v;
  }
};

}  // namespace sluice
