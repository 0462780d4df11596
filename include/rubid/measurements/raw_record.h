// A raw gap-sensor record as acquired: time, two probe channels and a speed reference
// (a once-per-revolution keyphasor pulse train or a tachometer speed), in SI.
#pragma once

#include <string>
#include <vector>

namespace rubid {

// Which speed reference a record carries.
enum class SpeedReference {
  kKeyphasor,  // keyphasor_V: once-per-revolution pulse train, V
  kSpeedRpm,   // speed_rpm: shaft speed, rpm (no angle reference: 1X phase is relative)
};

// Raw channels are float: a gap-sensor reading has far fewer than 7 significant digits, and
// float halves the memory of a record of hundreds of MB. Time stays double (sub-ms over minutes).
struct RawRecord {
  std::string source;                   // where it came from (file name as given)
  SpeedReference reference = SpeedReference::kKeyphasor;
  std::vector<double> time_s;           // s, strictly increasing
  std::vector<float> x_m, y_m;          // probe readings along each probe's axis, m
  std::vector<float> keyphasor_V;       // V, when reference == kKeyphasor
  std::vector<float> speed_rpm;         // rpm, when reference == kSpeedRpm
  std::size_t size() const { return time_s.size(); }
};

}  // namespace rubid
