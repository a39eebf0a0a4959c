// meridian-web against a real-time station: the page and its assets over HTTP, an independent Foxglove
// WebSocket client (@foxglove/ws-protocol from npm) reading and commanding, and the page itself in
// Debian's Chromium driven by puppeteer-core.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <regex>
#include <thread>

#include "dds/catalogue.hpp"
#include "harness.hpp"
#include "launch/lease.hpp"

namespace {

const std::string kJs = MERIDIAN_JS_DIR;
const std::string kNode = MERIDIAN_NODE;

/// GET http://127.0.0.1:port/path: the status line and the body ("" when nothing answered).
std::pair<std::string, std::string> http_get(int port, const std::string& path) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return {};
  }
  const std::string req = "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  if (::send(fd, req.data(), req.size(), 0) < 0) {
    ::close(fd);
    return {};
  }
  std::string resp;
  char buf[65536];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) resp.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  const auto eol = resp.find("\r\n"), body = resp.find("\r\n\r\n");
  if (eol == std::string::npos || body == std::string::npos) return {};
  return {resp.substr(0, eol), resp.substr(body + 4)};
}

/// Starts a real-time station (sim, gateway, servo, monitor) and meridian-web on a port of its choosing;
/// the port, 0 when the console did not come up.
int start_console(LocalStation& station, std::vector<std::string> web_args = {},
                  meridian::launch::Process** web_process = nullptr) {
  const std::string port = std::to_string(meridian::launch::free_tcp_port());
  station.start("meridian-sim", {"--clock", "real", "--port", port, "--initial-deg", "0", "0"});
  station.start("meridian-gateway", {"--port", port});
  station.start("meridian-servo", {"--clock", "real"});
  station.start("meridian-monitor",
                {"--clock", "real", "--database", (station.dir / "alarms.sqlite").string()});
  web_args.insert(web_args.begin(), {"--port", "0"});
  // The servo takes commands once its encoder is fresh: the console's commands are not the first.
  eventually(20, [&] { return run(station.ctl() + "mode MANUAL_POSITION 0 0").rc == 0; });
  auto& proc = station.start("meridian-web", web_args);
  if (web_process) *web_process = &proc;
  int web = 0;
  eventually(20, [&] {
    std::smatch m;
    const std::string log = read_text(station.dir / "meridian-web.log");
    static const std::regex re("console at http://127\\.0\\.0\\.1:([0-9]+)/");
    if (std::regex_search(log, m, re)) web = std::stoi(m[1]);
    return web != 0;
  });
  return web;
}

TEST(Web, TheConsoleServesItsPageAndAFoxgloveClientReadsTheServoAndCommandsIt) {
  LocalStation station("web_foxglove");
  const int port = start_console(station);
  ASSERT_NE(port, 0) << read_text(station.dir / "meridian-web.log");
  // The page, its script, the bundled uPlot from npm, the station's mount; nothing outside the assets.
  auto [status, body] = http_get(port, "/");
  EXPECT_NE(status.find("200"), std::string::npos) << status;
  EXPECT_NE(body.find("<title>Meridian console</title>"), std::string::npos);
  EXPECT_EQ(body.find("http://"), std::string::npos) << "the page loads nothing from the internet";
  EXPECT_EQ(body.find("https://"), std::string::npos);
  EXPECT_NE(http_get(port, "/uPlot.iife.min.js").first.find("200"), std::string::npos);
  EXPECT_NE(http_get(port, "/console.js").first.find("200"), std::string::npos);
  const auto st = http_get(port, "/station.json");
  ASSERT_NE(st.first.find("200"), std::string::npos);
  EXPECT_EQ(json::parse(st.second)["mount"], "XY");
  EXPECT_NE(http_get(port, "/../CMakeLists.txt").first.find("404"), std::string::npos);
  EXPECT_NE(http_get(port, "/nothing.html").first.find("404"), std::string::npos);

  const CmdResult r = run("NODE_PATH=" + kJs + "/node_modules " + kNode + " " + kSrc +
                          "/tests/js/web_check.cjs ws://127.0.0.1:" + std::to_string(port) +
                          "/ --samples 5 --mode MODE_STOW --timeout 40");
  ASSERT_EQ(r.rc, 0) << r.out;
  const json out = json::parse(r.out.substr(r.out.find('{')));
  EXPECT_EQ(out["server"]["name"], "meridian-web");
  EXPECT_NE(out["server"]["capabilities"].dump().find("clientPublish"), std::string::npos);
  // Every catalogue topic is a channel, with a JSON Schema from the IDL.
  EXPECT_EQ(out["channels"].size(), meridian::dds::topics().size());
  const json& schema = out["schemas"]["meridian/servo/status"];
  EXPECT_EQ(schema["encoding"], "json");
  EXPECT_EQ(schema["schemaEncoding"], "jsonschema");
  EXPECT_EQ(schema["schema"]["properties"]["axis"]["maxItems"], 2);
  // Decoded samples: the servo's mode and finite angles, ticks moving on.
  ASSERT_EQ(out["samples"].size(), 5u);
  const json& first = out["samples"][0];
  const json& last = out["samples"][4];
  EXPECT_EQ(first["mode"].get<std::string>().rfind("MODE_", 0), 0u) << first.dump();
  EXPECT_TRUE(std::isfinite(first["axis"][0]["angle_rad"].get<double>()));
  EXPECT_GT(last["tick"].get<std::uint64_t>(), first["tick"].get<std::uint64_t>());
  // A topic the console may not write is refused with a status naming it.
  bool refused = false;
  for (const auto& s : out["statuses"])
    refused = refused || (s["level"] == 2 &&
                          s["message"].get<std::string>().find("meridian/hw/drive") != std::string::npos);
  EXPECT_TRUE(refused) << out["statuses"].dump();
  // The mode command went through the servo's acknowledged topic.
  ASSERT_TRUE(out["ack"].is_object()) << out.dump();
  EXPECT_EQ(out["ack"]["status"], "ACK_DONE") << out["ack"].dump();
  const CmdResult echo = run(station.ctl() + "echo meridian/servo/status --count 1 --json --timeout 10");
  EXPECT_NE(echo.out.find("\"MODE_STOW\""), std::string::npos) << echo.out;
  EXPECT_NE(read_text(station.dir / "meridian-servo.log").find("meridian-web"), std::string::npos)
      << "the servo names the console as the command's source";
}

TEST(Web, AReadOnlyConsoleRefusesCommands) {
  LocalStation station("web_read_only");
  const int port = start_console(station, {"--read-only"});
  ASSERT_NE(port, 0) << read_text(station.dir / "meridian-web.log");
  const CmdResult r =
      run("NODE_PATH=" + kJs + "/node_modules " + kNode + " " + kSrc +
          "/tests/js/web_check.cjs ws://127.0.0.1:" + std::to_string(port) + "/ --samples 2 --timeout 20");
  ASSERT_EQ(r.rc, 0) << r.out;
  const json out = json::parse(r.out.substr(r.out.find('{')));
  EXPECT_EQ(out["server"]["capabilities"], json::array());
  EXPECT_NE(out["statuses"].dump().find("read only"), std::string::npos) << out["statuses"].dump();
}

TEST(Web, ThePageInChromiumShowsTheAntennaMovingAnAlarmItAcknowledgesAndAnAcknowledgedCommand) {
  LocalStation station("web_page");
  meridian::launch::Process* web = nullptr;
  const int port = start_console(station, {}, &web);
  ASSERT_NE(port, 0) << read_text(station.dir / "meridian-web.log");
  // The oil pump's supply falls to half: the monitor's hydraulic alarm, with its safety action.
  const fs::path shot = station.dir / "console.png";
  const fs::path ready = station.dir / "restart-now";
  const std::string cmd = "NODE_PATH=" + kJs + "/node_modules " + kNode + " " + kSrc +
                          "/tests/js/console_check.cjs http://127.0.0.1:" + std::to_string(port) +
                          "/ --user ana --screenshot " + shot.string() + " --fault-cmd '" + station.ctl() +
                          "fault --axis 1 --parameter supply_pressure_pa --factor 0.5' --ready " +
                          ready.string() + " --timeout 120";
  // The page runs in a thread of its own; when it says so, the console is stopped and started again on
  // its port, and the page must notice and come back by itself.
  CmdResult r;
  std::atomic<bool> page_done{false};
  std::thread page([&] {
    r = run(cmd);
    page_done = true;
  });
  eventually(100, [&] { return fs::exists(ready) || page_done; });
  const bool asked = fs::exists(ready);
  if (asked) {
    web->stop();
    std::this_thread::sleep_for(std::chrono::seconds(2));
    auto spec = web->spec();
    for (std::size_t i = 0; i + 1 < spec.argv.size(); ++i)
      if (spec.argv[i] == "--port") spec.argv[i + 1] = std::to_string(port);
    web->respec(spec);
    web->start();
  }
  page.join();
  ASSERT_TRUE(asked) << r.out;
  ASSERT_EQ(r.rc, 0) << r.out;
  const json out = json::parse(r.out.substr(r.out.find('{')));
  EXPECT_TRUE(out["connected"].get<bool>());
  EXPECT_NE(out["angle_before"], out["angle_after"]) << "the axis angles change as the antenna moves";
  EXPECT_EQ(out["go_status"], "ACK_DONE") << out.dump();
  ASSERT_FALSE(out["alarm_code"].get<std::string>().empty()) << out.dump();
  EXPECT_NE(out["acked_text"].get<std::string>().find("ana"), std::string::npos) << out.dump();
  EXPECT_TRUE(fs::exists(shot));
  // Dropped and back: the page said so, and resumed by itself with the alarm still shown.
  EXPECT_NE(out.value("lost_text", "").find("connection lost"), std::string::npos) << out.dump();
  EXPECT_TRUE(out.value("reconnected", false)) << out.dump();
  EXPECT_TRUE(out.value("alarm_after", false)) << out.dump();
  // The monitor recorded the acknowledgement with the user.
  const CmdResult alarms = run(station.ctl() + "alarms --json");
  const json list = json::parse(alarms.out.substr(alarms.out.find_first_of("[{")));
  bool acked = false;
  for (const auto& a : list.is_array() ? list : list.value("alarms", json::array()))
    acked = acked || (a.value("code", "") == out["alarm_code"] && a.value("acknowledged_by", "") == "ana");
  EXPECT_TRUE(acked) << alarms.out;
}

TEST(Web, TheLiveDemoStartsTheConsoleBesideTheStation) {
  // ./meridian demo --console: the live demo scenario (real time), cut to its first 20 s, with the console
  // the scenario runner starts and announces before time 0 (15 s after the start in real time); a Foxglove
  // client reads the servo through it, in STANDBY and then in PROGRAM, and the run ends as any other (its
  // summary, the console's log).
  const fs::path dir = out_dir("web_demo");
  const fs::path sc = variant("demo_live.pbtxt", "", dir / "cfg", {{"duration_s: 700", "duration_s: 20"}});
  std::string text = read_text(sc);
  for (const char* cut :
       {"timeline { at_s: 150", "timeline { at_s: 270", "timeline { at_s: 400", "timeline { at_s: 660"})
    text.erase(text.find(cut), text.find('\n', text.find(cut)) - text.find(cut) + 1);
  std::ofstream(sc) << text;
  const std::string cmd = kBin + "/meridian-scenario " + sc.string() + " --no-record --console 0 --out " +
                          (dir / "run").string() + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out, url;
  std::array<char, 4096> buf{};
  while (url.empty() && fgets(buf.data(), buf.size(), p)) {
    out += buf.data();
    static const std::regex re("^operator console: (http://127\\.0\\.0\\.1:([0-9]+)/)");
    std::smatch m;
    const std::string line = buf.data();
    if (std::regex_search(line, m, re)) url = m[1];
  }
  ASSERT_FALSE(url.empty()) << out;
  const int port = std::stoi(url.substr(url.rfind(':') + 1));
  const auto [status, body] = http_get(port, "/");
  EXPECT_NE(status.find("200"), std::string::npos) << status;
  EXPECT_NE(body.find("<title>Meridian console</title>"), std::string::npos);
  const CmdResult r = run("NODE_PATH=" + kJs + "/node_modules " + kNode + " " + kSrc +
                          "/tests/js/web_check.cjs ws://127.0.0.1:" + std::to_string(port) +
                          "/ --samples 5 --until-mode MODE_PROGRAM --timeout 40");
  ASSERT_EQ(r.rc, 0) << r.out;
  const json check = json::parse(r.out.substr(r.out.find('{')));
  const json& modes = check["modes"];
  EXPECT_NE(std::find(modes.begin(), modes.end(), "MODE_STANDBY"), modes.end()) << modes.dump();
  EXPECT_NE(std::find(modes.begin(), modes.end(), "MODE_PROGRAM"), modes.end()) << modes.dump();
  while (fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int st = pclose(p);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << out;
  const json summary = json::parse(read_text(dir / "run" / "summary.json"));
  EXPECT_EQ(summary["clock"], "realtime");
  EXPECT_NE(read_text(dir / "run" / "meridian-web.log").find("console at " + url), std::string::npos);
}

}  // namespace
