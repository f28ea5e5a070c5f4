// Camera paths: reading and checking a path file, interpolating it, and the zoom shortcut.
#include "host/lod/camera_path.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <system_error>

#include "host/common/error.h"
#include "host/scene/json_reader.h"
#include "host/scene/json_syntax.h"

namespace fracvol::lod {
namespace {

using scene_io::formatNumber;
using scene_io::indexPath;
using scene_io::Node;
using scene_io::quoteInput;
using scene_io::Reader;

constexpr std::size_t kMaxPathFileBytes = 64u << 20;
constexpr double kParallelTolerance = 1e-6;   // |sin| of the angle between up and view (the scene's)
constexpr double kAntipodalTolerance = 1e-6;  // |a + b| of two unit vectors too opposed to slerp
// The eye closer to its target than this part of the coordinates' magnitude: double rounds the
// view direction by more than 2e-16 / 1e-13, 0.2%.
constexpr double kMinRelativeDistance = 1e-13;
constexpr double kMinDistance = 1e-280;  // far above double's subnormals

Vec3 operator-(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 operator+(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3 operator*(double s, const Vec3& a) { return {s * a[0], s * a[1], s * a[2]}; }
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double maxAbs(const Vec3& a) { return std::max({std::fabs(a[0]), std::fabs(a[1]), std::fabs(a[2])}); }
// Lengths and directions scaled by the largest component first: nothing squares into underflow
// or overflow, however small (deep zooms) or large the vector.
double length(const Vec3& a) {
    const double m = maxAbs(a);
    if (!(m > 0)) return m;
    const Vec3 b = (1 / m) * a;
    return m * std::sqrt(dot(b, b));
}
Vec3 unit(const Vec3& a) {
    const double m = maxAbs(a);
    if (!(m > 0)) return {0, 0, 0};
    const Vec3 b = {a[0] / m, a[1] / m, a[2] / m};
    return (1 / std::sqrt(dot(b, b))) * b;
}
double angleBetween(const Vec3& a, const Vec3& b) { return 2 * std::atan2(length(a - b), length(a + b)); }

// Unit a towards unit b by the fraction s of the angle between them. In this form (a and the
// unit c orthogonal to it in the plane of b) the rounding of c matters only in proportion to the
// angle turned, so tiny angles stay accurate.
Vec3 slerp(const Vec3& a, const Vec3& b, double s) {
    const Vec3 c = unit(b - dot(a, b) * a);
    if (maxAbs(c) == 0) return a;
    const double phi = s * angleBetween(a, b);
    return unit(std::cos(phi) * a + std::sin(phi) * c);
}
// v turned by the rotation that takes unit a to unit b about their common normal (Rodrigues).
Vec3 turnedLike(const Vec3& v, const Vec3& a, const Vec3& b) {
    const Vec3 k = unit(cross(a, b));
    if (maxAbs(k) == 0) return v;
    const double phi = angleBetween(a, b);
    return std::cos(phi) * v + std::sin(phi) * cross(k, v) + (dot(k, v) * (1 - std::cos(phi))) * k;
}
// Geometric interpolation of positive values; exact where they agree.
double geometric(double a, double b, double s) {
    return a == b ? a : std::exp((1 - s) * std::log(a) + s * std::log(b));
}
double fovBetween(double a_deg, double b_deg, double s) {
    if (a_deg == b_deg) return a_deg;
    const double k = std::numbers::pi / 360;  // degrees to half-angle radians
    return std::atan(geometric(std::tan(a_deg * k), std::tan(b_deg * k), s)) / k;
}

std::string readPathFile(const std::filesystem::path& file, const std::string& name) {
    if (std::error_code ec; std::filesystem::is_directory(file, ec))
        throw InputError(name + ": cannot read camera path file: it is a directory");
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(name + ": cannot open camera path file: " + std::generic_category().message(errno));
    std::string text;
    char buffer[65536];
    while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
        text.append(buffer, static_cast<std::size_t>(in.gcount()));
        if (text.size() > kMaxPathFileBytes) throw InputError(name + ": not a camera path file: longer than 64 MiB");
    }
    if (in.bad()) throw InputError(name + ": cannot read camera path file");
    return text;
}

// The rules of the scene's camera (host/scene/scene_reader.cpp), for one key with all its values.
void checkKey(const Reader& r, const std::string& key, const CameraSettings& c) {
    const Vec3 view = c.target - c.eye;
    const double distance = length(view);
    if (!(distance > 0)) r.fail(key + ".eye", "must differ from target");
    const double magnitude = std::max(maxAbs(c.eye), maxAbs(c.target));
    if (distance < kMinRelativeDistance * magnitude || distance < kMinDistance) {
        r.fail(key + ".eye", "is " + formatNumber(distance) + " from target at coordinates of magnitude " +
                                 formatNumber(magnitude) + ": too close for double precision to resolve the view");
    }
    if (!(maxAbs(c.up) > 0)) r.fail(key + ".up", "must not be the zero vector");
    if (length(cross(unit(c.up), unit(view))) <= kParallelTolerance)
        r.fail(key + ".up", "must not be parallel to the view direction (target - eye)");
}

// Two keys whose view or up turn by 180 degrees: slerp would pick an arbitrary way round.
void checkTurn(const Reader& r, const std::string& key, const CameraSettings& a, const CameraSettings& b) {
    if (length(unit(a.eye - a.target) + unit(b.eye - b.target)) <= kAntipodalTolerance)
        r.fail(key + ".eye",
               "the view turns by 180 degrees from the previous key, which way round is undefined: "
               "add a key between");
    if (length(unit(a.up) + unit(b.up)) <= kAntipodalTolerance)
        r.fail(key + ".up",
               "turns by 180 degrees from the previous key's up, which way round is undefined: "
               "add a key between");
}

// Where an evenly spread key i of k lies in n frames: round(i (n-1) / (k-1)), halves up.
int evenFrame(std::size_t i, std::size_t k, int n) {
    if (k <= 1) return 0;
    const long long num = 2 * static_cast<long long>(i) * (n - 1) + static_cast<long long>(k - 1);
    return static_cast<int>(num / (2 * static_cast<long long>(k - 1)));
}

CameraSettings between(const CameraSettings& a, const CameraSettings& b, double s) {
    CameraSettings c = a;
    for (std::size_t i = 0; i < 3; ++i) c.target[i] = a.target[i] + s * (b.target[i] - a.target[i]);
    const Vec3 oa = a.eye - a.target, ob = b.eye - b.target;
    const Vec3 ua = unit(oa), ub = unit(ob);
    const Vec3 dir = slerp(ua, ub, s);
    c.eye = c.target + geometric(length(oa), length(ob), s) * dir;
    const Vec3 w = slerp(unit(a.up), unit(b.up), s);
    Vec3 up = w - dot(w, dir) * dir;
    if (length(up) <= kParallelTolerance) {
        // the slerped up ran into the view: a's up, orthogonalised, turned with the view instead
        const Vec3 wa = unit(a.up);
        up = turnedLike(wa - dot(wa, ua) * ua, ua, dir);
    }
    c.up = unit(up);
    c.fov_deg = fovBetween(a.fov_deg, b.fov_deg, s);
    c.ortho_height = geometric(a.ortho_height, b.ortho_height, s);
    return c;
}

void checkZoom(const CameraSettings& start, const Vec3& point, double factor, int frames) {
    if (!(std::isfinite(factor) && factor > 0))
        throw InputError("--zoom: expected a finite number > 0, got " + formatNumber(factor));
    if (frames < 1 || frames > kMaxFrames)
        throw InputError("--frames: expected 1.." + std::to_string(kMaxFrames) + ", got " + std::to_string(frames));
    if (!(std::isfinite(point[0]) && std::isfinite(point[1]) && std::isfinite(point[2])))
        throw InputError("--zoom-to: expected finite coordinates");
    if (frames == 1) return;
    // the last frame is the closest (or, zooming out, the farthest) the eye comes
    const double inv = std::pow(factor, -1.0);
    const Vec3 eye = point + inv * (start.eye - point), target = point + inv * (start.target - point);
    const double distance = length(eye - target);
    const double magnitude = std::max({maxAbs(point), maxAbs(eye), maxAbs(target)});
    if (!(magnitude <= scene_io::kMaxCoordinate)) {
        throw InputError("--zoom: a zoom by " + formatNumber(factor) +
                         " takes the camera to coordinates of magnitude " + formatNumber(magnitude) +
                         ", beyond the scene's limit of 1e18: zoom out less");
    }
    if (!(distance >= kMinRelativeDistance * magnitude && distance >= kMinDistance)) {
        throw InputError("--zoom: a zoom by " + formatNumber(factor) + " brings the eye to " + formatNumber(distance) +
                         " from its target at coordinates of magnitude " + formatNumber(magnitude) +
                         ", which double precision cannot resolve: zoom less");
    }
}

CameraSettings zoomed(const CameraSettings& start, const Vec3& point, double factor, int frame, int frames) {
    frame = std::clamp(frame, 0, frames - 1);
    if (frame == 0) return start;  // point + (eye - point) need not round back to eye
    const double inv = std::pow(factor, -static_cast<double>(frame) / (frames - 1));
    CameraSettings c = start;
    c.eye = point + inv * (start.eye - point);
    c.target = point + inv * (start.target - point);
    c.ortho_height = inv * start.ortho_height;
    return c;
}

std::string trimmed(const std::string& s) {
    const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}
bool parseNumber(const std::string& text, double& out) {
    const std::string t = trimmed(text);
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
    return !t.empty() && ec == std::errc() && end == t.data() + t.size() && std::isfinite(out);
}

}  // namespace

CameraPath readCameraPath(const std::filesystem::path& file, const CameraSettings& scene_camera) {
    const std::string name = quoteInput(file.string(), 4096);
    const nlohmann::json doc = scene_io::parseJsonStrictly(readPathFile(file, name), name);
    const Reader r(name);
    CameraPath path;
    std::vector<bool> hasFrame;
    // clang-format off
    r.object({doc, ""}, {{"keys", [&](const Node& keys) {
        r.array(keys, 1, kMaxFrames, "keys");
        for (std::size_t i = 0; i < keys.value.size(); ++i) {
            CameraKey key{-1, path.keys.empty() ? scene_camera : path.keys.back().camera};
            CameraSettings& c = key.camera;
            r.object(keys.at(i), {
                {"frame", [&](auto& n) { key.frame = r.integer(n, 0, kMaxFrames - 1); }},
                {"eye", [&](auto& n) { c.eye = r.vec<3>(n, scene_io::kCoordinate); }},
                {"target", [&](auto& n) { c.target = r.vec<3>(n, scene_io::kCoordinate); }},
                {"up", [&](auto& n) { c.up = r.vec<3>(n, scene_io::kCoordinate); }},
                {"fov_deg", [&](auto& n) { c.fov_deg = r.number(n, {0, 170, true, true}); }},
                {"ortho_height", [&](auto& n) { c.ortho_height = r.number(n, {0, scene_io::kMaxCoordinate, true, false}); }},
            });
            path.keys.push_back(key);
            hasFrame.push_back(keys.value[i].contains("frame"));
        }
    }}});
    // clang-format on
    if (!doc.contains("keys")) r.fail("", "missing key 'keys' (an array of camera keys)");

    for (std::size_t i = 0; i < path.keys.size(); ++i) {
        const std::string key = indexPath("keys", i);
        if (hasFrame[i] != hasFrame[0]) {
            r.fail(key, std::string(hasFrame[0] ? "missing key 'frame'" : "has a 'frame'") + " while keys[0] " +
                            (hasFrame[0] ? "has one" : "has none") + ": give every key a frame or none");
        }
        if (i > 0 && hasFrame[i] && path.keys[i].frame <= path.keys[i - 1].frame) {
            r.fail(key + ".frame", "frames must increase strictly: expected more than keys[" + std::to_string(i - 1) +
                                       "].frame " + std::to_string(path.keys[i - 1].frame) + ", got " +
                                       std::to_string(path.keys[i].frame));
        }
        checkKey(r, key, path.keys[i].camera);
        if (i > 0) checkTurn(r, key, path.keys[i - 1].camera, path.keys[i].camera);
    }
    return path;
}

CameraSettings cameraAt(const CameraPath& path, int frame, int frames) {
    const auto& keys = path.keys;
    if (keys.empty()) throw InputError("a camera path without keys");
    frames = std::max(frames, 1);
    const auto frameOf = [&](std::size_t i) {
        return keys[i].frame >= 0 ? keys[i].frame : evenFrame(i, keys.size(), frames);
    };
    // the last key at or before the frame (the frames of the keys never decrease)
    std::size_t lo = 0, hi = keys.size();
    while (lo < hi) {
        const std::size_t mid = lo + (hi - lo) / 2;
        if (frameOf(mid) <= frame)
            lo = mid + 1;
        else
            hi = mid;
    }
    if (lo == 0) return keys.front().camera;
    const std::size_t k = lo - 1;
    if (frameOf(k) == frame || k + 1 == keys.size()) return keys[k].camera;
    const int f0 = frameOf(k), f1 = frameOf(k + 1);
    return between(keys[k].camera, keys[k + 1].camera, static_cast<double>(frame - f0) / (f1 - f0));
}

CameraSettings zoomCamera(const CameraSettings& start, const Vec3& point, double factor, int frame, int frames) {
    checkZoom(start, point, factor, frames);
    return zoomed(start, point, factor, frame, frames);
}

CameraPath zoomPath(const CameraSettings& start, const Vec3& point, double factor, int frames) {
    checkZoom(start, point, factor, frames);
    CameraPath path;
    path.keys.reserve(static_cast<std::size_t>(frames));
    for (int i = 0; i < frames; ++i) path.keys.push_back({i, zoomed(start, point, factor, i, frames)});
    return path;
}

Vec3 parseVec3(const std::string& text, const std::string& option) {
    Vec3 v{};
    std::size_t begin = 0;
    for (std::size_t i = 0; i < 3; ++i) {
        const std::size_t comma = text.find(',', begin);
        const bool last = i == 2;
        if ((comma == std::string::npos) != last ||
            !parseNumber(text.substr(begin, last ? std::string::npos : comma - begin), v[i])) {
            throw InputError(option + ": expected X,Y,Z (three finite numbers separated by commas), got '" +
                             quoteInput(text) + "'");
        }
        begin = comma + 1;
    }
    return v;
}

double parseZoomFactor(const std::string& text, const std::string& option) {
    double f = 0;
    if (!parseNumber(text, f) || !(f > 0))
        throw InputError(option + ": expected a finite number > 0 (below 1 zooms out), got '" + quoteInput(text) + "'");
    return f;
}

int parseFrameCount(const std::string& text, const std::string& option) {
    const std::string t = trimmed(text);
    int n = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), n);
    if (t.empty() || ec != std::errc() || end != t.data() + t.size() || n < 1 || n > kMaxFrames)
        throw InputError(option + ": expected a whole number in 1.." + std::to_string(kMaxFrames) + ", got '" +
                         quoteInput(text) + "'");
    return n;
}

}  // namespace fracvol::lod
