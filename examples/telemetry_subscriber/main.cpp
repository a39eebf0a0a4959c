// telemetry_subscriber: reads a Meridian station's servo status and encoder frames and prints them.
//
// What an outside reader needs (docs/telemetry.md): the station's DDS domain, the QoS profiles file, a
// reader profile named after the topic's class (telemetry: best-effort; control: reliable), the topic
// name and type from the catalogue, and the time scale (tai_ns is TAI, ns since 1970).
//
//   telemetry_subscriber [--domain N] [--count N] [--antenna NAME] [--profiles FILE] [--timeout S]
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "dds/catalogue.hpp"  // topic names, types and classes: meridian::dds::topic::ServoStatus, ...

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;
namespace topic = meridian::dds::topic;

namespace {

// TAI - UTC has been 37 s since 2017-01-01; a tool that spans a leap second takes it from a table
// (Meridian's libs/time uses ERFA's).
constexpr long long kTaiMinusUtcNs = 37'000'000'000LL;

std::string utc_of(long long tai_ns) {
  const long long utc_ns = tai_ns - kTaiMinusUtcNs;
  const std::time_t s = static_cast<std::time_t>(utc_ns / 1'000'000'000LL);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[40];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  char out[64];
  std::snprintf(out, sizeof out, "%s.%03lldZ", buf, (utc_ns / 1'000'000LL) % 1000);
  return out;
}

// A reader on the topic of catalogue tag T with the reader profile of its QoS class.
template <class T>
fdds::DataReader* reader_of(fdds::DomainParticipant* p, fdds::Subscriber* sub) {
  fdds::TypeSupport type(new typename T::PubSub());
  type.register_type(p);
  fdds::Topic* t = p->create_topic(T::name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  const char* profile = meridian::dds::qos_name(T::qos);  // "telemetry", "control", ...
  fdds::DataReader* r = t ? sub->create_datareader_with_profile(t, profile) : nullptr;
  if (!r) {
    std::fprintf(stderr, "telemetry_subscriber: cannot read %s with profile %s\n", T::name, profile);
    std::exit(1);
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  int domain = 0, count = 10;
  double timeout_s = 30;
  std::string antenna, profiles = MERIDIAN_PROFILES;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "telemetry_subscriber: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--domain")
      domain = std::atoi(value().c_str());
    else if (a == "--count")
      count = std::atoi(value().c_str());
    else if (a == "--antenna")
      antenna = value();
    else if (a == "--profiles")
      profiles = value();
    else if (a == "--timeout")
      timeout_s = std::atof(value().c_str());
    else {
      std::fprintf(stderr,
                   "usage: telemetry_subscriber [--domain N] [--count N] [--antenna NAME] [--profiles FILE] "
                   "[--timeout S]\n");
      return 2;
    }
  }
  if (domain < 0 || domain > 232 || count < 1) {
    std::fprintf(stderr, "telemetry_subscriber: --domain must be 0..232 and --count at least 1\n");
    return 2;
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(profiles) != ReturnCode_t::RETCODE_OK) {
    std::fprintf(stderr, "telemetry_subscriber: cannot load the QoS profiles %s\n", profiles.c_str());
    return 1;
  }
  fdds::DomainParticipantQos pqos;
  factory->get_participant_qos_from_profile("meridian_participant", pqos);
  pqos.name("telemetry_subscriber");
  fdds::DomainParticipant* p = factory->create_participant(domain, pqos);
  if (!p) return 1;
  fdds::Subscriber* sub = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  fdds::DataReader* status = reader_of<topic::ServoStatus>(p, sub);
  fdds::DataReader* encoder = reader_of<topic::Encoder>(p, sub);

  int n_status = 0, n_encoder = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while ((n_status < count || n_encoder < count) && std::chrono::steady_clock::now() < end) {
    fdds::SampleInfo info;
    meridian::msg::ServoStatus s;
    while (n_status < count && status->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || (!antenna.empty() && s.antenna() != antenna)) continue;
      ++n_status;
      std::printf(
          "%s status %s tick %llu mode %d axis1 %.6f deg error %.4f mrad axis2 %.6f deg error %.4f mrad\n",
          utc_of(s.tai_ns()).c_str(), s.antenna().c_str(), static_cast<unsigned long long>(s.tick()),
          static_cast<int>(s.mode()), s.axis()[0].angle_rad() * 180 / M_PI, s.axis()[0].error_rad() * 1e3,
          s.axis()[1].angle_rad() * 180 / M_PI, s.axis()[1].error_rad() * 1e3);
    }
    meridian::msg::Encoder e;
    while (n_encoder < count && encoder->take_next_sample(&e, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || (!antenna.empty() && e.antenna() != antenna)) continue;
      ++n_encoder;
      std::printf("%s encoder %s tick %llu axis1 %.6f deg axis2 %.6f deg\n", utc_of(e.tai_ns()).c_str(),
                  e.antenna().c_str(), static_cast<unsigned long long>(e.tick()),
                  e.axis()[0].angle_rad() * 180 / M_PI, e.axis()[1].angle_rad() * 180 / M_PI);
    }
    std::fflush(stdout);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  p->delete_contained_entities();
  factory->delete_participant(p);
  if (n_status < count || n_encoder < count) {
    std::fprintf(stderr,
                 "telemetry_subscriber: %d servo status and %d encoder samples in %.0f s (wanted %d each)\n",
                 n_status, n_encoder, timeout_s, count);
    return 1;
  }
  return 0;
}
