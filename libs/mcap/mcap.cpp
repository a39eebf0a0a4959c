// MCAP writer and streaming reader (mcap.hpp).
#include "mcap/mcap.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <fstream>
#include <memory>

namespace meridian::mcap {

namespace {

constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

const std::array<std::uint32_t, 256>& crc_table() {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return table;
}

// Little-endian record building.
class Out {
 public:
  std::vector<std::uint8_t> b;
  Out& u8(std::uint8_t v) {
    b.push_back(v);
    return *this;
  }
  Out& u16(std::uint16_t v) { return le(v, 2); }
  Out& u32(std::uint32_t v) { return le(v, 4); }
  Out& u64(std::uint64_t v) { return le(v, 8); }
  Out& bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const std::uint8_t*>(p);
    b.insert(b.end(), c, c + n);
    return *this;
  }
  Out& str(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size()));
    return bytes(s.data(), s.size());
  }
  Out& map(const Metadata& m) {
    Out inner;
    for (const auto& [k, v] : m) inner.str(k).str(v);
    u32(static_cast<std::uint32_t>(inner.b.size()));
    return bytes(inner.b.data(), inner.b.size());
  }

 private:
  Out& le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    return *this;
  }
};

std::vector<std::uint8_t> record(std::uint8_t op, const Out& body) {
  Out r;
  r.u8(op).u64(body.b.size()).bytes(body.b.data(), body.b.size());
  return std::move(r.b);
}

std::string at(const std::filesystem::path& path, std::uint64_t offset) {
  return path.string() + ": byte " + std::to_string(offset) + ": ";
}

// Little-endian parsing of one record's body, every read bounds-checked.
class In {
 public:
  In(const std::uint8_t* p, std::size_t n, const std::filesystem::path& path, std::uint64_t base,
     const char* what)
      : p_(p), n_(n), path_(path), base_(base), what_(what) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  std::string str() {
    const std::uint32_t len = u32();
    need(len);
    std::string s(reinterpret_cast<const char*>(p_ + pos_), len);
    pos_ += len;
    return s;
  }
  Metadata map() {
    const std::uint32_t len = u32();
    need(len);
    In inner(p_ + pos_, len, path_, base_ + pos_, what_);
    pos_ += len;
    Metadata m;
    while (inner.left() > 0) {
      std::string k = inner.str();
      m[k] = inner.str();
    }
    return m;
  }
  std::span<const std::uint8_t> rest() {
    auto s = std::span<const std::uint8_t>(p_ + pos_, n_ - pos_);
    pos_ = n_;
    return s;
  }
  std::span<const std::uint8_t> take(std::uint64_t len) {
    need(len);
    auto s = std::span<const std::uint8_t>(p_ + pos_, static_cast<std::size_t>(len));
    pos_ += static_cast<std::size_t>(len);
    return s;
  }
  std::size_t left() const { return n_ - pos_; }
  std::uint64_t offset() const { return base_ + pos_; }
  const std::filesystem::path& where() const { return path_; }  // the file, or a place in it

 private:
  void need(std::uint64_t len) const {
    if (len > n_ - pos_)
      throw McapError(at(path_, base_ + pos_) + what_ + ": a field of " + std::to_string(len) +
                      " bytes runs past its record (" + std::to_string(n_ - pos_) + " left)");
  }
  std::uint64_t le(int n) {
    need(static_cast<std::uint64_t>(n));
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i)
      v |= static_cast<std::uint64_t>(p_[pos_ + static_cast<std::size_t>(i)]) << (8 * i);
    pos_ += static_cast<std::size_t>(n);
    return v;
  }
  const std::uint8_t* p_;
  std::size_t n_;
  std::size_t pos_ = 0;
  const std::filesystem::path& path_;
  std::uint64_t base_;
  const char* what_;
};

const char* op_name(std::uint8_t op) {
  switch (op) {
    case kHeader:
      return "Header";
    case kFooter:
      return "Footer";
    case kSchema:
      return "Schema";
    case kChannel:
      return "Channel";
    case kMessage:
      return "Message";
    case kChunk:
      return "Chunk";
    case kMessageIndex:
      return "Message Index";
    case kChunkIndex:
      return "Chunk Index";
    case kAttachment:
      return "Attachment";
    case kAttachmentIndex:
      return "Attachment Index";
    case kStatistics:
      return "Statistics";
    case kMetadata:
      return "Metadata";
    case kMetadataIndex:
      return "Metadata Index";
    case kSummaryOffset:
      return "Summary Offset";
    case kDataEnd:
      return "Data End";
    default:
      return "record";
  }
}

// --- Chunk compression ------------------------------------------------------------------------------

constexpr std::size_t kStep = 256 * 1024;  // decompressed output is taken this much at a time

std::vector<std::uint8_t> compress(const std::string& kind, std::span<const std::uint8_t> src,
                                   const std::filesystem::path& path) {
  std::vector<std::uint8_t> out;
  if (kind == "zstd") {
    out.resize(ZSTD_compressBound(src.size()));
    const std::size_t n = ZSTD_compress(out.data(), out.size(), src.data(), src.size(), ZSTD_CLEVEL_DEFAULT);
    if (ZSTD_isError(n))
      throw McapError(path.string() + ": zstd compression of a chunk failed: " + ZSTD_getErrorName(n));
    out.resize(n);
  } else if (kind == "lz4") {
    LZ4F_preferences_t prefs{};
    prefs.frameInfo.contentSize = src.size();  // lets a reader size its buffer
    out.resize(LZ4F_compressFrameBound(src.size(), &prefs));
    const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), src.data(), src.size(), &prefs);
    if (LZ4F_isError(n))
      throw McapError(path.string() + ": lz4 compression of a chunk failed: " + LZ4F_getErrorName(n));
    out.resize(n);
  } else {
    out.assign(src.begin(), src.end());
  }
  return out;
}

// Appends `n` decompressed bytes, refusing to go beyond the size the chunk states.
void take_output(std::vector<std::uint8_t>& out, const std::uint8_t* p, std::size_t n, std::uint64_t size,
                 const std::string& where) {
  if (n > size - out.size())
    throw McapError(where + "decompresses to more than the " + std::to_string(size) + " bytes it states");
  out.insert(out.end(), p, p + n);
}

// Decompresses a chunk's records stepwise: memory grows with what the data really holds, never with the
// size a (possibly hostile) chunk claims. Several frames one after the other are taken, as both formats
// allow.
std::vector<std::uint8_t> decompress(const std::string& kind, std::span<const std::uint8_t> src,
                                     std::uint64_t size, const std::string& where) {
  std::vector<std::uint8_t> out;
  out.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(size, 16 * kStep)));
  std::vector<std::uint8_t> step(kStep);
  if (kind == "zstd") {
    std::unique_ptr<ZSTD_DCtx, decltype(&ZSTD_freeDCtx)> d(ZSTD_createDCtx(), &ZSTD_freeDCtx);
    if (!d) throw McapError(where + "no memory for a zstd decoder");
    ZSTD_inBuffer in{src.data(), src.size(), 0};
    // `hint` is 0 once a frame is whole and flushed; a full output step may leave more to flush.
    std::size_t hint = 0;
    bool filled = false;
    while (in.pos < in.size || (hint != 0 && filled)) {
      ZSTD_outBuffer o{step.data(), step.size(), 0};
      const std::size_t before = in.pos;
      hint = ZSTD_decompressStream(d.get(), &o, &in);
      if (ZSTD_isError(hint)) throw McapError(where + "zstd: " + ZSTD_getErrorName(hint));
      take_output(out, step.data(), o.pos, size, where);
      filled = o.pos == o.size;
      if (in.pos == before && o.pos == 0) break;  // no progress
    }
    if (hint != 0) throw McapError(where + "zstd frame cut short");
  } else if (kind == "lz4") {
    LZ4F_dctx* raw = nullptr;
    const std::size_t rc = LZ4F_createDecompressionContext(&raw, LZ4F_VERSION);
    if (LZ4F_isError(rc)) throw McapError(where + "lz4: " + LZ4F_getErrorName(rc));
    std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> d(raw,
                                                                           &LZ4F_freeDecompressionContext);
    // As for zstd: `hint` is 0 once a frame is whole, and a full output step may leave more to flush.
    std::size_t pos = 0, hint = 0;
    bool filled = false;
    while (pos < src.size() || (hint != 0 && filled)) {
      std::size_t dst_n = step.size(), src_n = src.size() - pos;
      hint = LZ4F_decompress(d.get(), step.data(), &dst_n, src.data() + pos, &src_n, nullptr);
      if (LZ4F_isError(hint)) throw McapError(where + "lz4: " + LZ4F_getErrorName(hint));
      pos += src_n;
      take_output(out, step.data(), dst_n, size, where);
      filled = dst_n == step.size();
      if (src_n == 0 && dst_n == 0) break;  // no progress
    }
    if (hint != 0) throw McapError(where + "lz4 frame cut short");
  } else {
    throw McapError(where + "compression '" + kind + "' is not one this reader takes (zstd, lz4 or none)");
  }
  if (out.size() != size)
    throw McapError(where + "decompresses to " + std::to_string(out.size()) + " bytes, states " +
                    std::to_string(size));
  return out;
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  const auto& t = crc_table();
  std::uint32_t c = crc ^ 0xFFFFFFFFu;
  for (std::uint8_t b : bytes) c = t[(c ^ b) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

const std::vector<std::string>& compressions() {
  static const std::vector<std::string> kinds = {"zstd", "lz4", ""};
  return kinds;
}

// --- Writer ---------------------------------------------------------------------------------------------

Writer::Writer(const std::filesystem::path& path, Options options)
    : path_(path), options_(std::move(options)) {
  const auto& kinds = compressions();
  if (std::find(kinds.begin(), kinds.end(), options_.compression) == kinds.end())
    throw McapError(path.string() + ": chunk compression '" + options_.compression +
                    "' is not one of zstd, lz4 or none");
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw McapError(path.string() + ": cannot create: " + std::strerror(errno));
  put(std::vector<std::uint8_t>(kMagic.begin(), kMagic.end()));
  Out h;
  h.str(options_.profile).str(options_.library);
  put(record(kHeader, h));
}

Writer::~Writer() {
  if (!file_) return;
  try {
    close();
  } catch (const McapError&) {
    if (file_) std::fclose(file_);
    file_ = nullptr;
  }
}

void Writer::put(const std::vector<std::uint8_t>& bytes) {
  if (!file_) throw McapError(path_.string() + ": written after close");
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
    throw McapError(at(path_, offset_) + "write failed: " + std::strerror(errno));
  data_crc_ = crc32(bytes, data_crc_);
  offset_ += bytes.size();
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding,
                                 const std::string& data) {
  Schema s{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data};
  Out o;
  o.u16(s.id).str(s.name).str(s.encoding).str(s.data);
  put(record(kSchema, o));
  schemas_.push_back(std::move(s));
  return schemas_.back().id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                  const std::string& encoding, const Metadata& metadata) {
  Channel c{static_cast<std::uint16_t>(channels_.size() + 1), schema_id, topic, encoding, metadata};
  Out o;
  o.u16(c.id).u16(c.schema_id).str(c.topic).str(c.message_encoding).map(c.metadata);
  put(record(kChannel, o));
  channels_.push_back(std::move(c));
  channel_counts_[channels_.back().id] = 0;
  return channels_.back().id;
}

void Writer::write(const Message& m) {
  if (m.channel_id == 0 || m.channel_id > channels_.size())
    throw McapError(path_.string() + ": message on unknown channel " + std::to_string(m.channel_id));
  if (chunk_.empty()) {
    chunk_start_ = m.log_time;
    chunk_end_ = m.log_time;
  }
  chunk_start_ = std::min(chunk_start_, m.log_time);
  chunk_end_ = std::max(chunk_end_, m.log_time);
  chunk_index_[m.channel_id].emplace_back(m.log_time, chunk_.size());
  Out o;
  o.u16(m.channel_id).u32(m.sequence).u64(m.log_time).u64(m.publish_time).bytes(m.data.data(), m.data.size());
  const auto r = record(kMessage, o);
  chunk_.insert(chunk_.end(), r.begin(), r.end());
  if (message_count_ == 0) {
    message_start_ = m.log_time;
    message_end_ = m.log_time;
  }
  message_start_ = std::min(message_start_, m.log_time);
  message_end_ = std::max(message_end_, m.log_time);
  ++message_count_;
  ++channel_counts_[m.channel_id];
  if (chunk_.size() >= options_.chunk_bytes) write_chunk();
}

void Writer::write_chunk() {
  if (chunk_.empty()) return;
  ChunkIndex ci{};
  ci.start_time = chunk_start_;
  ci.end_time = chunk_end_;
  ci.offset = offset_;
  ci.uncompressed = chunk_.size();
  const auto stored = compress(options_.compression, chunk_, path_);
  ci.compressed = stored.size();
  Out o;
  o.u64(chunk_start_).u64(chunk_end_).u64(chunk_.size()).u32(crc32(chunk_)).str(options_.compression);
  o.u64(stored.size()).bytes(stored.data(), stored.size());
  put(record(kChunk, o));
  chunk_records_bytes_ += chunk_.size();
  ci.length = offset_ - ci.offset;
  const std::uint64_t index_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    ci.index_offsets[channel] = offset_;
    Out mi;
    mi.u16(channel).u32(static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) mi.u64(t).u64(off);
    put(record(kMessageIndex, mi));
  }
  ci.index_length = offset_ - index_start;
  chunk_indexes_.push_back(std::move(ci));
  chunk_.clear();
  chunk_index_.clear();
  if (std::fflush(file_) != 0) throw McapError(at(path_, offset_) + "flush failed: " + std::strerror(errno));
}

void Writer::flush() {
  write_chunk();
  if (file_ && std::fflush(file_) != 0)
    throw McapError(at(path_, offset_) + "flush failed: " + std::strerror(errno));
}

void Writer::add_metadata(const std::string& name, const Metadata& metadata) {
  write_chunk();  // keeps the data section's order: the messages before it were received before it
  const std::uint64_t start = offset_;
  Out o;
  o.str(name).map(metadata);
  put(record(kMetadata, o));
  metadata_indexes_.push_back({start, offset_ - start, name});
}

void Writer::close() {
  if (!file_) return;
  write_chunk();
  {
    Out de;
    de.u32(data_crc_);
    put(record(kDataEnd, de));
  }
  const std::uint64_t summary_start = offset_;
  std::uint32_t crc = 0;
  auto put_summary = [&](const std::vector<std::uint8_t>& r) {
    put(r);
    crc = crc32(r, crc);
  };
  struct Group {
    std::uint8_t op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](std::uint8_t op, const std::function<void()>& body) {
    const std::uint64_t start = offset_;
    body();
    if (offset_ > start) groups.push_back({op, start, offset_ - start});
  };
  group(kSchema, [&] {
    for (const auto& s : schemas_) {
      Out o;
      o.u16(s.id).str(s.name).str(s.encoding).str(s.data);
      put_summary(record(kSchema, o));
    }
  });
  group(kChannel, [&] {
    for (const auto& c : channels_) {
      Out o;
      o.u16(c.id).u16(c.schema_id).str(c.topic).str(c.message_encoding).map(c.metadata);
      put_summary(record(kChannel, o));
    }
  });
  group(kStatistics, [&] {
    Out o;
    o.u64(message_count_).u16(static_cast<std::uint16_t>(schemas_.size()));
    o.u32(static_cast<std::uint32_t>(channels_.size())).u32(0);
    o.u32(static_cast<std::uint32_t>(metadata_indexes_.size()))
        .u32(static_cast<std::uint32_t>(chunk_indexes_.size()));
    o.u64(message_start_).u64(message_end_);
    Out counts;
    for (const auto& [id, n] : channel_counts_) counts.u16(id).u64(n);
    o.u32(static_cast<std::uint32_t>(counts.b.size())).bytes(counts.b.data(), counts.b.size());
    put_summary(record(kStatistics, o));
  });
  group(kChunkIndex, [&] {
    for (const auto& ci : chunk_indexes_) {
      Out o;
      o.u64(ci.start_time).u64(ci.end_time).u64(ci.offset).u64(ci.length);
      Out offs;
      for (const auto& [ch, off] : ci.index_offsets) offs.u16(ch).u64(off);
      o.u32(static_cast<std::uint32_t>(offs.b.size())).bytes(offs.b.data(), offs.b.size());
      o.u64(ci.index_length).str(options_.compression).u64(ci.compressed).u64(ci.uncompressed);
      put_summary(record(kChunkIndex, o));
    }
  });
  group(kMetadataIndex, [&] {
    for (const auto& mi : metadata_indexes_) {
      Out o;
      o.u64(mi.offset).u64(mi.length).str(mi.name);
      put_summary(record(kMetadataIndex, o));
    }
  });
  const std::uint64_t summary_offset_start = offset_;
  for (const auto& g : groups) {
    Out o;
    o.u8(g.op).u64(g.start).u64(g.length);
    put_summary(record(kSummaryOffset, o));
  }
  // The summary CRC covers the summary and summary offset sections and the Footer up to the CRC field.
  Out footer_head;
  footer_head.u8(kFooter).u64(20).u64(summary_start).u64(summary_offset_start);
  crc = crc32(footer_head.b, crc);
  Out f;
  f.u64(summary_start).u64(summary_offset_start).u32(crc);
  put(record(kFooter, f));
  put(std::vector<std::uint8_t>(kMagic.begin(), kMagic.end()));
  const int rc = std::fclose(file_);
  file_ = nullptr;
  if (rc != 0) throw McapError(path_.string() + ": close failed: " + std::strerror(errno));
}

// --- Reader ---------------------------------------------------------------------------------------------

ReadSummary read(const std::filesystem::path& path,
                 const std::function<void(const Channel&, const Message&)>& on_message) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw McapError(path.string() + ": cannot open");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                        std::istreambuf_iterator<char>());
  return read(bytes, path, on_message);
}

ReadSummary read(std::span<const std::uint8_t> file, const std::filesystem::path& path,
                 const std::function<void(const Channel&, const Message&)>& on_message) {
  ReadSummary out;
  if (file.size() < kMagic.size() || !std::equal(kMagic.begin(), kMagic.end(), file.begin()))
    throw McapError(at(path, 0) + "not an MCAP file (no magic)");
  std::uint32_t data_crc = crc32(std::span(file.data(), kMagic.size()));
  bool in_data = true;

  // Handles one record; `chunk` when it came out of a chunk.
  std::function<void(std::uint8_t, In&, bool)> handle = [&](std::uint8_t op, In& r, bool chunk) {
    switch (op) {
      case kSchema: {
        Schema s;
        s.id = r.u16();
        s.name = r.str();
        s.encoding = r.str();
        s.data = r.str();
        if (s.id == 0) throw McapError(at(r.where(), r.offset()) + "Schema id 0 is reserved");
        out.schemas[s.id] = std::move(s);
        break;
      }
      case kChannel: {
        Channel c;
        c.id = r.u16();
        c.schema_id = r.u16();
        c.topic = r.str();
        c.message_encoding = r.str();
        c.metadata = r.map();
        if (c.schema_id != 0 && !out.schemas.count(c.schema_id))
          throw McapError(at(r.where(), r.offset()) + "Channel " + c.topic + " names schema " +
                          std::to_string(c.schema_id) + ", not defined before it");
        out.channels[c.id] = std::move(c);
        break;
      }
      case kMessage: {
        Message m;
        m.channel_id = r.u16();
        m.sequence = r.u32();
        m.log_time = r.u64();
        m.publish_time = r.u64();
        m.data = r.rest();
        auto it = out.channels.find(m.channel_id);
        if (it == out.channels.end())
          throw McapError(at(r.where(), r.offset()) + "Message on channel " + std::to_string(m.channel_id) +
                          ", not defined before it");
        ++out.messages;
        if (on_message) on_message(it->second, m);
        break;
      }
      case kChunk: {
        if (chunk) throw McapError(at(path, r.offset()) + "a Chunk inside a Chunk");
        r.u64();
        r.u64();
        const std::uint64_t size = r.u64();
        const std::uint32_t crc = r.u32();
        const std::string compression = r.str();
        const std::uint64_t len = r.u64();
        const std::uint64_t base = r.offset();
        auto records = r.take(len);
        std::vector<std::uint8_t> plain;
        // Inside a compressed chunk a place is named by the chunk and the byte of its decompressed records.
        const std::filesystem::path where =
            compression.empty()
                ? path
                : std::filesystem::path(path.string() + ": " + compression + " Chunk at byte " +
                                        std::to_string(base) + ", decompressed");
        std::uint64_t inner_base = base;
        if (compression.empty()) {
          if (size != len)
            throw McapError(at(path, base) + "Chunk says " + std::to_string(size) +
                            " bytes uncompressed, holds " + std::to_string(len));
        } else {
          plain = decompress(compression, records, size, at(path, base) + "Chunk: ");
          records = plain;
          inner_base = 0;
        }
        out.chunk_compression[compression] += 1;
        out.chunk_bytes += len;
        out.chunk_records_bytes += records.size();
        if (crc != 0 && crc32(records) != crc)
          throw McapError(at(path, base) + "Chunk CRC does not match its records");
        std::size_t pos = 0;
        while (pos < records.size()) {
          if (records.size() - pos < 9)
            throw McapError(at(where, inner_base + pos) + "a record inside a Chunk cut short");
          In head(records.data() + pos, 9, where, inner_base + pos, "record");
          const std::uint8_t inner_op = head.u8();
          const std::uint64_t inner_len = head.u64();
          if (inner_len > records.size() - pos - 9)
            throw McapError(at(where, inner_base + pos) + op_name(inner_op) + " of " +
                            std::to_string(inner_len) + " bytes runs past its Chunk");
          In body(records.data() + pos + 9, static_cast<std::size_t>(inner_len), where, inner_base + pos + 9,
                  op_name(inner_op));
          handle(inner_op, body, true);
          pos += 9 + static_cast<std::size_t>(inner_len);
        }
        ++out.chunks;
        break;
      }
      case kMetadata: {
        std::string name = r.str();
        out.metadata.emplace_back(std::move(name), r.map());
        break;
      }
      case kStatistics: {
        r.u64();
        r.u16();
        r.u32();
        r.u32();
        r.u32();
        r.u32();
        r.u64();
        r.u64();
        const std::uint32_t len = r.u32();
        auto counts = r.take(len);
        In c(counts.data(), counts.size(), path, r.offset() - len, "Statistics");
        while (c.left() > 0) {
          const std::uint16_t id = c.u16();
          out.statistics_counts[id] = c.u64();
        }
        out.has_statistics = true;
        break;
      }
      case kDataEnd: {
        const std::uint32_t crc = r.u32();
        if (crc != 0 && crc != data_crc)
          throw McapError(at(path, r.offset()) + "data section CRC does not match");
        in_data = false;
        break;
      }
      default:
        break;  // Header, indexes, attachments, summary offsets, footer and unknown opcodes: skipped
    }
  };

  std::size_t pos = kMagic.size();
  bool first = true;
  while (true) {
    if (pos + kMagic.size() == file.size() && std::equal(kMagic.begin(), kMagic.end(), file.begin() + pos)) {
      out.complete = out.stopped.empty();
      break;
    }
    if (file.size() - pos < 9) {
      out.stopped =
          at(path, pos) + (pos == file.size() ? "file ends without its closing magic"
                                              : "file cut short inside a record's opcode and length");
      break;
    }
    In head(file.data() + pos, 9, path, pos, "record");
    const std::uint8_t op = head.u8();
    const std::uint64_t len = head.u64();
    if (first && op != kHeader) throw McapError(at(path, pos) + "the first record is not a Header");
    first = false;
    if (len > file.size() - pos - 9) {
      out.stopped = at(path, pos) + op_name(op) + " of " + std::to_string(len) + " bytes cut short (" +
                    std::to_string(file.size() - pos - 9) + " in the file)";
      break;
    }
    In body(file.data() + pos + 9, static_cast<std::size_t>(len), path, pos + 9, op_name(op));
    handle(op, body, false);
    if (in_data) data_crc = crc32(std::span(file.data() + pos, 9 + static_cast<std::size_t>(len)), data_crc);
    pos += 9 + static_cast<std::size_t>(len);
  }
  return out;
}

}  // namespace meridian::mcap
