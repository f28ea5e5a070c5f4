#pragma once
// Camera paths and zoom sequences: the camera of each frame of a sequence, in double precision
// (a deep zoom brings the eye to within 1e-12 of the scene's size of its target). No OpenCL.
//
// A path file is JSON:
//   {"keys": [{"frame": 0, "eye": [x, y, z], "target": [..], "up": [..], "fov_deg": 36,
//              "ortho_height": 3.4}, ...]}
// Every field of a key but "frame" is optional and keeps the previous key's value (the first key
// the scene camera's); the projection is always the scene's. "frame" is given on every key or on
// none: without it the K keys are spread evenly over the N frames of the sequence, key i at frame
// round(i (N-1) / (K-1)) (halves rounded up), which cameraAt resolves, since only it knows N.
#include <filesystem>
#include <string>
#include <vector>

#include "host/scene/scene.h"

namespace fracvol::lod {

// The most frames a sequence may have (--frames): 11.5 hours at 24 frames per second.
inline constexpr int kMaxFrames = 1000000;

struct CameraKey {
    int frame = -1;  // -1 on every key of a path whose keys are spread evenly (see above)
    CameraSettings camera;
};
struct CameraPath {
    std::vector<CameraKey> keys;  // at least one; explicit frames strictly increasing
};

// Reads and checks a path file: unknown keys (with "did you mean"), values that are not finite
// numbers within the scene's ranges, fov_deg outside (0, 170) (the scene's range), eye equal to
// target, up zero or parallel to the view, frames not strictly increasing, frame on some keys
// only, no keys, and a turn of the view or up by 180 degrees between two keys (which way to turn
// is undefined). Every error is an InputError "<file>: keys[2].eye: ...", malformed JSON
// "<file>:<line>:<column>: malformed JSON: ...".
CameraPath readCameraPath(const std::filesystem::path& file, const CameraSettings& scene_camera);

// The camera of `frame` (0 <= frame < frames) of a sequence of `frames` frames. Made for zooms:
// between the two keys around the frame, with s in (0, 1) linear in the frame number (no
// smoothstep: a key's speed carries through it, and a zoom keeps a constant rate),
//   target   linear,
//   eye      target + distance * direction: the distance geometric (log-linear: a constant zoom
//            rate), the direction (eye - target, normalised) by slerp,
//   up       slerp, then made orthogonal to the view (where that degenerates, the first key's up
//            turned with the view instead),
//   fov_deg  log(tan(fov / 2)) linear (the image's magnification geometric, as with distance),
//   ortho_height  geometric.
// Before the first key and after the last the camera holds; at a key's frame it is the key's
// camera, bit for bit. Evenly spread keys that round onto one frame (fewer frames than keys):
// the later key is shown there.
CameraSettings cameraAt(const CameraPath& path, int frame, int frames);

// The --zoom-to POINT --zoom FACTOR --frames N sequence: frame i's camera is `start` scaled about
// `point` by 1/m_i, m_i = factor^(i / (N-1)): eye_i = point + (eye_0 - point) / m_i, the same for
// target and ortho_height; up and fov_deg unchanged. The point therefore stays where it is in the
// image while the image magnifies by m_i (factor over the sequence; factor < 1 zooms out).
// Frame 0 is `start` bit for bit; frames == 1 is just `start`.
// InputError ("--zoom: ...", "--frames: ...", "--zoom-to: ...") when factor is not finite and
// > 0, frames is outside 1..kMaxFrames, the point is not finite, or the last frame's eye comes so
// close to its target that double precision no longer resolves the view direction (closer than
// 1e-13 of the coordinates' magnitude).
CameraSettings zoomCamera(const CameraSettings& start, const Vec3& point, double factor, int frame, int frames);
// Every frame's zoomCamera as a path with one key per frame (96 bytes a frame: a long sequence
// is better served by zoomCamera frame by frame).
CameraPath zoomPath(const CameraSettings& start, const Vec3& point, double factor, int frames);

// Command-line values. InputError naming the option and the text on anything else:
// "X,Y,Z" (three finite numbers, spaces around them allowed),
Vec3 parseVec3(const std::string& text, const std::string& option = "--zoom-to");
// a finite number > 0,
double parseZoomFactor(const std::string& text, const std::string& option = "--zoom");
// a whole number in 1..kMaxFrames.
int parseFrameCount(const std::string& text, const std::string& option = "--frames");

}  // namespace fracvol::lod
