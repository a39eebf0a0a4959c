// The station file: loading, validation before anything moves, and unit conversion at the edge.
#pragma once
#include <string>
#include <vector>

#include "config.pb.h"
#include "control/shaper.hpp"

namespace meridian::config {

struct StationFile {
  meridian::config::Station station;
  std::string path;           // as given
  std::string profiles_path;  // QoS profile XML, resolved against the station file's folder
  std::string security_dir;   // security.dir resolved against the station file's folder ("": security off)
  std::string antenna;        // the antenna `station` is the view of (load_station's); "": the whole station
  std::string name;           // the station's own name (a view's `station.name()` is its antenna's)
};

/// Loads and validates a station file. Throws ConfigError "file:line:col: field: reason". Start-up only.
/// With `antenna`, `station` is that antenna's view (antenna_view; an unknown name throws ConfigError
/// naming the station's antennas).
StationFile load_station(const std::string& path, const std::string& antenna = "");

/// The names of the station's antennas: its `antenna` entries', or its own name when it has none.
std::vector<std::string> antenna_names(const Station& station);
/// The same names quoted and joined for a message: "'east', 'west'".
std::string quoted_antenna_names(const Station& station);

/// The station as the processes of antenna `name` see it: a station of one antenna named `name`, each
/// section the antenna's entry writes standing in for the station's (a field it sets replaces the
/// station's, a repeated field it sets the station's list whole), only its own placements. A station
/// without antenna entries is its own view under its own name. Throws std::runtime_error, naming the
/// antennas, for any other name.
Station antenna_view(const Station& station, const std::string& name);

/// True for a process that serves one antenna (all of kStationProcesses but the recorder, which records
/// the whole station): in a station of several antennas its placement names the antenna.
bool serves_one_antenna(const std::string& process);

/// Parses and validates station text without touching the file system (no profile check). Throws
/// ConfigError. For tools and fuzzers.
meridian::config::Station parse_station_text(const std::string& name, const std::string& text);

/// A number (integer or floating) field of the station schema: each has a range in idl/config.proto.
bool is_numeric_field(const google::protobuf::FieldDescriptor* field);
/// Why `v` cannot be the field's value (not finite, outside the range idl/config.proto declares), or "".
std::string range_violation(const google::protobuf::FieldDescriptor* field, double v);

/// The processes a station file may place on its hosts, in start order (the reverse is the stop order).
inline constexpr const char* kStationProcesses[] = {
    "meridian-sim",       "meridian-gateway", "meridian-servo",   "meridian-predict",  "meridian-pointing",
    "meridian-autotrack", "meridian-augment", "meridian-monitor", "meridian-recorder", "meridian-web"};

/// The host entry named `name`, or nullptr.
const Host* find_host(const Station& station, const std::string& name);

/// Software limits, rate and acceleration limits of axis 0 or 1, in radians.
meridian::control::AxisLimitsRad axis_limits_rad(const Station& station, int axis);

/// The receiver's half-power beamwidth (rad): 1.2 lambda / D, an edge-tapered circular aperture.
double beamwidth_rad(const Receiver& receiver);

/// Plant parameters of an axis: the axis's own entry, the single shared entry, or the defaults.
PlantAxis plant_axis(const Station& station, int axis);

constexpr double kDegToRad = 0.017453292519943295;
constexpr double kRadToDeg = 57.29577951308232;

}  // namespace meridian::config
