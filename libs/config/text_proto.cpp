// Text-format parsing with locations.
#include "config/text_proto.hpp"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

namespace meridian::config {

namespace pb = google::protobuf;

namespace {
class Collector final : public pb::io::ErrorCollector {
 public:
  explicit Collector(std::string path) : path_(std::move(path)) {}
  void AddError(int line, pb::io::ColumnNumber column, const std::string& message) override {
    if (first_.empty())
      first_ = path_ + ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " + message;
  }
  void AddWarning(int, pb::io::ColumnNumber, const std::string&) override {}
  const std::string& first() const { return first_; }

 private:
  std::string path_;
  std::string first_;
};
}  // namespace

namespace {
std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ":1:1: cannot open the file");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}
}  // namespace

TextProtoFile::TextProtoFile(const std::string& path, pb::Message& message)
    : TextProtoFile(path, read_file(path), message) {}

TextProtoFile::TextProtoFile(const std::string& name, const std::string& text, pb::Message& message)
    : path_(name), root_(&message) {
  Collector collector(name);
  pb::TextFormat::Parser parser;
  parser.RecordErrorsTo(&collector);
  parser.WriteLocationsTo(&tree_);
  parser.AllowPartialMessage(true);
  if (!parser.ParseFromString(text, &message)) {
    throw ConfigError(collector.first().empty() ? name + ":1:1: cannot parse" : collector.first());
  }
}

TextProtoFile::Found TextProtoFile::find(const std::string& field_path) const {
  // Walk "a.b[2].c", keeping the deepest location that was written.
  const pb::Descriptor* desc = root_->GetDescriptor();
  const pb::TextFormat::ParseInfoTree* tree = &tree_;
  Found found;
  std::stringstream parts(field_path);
  std::string part;
  while (std::getline(parts, part, '.') && desc && tree) {
    int index = -1;
    const auto bracket = part.find('[');
    std::string name = part;
    if (bracket != std::string::npos) {
      index = std::atoi(part.c_str() + bracket + 1);
      name = part.substr(0, bracket);
    }
    const pb::FieldDescriptor* field = desc->FindFieldByName(name);
    if (!field) break;
    const auto loc = tree->GetLocation(field, field->is_repeated() ? std::max(index, 0) : -1);
    if (loc.line < 0) break;
    found.line = loc.line;
    found.col = loc.column;
    ++found.depth;
    if (field->type() != pb::FieldDescriptor::TYPE_MESSAGE) break;
    tree = tree->GetTreeForNested(field, field->is_repeated() ? std::max(index, 0) : -1);
    desc = field->message_type();
  }
  return found;
}

int TextProtoFile::written_depth(const std::string& field_path) const { return find(field_path).depth; }

ConfigError TextProtoFile::error(const std::string& field_path, const std::string& reason) const {
  const Found f = find(field_path);
  return ConfigError(path_ + ":" + std::to_string(f.line + 1) + ":" + std::to_string(f.col + 1) + ": " +
                     field_path + ": " + reason);
}

}  // namespace meridian::config
