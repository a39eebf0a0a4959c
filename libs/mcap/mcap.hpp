// MCAP files (https://mcap.dev/spec, format version 0), written and read from the public specification:
// the recorder's output and what replay, export and the post-pass report read.
//
// The writer lays a file out as the specification's indexed form: magic, Header, the data section
// (Schema and Channel records first, then Chunks each followed by its channels' Message Index records,
// then Metadata), Data End with the data section's CRC, the summary section (Schemas, Channels,
// Statistics, Chunk Indexes, Metadata Indexes), Summary Offsets, Footer and the closing magic. Chunks are
// compressed as the specification names it ("zstd": a Zstandard frame, "lz4": an LZ4 frame, "": none)
// and carry the CRC of their uncompressed records. A chunk is written and flushed to the file as soon as
// it is full or old enough, so a file cut short (the process killed) holds every complete chunk before
// the cut: the reader reads it up to there and says where it stopped.
#pragma once
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace meridian::mcap {

/// A file that does not follow the specification, or cannot be read or written; what() names the file
/// and the byte offset.
class McapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The chunk compressions the writer and reader take, as the specification spells them: "zstd", "lz4"
/// and "" (none).
const std::vector<std::string>& compressions();

/// CRC-32 (ISO-HDLC, zlib's), as the specification's CRC fields use; `crc` continues an earlier call.
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

using Metadata = std::map<std::string, std::string>;

struct Schema {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;  // e.g. "omgidl"
  std::string data;
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  // e.g. "cdr"
  Metadata metadata;
};

struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;      // ns
  std::uint64_t publish_time = 0;  // ns
  std::span<const std::uint8_t> data;
};

class Writer {
 public:
  struct Options {
    std::size_t chunk_bytes = 512 * 1024;  // a chunk is written when its records reach this size
    std::string profile;                   // the Header's profile ("" for none)
    std::string library = "meridian";
    std::string compression;  // one of compressions(): "zstd", "lz4" or "" (none)
  };
  /// Creates (truncates) the file and writes magic and Header. Throws McapError, also for a compression
  /// not in compressions().
  Writer(const std::filesystem::path& path, Options options);
  ~Writer();  // closes (summary written) if still open; errors are swallowed there: call close()
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Schemas and channels go into the data section at once (before any chunk that uses them) and into
  /// the summary. Ids start at 1.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& encoding,
                            const Metadata& metadata = {});
  /// Appends a message to the open chunk; writes the chunk when it is full.
  void write(const Message& m);
  /// Writes the open chunk now (if it holds anything) and flushes the file.
  void flush();
  /// A Metadata record (data section; indexed in the summary).
  void add_metadata(const std::string& name, const Metadata& metadata);
  /// Writes the open chunk, Data End, the summary, the Footer and the closing magic.
  void close();

  bool open() const { return file_ != nullptr; }
  const std::filesystem::path& path() const { return path_; }
  /// Bytes in the file so far (the open chunk not included).
  std::uint64_t bytes() const { return offset_; }
  /// Bytes of records the written chunks hold before their compression (their size in the file is in
  /// bytes()).
  std::uint64_t chunk_records_bytes() const { return chunk_records_bytes_; }
  /// Bytes waiting in the open chunk (uncompressed).
  std::size_t pending_bytes() const { return chunk_.size(); }
  std::uint64_t message_count() const { return message_count_; }
  std::uint64_t first_log_time() const { return message_start_; }

 private:
  struct ChunkIndex {
    std::uint64_t start_time, end_time, offset, length, index_length, compressed, uncompressed;
    std::map<std::uint16_t, std::uint64_t> index_offsets;
  };
  struct MetadataIndex {
    std::uint64_t offset, length;
    std::string name;
  };
  void put(const std::vector<std::uint8_t>& bytes);
  void write_chunk();

  std::filesystem::path path_;
  Options options_;
  std::FILE* file_ = nullptr;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;  // CRC of everything written before Data End
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<std::uint8_t> chunk_;  // the open chunk's records
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::uint64_t message_count_ = 0, message_start_ = 0, message_end_ = 0;
  std::uint64_t chunk_records_bytes_ = 0;
};

/// What a read found besides the messages.
struct ReadSummary {
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::vector<std::pair<std::string, Metadata>> metadata;
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  std::map<std::string, std::uint64_t> chunk_compression;  // chunks by compression ("" for none)
  std::uint64_t chunk_bytes = 0;                           // the chunks' records as stored in the file
  std::uint64_t chunk_records_bytes = 0;                   // the same, uncompressed
  bool complete = false;  // the closing magic was reached and every CRC matched
  std::string stopped;    // why the read stopped early ("" when complete): file cut short, and where
  std::map<std::uint16_t, std::uint64_t> statistics_counts;  // the Statistics record's, when there is one
  bool has_statistics = false;
};

/// Reads a file front to back as the specification's streaming reader does, handing each message to
/// `on_message` in file order (with its channel, known by then); the message's data lives only as long
/// as the call. A file cut short ends the read at its
/// last complete record, with `stopped` saying where; a record that breaks the specification (bad
/// magic, a length beyond its container, an unknown chunk compression, a compressed chunk that does not
/// decompress to the size it states, a CRC that does not match, a message on an unknown channel) throws
/// McapError naming the offset. A compressed chunk is decompressed as it goes, never beyond the size it
/// states, so a hostile size costs no memory.
ReadSummary read(const std::filesystem::path& path,
                 const std::function<void(const Channel&, const Message&)>& on_message = {});
/// The same for a file's bytes in memory; `path` names them in errors.
ReadSummary read(std::span<const std::uint8_t> bytes, const std::filesystem::path& path,
                 const std::function<void(const Channel&, const Message&)>& on_message = {});

}  // namespace meridian::mcap
