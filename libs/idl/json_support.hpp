// Helpers of the generated JSON readers (idl/idlgen.py): strict types, ranges and lengths, and errors
// that name the field path ("axis[1].angle_rad: expected a number").
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace meridian::idl {

/// A JSON document that does not fit an IDL type; what() starts with the field path.
class JsonError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The path of the field being read, kept per thread while the generated readers descend.
std::string& json_path();

class field_scope {
 public:
  explicit field_scope(std::string_view name) : saved_(json_path().size()) {
    auto& p = json_path();
    if (!p.empty()) p += '.';
    p += name;
  }
  explicit field_scope(std::size_t index) : saved_(json_path().size()) {
    json_path() += "[" + std::to_string(index) + "]";
  }
  ~field_scope() { json_path().resize(saved_); }
  field_scope(const field_scope&) = delete;
  field_scope& operator=(const field_scope&) = delete;

 private:
  std::size_t saved_;
};

[[noreturn]] inline void fail(const std::string& what) {
  const std::string& p = json_path();
  throw JsonError((p.empty() ? std::string("(top level)") : p) + ": " + what);
}

inline void expect_object(const nlohmann::json& j, const char* type) {
  if (!j.is_object()) fail(std::string("expected an object (") + type + ")");
}

template <std::size_t N>
void refuse_unknown(const nlohmann::json& j, const char* const (&fields)[N], const char* type) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (const char* f : fields) known = known || it.key() == f;
    if (!known) {
      field_scope s(it.key());
      fail(std::string("no such field in ") + type);
    }
  }
}

template <class E, class Parse>
void enum_from_json(const nlohmann::json& j, E& v, const char* type, Parse parse) {
  if (!j.is_string()) fail(std::string("expected the name of a ") + type + " enumerator");
  if (!parse(j.get_ref<const std::string&>(), v))
    fail("'" + j.get<std::string>() + "' is not a " + type + " enumerator");
}

inline void value_from_json(const nlohmann::json& j, bool& v) {
  if (!j.is_boolean()) fail("expected true or false");
  v = j.get<bool>();
}
inline void value_from_json(const nlohmann::json& j, std::string& v) {
  if (!j.is_string()) fail("expected a string");
  v = j.get<std::string>();
}
inline void value_from_json(const nlohmann::json& j, double& v) {
  if (!j.is_number()) fail("expected a number");
  v = j.get<double>();
}
inline void value_from_json(const nlohmann::json& j, float& v) {
  if (!j.is_number()) fail("expected a number");
  const double d = j.get<double>();
  if (std::abs(d) > std::numeric_limits<float>::max()) fail("beyond the range of a float");
  v = static_cast<float>(d);
}
template <class I>
  requires(std::is_integral_v<I> && !std::is_same_v<I, bool>)
void value_from_json(const nlohmann::json& j, I& v) {
  if (j.is_number_unsigned()) {
    const auto u = j.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<I>::max())) fail("integer out of range");
    v = static_cast<I>(u);
    return;
  }
  if (j.is_number_integer()) {
    const auto s = j.get<std::int64_t>();
    if constexpr (std::is_unsigned_v<I>) {
      if (s < 0) fail("expected a non-negative integer");
      if (static_cast<std::uint64_t>(s) > static_cast<std::uint64_t>(std::numeric_limits<I>::max()))
        fail("integer out of range");
    } else {
      if (s < static_cast<std::int64_t>(std::numeric_limits<I>::min()) ||
          s > static_cast<std::int64_t>(std::numeric_limits<I>::max()))
        fail("integer out of range");
    }
    v = static_cast<I>(s);
    return;
  }
  fail("expected an integer");
}
/// Enums and structs: through their generated from_json (found by argument-dependent lookup).
template <class T>
  requires(std::is_class_v<T> && !std::is_same_v<T, std::string>) || std::is_enum_v<T>
void value_from_json(const nlohmann::json& j, T& v) {
  from_json(j, v);
}

template <class T, std::size_t N>
void array_from_json(const nlohmann::json& j, std::array<T, N>& v) {
  if (!j.is_array() || j.size() != N) fail("expected an array of " + std::to_string(N));
  for (std::size_t i = 0; i < N; ++i) {
    field_scope s(i);
    value_from_json(j[i], v[i]);
  }
}

template <class T>
void sequence_from_json(const nlohmann::json& j, std::vector<T>& v, std::size_t bound) {
  if (!j.is_array()) fail("expected an array");
  if (bound && j.size() > bound) fail("more than " + std::to_string(bound) + " elements");
  v.clear();
  v.resize(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    field_scope s(i);
    value_from_json(j[i], v[i]);
  }
}

/// Reads a whole sample, resetting the path first. Throws JsonError.
template <class T>
void read_json(const nlohmann::json& j, T& out) {
  json_path().clear();
  from_json(j, out);
}

}  // namespace meridian::idl
