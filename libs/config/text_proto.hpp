// Protobuf text-format files with file:line:col errors, for syntax and for semantic checks alike.
#pragma once
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace meridian::config {

/// A refused configuration file; what() is "file:line:col: field: reason".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A parsed text-format file together with where each field was written.
class TextProtoFile {
 public:
  /// Parses `path` into `message`. Throws ConfigError on unreadable files, syntax errors, unknown
  /// fields and out-of-range values. Start-up only.
  TextProtoFile(const std::string& path, google::protobuf::Message& message);
  /// Parses `text`, reporting errors against `name` (a file already read, or a fuzzer's input).
  TextProtoFile(const std::string& name, const std::string& text, google::protobuf::Message& message);

  const std::string& path() const { return path_; }

  /// Builds a ConfigError at the place `field_path` (e.g. "mount.axis[1].max_deg") was written, or at
  /// its closest written parent when it was not written.
  ConfigError error(const std::string& field_path, const std::string& reason) const;

  /// How many leading parts of `field_path` were written in the file: 0 when not even its first was, its
  /// part count when all were ("antenna[1].mount.axis" is 1 where the antenna's entry has no mount).
  int written_depth(const std::string& field_path) const;

 private:
  struct Found {
    int depth = 0, line = 0, col = 0;  // written parts; the deepest one's place (0-based)
  };
  Found find(const std::string& field_path) const;

  std::string path_;
  const google::protobuf::Message* root_;
  google::protobuf::TextFormat::ParseInfoTree tree_;
};

}  // namespace meridian::config
