// The recorder over real processes: a lockstep pass recorded by the scenario runner's meridian-recorder,
// read by an independent reader from npm (@mcap/core, @foxglove/omgidl-serialization), exported to CSV,
// and counted three ways; a recorder killed without warning leaves a file readable up to its last chunk.
// The pass's chunks are zstd, the killed recorder's lz4.
#include <signal.h>

#include "harness.hpp"

namespace {

const std::string kJs = MERIDIAN_JS_DIR;
const std::string kNode = MERIDIAN_NODE;

/// node tests/js/mcap_check.cjs FILE args...: its JSON (null and a test failure when it failed).
json mcap_check(const fs::path& file, const std::string& args = "") {
  const CmdResult r = run("NODE_PATH=" + kJs + "/node_modules " + kNode + " " + kSrc +
                          "/tests/js/mcap_check.cjs " + file.string() + " " + args);
  EXPECT_EQ(r.rc, 0) << r.out;
  if (r.rc != 0) return nullptr;
  return json::parse(r.out.substr(r.out.find('{')));
}

std::vector<fs::path> recordings(const fs::path& dir) {
  std::vector<fs::path> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".mcap") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST(Recorder, ALockstepPassIsRecordedReadByAnIndependentReaderAndExportedWithTheSameCounts) {
  const fs::path dir = out_dir("recorder-pass");
  const json s = scenario(kSrc + "/deploy/scenarios/fig43_sequence.pbtxt", dir, 0, true);
  ASSERT_FALSE(s.empty());
  const auto files = recordings(dir / "recording");
  ASSERT_EQ(files.size(), 1u);
  const json stats = json::parse(read_text(dir / "meridian-recorder.1.stats.json"));
  ASSERT_TRUE(stats.contains("topics")) << stats.dump();
  const json& counted = stats["topics"];

  // A servo status sample of the run's middle as the runner saw it live.
  const Csv live = read_csv(dir / "servo_status.csv");
  ASSERT_GT(live.rows.size(), 100u);
  const auto& row = live.rows[live.rows.size() / 2];
  const std::string tick = row[live.col.at("tick")];
  const json check = mcap_check(files[0], "--decode meridian/servo/status --where tick=" + tick);
  ASSERT_FALSE(check.is_null());

  // Channels: every topic of the catalogue, its IDL as omgidl schema, CDR payloads.
  EXPECT_EQ(check["channels"].size(), counted.size());
  std::uint64_t total = 0, missed = 0;
  for (const auto& [topic, c] : counted.items()) {
    ASSERT_TRUE(check["channels"].contains(topic)) << topic;
    const json& ch = check["channels"][topic];
    EXPECT_EQ(ch["schema_encoding"], "omgidl") << topic;
    EXPECT_EQ(ch["message_encoding"], "cdr") << topic;
    EXPECT_EQ(ch["messages"].get<std::uint64_t>(), c["received"].get<std::uint64_t>()) << topic;
    EXPECT_EQ(check["statistics"]["channel_message_counts"][topic].get<std::string>(),
              std::to_string(c["received"].get<std::uint64_t>()))
        << topic;
    total += c["received"].get<std::uint64_t>();
    missed += c["missed"].get<std::uint64_t>();
  }
  // At the station's lockstep rate the recorder misses nothing, and it heard every stream.
  EXPECT_EQ(missed, 0u) << counted.dump();
  for (const char* t : {"meridian/clock", "meridian/hw/encoder", "meridian/hw/drive", "meridian/hw/receiver",
                        "meridian/servo/status", "meridian/pointing/command", "meridian/autotrack/error",
                        "meridian/augment/correction", "meridian/system/state", "meridian/servo/mode"})
    EXPECT_GT(counted[t]["received"].get<std::uint64_t>(), 0u) << t;
  EXPECT_GE(counted["meridian/servo/status"]["received"].get<std::uint64_t>(), live.rows.size());
  std::printf("[ recorded ] %llu messages in %s (%.1f MiB)\n", static_cast<unsigned long long>(total),
              files[0].filename().c_str(), static_cast<double>(fs::file_size(files[0])) / 1048576.0);
  ASSERT_TRUE(check["metadata"].contains("meridian.counters"));
  EXPECT_EQ(check["metadata"]["meridian.counters"]["received"], std::to_string(total));
  // Every chunk is zstd (the recorder's default), decompressed by a JavaScript decoder of its own.
  ASSERT_EQ(check["chunk_compression"].size(), 1u) << check["chunk_compression"].dump();
  EXPECT_EQ(check["chunk_compression"].value("zstd", 0), check["statistics"]["chunk_count"].get<int>());

  // The decoded sample is the one the runner saw.
  const json& d = check["decoded"];
  ASSERT_TRUE(d.is_object()) << "no servo status of tick " << tick;
  // 64-bit integers arrive as BigInt, which the checker prints as text.
  EXPECT_EQ(d["tick"].is_string() ? d["tick"].get<std::string>() : d["tick"].dump(), tick);
  for (int i = 0; i < 2; ++i) {
    const std::string a = std::to_string(i + 1);
    EXPECT_NEAR(d["axis"][i]["angle_rad"].get<double>(), std::stod(row[live.col.at("angle" + a + "_rad")]),
                1e-9);
    EXPECT_NEAR(d["axis"][i]["error_rad"].get<double>(), std::stod(row[live.col.at("err" + a + "_rad")]),
                1e-12);
  }

  // Export: one CSV per topic, a row per message, the same values.
  const CmdResult ex =
      run(kBin + "/meridianctl export " + files[0].string() + " --csv " + (dir / "csv").string());
  ASSERT_EQ(ex.rc, 0) << ex.out;
  EXPECT_NE(ex.out.find(std::to_string(total) + " messages exported"), std::string::npos) << ex.out;
  const Csv exported = read_csv(dir / "csv" / "meridian_servo_status.csv");
  EXPECT_EQ(exported.rows.size(), counted["meridian/servo/status"]["received"].get<std::uint64_t>());
  bool found = false;
  for (const auto& r : exported.rows) {
    if (r[exported.col.at("tick")] != tick) continue;
    found = true;
    EXPECT_NEAR(std::stod(r[exported.col.at("axis[0].angle_rad")]), d["axis"][0]["angle_rad"].get<double>(),
                1e-15);
    // Enums: the exporter writes the IDL name, the runner the short one (the npm reader gives the number).
    const std::string mode = r[exported.col.at("mode")];
    EXPECT_EQ(mode.substr(mode.find('_') + 1), row[live.col.at("mode")]);
    EXPECT_EQ(r[exported.col.at("tai_utc")].size(), 24u) << r[exported.col.at("tai_utc")];
  }
  EXPECT_TRUE(found) << "tick " << tick << " not exported";
}

TEST(Recorder, ARecorderKilledWithoutWarningLeavesAFileReadableUpToItsLastChunk) {
  LocalStation station("recorder-kill");
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  const fs::path out = station.dir / "rec";
  // LZ4 chunks here, read back by lz4js (the pass above is zstd).
  auto& rec = station.start("meridian-recorder", {"--out", out.string(), "--compression", "lz4"});
  station.start("meridian-sim", {"--clock", "real", "--port", port});
  station.start("meridian-gateway", {"--port", port});
  // Recording until the encoder frames have been flushed at least twice (flush_s is 1 s).
  ASSERT_TRUE(eventually(20, [&] {
    const auto f = recordings(out);
    return !f.empty() && fs::file_size(f[0]) > 12000;
  }));
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  ASSERT_TRUE(rec.alive());
  ::kill(rec.pid(), SIGKILL);
  ASSERT_TRUE(eventually(5, [&] { return !rec.alive(); }));
  const auto files = recordings(out);
  ASSERT_EQ(files.size(), 1u);
  const json check = mcap_check(files[0], "--stream");
  ASSERT_FALSE(check.is_null());
  EXPECT_FALSE(check.value("complete", true));  // no summary, no closing magic
  const auto encoder = check["channels"]["meridian/hw/encoder"]["messages"].get<std::uint64_t>();
  EXPECT_GT(encoder, 0u);  // what was flushed before the kill (at least the chunk the wait above saw)
  // Meridian's own reader agrees and says where the file stops.
  const CmdResult ex =
      run(kBin + "/meridianctl export " + files[0].string() + " --csv " + (station.dir / "csv").string());
  ASSERT_EQ(ex.rc, 0) << ex.out;
  EXPECT_NE(ex.out.find("the recording stops early"), std::string::npos) << ex.out;
  EXPECT_EQ(read_csv(station.dir / "csv" / "meridian_hw_encoder.csv").rows.size(), encoder);
}

TEST(Recorder, ReplayingALockstepRunsInputsIntoAFreshServoReproducesItsDrivesExactly) {
  const fs::path dir = out_dir("recorder-replay");
  const json s = scenario(kSrc + "/deploy/scenarios/reference_pass_1972.pbtxt", dir / "run", 0, true);
  ASSERT_FALSE(s.empty());
  const auto files = recordings(dir / "run" / "recording");
  ASSERT_EQ(files.size(), 1u);

  // A fresh servo on a domain of its own, on the recorded clock, and a recorder of what it drives.
  LocalStation station("replay-servo");
  auto& rec = station.start("meridian-recorder",
                            {"--out", (station.dir / "rec").string(), "--topics", "meridian/hw/drive"});
  station.start("meridian-servo", {"--clock", "sim"});
  // The recorder hears the servo's drive before the first tick (the control class is volatile).
  CmdResult graph;
  ASSERT_TRUE(eventually(30, [&] {
    graph = run(station.ctl() + "topics --wait 1 --json");
    if (graph.rc != 0 || graph.out.find('{') == std::string::npos) return false;
    const json parsed = json::parse(graph.out.substr(graph.out.find('{')));
    for (const auto& tp : parsed["topics"])
      if (tp["topic"] == "meridian/hw/drive")
        return tp["writers"].dump().find("meridian-servo") != std::string::npos &&
               tp["readers"].dump().find("meridian-recorder") != std::string::npos;
    return false;
  })) << graph.out;
  const CmdResult r = run(station.ctl() + "replay " + files[0].string() +
                          " --lockstep --topics meridian/clock,meridian/hw/encoder,meridian/pointing/command,"
                          "meridian/servo/mode");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find(" 0 unanswered"), std::string::npos) << r.out;
  // The recorder takes its readers every 0.1 s at a lower priority: the servo's last drives reach its file
  // a moment after the replay saw them answered.
  std::this_thread::sleep_for(std::chrono::seconds(3));
  rec.stop();
  const auto replayed = recordings(station.dir / "rec");
  ASSERT_EQ(replayed.size(), 1u);

  auto drives = [&](const fs::path& file, const fs::path& out) {
    const CmdResult ex = run(kBin + "/meridianctl export " + file.string() + " --csv " + out.string() +
                             " --topics meridian/hw/drive");
    EXPECT_EQ(ex.rc, 0) << ex.out;
    const Csv c = read_csv(out / "meridian_hw_drive.csv");
    std::map<std::string, std::vector<std::string>> by_tick;
    for (const auto& row : c.rows) {
      std::vector<std::string> v;
      for (const char* col :
           {"valve_ma[0]", "valve_ma[1]", "brake_release[0]", "brake_release[1]", "enable[0]", "enable[1]"})
        v.push_back(row[c.col.at(col)]);
      by_tick[row[c.col.at("tick")]] = v;
    }
    return by_tick;
  };
  const auto original = drives(files[0], dir / "original");
  const auto again = drives(replayed[0], dir / "again");
  ASSERT_GT(original.size(), 4000u);  // 240 s at 20 Hz
  std::size_t common = 0, moving = 0;
  std::string absent;
  for (const auto& [tick, v] : original) {
    const auto it = again.find(tick);
    if (it == again.end()) {
      if (absent.size() < 200) absent += " " + tick;
      continue;
    }
    ++common;
    if (v[0] != "0" || v[1] != "0") ++moving;
    ASSERT_EQ(it->second, v) << "drive of tick " << tick;
  }
  EXPECT_EQ(common, original.size()) << "ticks without a replayed drive:" << absent;
  EXPECT_GT(moving, 1000u);  // the drives compared are a tracking servo's, not a braked one's
  std::printf("[ replay ] %zu drives of a fresh servo equal the recorded ones (%zu with current)\n", common,
              moving);
}

TEST(Recorder, ReplayingAPassIntoAFreshMonitorReproducesItsAlarms) {
  // The lockstep star pass with a clogged pressure filter from the start and the pump losing half its
  // pressure at 100 s, recorded. Its hardware frames, encoder, servo status and clock replayed into a fresh
  // monitor on a domain of its own: the same alarms, raised at the same station time to the nanosecond
  // (the rules count the frames' own stamps, not their arrival). At half the recorded pace (the run went
  // at about 24 station seconds a wall second): the hardware frames are best-effort and keep-last 1, so
  // a monitor that could not keep up would miss some. The one difference is honest: the fresh
  // monitor's STANDBY for the pump finds no servo to answer it, and it says so (monitor.action_failed).
  const fs::path dir = out_dir("recorder-monitor");
  const fs::path sc = variant("star_case2.pbtxt",
                              "faults { at_s: 0 axis: 1 parameter: \"filter1_k\" factor: 3 }\n"
                              "faults { at_s: 100 axis: 1 parameter: \"supply_pressure_pa\" factor: 0.5 }\n",
                              dir / "cfg", {{"duration_s: 1000", "duration_s: 130"}});
  const json s = scenario(sc.string(), dir / "run", 0, true);
  const auto files = recordings(dir / "run" / "recording");
  ASSERT_EQ(files.size(), 1u);
  // The original monitor's records, from the recording.
  const CmdResult ex = run(kBin + "/meridianctl export " + files[0].string() + " --csv " +
                           (dir / "csv").string() + " --topics meridian/monitor/alarm");
  ASSERT_EQ(ex.rc, 0) << ex.out;
  const Csv rec = read_csv(dir / "csv" / "meridian_monitor_alarm.csv");
  // The monitor's own alarms (the pointing service's plan events reach it on meridian/alarm, not replayed).
  std::map<std::string, std::string> original;  // code -> raised_tai_ns
  for (const auto& row : rec.rows)
    if (row[rec.col.at("raised_tai_ns")] != "0" && row[rec.col.at("source")] == "meridian-monitor")
      original[row[rec.col.at("code")]] = row[rec.col.at("raised_tai_ns")];
  ASSERT_TRUE(original.count("hyd.pressure_filter.1") && original.count("hyd.supply_low.1")) << ex.out;

  LocalStation station("replay-monitor", kSrc + "/deploy/stations/sim34_azel.pbtxt");
  station.start("meridian-monitor",
                {"--clock", "sim", "--database", (station.dir / "alarms.sqlite").string()});
  const CmdResult r = run(station.ctl() + "replay " + files[0].string() +
                          " --rate 0.5 --topics meridian/clock,meridian/hw/health,meridian/hw/encoder,"
                          "meridian/servo/status");
  ASSERT_EQ(r.rc, 0) << r.out;
  json fresh;
  std::string said;
  ASSERT_TRUE(eventually(15, [&] {
    const CmdResult a = run(station.ctl() + "alarms --all --json");
    said = a.out;
    if (a.rc != 1 || a.out.find('[') == std::string::npos) return false;  // 1: alarms active
    fresh = json::parse(a.out.substr(a.out.find('[')));
    std::size_t found = 0;
    for (const auto& x : fresh) found += original.count(x["code"].get<std::string>());
    said += "\n(" + std::to_string(found) + " of the " + std::to_string(original.size()) + " recorded)";
    return found == original.size();
  })) << said;
  for (const auto& x : fresh) {
    const std::string code = x["code"];
    if (code == "monitor.action_failed") {
      EXPECT_NE(x["text"].get<std::string>().find("hyd.supply_low.1"), std::string::npos) << x.dump();
      continue;
    }
    ASSERT_TRUE(original.count(code)) << "raised only in the replay: " << x.dump();
    EXPECT_EQ(std::to_string(x["raised_tai_ns"].get<std::int64_t>()), original[code]) << code;
  }
  std::printf("[ replay ] %zu alarms of the pass raised again by a fresh monitor at the same stamps\n",
              original.size());
}
