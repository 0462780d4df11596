// rubid simulate: one constant-speed run, written as a time series.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>

#include "cli_common.h"
#include "commands.h"
#include "rubid/simulate/simulate.h"

namespace rubid::cli {

void RegisterSimulate(CLI::App& app) {
  auto* cmd = app.add_subcommand("simulate", "Simulate the rotor at one constant speed from rest "
                                             "(or from the linear steady state) and write a time series");
  struct Opts {
    std::string law = "piecewise";
    std::vector<std::string> sets;
    double rpm = 1600;
    int revs = 100;
    int samples_per_rev = 256;
    std::string start = "rest";
    double rtol = 1e-10;
    std::string out;
  };
  auto o = std::make_shared<Opts>();
  cmd->add_option("--law", o->law, "Contact law: piecewise, rebound, hunt-crossley, kelvin-voigt")
      ->capture_default_str();
  cmd->add_option("--set", o->sets,
                  "Model parameter NAME=VALUE with units (d=0.1mm, e=36um, Kc=2000k, beta=30deg); "
                  "names: m c k e beta db d Rs Kc mu nu Kh hc_alpha Cc W W_angle")
      ->take_all();
  cmd->add_option("--rpm", o->rpm, "Rotor speed, rpm")->capture_default_str();
  cmd->add_option("--revs", o->revs, "Revolutions to simulate")->capture_default_str();
  cmd->add_option("--samples-per-rev", o->samples_per_rev, "Output samples per revolution")
      ->capture_default_str();
  cmd->add_option("--start", o->start, "Initial state: rest or linear (Jeffcott steady state)")
      ->capture_default_str();
  cmd->add_option("--rtol", o->rtol, "Integrator relative tolerance")->capture_default_str();
  cmd->add_option("-o,--output", o->out, "Output CSV (time_s,theta_rad,x_um,y_um,vx_m_s,vy_m_s)")
      ->required();
  cmd->callback([o]() {
    // Every setting is checked before the simulation starts, each with its own message.
    Model model = ModelFromArgs(o->law, o->sets);
    auto refuse = [](const std::string& why) { throw std::invalid_argument(why); };
    if (!(std::isfinite(o->rpm) && o->rpm > 0))
      refuse("--rpm " + Num(o->rpm) + ": must be a finite speed > 0 rpm");
    if (o->revs < 1) refuse("--revs " + std::to_string(o->revs) + ": must be >= 1");
    if (o->samples_per_rev < 4)
      refuse("--samples-per-rev " + std::to_string(o->samples_per_rev) + ": must be >= 4");
    constexpr long kMaxRows = 20000000;  // ~1.5 GB of CSV
    if (static_cast<long>(o->revs) * o->samples_per_rev > kMaxRows)
      refuse("--revs " + std::to_string(o->revs) + " x --samples-per-rev " +
             std::to_string(o->samples_per_rev) + ": more than " + std::to_string(kMaxRows) +
             " output rows");
    if (o->start != "rest" && o->start != "linear")
      refuse("--start must be rest or linear, not '" + o->start + "'");
    IntegratorOptions opt;
    opt.rtol = o->rtol;
    std::string why;
    if (!opt.IsValid(&why)) refuse("--rtol " + Num(o->rtol) + ": " + why);
    PrepareOutput(o->out);

    const SpeedProfile profile = SpeedProfile::Constant(o->rpm);
    Phase phase;
    if (o->start == "linear") phase.s = LinearSteadyState(model, profile.Omega(0), 0.0);
    phase.mode = ConsistentMode(model, profile, 0.0, phase.s);
    const double period = 60.0 / o->rpm;
    std::vector<double> times;
    for (long i = 0; i <= static_cast<long>(o->revs) * o->samples_per_rev; ++i) {
      times.push_back(i * period / o->samples_per_rev);
    }
    std::vector<SampleT<double>> samples;
    SimulationStats stats;
    const SimulationStatus st =
        Advance(model, profile, opt, &phase, o->revs * period, times, &samples, &stats);
    if (!st.ok) throw std::runtime_error(st.message);
    AtomicWrite(o->out, [&](std::ostream& os) {
      os << "time_s,theta_rad,x_um,y_um,vx_m_s,vy_m_s\n";
      os.precision(12);
      for (const auto& s : samples) {
        os << s.t << ',' << s.theta << ',' << s.x * 1e6 << ',' << s.y * 1e6 << ',' << s.vx << ','
           << s.vy << '\n';
      }
    });
    std::cerr << "rubid simulate: " << samples.size() << " samples, " << stats.steps << " steps, "
              << stats.events << " events -> " << o->out << "\n";
  });
}

}  // namespace rubid::cli
