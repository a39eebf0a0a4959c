// What the IDL says about each type, generated at build time from idl/*.idl (idl/idlgen.py): fields
// with their IDL type, key flag and unit comment; enum values. For docs, `meridianctl info`, schemas.
#pragma once
#include <cstddef>
#include <span>
#include <string_view>

namespace meridian::idl {

enum class FieldKind : unsigned char {
  kBool = 0,
  kUInt8 = 1,
  kChar = 2,
  kInt16 = 3,
  kUInt16 = 4,
  kInt32 = 5,
  kUInt32 = 6,
  kInt64 = 7,
  kUInt64 = 8,
  kFloat = 9,
  kDouble = 10,
  kString = 11,
  kEnum = 12,
  kStruct = 13,
};

struct FieldInfo {
  const char* name;
  FieldKind kind;
  const char* type;      // element type: IDL primitive, or the scoped C++ name of an enum or struct
  const char* idl_type;  // as written in the IDL, e.g. "sequence<PredictRow, 20001>", "double[2]"
  unsigned array;        // fixed length, 0 when not an array
  bool sequence;
  unsigned bound;  // sequence bound, 0 = unbounded
  bool key;
  const char* comment;  // the member's comment in the IDL: units, meaning
};

struct StructInfo {
  const char* name;   // scoped, e.g. "meridian::msg::Encoder"
  const char* where;  // file:line of the definition
  const char* comment;
  const FieldInfo* fields;
  std::size_t field_count;
  /// Self-contained IDL text defining this type: its file and every file it includes, each once, without
  /// the preprocessor lines (an MCAP channel's `omgidl` schema data).
  const char* schema;
  std::span<const FieldInfo> field_span() const { return {fields, field_count}; }
};

struct EnumInfo {
  const char* name;
  const char* where;
  const char* comment;
  const char* const* values;
  std::size_t value_count;
};

extern const StructInfo kStructs[];
extern const EnumInfo kEnums[];
extern const std::size_t kStructCount;
extern const std::size_t kEnumCount;

inline std::span<const StructInfo> structs() { return {kStructs, kStructCount}; }
inline std::span<const EnumInfo> enums() { return {kEnums, kEnumCount}; }
/// By scoped name ("meridian::msg::Encoder") or plain name ("Encoder"); nullptr when unknown.
const StructInfo* find_struct(std::string_view name);
const EnumInfo* find_enum(std::string_view name);

}  // namespace meridian::idl
