// meridian-recorder: records the station's topics, each sample as received, into MCAP files
// (tools/recorder/README.md). Placed like the other processes; the scenario runner starts one per run.
#include <spdlog/spdlog.h>

#include <chrono>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "mcap_recorder.hpp"
#include "node/main.hpp"
#include "node/stop.hpp"

#include <nlohmann/json.hpp>

namespace {

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  namespace md = meridian::dds;
  meridian::node::Main m("meridian-recorder", "records the station's topics into MCAP files",
                         {.station_wide = true});
  std::string out, topics;
  double rotate_mb = -1, rotate_s = -1;
  m.cli().add_option("--out", out, "directory of the files (overrides the station file's recorder.dir)");
  m.cli().add_option("--topics", topics,
                     "topics to record, comma-separated (default: the station file's, or all)");
  m.cli()
      .add_option("--rotate-mb", rotate_mb, "a new file beyond this many MiB (0: never)")
      ->check(CLI::Range(0.0, 1048576.0));
  m.cli()
      .add_option("--rotate-s", rotate_s, "a new file after this many seconds (0: never)")
      ->check(CLI::Range(0.0, 604800.0));
  std::string compression;
  m.cli()
      .add_option("--compression", compression, "chunk compression: zstd (default), lz4 or none")
      ->check(CLI::IsMember({"zstd", "lz4", "none"}));
  return m.run(argc, argv, [&](meridian::node::Node& node) {
    const auto& st = node.station();
    const auto& cfg = st.recorder();
    meridian::recorder::Options o;
    o.dir = !out.empty() ? out : (cfg.has_dir() ? cfg.dir() : "recordings");
    o.stem = st.name().empty() ? node.antenna() : st.name();
    if (o.stem != node.antenna()) o.stem += "-" + node.antenna();
    o.rotate_bytes = static_cast<std::uint64_t>((rotate_mb >= 0 ? rotate_mb : cfg.rotate_mb()) * 1048576.0);
    o.rotate_s = rotate_s >= 0 ? rotate_s : cfg.rotate_s();
    o.chunk_bytes = static_cast<std::size_t>(cfg.chunk_kib() * 1024.0);
    o.flush_s = cfg.flush_s();
    if (compression.empty())
      compression = cfg.compression() == meridian::config::LZ4            ? "lz4"
                    : cfg.compression() == meridian::config::UNCOMPRESSED ? "none"
                                                                          : "zstd";
    o.compression = compression == "none" ? "" : compression;
    std::vector<std::string> names = split(topics);
    const bool from_cli = !names.empty();
    if (!from_cli) names.assign(cfg.topic().begin(), cfg.topic().end());
    for (const auto& n : names) {
      const auto* t = md::find_topic(n);
      if (!t)
        throw std::runtime_error(
            (from_cli ? std::string("--topics") : node.station_file().path + ": recorder.topic") +
            ": no topic '" + n + "' in the catalogue (meridianctl catalogue lists them)");
      o.topics.push_back(t);
    }
    if (o.topics.empty())
      for (const auto& t : md::topics()) o.topics.push_back(&t);
    o.metadata = {{"station", st.name()},
                  {"antenna", node.antenna()},
                  {"domain", std::to_string(node.domain())},
                  {"host", node.host()},
                  {"station_file", node.station_file().path}};

    // The raw readers need a participant that opens nothing typed (a topic has one type per participant).
    auto raw = meridian::node::open_participant(node.station_file(), node.domain(), "meridian-recorder",
                                                node.host());
    meridian::recorder::Recorder rec(*raw, o);
    for (const auto& [t, r] : rec.readers())
      if (t->qos == md::QosClass::kControl || t->qos == md::QosClass::kTelemetry)
        node.participant().add_stream_reader(t->name, r);
    // DEGRADED while samples are being missed: from a miss until 60 s pass without another. The count
    // stays in the reason, the file's counters and the statistics.
    meridian::recorder::MissWatch misses(std::chrono::seconds(60));
    auto describe = [&] {
      const auto files = rec.files();
      std::string text = "recording " + std::to_string(o.topics.size()) + " topics into " +
                         files.back().string() + ": " + std::to_string(rec.received()) + " samples, " +
                         std::to_string(rec.missed()) + " missed";
      if (misses.recovered(std::chrono::steady_clock::now()))
        text += " (none in the last " +
                std::to_string(std::chrono::duration_cast<std::chrono::seconds>(misses.quiet()).count()) +
                " s)";
      return text;
    };
    spdlog::info("{} ({} chunks of {} KiB)", describe(), compression == "none" ? "uncompressed" : compression,
                 o.chunk_bytes / 1024);
    node.state().set(meridian::msg::SERVICE_ENABLED, describe());
    auto last_state = std::chrono::steady_clock::now();
    std::uint64_t missed_seen = 0;
    while (!meridian::node::stop_requested()) {
      node.between_waits();
      rec.tick();
      const auto now = std::chrono::steady_clock::now();
      if (now - last_state >= std::chrono::seconds(2)) {
        last_state = now;
        const auto missed = rec.missed();
        if (missed > missed_seen) spdlog::warn("missed {} samples so far", missed);
        missed_seen = missed;
        misses.update(missed, now);
        const bool missing = misses.missing(now);
        node.state().set(missing ? meridian::msg::SERVICE_DEGRADED : meridian::msg::SERVICE_ENABLED,
                         describe());
      }
      meridian::node::sleep_for(std::chrono::milliseconds(100));
    }
    for (const auto& [t, r] : rec.readers()) node.participant().remove_stream_reader(r);
    rec.close();
    std::string files = "[", counts = "{";
    for (const auto& f : rec.files())
      files += (files.size() > 1 ? "," : "") + nlohmann::json(f.string()).dump();
    for (const auto& c : rec.counts())
      counts += (counts.size() > 1 ? "," : "") + nlohmann::json(c.topic).dump() +
                ":{\"received\":" + std::to_string(c.received) + ",\"missed\":" + std::to_string(c.missed) +
                ",\"repeated\":" + std::to_string(c.repeated) + "}";
    node.stats().set_extra("files", files + "]");
    node.stats().set_extra("topics", counts + "}");
    const auto volume = rec.volume();
    node.stats().set_extra("volume", "{\"records_bytes\":" + std::to_string(volume.records_bytes) +
                                         ",\"file_bytes\":" + std::to_string(volume.stored_bytes) +
                                         ",\"compression\":" + nlohmann::json(compression).dump() + "}");
    spdlog::info(
        "stopped: {} samples recorded, {} missed, in {} file(s): {:.2f} MiB of records in {:.2f} MiB "
        "({})",
        rec.received(), rec.missed(), rec.files().size(),
        static_cast<double>(volume.records_bytes) / 1048576.0,
        static_cast<double>(volume.stored_bytes) / 1048576.0, compression);
    return 0;
  });
}
