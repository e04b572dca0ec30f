// StateArchive: the state a checkpoint holds, as named arrays in memory ("group/name" paths), so
// that the classes that own state fill and read it without knowing HDF5 (checkpoint.hpp writes
// and reads the file). Doubles are kept bit for bit; counters and flags are uint64; texts are
// strings. A missing or mis-sized entry on reading throws CheckpointError.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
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
  std::map<std::string, std::vector<double>> f64;
  std::map<std::string, std::vector<std::uint64_t>> u64;
  std::map<std::string, std::string> text;

  void put(const std::string& name, const std::vector<double>& v) { f64[name] = v; }
  template <class Alloc>
  void put(const std::string& name, const std::vector<double, Alloc>& v) {
    f64[name].assign(v.begin(), v.end());
  }
  void put(const std::string& name, double v) { f64[name] = {v}; }
  void put_u(const std::string& name, std::uint64_t v) { u64[name] = {v}; }
  template <class T>
  void put_u(const std::string& name, const std::vector<T>& v) {
    u64[name].assign(v.begin(), v.end());
  }
  void put_text(const std::string& name, std::string v) { text[name] = std::move(v); }

  /// Removes every entry whose name starts with `prefix`.
  void erase_group(const std::string& prefix) {
    const auto drop = [&](auto& m) {
      for (auto it = m.lower_bound(prefix); it != m.end() && it->first.compare(0, prefix.size(), prefix) == 0;)
        it = m.erase(it);
    };
    drop(f64);
    drop(u64);
    drop(text);
  }

  [[nodiscard]] bool has(const std::string& name) const {
    return f64.count(name) > 0 || u64.count(name) > 0 || text.count(name) > 0;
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
