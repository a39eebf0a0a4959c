// Lookups in the generated type tables.
#include "idl/type_info.hpp"

namespace meridian::idl {

namespace {
bool same(std::string_view scoped, std::string_view name) {
  if (scoped == name) return true;
  const auto p = scoped.rfind("::");
  return p != std::string_view::npos && scoped.substr(p + 2) == name;
}
}  // namespace

const StructInfo* find_struct(std::string_view name) {
  for (const auto& s : structs())
    if (same(s.name, name)) return &s;
  return nullptr;
}

const EnumInfo* find_enum(std::string_view name) {
  for (const auto& e : enums())
    if (same(e.name, name)) return &e;
  return nullptr;
}

}  // namespace meridian::idl
