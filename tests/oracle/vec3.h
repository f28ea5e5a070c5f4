#pragma once
// Double-precision 3-vector arithmetic for the oracles the tests write out
// (camera, shading): independent of the float math in kernels/shared.
#include <cmath>
#include <sstream>
#include <string>

#include "host/scene/scene.h"

namespace fracvol::oracle {

inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 mul(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double dot3(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline double norm3(const Vec3& a) { return std::sqrt(dot3(a, a)); }
inline Vec3 unit(const Vec3& a) { return mul(a, 1.0 / norm3(a)); }
inline Vec3 cross3(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
// "(x, y, z)", for failure messages.
inline std::string str(const Vec3& a) {
    std::ostringstream o;
    o << "(" << a[0] << ", " << a[1] << ", " << a[2] << ")";
    return o.str();
}

}  // namespace fracvol::oracle
