#pragma once
// The files of a frame sequence: the name of each frame (from -o), which frames a resumed run
// still has to render, and the manifest that keeps --resume from continuing a sequence made from
// a different scene. No OpenCL.
#include <filesystem>
#include <string>

namespace fracvol::lod {

// The frames' names, from the -o path and the frame count. The file name (never the directories
// above it, whose '%' are literal) may hold one printf integer conversion for the frame number:
// %d or %i with the flags - 0 + and space, a width and a precision ("%d", "%04d", "%5d", "%.3i"),
// written here, not by printf; "%%" is a literal '%'. Any other '%', or a second conversion, is an
// InputError naming -o. Without a conversion, "_%04d" goes before the extension (out.png ->
// out_%04d.png, dir/a.b.exr -> dir/a.b_%04d.exr, out -> out_%04d; wider than 4 digits where the
// frames need more, so that names keep sorting), except for a single frame, which is written to
// the path as given. Frames are numbered from 0.
class FramePattern {
public:
    // InputError ("-o: ...") on a bad conversion, a path without a file name, frames < 1, or
    // frame names that are not distinct or longer than 255 bytes.
    FramePattern(const std::filesystem::path& output, int frames);

    std::filesystem::path pathOf(int frame) const;
    // The pattern for messages, as the user wrote it or with the "_%04d" added.
    const std::filesystem::path& pattern() const { return pattern_; }
    int frames() const { return frames_; }

    // The sequence manifest beside the frames: the file name with its conversion removed, cut
    // before the last '.' that follows the conversion (the extension), trailing '_', '-', '.' and
    // spaces removed, and ".sequence.json" appended; "sequence.json" where nothing is left:
    //   out_%04d.png -> out.sequence.json   dir/a.b_%04d.exr -> dir/a.b.sequence.json
    //   frame%d -> frame.sequence.json      %04d.png -> sequence.json   out.png (1 frame) -> out.sequence.json
    std::filesystem::path manifestPath() const;

private:
    std::string name(int frame) const;

    std::filesystem::path pattern_;
    std::filesystem::path dir_;
    std::string prefix_, suffix_;  // the file name around the conversion, "%%" resolved
    bool numbered_ = false;        // whether the file name has a conversion
    bool left_ = false, zero_ = false, plus_ = false, space_ = false;  // the flags - 0 + ' '
    int width_ = 0;
    int precision_ = -1;  // -1: none
    int frames_ = 1;
};

// The first frame in 0..frames-1 whose file is not there as a regular, non-empty file (a link to
// one counts); `frames` when all are. Frames are written atomically, so a file there is complete.
int firstMissingFrame(const FramePattern& pattern, int frames);

// Writes the manifest (atomically) holding the fingerprint (what the frames were made from: the
// caller's text, e.g. the scene JSON and the options that change the image, or a hash of them),
// the frame count and the pattern's file name.
void writeSequenceManifest(const FramePattern& pattern, const std::string& fingerprint, int frames);

// For --resume: InputError naming the manifest when it is missing, unreadable or malformed, or
// was written for another fingerprint, frame count or frame name ("... was made from a different
// scene: rerun without --resume to start over").
void checkResumable(const FramePattern& pattern, const std::string& fingerprint, int frames);

}  // namespace fracvol::lod
