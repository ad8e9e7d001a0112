// Number formatting for the planner's messages to people (private to lcdr_planning).
#pragma once

#include <sstream>
#include <string>

#include <Eigen/Core>

namespace lcdr::planning::detail {

/// Up to 6 significant digits, like %g ("0.5", "-0.4", "1999", "nan", "inf").
inline std::string num(double value) {
  std::ostringstream os;
  os << value;
  return os.str();
}

/// "(x, y, z)" with num() for each component.
inline std::string vec(const Eigen::Vector3d& v) {
  return "(" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + ")";
}

/// A time with millisecond resolution, "1.234".
inline std::string seconds(double t_s) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(3);
  os << t_s;
  return os.str();
}

}  // namespace lcdr::planning::detail
