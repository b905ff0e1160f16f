// Clip readers behind the file camera: a .y4m file (parsed here), a container FFmpeg
// decodes (.mp4/.avi/.mpg/.mkv), or a folder of PNG/JPEG stills. Each delivers I420.
#pragma once

#include <memory>
#include <string>

#include "core/frame.h"
#include "core/result.h"

namespace am::hal {

struct ClipInfo {
    int width = 0;
    int height = 0;
    double fps = 0;
    long frameCount = -1;  // -1 when the container does not say
};

enum class ReadStatus { Ok, End, Error };

class ClipReader {
public:
    virtual ~ClipReader() = default;
    virtual const ClipInfo& info() const = 0;
    // Decodes the next frame into `frame`, an I420 slot of info()'s size.
    virtual ReadStatus read(Frame& frame) = 0;
    // Back to the first frame (for looping).
    virtual Status rewind() = 0;
    // What went wrong on the last Error, naming the file.
    virtual const std::string& error() const = 0;
};

Result<std::unique_ptr<ClipReader>> openY4m(const std::string& path);
Result<std::unique_ptr<ClipReader>> openFfmpeg(const std::string& path);
Result<std::unique_ptr<ClipReader>> openImageFolder(const std::string& path, double fps);

// Picks the reader by what `path` is: a directory, a .y4m file, or anything else FFmpeg reads.
Result<std::unique_ptr<ClipReader>> openClip(const std::string& path, double folderFps);

// The .y4m stream header parser, exposed for tests and the fuzzer.
struct Y4mHeader {
    int width = 0;
    int height = 0;
    int fpsNum = 0;
    int fpsDen = 0;
    bool mono = false;
};
Result<Y4mHeader> parseY4mHeader(std::string_view line);

}  // namespace am::hal
