// The motion map as an HDF5 file: the grid's axes and, per direction, 2-D datasets
// [parameter value][speed] of the motion, its period, pk-pk and Lyapunov exponent.
#pragma once

#include <string>

#include "rubid/bifurcation/motion_map.h"

namespace rubid {

// Layout (format "rubid-motion-map" 1): the stepped axis /speed_rpm, or /<swept>_<SI unit> with
// attributes swept_unit and speed_rpm (the fixed speed); /<parameter>_<SI unit> (values, SI);
// attributes parameter, parameter_unit (SI), swept ("speed" or the parameter), law; groups /up and /down with motion
// (strings: MotionName), period_revs, pp_x_um, pp_y_um, lle_per_rev, message (strings, "" unless
// failed), each [values][speeds]. Written through a temporary and renamed (atomic_write.h);
// false with error naming the path on failure.
bool WriteMotionMapH5(const std::string& path, const MotionMap& map, const Model& model,
                      std::string* error);

}  // namespace rubid
