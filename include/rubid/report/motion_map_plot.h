// The motion map as a colour map of motion type (the paper's Fig. 7-9 read as a bifurcation
// picture): speed (or a swept parameter) across, the parameter up, the up sweep and the down sweep side by side, so
// that where they differ the rotor has two attractors (hysteresis).
#pragma once

#include <string>

#include "rubid/bifurcation/motion_map.h"
#include "rubid/report/plots.h"
#include "rubid/report/user_units.h"

namespace rubid {

// The colour class of a cell: 0 no contact, 1 period 1, 2 period 2, 3 period 3 or more,
// 4 quasi-periodic, 5 chaotic, 6 not settled, 7 failed.
int MotionColourClass(const MotionCell& cell);

// Draws the map (SVG, or PNG bytes for PlotFormat::kPng) into figure->svg; swept_unit and unit
// give the stepped axis (ignored for speed, drawn in rpm) and the parameter axis (UserUnitFor).
// Fails when gnuplot is missing or fails (its message included).
bool DrawMotionMap(const MotionMap& map, const UserUnit& swept_unit, const UserUnit& unit,
                   const std::string& title,
                   const PlotOptions& options, PlotFormat format, PlotFile* figure,
                   std::string* error);

}  // namespace rubid
