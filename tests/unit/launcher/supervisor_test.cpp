// The launcher's decisions: the host this machine is, what it starts there, and when it restarts.
#include "supervisor.hpp"
#include "systemd.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include "config/deployment.hpp"
#include "config/station.hpp"

namespace ml = meridian::launcher;

namespace {

meridian::config::Station three_hosts() {
  return meridian::config::parse_station_text("three", R"(
name: "three"
site { latitude_deg: 39 longitude_deg: -76.8 height_m: 50 }
mount {
  type: XY
  axis { name: "x" min_deg: -85 max_deg: 85 max_rate_deg_s: 5 max_accel_deg_s2: 10 stow_deg: 0 }
  axis { name: "y" min_deg: -85 max_deg: 85 max_rate_deg_s: 5 max_accel_deg_s2: 10 stow_deg: 0 }
}
hardware { host: "10.9.0.1" }
host { name: "antenna" address: "10.9.0.1" }
host { name: "ops" address: "10.9.0.2" }
host { name: "tools" address: "10.9.0.3" }
placement { process: "meridian-servo" host: "antenna" arg: "--feed-forward" arg: "on" }
placement { process: "meridian-monitor" host: "ops" }
placement { process: "meridian-gateway" host: "antenna" }
placement { process: "meridian-sim" host: "antenna" }
placement { process: "meridian-predict" host: "ops" }
)");
}

TEST(Launcher, TheHostIsNamedOrFoundByAddressOrName) {
  const auto s = three_hosts();
  EXPECT_EQ(ml::pick_host(s, "ops", {}, "x").name(), "ops");
  EXPECT_EQ(ml::pick_host(s, "", {"127.0.0.1", "10.9.0.3"}, "x").name(), "tools");
  EXPECT_EQ(ml::pick_host(s, "", {"127.0.0.1"}, "antenna").name(), "antenna");
  try {
    ml::pick_host(s, "", {"127.0.0.1"}, "laptop");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("laptop: 127.0.0.1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--host"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ml::pick_host(s, "nowhere", {}, "x"), std::runtime_error);
}

TEST(Launcher, AHostStartsItsProcessesInTheStationsOrderWithTheirArguments) {
  const auto plan = ml::plan_host(three_hosts(), "antenna", "/etc/meridian/three.pbtxt", 7);
  ASSERT_EQ(plan.size(), 3u);
  EXPECT_EQ(plan[0].process, "meridian-sim");
  EXPECT_EQ(plan[1].process, "meridian-gateway");
  EXPECT_EQ(plan[2].process, "meridian-servo");
  const std::vector<std::string> servo = {"--station",      "/etc/meridian/three.pbtxt",
                                          "--domain",       "7",
                                          "--host",         "antenna",
                                          "--clock",        "real",
                                          "--feed-forward", "on"};
  EXPECT_EQ(plan[2].args, servo);
  // No station clock of its own; the hardware's frames must be real time (a claim of lockstep is refused).
  const std::vector<std::string> gateway = {
      "--station", "/etc/meridian/three.pbtxt", "--domain", "7", "--host",
      "antenna",   "--hardware-clock",          "real"};
  EXPECT_EQ(plan[1].args, gateway);
  EXPECT_EQ(ml::plan_host(three_hosts(), "ops", "f", 0).size(), 2u);
  EXPECT_TRUE(ml::plan_host(three_hosts(), "tools", "f", 0).empty());
}

meridian::config::Supervision supervision(unsigned crash_loop_exits) {
  meridian::config::Supervision s;
  s.set_restart_min_s(0.5);
  s.set_restart_max_s(3);
  s.set_crash_loop_exits(crash_loop_exits);
  s.set_crash_loop_window_s(60);
  return s;
}

TEST(Launcher, RestartsBackOffDoublingAndACrashLoopStopsThem) {
  const auto s = supervision(5);
  ml::RestartPolicy p(s);
  EXPECT_DOUBLE_EQ(*p.ended(0, 1), 1.5);
  EXPECT_DOUBLE_EQ(*p.ended(1.5, 2), 3.0);
  EXPECT_DOUBLE_EQ(*p.ended(3, 4), 6.0);
  EXPECT_DOUBLE_EQ(*p.ended(6, 7), 10.0);     // capped at restart_max_s
  EXPECT_FALSE(p.ended(10, 11).has_value());  // the fifth exit within 60 s
  EXPECT_TRUE(p.looping());
  EXPECT_EQ(p.why(), "5 exits within 60 s");
  p.reset();
  EXPECT_DOUBLE_EQ(*p.ended(20, 21), 21.5);
  // Exits far apart are no loop, and a long run starts the back-off again.
  ml::RestartPolicy q(s);
  for (int k = 0; k < 10; ++k) EXPECT_DOUBLE_EQ(*q.ended(100.0 * k, 100.0 * k + 90), 100.0 * k + 90.5);
}

TEST(Launcher, AProcessAskingToStartAfreshIsNoCrash) {
  // Exit 75 (stopped beyond its DDS lease): started again after restart_min_s every time, however often,
  // and the crash history is left as it was.
  ml::RestartPolicy p(supervision(3));
  EXPECT_DOUBLE_EQ(*p.ended(0, 1), 1.5);
  for (int k = 0; k < 10; ++k) EXPECT_DOUBLE_EQ(p.afresh(2.0 + k), 2.5 + k);
  EXPECT_FALSE(p.looping());
  EXPECT_DOUBLE_EQ(*p.ended(12, 13), 14.0);   // the second crash: the back-off doubles from the first
  EXPECT_FALSE(p.ended(14, 15).has_value());  // the third crash within 60 s is the loop
}

TEST(Launcher, TheWatchdogJudgesAProcessOnlyOnceHeardAndFrozenAfterItsTimeoutOfSilence) {
  ml::Watchdog dog(10);
  EXPECT_FALSE(dog.armed());
  EXPECT_FALSE(dog.frozen(1000));  // never heard: starting up, not frozen
  dog.heard(100);
  for (double t = 100; t < 200; t += 0.5) {  // heartbeats every 0.5 s
    dog.heard(t);
    EXPECT_FALSE(dog.frozen(t + 0.4));
  }
  EXPECT_FALSE(dog.frozen(209.4));
  EXPECT_TRUE(dog.frozen(209.5));  // 10 s since the last, at 199.5
  EXPECT_DOUBLE_EQ(dog.silent_s(209.5), 10.0);
  dog.started();  // the next instance
  EXPECT_FALSE(dog.frozen(1000));
  EXPECT_DOUBLE_EQ(dog.silent_s(1000), 0.0);
  ml::Watchdog off(0);
  off.heard(0);
  EXPECT_FALSE(off.frozen(1e9));
}

TEST(Launcher, AnInputWhoseLiveWriterNeverMatchedIsLackingAndNothingElse) {
  using V = std::vector<std::string>;
  // The servo without the encoder, its gateway alive: lacking. The pointing, pace and correction writers
  // are not alive here, so their topics are not asked for.
  const V servo_in = {"meridian/pointing/command"};
  EXPECT_EQ(ml::unmatched_inputs("meridian-servo", servo_in, {"meridian-gateway", "meridian-sim"}),
            V{"meridian/hw/encoder"});
  EXPECT_EQ(ml::unmatched_inputs("meridian-servo", {"meridian/hw/encoder"}, {"meridian-gateway"}), V{});
  EXPECT_EQ(ml::unmatched_inputs("meridian-servo", {}, {"meridian-predict"}), V{});  // writes no servo input
  // Every input of the monitor that the gateway writes (encoder, receiver, health, its loop statistics).
  EXPECT_EQ(ml::unmatched_inputs("meridian-monitor", {"meridian/hw/receiver"}, {"meridian-gateway"}),
            (V{"meridian/hw/encoder", "meridian/hw/health", "meridian/system/loop_stats"}));
  // The lockstep clock is not asked for (a deployed station runs in real time), nor the inputs of a tool
  // or of a station-wide process, nor a tool's writes.
  EXPECT_EQ(ml::unmatched_inputs("meridian-pointing", {"meridian/hw/encoder"},
                                 {"meridian-sim", "meridian-gateway"}),
            V{});
  EXPECT_EQ(ml::unmatched_inputs("meridian-recorder", {}, {"meridian-gateway", "meridian-servo"}), V{});
  EXPECT_EQ(ml::unmatched_inputs("meridianctl", {}, {"meridian-gateway"}), V{});
  EXPECT_EQ(ml::unmatched_inputs("meridian-monitor",
                                 {"meridian/hw/encoder", "meridian/hw/receiver", "meridian/hw/health",
                                  "meridian/servo/status"},
                                 {"meridian-web", "meridian-recorder", "meridian-launcher"}),
            V{});
}

TEST(Launcher, AProcessLackingAnInputIsStartedAgainAfterItsDelayAtMostThreeTimes) {
  ml::StartRepair r(10, 3);
  EXPECT_FALSE(r.judge(0, true));
  EXPECT_FALSE(r.judge(9.9, true));
  EXPECT_TRUE(r.judge(10, true));  // lacking for 10 s
  EXPECT_EQ(r.repairs(), 1);
  // The next instance is judged afresh: its own 10 s.
  EXPECT_FALSE(r.judge(12, true));
  EXPECT_FALSE(r.judge(21.9, true));
  EXPECT_TRUE(r.judge(22, true));
  // A moment with every input resets the lack's start.
  EXPECT_FALSE(r.judge(25, true));
  EXPECT_FALSE(r.judge(30, false));
  EXPECT_EQ(r.repairs(), 0);  // it had every input: the tries start again
  EXPECT_FALSE(r.judge(31, true));
  EXPECT_FALSE(r.judge(40.9, true));
  EXPECT_TRUE(r.judge(41, true));
  EXPECT_FALSE(r.judge(42, true));
  EXPECT_TRUE(r.judge(52, true));
  EXPECT_FALSE(r.judge(53, true));
  EXPECT_TRUE(r.judge(63, true));
  EXPECT_EQ(r.repairs(), 3);
  EXPECT_FALSE(r.exhausted(64));
  EXPECT_FALSE(r.judge(66, true));
  EXPECT_FALSE(r.exhausted(75.9));  // the third start is given its own 10 s
  EXPECT_TRUE(r.exhausted(76));     // then the operator is told
  for (double t = 67; t < 1000; t += 1) EXPECT_FALSE(r.judge(t, true));  // three tries, then no more
  EXPECT_TRUE(r.exhausted(1000));
  r.started();
  EXPECT_FALSE(r.exhausted(2000));  // a new instance (the writer's side restarted it): judged afresh
  EXPECT_FALSE(r.judge(2000, true));
  EXPECT_FALSE(r.judge(2100, true));
  EXPECT_TRUE(r.exhausted(2100));
  EXPECT_FALSE(r.judge(2101, false));  // every input: cured, the tries start again
  EXPECT_FALSE(r.exhausted(2200));
  EXPECT_EQ(r.repairs(), 0);
}

}  // namespace

namespace {

TEST(Launcher, SystemdUnitsPerPlacedProcessWithRealTimeForTheLoopAndATarget) {
  meridian::launcher::UnitPaths paths{"/opt/meridian/bin", "/etc/meridian/three.pbtxt", "/var/lib/meridian",
                                      "meridian", 7};
  const auto u = meridian::launcher::systemd_units(three_hosts(), "antenna", paths);
  ASSERT_EQ(u.size(), 4u);
  ASSERT_TRUE(u.count("meridian-three-antenna.target"));
  const std::string& servo = u.at("meridian-three-servo.service");
  EXPECT_NE(
      servo.find("ExecStart=/opt/meridian/bin/meridian-servo --station /etc/meridian/three.pbtxt --domain 7 "
                 "--host antenna --clock real --feed-forward on --realtime 80 --lock-memory\n"),
      std::string::npos)
      << servo;
  for (const char* line :
       {"Restart=on-failure\n", "LimitRTPRIO=80\n", "LimitMEMLOCK=infinity\n",
        "WantedBy=meridian-three-antenna.target\n", "PartOf=meridian-three-antenna.target\n",
        "StartLimitBurst=5\n", "StartLimitIntervalSec=60\n", "User=meridian\n",
        "After=network-online.target meridian-three-gateway.service\n"})
    EXPECT_NE(servo.find(line), std::string::npos) << line << servo;
  EXPECT_EQ(servo.find("CPUSchedulingPolicy"), std::string::npos) << "a unit never fails to start for it";
  EXPECT_EQ(u.at("meridian-three-sim.service").find("--realtime"), std::string::npos);
  EXPECT_EQ(u.at("meridian-three-sim.service").find("LimitRTPRIO"), std::string::npos);
  EXPECT_NE(u.at("meridian-three-gateway.service").find(" --realtime 70 --lock-memory\n"), std::string::npos);
  EXPECT_NE(u.at("meridian-three-antenna.target")
                .find("Wants=network-online.target meridian-three-sim.service meridian-three-gateway.service "
                      "meridian-three-servo.service\n"),
            std::string::npos)
      << u.at("meridian-three-antenna.target");
  EXPECT_THROW(meridian::launcher::systemd_units(three_hosts(), "nowhere", paths), std::runtime_error);

  // A placement that asks its own priority keeps it, and the unit's limit follows it.
  auto own = three_hosts();
  for (auto& pl : *own.mutable_placement())
    if (pl.process() == "meridian-gateway") pl.add_arg("--realtime"), pl.add_arg("60");
  const std::string gw =
      meridian::launcher::systemd_units(own, "antenna", paths).at("meridian-three-gateway.service");
  EXPECT_NE(gw.find("--host antenna --hardware-clock real --realtime 60\n"), std::string::npos) << gw;
  EXPECT_NE(gw.find("LimitRTPRIO=60\n"), std::string::npos) << gw;
}

}  // namespace

namespace {

meridian::config::Station with_servers() {
  auto s = three_hosts();
  auto* d = s.mutable_dds()->mutable_discovery();
  auto* a = d->add_server();
  a->set_host("ops");
  a->set_port(11811);
  auto* b = d->add_server();
  b->set_host("tools");
  b->set_port(11900);
  s.mutable_host(0)->add_interface("10.9.0.1");
  return s;
}

}  // namespace

TEST(Launcher, AHostWithADiscoveryServerStartsItFirst) {
  const auto s = with_servers();
  const auto ops = ml::plan_host(s, "ops", "f", 3);
  ASSERT_EQ(ops.size(), 3u);
  EXPECT_EQ(ops[0].process, "meridian-discovery");
  const std::vector<std::string> args = {"--station", "f", "--domain", "3", "--host", "ops"};
  EXPECT_EQ(ops[0].args, args);
  EXPECT_EQ(ml::plan_host(s, "tools", "f", 3).size(), 1u);
  EXPECT_EQ(ml::plan_host(s, "antenna", "f", 3)[0].process, "meridian-sim");
  meridian::launcher::UnitPaths paths{"/opt/meridian/bin", "/etc/three.pbtxt", "", "", 3};
  const auto u = meridian::launcher::systemd_units(s, "ops", paths);
  ASSERT_TRUE(u.count("meridian-three-discovery.service"));
  EXPECT_NE(u.at("meridian-three-monitor.service")
                .find("After=network-online.target meridian-three-predict.service"),
            std::string::npos);
  EXPECT_NE(u.at("meridian-three-predict.service")
                .find("After=network-online.target meridian-three-discovery.service"),
            std::string::npos);
}

// The generated per-host profile as Fast DDS reads it: a client lists both servers by their fixed
// prefixes and addresses; a server has its own prefix and listening locator and lists the other server;
// the allow-list limits the host's transport.
TEST(Launcher, TheGeneratedParticipantProfilesAreWhatFastDdsReads) {
  namespace fdds = eprosima::fastdds::dds;
  using eprosima::fastrtps::rtps::DiscoveryProtocol_t;
  const auto s = with_servers();
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  const auto client = meridian::config::host_participant_profile(s, "antenna", 3);
  const auto server = meridian::config::host_participant_profile(s, "tools", 3, 1);
  EXPECT_EQ(client.name, "meridian_participant@antenna");
  EXPECT_EQ(server.name, "meridian_discovery@tools");
  for (const auto* p : {&client, &server})
    ASSERT_EQ(factory->load_XML_profiles_string(p->xml.c_str(), p->xml.size()),
              eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        << p->xml;
  fdds::DomainParticipantQos c, v;
  ASSERT_EQ(factory->get_participant_qos_from_profile(client.name, c),
            eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  ASSERT_EQ(factory->get_participant_qos_from_profile(server.name, v),
            eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  const auto& cd = c.wire_protocol().builtin.discovery_config;
  EXPECT_EQ(cd.discoveryProtocol, DiscoveryProtocol_t::CLIENT);
  ASSERT_EQ(cd.m_DiscoveryServers.size(), 2u);
  std::vector<std::string> seen;
  for (const auto& rs : cd.m_DiscoveryServers) {
    std::ostringstream o;
    o << rs.guidPrefix << " " << *rs.metatrafficUnicastLocatorList.begin();
    seen.push_back(o.str());
  }
  EXPECT_NE(seen[0].find("4d.45.52.49.44.49.41.4e.00.03.00.00"), std::string::npos) << seen[0];
  EXPECT_NE(seen[0].find("[10.9.0.2]:11811"), std::string::npos) << seen[0];
  EXPECT_NE(seen[1].find("[10.9.0.3]:11900"), std::string::npos) << seen[1];
  const auto& vd = v.wire_protocol().builtin.discovery_config;
  EXPECT_EQ(vd.discoveryProtocol, DiscoveryProtocol_t::SERVER);
  ASSERT_EQ(vd.m_DiscoveryServers.size(), 1u);  // the other one
  std::ostringstream prefix, listen;
  prefix << v.wire_protocol().prefix;
  EXPECT_NE(prefix.str().find("4d.45.52.49.44.49.41.4e.00.03.00.01"), std::string::npos) << prefix.str();
  listen << *v.wire_protocol().builtin.metatrafficUnicastLocatorList.begin();
  EXPECT_NE(listen.str().find("[10.9.0.3]:11900"), std::string::npos) << listen.str();
  EXPECT_NE(client.xml.find("<interfaceWhiteList>"), std::string::npos);
  EXPECT_EQ(server.xml.find("<interfaceWhiteList>"), std::string::npos);  // tools lists none
  EXPECT_EQ(c.transport().user_transports.size(), 1u);
  EXPECT_FALSE(c.transport().use_builtin_transports);
}

// dds.discovery.peers: every participant announces itself to every host's address (port 0: Fast DDS's
// well-known ports of the domain), to as many participant ids there as the station file says; no servers.
TEST(Launcher, APeersProfileAnnouncesToEveryHostOfTheStationFile) {
  namespace fdds = eprosima::fastdds::dds;
  using eprosima::fastrtps::rtps::DiscoveryProtocol_t;
  auto s = three_hosts();
  s.mutable_dds()->mutable_discovery()->set_peers(true);
  s.mutable_dds()->mutable_discovery()->set_participants_per_host(12);
  const auto p = meridian::config::host_participant_profile(s, "ops", 4);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  ASSERT_EQ(factory->load_XML_profiles_string(p.xml.c_str(), p.xml.size()),
            eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      << p.xml;
  fdds::DomainParticipantQos q;
  ASSERT_EQ(factory->get_participant_qos_from_profile(p.name, q),
            eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(q.wire_protocol().builtin.discovery_config.discoveryProtocol, DiscoveryProtocol_t::SIMPLE);
  EXPECT_TRUE(q.wire_protocol().builtin.discovery_config.m_DiscoveryServers.empty());
  std::vector<std::string> peers;
  for (const auto& l : q.wire_protocol().builtin.initialPeersList) {
    std::ostringstream o;
    o << l;
    peers.push_back(o.str());
  }
  ASSERT_EQ(peers.size(), static_cast<std::size_t>(s.host_size())) << p.xml;
  for (int i = 0; i < s.host_size(); ++i)
    EXPECT_NE(peers[static_cast<std::size_t>(i)].find("[" + s.host(i).address() + "]"), std::string::npos)
        << peers[static_cast<std::size_t>(i)];
  EXPECT_NE(p.xml.find("<maxInitialPeersRange>12</maxInitialPeersRange>"), std::string::npos) << p.xml;
  EXPECT_TRUE(meridian::config::needs_host_profile(s));
}

namespace {

/// Two antennas, east and west, of one station: each its own sim, gateway and servo on its own host,
/// their monitors side by side on ops with the recorder of the whole station.
meridian::config::Station two_antennas() {
  return meridian::config::parse_station_text("pair", R"(
name: "pair"
site { latitude_deg: 39 longitude_deg: -76.8 height_m: 50 }
mount {
  type: XY
  axis { name: "x" min_deg: -85 max_deg: 85 max_rate_deg_s: 5 max_accel_deg_s2: 10 stow_deg: 0 }
  axis { name: "y" min_deg: -85 max_deg: 85 max_rate_deg_s: 5 max_accel_deg_s2: 10 stow_deg: 0 }
}
host { name: "east" address: "10.9.0.1" }
host { name: "west" address: "10.9.0.2" }
host { name: "ops" address: "10.9.0.3" }
antenna { name: "e" hardware { host: "10.9.0.1" } monitor { database: "e.db" } }
antenna { name: "w" hardware { host: "10.9.0.2" } monitor { database: "w.db" } }
placement { process: "meridian-servo" host: "east" antenna: "e" }
placement { process: "meridian-sim" host: "east" antenna: "e" }
placement { process: "meridian-servo" host: "west" antenna: "w" }
placement { process: "meridian-monitor" host: "ops" antenna: "w" }
placement { process: "meridian-monitor" host: "ops" antenna: "e" }
placement { process: "meridian-recorder" host: "ops" }
)");
}

}  // namespace

TEST(Launcher, AHostOfSeveralAntennasStartsEachAntennasProcessesWithItsName) {
  const auto ops = ml::plan_host(two_antennas(), "ops", "/etc/meridian/pair.pbtxt", 7);
  ASSERT_EQ(ops.size(), 3u);
  // Process by process in the station's order, and within one the antennas in the file's order.
  EXPECT_EQ(ops[0].name(), "meridian-monitor.e");
  EXPECT_EQ(ops[1].name(), "meridian-monitor.w");
  EXPECT_EQ(ops[2].name(), "meridian-recorder");
  const std::vector<std::string> monitor = {
      "--station", "/etc/meridian/pair.pbtxt", "--domain", "7", "--host", "ops", "--antenna", "w", "--clock",
      "real"};
  EXPECT_EQ(ops[1].args, monitor);
  EXPECT_EQ(std::find(ops[2].args.begin(), ops[2].args.end(), "--antenna"), ops[2].args.end())
      << "the recorder records the whole station";
  const auto east = ml::plan_host(two_antennas(), "east", "f", 0);
  ASSERT_EQ(east.size(), 2u);
  EXPECT_EQ(east[0].name(), "meridian-sim.e");

  meridian::launcher::UnitPaths paths{"/opt/meridian/bin", "/etc/meridian/pair.pbtxt", "", "", 7};
  const auto u = meridian::launcher::systemd_units(two_antennas(), "ops", paths);
  ASSERT_TRUE(u.count("meridian-pair-monitor-e.service"));
  ASSERT_TRUE(u.count("meridian-pair-monitor-w.service"));
  ASSERT_TRUE(u.count("meridian-pair-recorder.service"));
  EXPECT_NE(u.at("meridian-pair-monitor-w.service").find("meridian-monitor of antenna w on ops"),
            std::string::npos);
}
