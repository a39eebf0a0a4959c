// What the tools print about the catalogue: samples as JSON (generated from the IDL, every field), short
// enum names for people, and docs/topics.md.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "dds/catalogue.hpp"
#include "idl_json.hpp"

namespace meridian::tools {

using nlohmann::json;

/// An IDL enumerator's name without its prefix, for people: "MODE_PROGRAM" -> "PROGRAM".
std::string short_name(const char* idl_name);

/// docs/topics.md: the catalogue with each class's QoS as the profiles file sets it, and each type's
/// fields with their units from the IDL comments.
std::string topics_markdown(const std::string& profiles_xml);

/// The catalogue as JSON: topics with type, class, writers, readers, description.
json catalogue_json();

}  // namespace meridian::tools
