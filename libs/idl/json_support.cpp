// The per-thread field path of the generated JSON readers.
#include "idl/json_support.hpp"

namespace meridian::idl {

std::string& json_path() {
  thread_local std::string path;
  return path;
}

}  // namespace meridian::idl
