// The report's figures, drawn by gnuplot's SVG terminal: one gnuplot run (a script and data
// files in a temporary folder) makes every figure; the SVG text is read back.
#pragma once

#include <string>
#include <vector>

#include "rubid/report/fit_summary.h"

namespace rubid {

struct PlotOptions {
  std::string gnuplot = "gnuplot";  // program: a path, or a name looked up on PATH
  int speed_width_px = 1000;        // pk-pk and residual figures (x and y side by side), px
  int speed_height_px = 480;        // px
  int orbit_px = 640;               // orbit figures are square, px
  int font_pt = 12;                 // text size, pt
  // The report's bifurcation diagram of the best law per clearance (bifurcation_plots.h): a
  // continuation over the measured range, ~2 s per clearance with a dead band.
  bool bifurcation = true;

  bool IsValid(std::string* why) const;
};

enum class PlotKind {
  kPkPk, kResiduals, kOrbit, kBode, kPolar, kCascade, kCentreline, kMotionMap, kBifurcation,
  kColourMap, kScatter  // grid_plots.h
};

// gnuplot's svg terminal, or pngcairo (raster, for pages that take no SVG).
enum class PlotFormat { kSvg, kPng };

struct PlotFile {
  PlotKind kind = PlotKind::kPkPk;
  std::string name;     // file name, e.g. "pkpk-1.svg"
  std::string title;    // one line, for the figure heading
  std::string caption;  // what is drawn, for the reader
  std::string svg;      // the SVG document as gnuplot wrote it (PNG bytes for PlotFormat::kPng)
};

// The full path of the gnuplot program, or an error saying how to install it
// (Debian: apt-get install gnuplot-nox).
bool FindGnuplot(const std::string& program, std::string* path, std::string* error);

// Figures for a fit result: per clearance (up and down sweeps together) pk-pk x and y against
// speed, measured (markers) against every law's fit (lines), and the residuals; per orbit
// speed, measured against fitted orbits. Fails when gnuplot is missing or fails (its message
// included); a result without curves gives no figures and no error.
bool MakePlots(const FitSummary& result, const PlotOptions& options, std::vector<PlotFile>* plots,
               std::string* error);

}  // namespace rubid
