// The MCAP writer and reader against the specification's layout: round trip, CRCs, a file cut short, and
// files that break the specification.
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

void write_bytes(const std::filesystem::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

// Writes `n` messages alternating over two channels; payload i holds i's bytes.
void write_sample(const std::filesystem::path& p, int n, std::size_t chunk_bytes, bool close = true) {
  mc::Writer w(p, {chunk_bytes, "", "mcap_test"});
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

TEST(Mcap, RoundTripKeepsEveryMessageInOrderWithTheSummary) {
  const auto p = temp_file("round.mcap");
  write_sample(p, 1000, 4096);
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

TEST(Mcap, AFileCutShortIsReadUpToItsLastCompleteChunk) {
  const auto p = temp_file("cut.mcap");
  write_sample(p, 400, 2048, /*close=*/false);  // flushed, never closed: as after SIGKILL
  std::filesystem::rename(p.string() + ".cut", p);
  const auto whole = mc::read(p);
  EXPECT_FALSE(whole.complete);
  EXPECT_EQ(whole.messages, 400u);
  EXPECT_NE(whole.stopped.find("without its closing magic"), std::string::npos) << whole.stopped;
  // Cut inside the last chunk: the chunks before it are read, the cut named.
  auto b = bytes_of(p);
  b.resize(b.size() - 1500);  // the last chunk's message indexes and part of the chunk
  write_bytes(p, b);
  std::uint64_t n = 0;
  const auto cut = mc::read(p, [&](const mc::Channel&, const mc::Message&) { ++n; });
  EXPECT_FALSE(cut.complete);
  EXPECT_GT(n, 300u);
  EXPECT_LT(n, 400u);
  EXPECT_NE(cut.stopped.find("cut short"), std::string::npos) << cut.stopped;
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
