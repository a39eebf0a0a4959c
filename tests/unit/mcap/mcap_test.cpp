// The MCAP writer and reader against the specification's layout: round trip (uncompressed, zstd and lz4
// chunks), CRCs, a file cut short, and files that break the specification.
#include "mcap/mcap.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace mc = meridian::mcap;

namespace {

std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("mcap_test_" + std::to_string(::getpid()) + "_" + name);
}

std::vector<std::uint8_t> bytes_of(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The offset of the first record with opcode `op` in the data section (0 if none).
std::size_t first_record(const std::vector<std::uint8_t>& b, std::uint8_t op) {
  for (std::size_t i = 8; i + 9 < b.size();) {
    std::uint64_t len;
    std::memcpy(&len, &b[i + 1], 8);
    if (b[i] == op) return i;
    i += 9 + static_cast<std::size_t>(len);
  }
  return 0;
}

void write_bytes(const std::filesystem::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// Writes `n` messages alternating over two channels; payload i holds i's bytes.
void write_sample(const std::filesystem::path& p, int n, std::size_t chunk_bytes, bool close = true,
                  const std::string& compression = "") {
  mc::Writer w(p, {chunk_bytes, "", "mcap_test", compression});
  const auto s = w.add_schema("test::A", "omgidl", "module test { struct A { long x; }; };");
  const auto a = w.add_channel(s, "a", "cdr", {{"qos", "telemetry"}});
  const auto b = w.add_channel(s, "b", "cdr");
  for (int i = 0; i < n; ++i) {
    std::uint8_t data[8];
    std::memcpy(data, &i, sizeof i);
    std::memset(data + 4, 0xAB, 4);
    w.write({i % 2 ? b : a, static_cast<std::uint32_t>(i), 1000u + static_cast<std::uint64_t>(i), 5u, data});
  }
  if (close) {
    w.add_metadata("counts", {{"written", std::to_string(n)}});
    w.close();
  } else {
    w.flush();
    EXPECT_EQ(w.chunk_records_bytes(), static_cast<std::uint64_t>(n) * (9 + 22 + 8));
    // What a process killed now leaves on disk (the writer's destructor would close the file).
    std::filesystem::copy_file(p, std::filesystem::path(p.string() + ".cut"),
                               std::filesystem::copy_options::overwrite_existing);
  }
}

}  // namespace

TEST(Mcap, Crc32IsZlibs) {
  const std::string s = "123456789";
  EXPECT_EQ(mc::crc32({reinterpret_cast<const std::uint8_t*>(s.data()), s.size()}), 0xCBF43926u);
  // Continued over two calls equals one call.
  const auto* p = reinterpret_cast<const std::uint8_t*>(s.data());
  EXPECT_EQ(mc::crc32({p + 4, 5}, mc::crc32({p, 4})), 0xCBF43926u);
}

class Compressed : public ::testing::TestWithParam<std::string> {};

INSTANTIATE_TEST_SUITE_P(Mcap, Compressed, ::testing::Values("", "zstd", "lz4"),
                         [](const ::testing::TestParamInfo<std::string>& p) {
                           return p.param.empty() ? std::string("none") : p.param;
                         });

TEST_P(Compressed, RoundTripKeepsEveryMessageInOrderWithTheSummary) {
  const auto p = temp_file("round" + GetParam() + ".mcap");
  write_sample(p, 1000, 4096, true, GetParam());
  std::vector<int> seen;
  std::vector<std::string> topics;
  const auto r = mc::read(p, [&](const mc::Channel& c, const mc::Message& m) {
    int v;
    ASSERT_EQ(m.data.size(), 8u);
    std::memcpy(&v, m.data.data(), sizeof v);
    EXPECT_EQ(m.log_time, 1000u + static_cast<std::uint64_t>(v));
    EXPECT_EQ(m.sequence, static_cast<std::uint32_t>(v));
    seen.push_back(v);
    topics.push_back(c.topic);
  });
  EXPECT_TRUE(r.complete) << r.stopped;
  ASSERT_EQ(seen.size(), 1000u);
  for (int i = 0; i < 1000; ++i) {
    EXPECT_EQ(seen[static_cast<std::size_t>(i)], i);
    EXPECT_EQ(topics[static_cast<std::size_t>(i)], i % 2 ? "b" : "a");
  }
  EXPECT_GT(r.chunks, 5u);  // 4 KiB chunks
  ASSERT_EQ(r.schemas.size(), 1u);
  EXPECT_EQ(r.schemas.at(1).encoding, "omgidl");
  ASSERT_EQ(r.channels.size(), 2u);
  EXPECT_EQ(r.channels.at(1).metadata.at("qos"), "telemetry");
  ASSERT_TRUE(r.has_statistics);
  EXPECT_EQ(r.statistics_counts.at(1), 500u);
  EXPECT_EQ(r.statistics_counts.at(2), 500u);
  ASSERT_EQ(r.metadata.size(), 1u);
  EXPECT_EQ(r.metadata[0].second.at("written"), "1000");
  ASSERT_EQ(r.chunk_compression.size(), 1u);
  EXPECT_EQ(r.chunk_compression.begin()->first, GetParam());
  EXPECT_EQ(r.chunk_compression.begin()->second, r.chunks);
  EXPECT_EQ(r.chunk_records_bytes, 1000u * (9 + 22 + 8));  // opcode and length, header, payload
  if (GetParam().empty())
    EXPECT_EQ(r.chunk_bytes, r.chunk_records_bytes);
  else  // the payloads repeat: compression saves at least a third
    EXPECT_LT(r.chunk_bytes * 3, r.chunk_records_bytes * 2) << r.chunk_bytes;
  // The same from the bytes in memory.
  EXPECT_EQ(mc::read(bytes_of(p), "in memory").messages, 1000u);
  // One chunk of 780 KB: decompressed in several steps.
  write_sample(p, 20000, 1 << 20, true, GetParam());
  const auto big = mc::read(p);
  EXPECT_TRUE(big.complete) << big.stopped;
  EXPECT_EQ(big.messages, 20000u);
  EXPECT_EQ(big.chunks, 1u);
  std::filesystem::remove(p);
}

TEST_P(Compressed, AFileCutShortIsReadUpToItsLastCompleteChunk) {
  const auto p = temp_file("cut" + GetParam() + ".mcap");
  write_sample(p, 400, 2048, /*close=*/false, GetParam());  // flushed, never closed: as after SIGKILL
  std::filesystem::rename(p.string() + ".cut", p);
  const auto whole = mc::read(p);
  EXPECT_FALSE(whole.complete);
  EXPECT_EQ(whole.messages, 400u);
  EXPECT_NE(whole.stopped.find("without its closing magic"), std::string::npos) << whole.stopped;
  // Cut inside the last chunk: the chunks before it are read, the cut named.
  auto b = bytes_of(p);
  std::size_t last = 0;
  for (std::size_t i = first_record(b, 0x06); i != 0 && i + 9 < b.size();) {
    std::uint64_t len;
    std::memcpy(&len, &b[i + 1], 8);
    if (b[i] == 0x06) last = i;
    i += 9 + static_cast<std::size_t>(len);
  }
  ASSERT_GT(last, 0u);
  b.resize(last + 40);  // the last chunk's head and a little of its records
  write_bytes(p, b);
  std::uint64_t n = 0;
  const auto cut = mc::read(p, [&](const mc::Channel&, const mc::Message&) { ++n; });
  EXPECT_FALSE(cut.complete);
  EXPECT_GT(n, 300u);
  EXPECT_LT(n, 400u);
  EXPECT_EQ(n, cut.messages);
  EXPECT_NE(cut.stopped.find("Chunk of"), std::string::npos) << cut.stopped;
  EXPECT_NE(cut.stopped.find("cut short"), std::string::npos) << cut.stopped;
  std::filesystem::remove(p);
}

TEST(Mcap, TheWriterRefusesACompressionTheSpecificationDoesNotName) {
  const auto p = temp_file("brotli.mcap");
  try {
    mc::Writer w(p, {4096, "", "mcap_test", "brotli"});
    ADD_FAILURE() << "a writer was made with brotli";
  } catch (const mc::McapError& e) {
    EXPECT_NE(std::string(e.what()).find("'brotli' is not one of zstd, lz4 or none"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove(p);
}

// A compressed chunk whose stated size, compression name or data is not what it holds is refused, at the
// chunk's offset, without taking the memory a hostile size asks for.
class CompressedOnly : public ::testing::TestWithParam<std::string> {};

INSTANTIATE_TEST_SUITE_P(Mcap, CompressedOnly, ::testing::Values("zstd", "lz4"));

TEST_P(CompressedOnly, ACompressedChunkThatIsNotWhatItStatesIsRefused) {
  const auto p = temp_file("badc" + GetParam() + ".mcap");
  write_sample(p, 200, 1 << 20, true, GetParam());
  const auto good = bytes_of(p);
  const std::size_t chunk = first_record(good, 0x06);
  ASSERT_GT(chunk, 0u);
  const std::size_t size_at = chunk + 9 + 16, name_at = chunk + 9 + 28 + 4;
  const std::size_t data_at = name_at + GetParam().size() + 8;
  auto expect_refused = [&](const std::vector<std::uint8_t>& b, const std::string& what) {
    try {
      mc::read(b, "bad.mcap");
      ADD_FAILURE() << "accepted: " << what;
    } catch (const mc::McapError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind("bad.mcap: byte ", 0), 0u) << msg;
      EXPECT_NE(msg.find(what), std::string::npos) << msg;
    }
  };
  std::uint64_t size;
  std::memcpy(&size, &good[size_at], 8);
  ASSERT_EQ(size, 200u * (9 + 22 + 8));
  auto b = good;
  const std::uint64_t larger = size + 1;
  std::memcpy(&b[size_at], &larger, 8);
  expect_refused(b, "decompresses to " + std::to_string(size) + " bytes, states " + std::to_string(larger));
  b = good;
  const std::uint64_t smaller = size - 1;
  std::memcpy(&b[size_at], &smaller, 8);
  expect_refused(b, "decompresses to more than the " + std::to_string(smaller) + " bytes it states");
  b = good;
  const std::uint64_t hostile = std::uint64_t{1} << 62;  // 4 EiB: refused, not allocated
  std::memcpy(&b[size_at], &hostile, 8);
  expect_refused(b, "states " + std::to_string(hostile));
  b = good;
  b[name_at] = 'x';  // "xstd" or "xz4"
  expect_refused(b, "is not one this reader takes");
  b = good;
  for (std::size_t i = 0; i < 16; ++i) b[data_at + i] ^= 0x5A;  // the frame's head broken
  expect_refused(b, GetParam() + ":");
  std::filesystem::remove(p);
}

TEST(Mcap, FooterPointsAtTheSummaryAndItsCrcCoversIt) {
  const auto p = temp_file("footer.mcap");
  write_sample(p, 10, 1 << 20);
  const auto b = bytes_of(p);
  ASSERT_GT(b.size(), 8u + 29u);
  const std::size_t footer = b.size() - 8 - 29;  // opcode, length, two offsets, CRC
  ASSERT_EQ(b[footer], 0x02);
  std::uint64_t summary_start = 0, summary_offset_start = 0;
  std::uint32_t crc = 0;
  std::memcpy(&summary_start, &b[footer + 9], 8);
  std::memcpy(&summary_offset_start, &b[footer + 17], 8);
  std::memcpy(&crc, &b[footer + 25], 4);
  ASSERT_LT(summary_start, summary_offset_start);
  EXPECT_EQ(b[summary_start], 0x03);         // the summary starts with the schemas
  EXPECT_EQ(b[summary_offset_start], 0x0E);  // then the summary offsets
  EXPECT_EQ(mc::crc32({b.data() + summary_start, footer + 25 - summary_start}), crc);
  std::filesystem::remove(p);
}

TEST(Mcap, FilesThatBreakTheSpecificationAreRefusedWithTheOffset) {
  const auto p = temp_file("bad.mcap");
  write_sample(p, 50, 1 << 20);
  const auto good = bytes_of(p);
  auto expect_refused = [&](std::vector<std::uint8_t> b, const std::string& what) {
    write_bytes(p, b);
    try {
      mc::read(p);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const mc::McapError& e) {
      EXPECT_NE(std::string(e.what()).find("byte "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  auto b = good;
  b[1] = 'X';
  expect_refused(b, "no magic");
  // A byte of the first chunk's records flipped: its CRC no longer matches.
  b = good;
  std::size_t chunk = 0;
  for (std::size_t i = 8; i + 9 < b.size();) {
    std::uint64_t len;
    std::memcpy(&len, &b[i + 1], 8);
    if (b[i] == 0x06) {
      chunk = i;
      break;
    }
    i += 9 + len;
  }
  ASSERT_GT(chunk, 0u);
  b[chunk + 9 + 8 + 8 + 8 + 4 + 4 + 8 + 30] ^= 0xFF;
  expect_refused(b, "CRC");
  // The schema's name length made huge: it runs past its record.
  b = good;
  std::size_t schema = 8;
  {
    std::uint64_t len;
    std::memcpy(&len, &b[schema + 1], 8);
    schema += 9 + len;  // past the Header
  }
  ASSERT_EQ(b[schema], 0x03);
  b[schema + 9 + 2 + 3] = 0x7F;
  expect_refused(b, "runs past");
  std::filesystem::remove(p);
}
