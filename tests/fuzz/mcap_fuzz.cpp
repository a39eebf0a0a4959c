// Fuzz target: MCAP files, as `meridianctl export`, `report` and `replay` read them (uncompressed, zstd and
// lz4 chunks). Any bytes are read or refused with an McapError naming the file; what is read agrees with
// itself (every message handed over is counted, on a channel the file defined, each chunk counted by its
// compression), and no chunk decompresses beyond the size it states.
#include <cstdint>
#include <span>
#include <string>

#include "mcap/mcap.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace mc = meridian::mcap;
  std::uint64_t handed = 0;
  try {
    const auto r =
        mc::read(std::span(data, size), "fuzz.mcap", [&](const mc::Channel& c, const mc::Message& m) {
          ++handed;
          if (c.id != m.channel_id) __builtin_trap();
        });
    if (r.messages != handed) __builtin_trap();
    std::uint64_t chunks = 0;
    for (const auto& [kind, n] : r.chunk_compression) chunks += n;
    if (chunks != r.chunks) __builtin_trap();
    if (r.complete && !r.stopped.empty()) __builtin_trap();
    if (r.chunk_records_bytes > (std::uint64_t{1} << 40)) __builtin_trap();
  } catch (const mc::McapError& e) {
    if (std::string(e.what()).rfind("fuzz.mcap", 0) != 0) __builtin_trap();
  }
  return 0;
}
