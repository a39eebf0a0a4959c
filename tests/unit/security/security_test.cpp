// The security directory: grants from the topic catalogue, the documents and certificates as the plugins
// check them, the refusals a process gives for bad credentials, and Fast DDS's access control holding a
// participant to its grant.
#include "security/security.hpp"

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "dds/catalogue.hpp"
#include "dds/participant.hpp"
#include "launch/lease.hpp"

namespace {

namespace fs = std::filesystem;
namespace ms = meridian::security;
namespace md = meridian::dds;
using ::testing::HasSubstr;

bool has(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A fresh security directory for station "unit", every domain.
struct Dir {
  fs::path path;
  explicit Dir(const std::string& name, ms::InitOptions o = {}) {
    path = fs::temp_directory_path() / ("meridian-sec-" + name + "-" + std::to_string(getpid()));
    fs::remove_all(path);
    if (o.station.empty()) o.station = "unit";
    if (o.domains.max == 0) o.domains = {0, md::kMaxDomain};
    ms::init(path, o);
  }
  ~Dir() { fs::remove_all(path); }
};

std::string refusal(const fs::path& dir, const std::string& id) {
  try {
    ms::check_identity(dir, id);
  } catch (const ms::SecurityError& e) {
    return e.what();
  }
  return "";
}

TEST(Grants, EachProcessPublishesExactlyWhatTheCatalogueSaysItWrites) {
  for (const auto& p : md::processes()) {
    if (p.id == md::Process::kCtl) continue;
    const auto g = ms::grant_of(p.binary);
    const md::ProcessSet bit = md::ProcessSet{1} << static_cast<unsigned>(p.id);
    for (const auto& t : md::topics()) {
      // The console's commands go out as the operator (its own identity publishes its status only).
      const bool console_command = p.id == md::Process::kWeb && t.qos == md::QosClass::kCommand;
      EXPECT_EQ(has(g.publish, t.name), (t.writers & bit) != 0 && !console_command)
          << p.binary << " " << t.name;
      if (p.id == md::Process::kScenario || p.id == md::Process::kRecorder || p.id == md::Process::kWeb) {
        EXPECT_TRUE(has(g.subscribe, t.name)) << p.binary << " records " << t.name;
      } else {
        EXPECT_EQ(has(g.subscribe, t.name), (t.readers & bit) != 0) << p.binary << " " << t.name;
      }
    }
  }
  EXPECT_TRUE(has(ms::grant_of("meridian-servo").publish, "meridian/hw/drive"));
  EXPECT_FALSE(has(ms::grant_of("meridian-web").publish, "meridian/servo/mode"));
  EXPECT_TRUE(has(ms::grant_of("meridian-web").publish, "meridian/system/state"));
  EXPECT_FALSE(has(ms::grant_of("meridian-pointing").publish, "meridian/hw/drive"));
  EXPECT_THROW(ms::grant_of("meridianctl"), ms::SecurityError);
  EXPECT_THROW(ms::grant_of("intruder"), ms::SecurityError);
}

TEST(Grants, TheOperatorCommandsButNeverTheHardwareAndTheObserverOnlyReadsTelemetryAndState) {
  const auto op = ms::grant_of(ms::kOperator);
  for (const char* t : {"meridian/servo/mode", "meridian/pointing/request", "meridian/predict/request",
                        "meridian/autotrack/request", "meridian/monitor/request"})
    EXPECT_TRUE(has(op.publish, t)) << t;
  for (const auto& t : op.publish) EXPECT_NE(t.rfind("meridian/hw/", 0), 0u) << t;
  EXPECT_EQ(op.subscribe.size(), md::topics().size());
  const auto ob = ms::grant_of(ms::kObserver);
  EXPECT_TRUE(ob.publish.empty());
  EXPECT_TRUE(has(ob.subscribe, "meridian/servo/status"));
  for (const auto& name : ob.subscribe) {
    const auto* t = md::find_topic(name);
    ASSERT_NE(t, nullptr);
    EXPECT_TRUE(t->qos == md::QosClass::kTelemetry || t->qos == md::QosClass::kState) << name;
  }
}

TEST(Grants, AnAntennasProcessIsGrantedItsOwnTopicsInItsAntennasPartitionOnly) {
  const auto east = ms::grant_of("meridian-servo.east"), any = ms::grant_of("meridian-servo");
  EXPECT_EQ(east.publish, any.publish);
  EXPECT_EQ(east.subscribe, any.subscribe);
  EXPECT_EQ(east.publish_partitions, (std::vector<std::string>{"east", ""}));
  EXPECT_EQ(east.subscribe_partitions, std::vector<std::string>{"east"});
  EXPECT_EQ(any.publish_partitions, std::vector<std::string>{"*"});
  EXPECT_EQ(ms::grant_of("meridian-web.st-2.b").subscribe_partitions, std::vector<std::string>{"st-2.b"});
  // Station-wide processes and people have no identity per antenna; a name that is not an antenna's
  // (a partition pattern, a path) is refused.
  for (const char* bad : {"meridian-recorder.east", "meridian-launcher.east", "meridian-discovery.east",
                          "meridian-scenario.east", "operator.east", "observer.east", "meridianctl.east",
                          "meridian-servo.", "meridian-servo.*", "meridian-servo.e/../x", "nobody.east"})
    EXPECT_THROW(ms::grant_of(bad), ms::SecurityError) << bad;
  EXPECT_EQ(ms::identity_of_name("meridian-servo@ops", "east"), "meridian-servo.east");
  EXPECT_EQ(ms::identity_of_name("meridian-recorder@ops", "east"), "meridian-recorder");
  EXPECT_EQ(ms::identity_of_name("meridian-servo@ops"), "meridian-servo");
  // A station of several: every process that serves one antenna once per antenna and never station-wide.
  const auto ids = ms::identities({"east", "west"});
  EXPECT_TRUE(has(ids, "meridian-gateway.west"));
  EXPECT_TRUE(has(ids, "meridian-web.east"));
  EXPECT_TRUE(has(ids, "meridian-recorder"));
  EXPECT_TRUE(has(ids, ms::kOperator));
  EXPECT_FALSE(has(ids, "meridian-servo"));
  EXPECT_FALSE(has(ids, "meridian-recorder.east"));
}

TEST(Documents, GovernanceRefusesStrangersAndProtectsEveryTopicOfTheCatalogue) {
  const std::string g = ms::governance_xml({20, 20});
  EXPECT_THAT(g, HasSubstr("<allow_unauthenticated_participants>false<"));
  EXPECT_THAT(g, HasSubstr("<domains><id>20</id></domains>"));
  for (const auto& t : md::topics())
    EXPECT_THAT(g, HasSubstr(std::string("<topic_expression>") + t.name + "<")) << t.name;
  std::size_t encrypted = 0;
  for (auto at = g.find("<data_protection_kind>ENCRYPT<"); at != std::string::npos;
       at = g.find("<data_protection_kind>ENCRYPT<", at + 1))
    ++encrypted;
  EXPECT_EQ(encrypted, md::topics().size());
}

TEST(Directory, EveryIdentityChecksAndItsPermissionsNameItsCertificate) {
  Dir d("ok");
  for (const auto& id : ms::identities()) EXPECT_EQ(refusal(d.path, id), "") << id;
  const ms::Layout l(d.path);
  EXPECT_THAT(read(l.permissions_text("meridian-servo")), HasSubstr("<topic>meridian/hw/drive</topic>"));
  EXPECT_THAT(read(l.permissions_text("meridian-servo")),
              HasSubstr(ms::subject_of("meridian-servo", "unit")));
  EXPECT_EQ(fs::status(l.key("meridian-servo")).permissions() & fs::perms::others_read, fs::perms::none);
  EXPECT_THROW(ms::init(d.path, {"unit", {0, 0}, 365, {}}), ms::SecurityError);  // never over an existing one
}

TEST(Directory, AStationOfSeveralAntennasHasEachAntennasIdentitiesAndGainsANewAntennasByRotation) {
  ms::InitOptions o;
  o.antennas = {"east", "west"};
  Dir d("antennas", o);
  const ms::Layout l(d.path);
  for (const auto& id : ms::identities(o.antennas)) EXPECT_EQ(refusal(d.path, id), "") << id;
  EXPECT_FALSE(fs::exists(l.cert("meridian-servo")));
  const std::string perms = read(l.permissions_text("meridian-servo.west"));
  EXPECT_THAT(perms, HasSubstr("<partition>west</partition>"));
  EXPECT_THAT(perms, HasSubstr("<partition></partition>"));
  EXPECT_EQ(perms.find("<partition>*</partition>"), std::string::npos);
  EXPECT_THAT(read(l.permissions_text("meridian-recorder")), HasSubstr("<partition>*</partition>"));
  EXPECT_EQ(ms::read_manifest(d.path).antennas, o.antennas);
  // An antenna added to the station file later: its identities from rotate, under the same CAs, and the
  // manifest then lists it, so that a rotation of all renews it too.
  EXPECT_THAT(refusal(d.path, "meridian-servo.north"), HasSubstr("missing"));
  ms::rotate(d.path, 30, {"meridian-servo.north"});
  EXPECT_EQ(refusal(d.path, "meridian-servo.north"), "");
  EXPECT_EQ(ms::read_manifest(d.path).antennas, (std::vector<std::string>{"east", "west", "north"}));
  EXPECT_TRUE(has(ms::rotate(d.path, 30), "meridian-gateway.north"));
  EXPECT_EQ(refusal(d.path, "meridian-gateway.north"), "");
}

TEST(Directory, AnAlteredPermissionsDocumentIsRefusedAsSuch) {
  Dir d("altered");
  const ms::Layout l(d.path);
  // Give the pointing service the drive inside its signed document.
  std::string p7 = read(l.permissions("meridian-pointing"));
  const std::string from = "<topic>meridian/pointing/command</topic>";
  ASSERT_NE(p7.find(from), std::string::npos);
  p7.replace(p7.find(from), from.size(), "<topic>meridian/hw/drive</topic>");
  std::ofstream(l.permissions("meridian-pointing")) << p7;
  EXPECT_THAT(refusal(d.path, "meridian-pointing"), HasSubstr("signature does not verify"));
  EXPECT_THAT(refusal(d.path, "meridian-pointing"), HasSubstr("permissions.p7s"));
  EXPECT_EQ(refusal(d.path, "meridian-servo"), "");
}

TEST(Directory, ACertificateOfAnotherCaAnExpiredOneAndAStrangeKeyAreRefusedSayingWhich) {
  Dir d("mine");
  Dir other("theirs");
  const ms::Layout l(d.path), o(other.path);
  fs::copy_file(o.cert("meridian-servo"), l.cert("meridian-servo"), fs::copy_options::overwrite_existing);
  fs::copy_file(o.key("meridian-servo"), l.key("meridian-servo"), fs::copy_options::overwrite_existing);
  EXPECT_THAT(refusal(d.path, "meridian-servo"), HasSubstr("not issued by this station's identity CA"));

  const std::time_t now = std::time(nullptr);
  ms::issue_identity(d.path, "meridian-gateway", now - 10 * 86400, now - 86400);
  EXPECT_THAT(refusal(d.path, "meridian-gateway"), HasSubstr("expired"));

  fs::copy_file(l.key("meridian-sim"), l.key("meridian-monitor"), fs::copy_options::overwrite_existing);
  EXPECT_THAT(refusal(d.path, "meridian-monitor"), HasSubstr("is not the key of its certificate"));

  fs::remove(l.cert("operator"));
  EXPECT_THAT(refusal(d.path, "operator"), HasSubstr("missing"));
}

TEST(Directory, RotationRenewsAnExpiredIdentityUnderTheSameCas) {
  Dir d("rotate");
  const ms::Layout l(d.path);
  const std::string ca = read(l.identity_ca());
  const std::time_t now = std::time(nullptr);
  ms::issue_identity(d.path, "meridian-servo", now - 10 * 86400, now - 86400);
  ASSERT_THAT(refusal(d.path, "meridian-servo"), HasSubstr("expired"));
  EXPECT_EQ(ms::rotate(d.path, 30, {"meridian-servo"}), std::vector<std::string>{"meridian-servo"});
  EXPECT_EQ(refusal(d.path, "meridian-servo"), "");
  EXPECT_NEAR(static_cast<double>(ms::certificate_not_after(l.cert("meridian-servo")) - now), 30 * 86400.0,
              120);
  EXPECT_EQ(read(l.identity_ca()), ca);
  EXPECT_THROW(ms::rotate(d.path, 30, {"nobody"}), ms::SecurityError);
}

TEST(Directory, ARevokedCertificateIsRefusedSayingSoUntilTheIdentityIsIssuedAnew) {
  Dir d("revoke");
  const ms::Layout l(d.path);
  EXPECT_TRUE(ms::revocations(d.path).empty());
  auto has_crl = [&](const std::string& id) {
    for (const auto& [k, v] : ms::participant_properties(d.path, id))
      if (k == "dds.sec.auth.builtin.PKI-DH.identity_crl") return v == "file://" + l.crl().string();
    return false;
  };
  EXPECT_FALSE(has_crl("meridian-servo"));
  const auto done = ms::revoke(d.path, {ms::kObserver});
  ASSERT_EQ(done.size(), 1u);
  EXPECT_THAT(refusal(d.path, ms::kObserver), HasSubstr("was revoked on"));
  EXPECT_THAT(refusal(d.path, ms::kObserver), HasSubstr("serial " + done[0].serial));
  EXPECT_THAT(refusal(d.path, ms::kObserver), HasSubstr("rotate --only observer"));
  EXPECT_EQ(refusal(d.path, ms::kOperator), "");
  EXPECT_TRUE(has_crl("meridian-servo"));  // every participant checks its peers against the list
  // Revoked once: a second revoke lists nothing new; an unknown identity changes nothing.
  EXPECT_TRUE(ms::revoke(d.path, {ms::kObserver}).empty());
  EXPECT_THROW(ms::revoke(d.path, {"nobody"}), ms::SecurityError);
  EXPECT_THROW(ms::revoke(d.path, {}), ms::SecurityError);
  const auto listed = ms::revocations(d.path);
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0].serial, done[0].serial);
  // Issued anew: a new certificate, not on the list.
  ms::rotate(d.path, 30, {ms::kObserver});
  EXPECT_EQ(refusal(d.path, ms::kObserver), "");
  ms::revoke(d.path, {"meridian-gateway"});
  EXPECT_EQ(ms::revocations(d.path).size(), 2u);
  EXPECT_THAT(refusal(d.path, "meridian-gateway"), HasSubstr("was revoked"));
  // Another station's list, or one altered, is refused as such by every identity.
  Dir other("revoke-other");
  ms::revoke(other.path, {ms::kOperator});
  fs::copy_file(ms::Layout(other.path).crl(), l.crl(), fs::copy_options::overwrite_existing);
  EXPECT_THAT(refusal(d.path, "meridian-servo"),
              HasSubstr("does not verify against this station's identity CA"));
  EXPECT_THROW(ms::revocations(d.path), ms::SecurityError);
  // Nor does a revoke add to it: it says how to start a new list.
  try {
    ms::revoke(d.path, {ms::kOperator});
    ADD_FAILURE() << "revoked onto another station's list";
  } catch (const ms::SecurityError& e) {
    EXPECT_THAT(e.what(), HasSubstr("does not verify against this station's identity CA"));
    EXPECT_THAT(e.what(), HasSubstr("move it away to start a new one"));
  }
}

/// Fast DDS itself holds a participant to its grant: a writer outside it cannot be created.
class AccessControl : public ::testing::Test {
 protected:
  static std::unique_ptr<md::Participant> as(const Dir& d, const std::string& id, std::uint32_t domain) {
    return std::make_unique<md::Participant>(
        std::string(MERIDIAN_SOURCE_DIR) + "/deploy/profiles/meridian.xml", domain, id, "", "",
        ms::participant_properties(d.path, id));
  }
};

TEST_F(AccessControl, AWriterOutsideTheGrantIsRefusedByFastDds) {
  Dir d("fastdds");
  const auto lease = meridian::launch::DomainLease::acquire();
  {
    auto servo = as(d, "meridian-servo", lease.domain());
    EXPECT_TRUE(servo->secure());
    EXPECT_NE(servo->writer<md::topic::Drive>().raw(), nullptr);
  }
  {
    auto pointing = as(d, "meridian-pointing", lease.domain());
    EXPECT_NE(pointing->writer<md::topic::PointingCommand>().raw(), nullptr);
    EXPECT_THROW(pointing->writer<md::topic::Drive>(), md::DdsError);
  }
  {
    auto op = as(d, ms::kOperator, lease.domain());
    EXPECT_NE(op->writer<md::topic::ServoMode>().raw(), nullptr);
    EXPECT_THROW(op->writer<md::topic::Drive>(), md::DdsError);
    EXPECT_THROW(op->writer<md::topic::BurstRequest>(), md::DdsError);
  }
  {
    auto ob = as(d, ms::kObserver, lease.domain());
    EXPECT_NE(ob->reader<md::topic::ServoStatus>().raw(), nullptr);
    EXPECT_THROW(ob->writer<md::topic::ServoMode>(), md::DdsError);
    EXPECT_THROW(ob->writer<md::topic::PointingRequest>(), md::DdsError);
    EXPECT_THROW(ob->reader<md::topic::Encoder>(), md::DdsError);
  }
}

TEST_F(AccessControl, AnAntennasProcessCanNeitherWriteNorReadInAnotherAntennasPartition) {
  ms::InitOptions o;
  o.antennas = {"east", "west"};
  Dir d("fastdds-antennas", o);
  const auto lease = meridian::launch::DomainLease::acquire();
  const auto in = [&](const std::string& id, const std::string& antenna) {
    return std::make_unique<md::Participant>(
        std::string(MERIDIAN_SOURCE_DIR) + "/deploy/profiles/meridian.xml", lease.domain(), id, "", "",
        ms::participant_properties(d.path, id), nullptr, antenna);
  };
  {
    auto own = in("meridian-servo.west", "west");
    EXPECT_NE(own->writer<md::topic::Drive>().raw(), nullptr);
    EXPECT_NE(own->reader<md::topic::Encoder>().raw(), nullptr);
  }
  {
    // West's servo in east's partition: it may not drive east's antenna nor read east's encoder.
    auto other = in("meridian-servo.west", "east");
    EXPECT_THROW(other->writer<md::topic::Drive>(), md::DdsError);
    EXPECT_THROW(other->reader<md::topic::Encoder>(), md::DdsError);
  }
  {
    // Nor station-wide, where its writer would reach every antenna.
    auto wide = in("meridian-servo.west", "");
    EXPECT_THROW(wide->writer<md::topic::Drive>(), md::DdsError);
  }
  {
    // The operator commands any antenna.
    auto op = in(ms::kOperator, "east");
    EXPECT_NE(op->writer<md::topic::ServoMode>().raw(), nullptr);
  }
}

}  // namespace
