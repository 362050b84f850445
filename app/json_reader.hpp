#pragma once
/// Reads the entries of one JSON file written by fiberdem (packing files, checkpoints), naming the
/// file and the entry ("fibers[3].bodies[2]") in every error.

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "model/so3.hpp"

namespace fiberdem {

class JsonReader {
 public:
  explicit JsonReader(std::string file) : file_(std::move(file)) {}

  const std::string& file() const { return file_; }
  [[noreturn]] void fail(const std::string& where, const std::string& problem) const {
    throw std::runtime_error(fmt::format("{}: {}: {}", file_, where, problem));
  }
  const nlohmann::json& at(const nlohmann::json& j, const char* key,
                           const std::string& where) const {
    if (!j.is_object() || !j.contains(key))
      fail(where.empty() ? key : where, fmt::format("missing '{}'", key));
    return j.at(key);
  }
  /// A finite number.
  double number(const nlohmann::json& j, const std::string& where) const {
    if (!j.is_number()) fail(where, "expected a number");
    return j.get<double>();
  }
  double number(const nlohmann::json& j, const char* key, const std::string& where) const {
    return number(at(j, key, where), join(where, key));
  }
  int integer(const nlohmann::json& j, const char* key, const std::string& where) const {
    const nlohmann::json& v = at(j, key, where);
    if (!v.is_number_integer()) fail(join(where, key), "expected an integer");
    return v.get<int>();
  }
  std::int64_t integer64(const nlohmann::json& j, const char* key, const std::string& where) const {
    const nlohmann::json& v = at(j, key, where);
    if (!v.is_number_integer()) fail(join(where, key), "expected an integer");
    return v.get<std::int64_t>();
  }
  bool boolean(const nlohmann::json& j, const char* key, const std::string& where) const {
    const nlohmann::json& v = at(j, key, where);
    if (!v.is_boolean()) fail(join(where, key), "expected a boolean");
    return v.get<bool>();
  }
  const nlohmann::json& array(const nlohmann::json& j, const char* key,
                              const std::string& where) const {
    const nlohmann::json& v = at(j, key, where);
    if (!v.is_array()) fail(join(where, key), "expected an array");
    return v;
  }
  std::vector<double> numbers(const nlohmann::json& j, std::size_t n,
                              const std::string& where) const {
    if (!j.is_array() || j.size() != n) fail(where, fmt::format("expected {} numbers", n));
    std::vector<double> out;
    out.reserve(n);
    for (std::size_t i = 0; i < n; ++i) out.push_back(number(j[i], where));
    return out;
  }
  Vec3 vector(const nlohmann::json& j, const char* key, const std::string& where) const {
    const auto v = numbers(at(j, key, where), 3, join(where, key));
    return Vec3(v[0], v[1], v[2]);
  }
  static std::string join(const std::string& where, const char* key) {
    return where.empty() ? std::string(key) : fmt::format("{}.{}", where, key);
  }

 private:
  std::string file_;
};

}  // namespace fiberdem
