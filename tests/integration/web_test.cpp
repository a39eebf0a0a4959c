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
#include <cmath>
#include <cstdio>
#include <cstdlib>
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
    static const std::regex re("console at https?://127\\.0\\.0\\.1:([0-9]+)/");
    if (std::regex_search(log, m, re)) web = std::stoi(m[1]);
    return web != 0;
  });
  return web;
}

/// web_check.cjs against the console's WebSocket; its JSON ({} when it printed none).
json web_check(int port, const std::string& args, CmdResult& r) {
  r = run("NODE_PATH=" + kJs + "/node_modules " + kNode + " " + kSrc +
          "/tests/js/web_check.cjs ws://127.0.0.1:" + std::to_string(port) + "/ " + args);
  const auto at = r.out.find('{');
  return at == std::string::npos ? json::object() : json::parse(r.out.substr(at));
}

/// An error status (level 2) of web_check's output naming `topic`: a publish the console refused.
bool refused_naming(const json& check, const std::string& topic) {
  for (const auto& s : check["statuses"])
    if (s["level"] == 2 && s["message"].get<std::string>().find(topic) != std::string::npos) return true;
  return false;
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

  CmdResult r;
  const json out = web_check(port, "--samples 5 --mode MODE_STOW --timeout 40", r);
  ASSERT_EQ(r.rc, 0) << r.out;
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
  EXPECT_TRUE(refused_naming(out, "meridian/hw/drive")) << out["statuses"].dump();
  // The mode command went through the servo's acknowledged topic.
  ASSERT_TRUE(out["ack"].is_object()) << out.dump();
  EXPECT_EQ(out["ack"]["status"], "ACK_DONE") << out["ack"].dump();
  const CmdResult echo = run(station.ctl() + "echo meridian/servo/status --count 1 --json --timeout 10");
  EXPECT_NE(echo.out.find("\"MODE_STOW\""), std::string::npos) << echo.out;
  EXPECT_NE(read_text(station.dir / "meridian-servo.log").find("meridian-web"), std::string::npos)
      << "the servo names the console as the command's source";
}

/// openssl: a self-signed certificate for 127.0.0.1 (EC P-256, valid a day) and its key.
bool self_signed(const fs::path& cert, const fs::path& key) {
  const CmdResult r =
      run("openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 1 "
          "-subj /CN=127.0.0.1 -addext subjectAltName=IP:127.0.0.1 -keyout " +
          key.string() + " -out " + cert.string() + " 2>&1");
  EXPECT_EQ(r.rc, 0) << r.out;
  return r.rc == 0;
}

// With a certificate and its key the console serves HTTPS and WSS only: a client that trusts the
// certificate reads the page and the servo over TLS; plain HTTP and WS on that port get nothing, a client
// that does not trust the certificate is refused by its own check, and a key that is not the
// certificate's stops the console at its start, naming the file.
TEST(Web, AConsoleWithTlsServesOnlyHttpsAndWssToClientsThatTrustItsCertificate) {
  LocalStation station("web_tls");
  const fs::path cert = station.dir / "console.crt", key = station.dir / "console.key";
  const fs::path other_cert = station.dir / "other.crt", other_key = station.dir / "other.key";
  ASSERT_TRUE(self_signed(cert, key));
  ASSERT_TRUE(self_signed(other_cert, other_key));
  const CmdResult wrong =
      run(kBin + "/meridian-web --station " + station.station + " --domain " + station.domain() +
          " --port 0 --tls-cert " + cert.string() + " --tls-key " + other_key.string());
  EXPECT_NE(wrong.rc, 0) << wrong.out;
  EXPECT_NE(wrong.out.find("TLS key " + other_key.string() + " is not the key of the certificate"),
            std::string::npos)
      << wrong.out;
  const int port = start_console(station, {"--tls-cert", cert.string(), "--tls-key", key.string()});
  ASSERT_NE(port, 0) << read_text(station.dir / "meridian-web.log");
  EXPECT_NE(read_text(station.dir / "meridian-web.log").find("console at https://127.0.0.1:"),
            std::string::npos);
  EXPECT_TRUE(http_get(port, "/").first.empty()) << "plain HTTP answered on the TLS port";
  // The page over HTTPS, the certificate as the one trusted authority (node's https).
  const fs::path get = station.dir / "https_get.cjs";
  std::ofstream(get)
      << "const https = require('https'), fs = require('fs');\n"
         "https.get({host: '127.0.0.1', port: Number(process.argv[2]), path: '/', ca: "
         "fs.readFileSync(process.argv[3])}, (r) => { let b = ''; r.on('data', (d) => b += d); "
         "r.on('end', () => console.log(r.statusCode, b.includes('<title>Meridian console</title>'))); })"
         ".on('error', (e) => { console.log('error', e.message); process.exit(1); });\n";
  const CmdResult page = run(kNode + " " + get.string() + " " + std::to_string(port) + " " + cert.string());
  EXPECT_EQ(page.rc, 0) << page.out;
  EXPECT_NE(page.out.find("200 true"), std::string::npos) << page.out;
  // The Foxglove client over WSS, trusting the certificate: the servo's samples.
  const std::string js =
      "NODE_PATH=" + kJs + "/node_modules " + kNode + " " + kSrc + "/tests/js/web_check.cjs ";
  CmdResult r = run("NODE_EXTRA_CA_CERTS=" + cert.string() + " " + js +
                    "wss://127.0.0.1:" + std::to_string(port) + "/ --samples 3 --timeout 30");
  ASSERT_EQ(r.rc, 0) << r.out;
  const json ok = json::parse(r.out.substr(r.out.find('{')));
  EXPECT_EQ(ok["server"]["name"], "meridian-web");
  EXPECT_EQ(ok["samples"].size(), 3u);
  // Not trusting it: the client's own check refuses the certificate. WS in the clear: no session.
  r = run(js + "wss://127.0.0.1:" + std::to_string(port) + "/ --samples 1 --timeout 3");
  EXPECT_NE(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("certificate"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("\"name\":\"meridian-web\""), std::string::npos) << r.out;
  r = run(js + "ws://127.0.0.1:" + std::to_string(port) + "/ --samples 1 --timeout 3");
  EXPECT_NE(r.rc, 0) << r.out;
  EXPECT_EQ(r.out.find("\"name\":\"meridian-web\""), std::string::npos) << r.out;
}

TEST(Web, ThePageShowsACommandsAnswerWhetherItComesBeforeOrAfterTheConsoleSaysItSentIt) {
  // meridian-web says "sent <topic> seq N" after it has published, from the thread that published; the
  // station's answer comes on a DDS thread of its own and, on a busy machine, can reach the page first.
  // Against a stand-in server that answers in each order, the page's log shows every command DONE.
  const CmdResult r = run("NODE_PATH=" + kJs + "/node_modules " + kNode + " " + kSrc +
                          "/tests/js/console_ack_order.cjs " + kBin + "/../share/meridian/web --timeout 60");
  ASSERT_EQ(r.rc, 0) << r.out;
  const json out = json::parse(r.out.substr(r.out.find('{')));
  ASSERT_EQ(out["log"].size(), 3u) << out.dump(1);
  for (const auto& e : out["log"]) {
    EXPECT_EQ(e["status"], "ACK_DONE") << out.dump(1);
    EXPECT_NE(e["text"].get<std::string>().find("DONE: in effect"), std::string::npos) << out.dump(1);
  }
  EXPECT_EQ(out["sent"].size(), 3u) << out.dump(1);
}

TEST(Web, AReadOnlyConsoleRefusesCommands) {
  LocalStation station("web_read_only");
  const int port = start_console(station, {"--read-only"});
  ASSERT_NE(port, 0) << read_text(station.dir / "meridian-web.log");
  CmdResult r;
  const json out = web_check(port, "--samples 2 --timeout 20", r);
  ASSERT_EQ(r.rc, 0) << r.out;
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
  const std::string cmd =
      "NODE_PATH=" + kJs + "/node_modules " + kNode + " " + kSrc +
      "/tests/js/console_check.cjs http://127.0.0.1:" + std::to_string(port) + "/ --user ana --screenshot " +
      shot.string() + " --fault-cmd '" + station.ctl() +
      "fault --axis 1 --parameter supply_pressure_pa --factor 0.5' --alarm hyd.supply_low.1 --ready " +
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
  ASSERT_EQ(out["alarm_code"], "hyd.supply_low.1") << out.dump();
  EXPECT_NE(out["acked_text"].get<std::string>().find("ana"), std::string::npos) << out.dump();
  EXPECT_TRUE(fs::exists(shot));
  // The strip chart's legend, the pointer elsewhere: the time now and both servo errors as numbers.
  const json& legend = out["legend_errors"];
  ASSERT_EQ(legend.size(), 4u) << out.dump();
  EXPECT_NE(legend[0].get<std::string>().find("(now)"), std::string::npos) << legend.dump();
  for (int i : {1, 2}) {
    const std::string v = legend[i].get<std::string>();
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    EXPECT_TRUE(!v.empty() && *end == '\0' && std::isfinite(x))
        << "servo error " << i << ": " << legend.dump();
  }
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

/// The live demo scenario cut to its first `duration_s` (its preposition in PROGRAM), on `station` when
/// given (else the shipped sim40).
fs::path live_demo(const fs::path& dir, int duration_s, const fs::path& station = {}) {
  const fs::path sc =
      variant("demo_live.pbtxt", "", dir, {{"duration_s: 700", "duration_s: " + std::to_string(duration_s)}});
  std::string text = read_text(sc);
  for (const char* cut :
       {"timeline { at_s: 150", "timeline { at_s: 270", "timeline { at_s: 400", "timeline { at_s: 660"})
    text.erase(text.find(cut), text.find('\n', text.find(cut)) - text.find(cut) + 1);
  if (!station.empty()) {
    const std::string shipped = kSrc + "/deploy/stations/sim40.pbtxt";
    text.replace(text.find(shipped), shipped.size(), station.string());
  }
  std::ofstream(sc) << text;
  return sc;
}

/// meridian-scenario with --console 0: the console it starts beside the station and announces on its
/// standard output before time 0.
struct ConsoleRun {
  FILE* p = nullptr;
  std::string out, url;
  int port = 0;
  ConsoleRun(const fs::path& scenario, const fs::path& out_dir, const std::string& extra = "") {
    const std::string cmd = kBin + "/meridian-scenario " + scenario.string() +
                            " --no-record --console 0 --out " + out_dir.string() + " " + extra + " 2>&1";
    p = popen(cmd.c_str(), "r");
    if (!p) return;
    std::array<char, 4096> buf{};
    static const std::regex re("^operator console: (http://127\\.0\\.0\\.1:([0-9]+)/)");
    while (url.empty() && fgets(buf.data(), buf.size(), p)) {
      out += buf.data();
      std::smatch m;
      const std::string line = buf.data();
      if (std::regex_search(line, m, re)) {
        url = m[1];
        port = std::stoi(m[2]);
      }
    }
  }
  ConsoleRun(const ConsoleRun&) = delete;
  ConsoleRun& operator=(const ConsoleRun&) = delete;
  /// Reads the rest of its output until it ends; true when it exited 0.
  bool finish() {
    if (!p) return false;
    std::array<char, 4096> buf{};
    while (fgets(buf.data(), buf.size(), p)) out += buf.data();
    const int st = pclose(p);
    p = nullptr;
    return WIFEXITED(st) && WEXITSTATUS(st) == 0;
  }
  ~ConsoleRun() { finish(); }
  /// On a failure: the run's whole output (it is waited for to its end), so that what the runner saw (a
  /// process started again, a start-up that failed) is in the failure's message.
  std::string rest() {
    finish();
    return "\n--- meridian-scenario:\n" + out;
  }
};

TEST(Web, TheLiveDemoStartsTheConsoleBesideTheStation) {
  // ./meridian demo --console: the live demo scenario (real time), cut to its first 20 s, with the console
  // the scenario runner starts and announces before time 0 (4 to 5 s after the station is up); a Foxglove
  // client reads the servo through it, in STANDBY and then in PROGRAM, and the run ends as any other (its
  // summary, the console's log).
  const fs::path dir = out_dir("web_demo");
  ConsoleRun live(live_demo(dir / "cfg", 20), dir / "run");
  ASSERT_FALSE(live.url.empty()) << live.out;
  const auto [status, body] = http_get(live.port, "/");
  EXPECT_NE(status.find("200"), std::string::npos) << status;
  EXPECT_NE(body.find("<title>Meridian console</title>"), std::string::npos);
  CmdResult r;
  const json check = web_check(live.port, "--samples 5 --until-mode MODE_PROGRAM --timeout 40", r);
  ASSERT_EQ(r.rc, 0) << r.out << live.rest();
  const json& modes = check["modes"];
  EXPECT_NE(std::find(modes.begin(), modes.end(), "MODE_STANDBY"), modes.end()) << modes.dump();
  EXPECT_NE(std::find(modes.begin(), modes.end(), "MODE_PROGRAM"), modes.end()) << modes.dump();
  EXPECT_TRUE(live.finish()) << live.out;
  const json summary = json::parse(read_text(dir / "run" / "summary.json"));
  EXPECT_EQ(summary["clock"], "realtime");
  EXPECT_NE(read_text(dir / "run" / "meridian-web.log").find("console at " + live.url), std::string::npos);
}

TEST(Web, TheConsoleOfASecureStationReadsAndCommandsWithinItsGrant) {
  // With DDS Security on (meridianctl security init), the console commands as the operator: a Foxglove
  // client reads the servo through it into PROGRAM, commands STOW and gets the servo's DONE, and a topic
  // outside the console's grant (the drive) is refused with a status. A read-only console started beside
  // it reads as the observer: it shows the servo and takes no command.
  const fs::path dir = out_dir("web_secure");
  const fs::path st = secure_station(dir);
  ConsoleRun live(live_demo(dir / "cfg", 40, st), dir / "run");
  ASSERT_FALSE(live.url.empty()) << live.out;
  std::smatch dm;
  static const std::regex domain_re("domain ([0-9]+)");
  ASSERT_TRUE(std::regex_search(live.out, dm, domain_re)) << live.out;
  meridian::launch::Launcher viewers;
  meridian::launch::ProcessSpec ro;
  ro.name = "meridian-web";
  ro.argv = {kBin + "/meridian-web", "--station", st.string(), "--domain", dm[1].str(), "--port", "0",
             "--read-only"};
  ro.log = dir / "read-only-web.log";
  viewers.start(ro);
  CmdResult r;
  json check = web_check(live.port, "--samples 5 --until-mode MODE_PROGRAM --timeout 60", r);
  ASSERT_EQ(r.rc, 0) << r.out << live.rest();
  EXPECT_TRUE(std::isfinite(check["samples"][0]["axis"][0]["angle_rad"].get<double>())) << r.out;
  check = web_check(live.port, "--samples 2 --mode MODE_STOW --timeout 30", r);
  ASSERT_EQ(r.rc, 0) << r.out << live.rest();
  ASSERT_TRUE(check["ack"].is_object()) << r.out;
  EXPECT_EQ(check["ack"]["status"], "ACK_DONE") << check["ack"].dump();
  EXPECT_TRUE(refused_naming(check, "meridian/hw/drive")) << check["statuses"].dump();
  // The read-only console, as the observer: the servo's status, and no command.
  int ro_port = 0;
  eventually(20, [&] {
    std::smatch m;
    const std::string log = read_text(ro.log);
    static const std::regex re("console at http://127\\.0\\.0\\.1:([0-9]+)/");
    if (std::regex_search(log, m, re)) ro_port = std::stoi(m[1]);
    return ro_port != 0;
  });
  ASSERT_NE(ro_port, 0) << read_text(ro.log);
  const json seen = web_check(ro_port, "--samples 2 --timeout 30", r);
  EXPECT_EQ(r.rc, 0) << r.out << read_text(ro.log);
  ASSERT_TRUE(seen["samples"].is_array() && !seen["samples"].empty()) << r.out << read_text(ro.log);
  EXPECT_TRUE(std::isfinite(seen["samples"][0]["axis"][0]["angle_rad"].get<double>())) << r.out;
  EXPECT_EQ(seen["server"]["capabilities"], json::array()) << r.out;
  EXPECT_NE(seen["statuses"].dump().find("read only"), std::string::npos) << seen["statuses"].dump();
  const std::string ro_log = read_text(ro.log);
  EXPECT_NE(ro_log.find("reads as observer and takes no commands"), std::string::npos) << ro_log;
  EXPECT_EQ(ro_log.find("meridian/servo/mode from"), std::string::npos) << ro_log;
  viewers.stop_all();
  EXPECT_TRUE(live.finish()) << live.out;
  const std::string web_log = read_text(dir / "run" / "meridian-web.log");
  EXPECT_NE(web_log.find("reads as operator and commands as operator"), std::string::npos) << web_log;
  EXPECT_NE(web_log.find("meridian/servo/mode from"), std::string::npos) << web_log;
  EXPECT_NE(read_text(dir / "run" / "meridian-servo.log").find("meridian-web"), std::string::npos)
      << "the servo names the console as the command's source";
}

}  // namespace

TEST(Web, ThePredictErrorCardShowsTheEstimateAndAddsItsTimeBiasToTheOneInUse) {
  // The 1972 error-budget pass in real time, cut to the minute about culmination and tracked in
  // AUGMENT_ESTIMATOR, with the console beside the station. The page's predict-error card shows the
  // estimator's time bias with its sigma as it learns (the truth: the predicts are 20 ms late), and its
  // button sends the pointing service the bias in use plus the estimate, acknowledged on the page.
  const fs::path dir = out_dir("web_estimate");
  const fs::path sc = variant("error_budget_1972.pbtxt", "", dir / "cfg",
                              {{"clock: LOCKSTEP", "clock: REALTIME"},
                               {"duration_s: 230", "duration_s: 60"},
                               {"tca_s: 150", "tca_s: 45"},
                               {"timeline { at_s: 80 label: \"settle\" mode: \"TRACK\" }",
                                "timeline { at_s: 15 label: \"track\" mode: \"TRACK\" }"},
                               {"timeline { at_s: 100 label: \"track\" }\n", ""},
                               {"timeline { at_s: 200 label: \"after\" }\n", ""}});
  ConsoleRun live(sc, dir / "run", "--track-mode AUGMENT_ESTIMATOR");
  ASSERT_FALSE(live.url.empty()) << live.out;
  const fs::path shot = dir / "estimate.png";
  const CmdResult r =
      run("NODE_PATH=" + kJs + "/node_modules " + kNode + " " + kSrc + "/tests/js/estimate_check.cjs " +
          live.url + " --user ana --min-samples 200 --max-sigma-ms 5 --screenshot " + shot.string() +
          " --timeout 70");
  ASSERT_EQ(r.rc, 0) << r.out;
  const json out = json::parse(r.out.substr(r.out.find('{')));
  EXPECT_NE(out["phase"].get<std::string>().find("its correction is sent"), std::string::npos) << out.dump();
  const double tb = out["time_bias_ms"].get<double>(), sigma = out["time_bias_sigma_ms"].get<double>();
  ASSERT_TRUE(std::isfinite(tb) && std::isfinite(sigma) && sigma > 0) << out.dump();
  // In milliseconds, learnt (the page waited for a sigma of 5 ms at most), and within what its own sigma
  // says of the truth.
  EXPECT_LE(sigma, 5.0) << out.dump();
  EXPECT_LT(std::abs(tb - 20.0), 4 * sigma + 1.0) << out.dump();
  EXPECT_EQ(out["apply_status"], "ACK_DONE") << out.dump();
  EXPECT_NE(out["apply_text"].get<std::string>().find("Time bias"), std::string::npos) << out.dump();
  EXPECT_NE(out["apply_text"].get<std::string>().find("ana"), std::string::npos) << out.dump();
  EXPECT_TRUE(fs::exists(shot));
  std::printf("the page's estimate: time bias %.2f +- %.2f ms (truth 20) after %d samples; %s\n", tb, sigma,
              out["samples"].get<int>(), out["apply_text"].get<std::string>().c_str());
  EXPECT_TRUE(live.finish()) << live.out;
}
