// The files of a frame sequence: frame names, resuming, and the sequence manifest.
#include "host/lod/frame_files.h"

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <system_error>

#include "host/common/atomic_file.h"
#include "host/common/error.h"
#include "host/scene/json_messages.h"
#include "host/scene/json_syntax.h"

namespace fracvol::lod {
namespace {

namespace fs = std::filesystem;
using scene_io::quoteInput;

constexpr std::size_t kMaxFileNameBytes = 255;
constexpr int kMaxWidth = 64;                          // of a conversion's width and precision
constexpr std::size_t kMaxManifestBytes = 128u << 20;  // a fingerprint may hold a large scene
constexpr int kManifestVersion = 1;

[[noreturn]] void badOutput(const fs::path& output, const std::string& what) {
    throw InputError("-o: '" + quoteInput(output.string()) + "': " + what);
}

// A width or precision: digits at text[i...], at most kMaxWidth.
int readCount(const std::string& text, std::size_t& i, const fs::path& output) {
    int n = 0;
    while (i < text.size() && text[i] >= '0' && text[i] <= '9') {
        n = n * 10 + (text[i++] - '0');
        if (n > kMaxWidth)
            badOutput(output, "a frame number's width or precision may be at most " + std::to_string(kMaxWidth));
    }
    return n;
}

// FNV-1a, 64 bits, of the exact bytes: the manifest's text of the fingerprint is for people and
// may have had invalid UTF-8 replaced.
std::string fnv1a64(const std::string& text) {
    std::uint64_t h = 14695981039346656037ull;
    for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
    char out[17];
    std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
    return out;
}

std::string jsonText(const nlohmann::ordered_json& j) {
    return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

// A cut before the last '.' of s (none there: all of s).
std::string beforeExtension(const std::string& s) {
    const auto dot = s.rfind('.');
    return dot == std::string::npos ? s : s.substr(0, dot);
}

std::string readManifest(const fs::path& file, const std::string& name) {
    std::error_code ec;
    const fs::file_status st = fs::status(file, ec);
    if (!fs::exists(st)) {
        throw InputError(name +
                         ": no sequence manifest here: --resume continues a sequence that an earlier run "
                         "started with the same -o: rerun without --resume to start over");
    }
    if (!fs::is_regular_file(st)) throw InputError(name + ": cannot read the sequence manifest: not a regular file");
    std::ifstream in(file, std::ios::binary);
    std::string text;
    char buffer[65536];
    while (in && (in.read(buffer, sizeof buffer) || in.gcount() > 0)) {
        text.append(buffer, static_cast<std::size_t>(in.gcount()));
        if (text.size() > kMaxManifestBytes) throw InputError(name + ": not a sequence manifest: too long");
    }
    if (!in.eof()) throw InputError(name + ": cannot read the sequence manifest");
    return text;
}

}  // namespace

FramePattern::FramePattern(const fs::path& output, int frames) : pattern_(output), frames_(frames) {
    if (frames < 1) throw InputError("--frames: expected at least 1, got " + std::to_string(frames));
    const std::string file = output.filename().string();
    if (file.empty() || file == "." || file == "..")
        badOutput(output, "names no file (a sequence's frames need a file name, e.g. out.png or out_%04d.png)");
    dir_ = output.parent_path();

    for (std::size_t i = 0; i < file.size(); ++i) {
        std::string& out = numbered_ ? suffix_ : prefix_;
        if (file[i] != '%') {
            out += file[i];
            continue;
        }
        if (i + 1 < file.size() && file[i + 1] == '%') {
            out += '%';
            ++i;
            continue;
        }
        if (numbered_) badOutput(output, "more than one frame number conversion (write %% for a literal '%')");
        std::size_t j = i + 1;
        for (; j < file.size(); ++j) {
            const char f = file[j];
            if (f == '-')
                left_ = true;
            else if (f == '0')
                zero_ = true;
            else if (f == '+')
                plus_ = true;
            else if (f == ' ')
                space_ = true;
            else
                break;
        }
        width_ = readCount(file, j, output);
        if (j < file.size() && file[j] == '.') precision_ = readCount(file, ++j, output);
        if (j >= file.size() || (file[j] != 'd' && file[j] != 'i')) {
            badOutput(output,
                      "a '%' in the file name starts the frame number (%d, %04d, %5d or %i) or is "
                      "written %% for a literal '%'");
        }
        numbered_ = true;
        i = j;
    }
    if (!numbered_ && frames > 1) {
        // no conversion: "_%04d" before the extension, wide enough for every frame
        const fs::path p(file);
        prefix_ = p.stem().string() + "_";
        suffix_ = p.extension().string();
        zero_ = true;
        width_ = std::max<int>(4, static_cast<int>(std::to_string(frames - 1).size()));
        numbered_ = true;
        char conversion[16];
        std::snprintf(conversion, sizeof conversion, "_%%0%dd", width_);
        pattern_ = dir_ / (p.stem().string() + conversion + suffix_);
    }
    // The largest frame number has the most digits; the width pads the others to at least as many.
    if (name(frames - 1).size() > kMaxFileNameBytes || manifestPath().filename().string().size() > kMaxFileNameBytes)
        badOutput(output, "the frames' or the sequence manifest's file names would be longer than 255 bytes");
    if (frames > 1 && (name(0) == name(1) || name(frames - 2) == name(frames - 1)))
        badOutput(output, "two frames would have the same file name");
}

std::string FramePattern::name(int frame) const {
    if (!numbered_) return prefix_;
    std::string digits = std::to_string(frame);
    if (precision_ == 0 && frame == 0) digits.clear();  // as printf("%.0d", 0)
    if (precision_ > 0 && digits.size() < static_cast<std::size_t>(precision_))
        digits.insert(0, static_cast<std::size_t>(precision_) - digits.size(), '0');
    const std::string sign = plus_ ? "+" : space_ ? " " : "";
    const std::size_t used = sign.size() + digits.size();
    const std::size_t pad = used < static_cast<std::size_t>(width_) ? static_cast<std::size_t>(width_) - used : 0;
    std::string number;
    if (left_)
        number = sign + digits + std::string(pad, ' ');
    else if (zero_ && precision_ < 0)
        number = sign + std::string(pad, '0') + digits;
    else
        number = std::string(pad, ' ') + sign + digits;
    return prefix_ + number + suffix_;
}

fs::path FramePattern::pathOf(int frame) const {
    if (!numbered_) return pattern_;  // a single frame, written where -o says
    return dir_ / name(frame);
}

fs::path FramePattern::manifestPath() const {
    std::string base = numbered_ ? prefix_ + beforeExtension(suffix_) : beforeExtension(prefix_);
    if (!numbered_ && base.empty()) base = prefix_;  // ".hidden": no extension to cut
    while (!base.empty() && (base.back() == '_' || base.back() == '-' || base.back() == '.' || base.back() == ' '))
        base.pop_back();
    return dir_ / (base.empty() ? std::string("sequence.json") : base + ".sequence.json");
}

int firstMissingFrame(const FramePattern& pattern, int frames) {
    for (int i = 0; i < frames; ++i) {
        std::error_code ec;
        const fs::path p = pattern.pathOf(i);
        if (!fs::is_regular_file(fs::status(p, ec))) return i;
        const auto size = fs::file_size(p, ec);
        if (ec || size == 0) return i;
    }
    return frames;
}

void writeSequenceManifest(const FramePattern& pattern, const std::string& fingerprint, int frames) {
    nlohmann::ordered_json j;
    j["fracvol_sequence"] = kManifestVersion;
    j["frames"] = frames;
    j["frame_name"] = pattern.pattern().filename().string();
    j["fingerprint_fnv1a64"] = fnv1a64(fingerprint);
    j["fingerprint"] = fingerprint;
    writeTextFileAtomically(pattern.manifestPath(), "sequence manifest", jsonText(j));
}

void checkResumable(const FramePattern& pattern, const std::string& fingerprint, int frames) {
    const fs::path file = pattern.manifestPath();
    const std::string name = quoteInput(file.string(), 4096);
    const nlohmann::json j = scene_io::parseJsonStrictly(readManifest(file, name), name);
    const auto field = [&](const char* key, bool ok) {
        if (!j.is_object() || !j.contains(key) || !ok)
            throw InputError(name + ": not a fracvol sequence manifest (version " + std::to_string(kManifestVersion) +
                             "): bad or missing '" + key + "': rerun without --resume to start over");
        return j[key];
    };
    const auto isString = [&](const char* key) { return j.is_object() && j.contains(key) && j[key].is_string(); };
    const auto isInt = [&](const char* key) { return j.is_object() && j.contains(key) && j[key].is_number_integer(); };
    if (field("fracvol_sequence", isInt("fracvol_sequence")).get<long long>() != kManifestVersion)
        field("fracvol_sequence", false);
    const long long madeFrames = field("frames", isInt("frames")).get<long long>();
    const std::string madeName = field("frame_name", isString("frame_name")).get<std::string>();
    const std::string madeHash = field("fingerprint_fnv1a64", isString("fingerprint_fnv1a64")).get<std::string>();
    const std::string madeText = field("fingerprint", isString("fingerprint")).get<std::string>();

    const std::string again = ": rerun without --resume to start over";
    // the text as the manifest would hold it (invalid UTF-8 replaced), and the exact bytes' hash
    const std::string text =
        nlohmann::json::parse(
            nlohmann::json(fingerprint).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace))
            .get<std::string>();
    if (madeHash != fnv1a64(fingerprint) || madeText != text)
        throw InputError(name + ": the sequence was made from a different scene or options" + again);
    if (madeFrames != frames)
        throw InputError(name + ": the sequence was made with --frames " + std::to_string(madeFrames) + ", not " +
                         std::to_string(frames) + again);
    const std::string frameName = pattern.pattern().filename().string();
    if (madeName != frameName)
        throw InputError(name + ": the sequence's frames are named '" + quoteInput(madeName) + "', not '" +
                         quoteInput(frameName) + "'" + again);
}

}  // namespace fracvol::lod
