#include "file/clip_reader.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libswscale/swscale.h>
}
#include <libyuv.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

#include "core/image_io.h"
#include "core/input_file.h"

namespace am::hal {
namespace {

constexpr int kMaxSide = 8192;

std::string ffError(int code) {
    char buf[AV_ERROR_MAX_STRING_SIZE] = {};
    av_strerror(code, buf, sizeof buf);
    return buf;
}

bool parseInt(std::string_view s, int& out) {
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && end == s.data() + s.size();
}

// ---------------------------------------------------------------------------------------
// .y4m: "YUV4MPEG2 W320 H240 F30:1 Ip A1:1 C420jpeg\n", then "FRAME[ params]\n" + planes.

class Y4mReader final : public ClipReader {
public:
    Status open(const std::string& path) {
        path_ = path;
        file_ = std::fopen(path.c_str(), "rb");
        if (!file_) return fail(path + ": cannot open: " + std::strerror(errno));
        std::string line;
        if (!readLine(line, 1024)) return fail(path + ": not a y4m file (no header line)");
        auto header = parseY4mHeader(line);
        if (!header) return fail(path + ": " + header.error());
        header_ = *header;
        info_.width = header_.width;
        info_.height = header_.height;
        info_.fps = static_cast<double>(header_.fpsNum) / header_.fpsDen;
        dataStart_ = std::ftell(file_);
        const size_t luma = static_cast<size_t>(info_.width) * info_.height;
        const size_t chroma = static_cast<size_t>((info_.width + 1) / 2) * ((info_.height + 1) / 2);
        frameBytes_ = header_.mono ? luma : luma + 2 * chroma;
        // Frame count from the file size when every frame header is the plain "FRAME\n".
        if (std::fseek(file_, 0, SEEK_END) == 0) {
            const long size = std::ftell(file_);
            const long per = static_cast<long>(frameBytes_) + 6;
            if (size >= dataStart_ && (size - dataStart_) % per == 0)
                info_.frameCount = (size - dataStart_) / per;
        }
        std::fseek(file_, dataStart_, SEEK_SET);
        return {};
    }
    ~Y4mReader() override {
        if (file_) std::fclose(file_);
    }

    const ClipInfo& info() const override { return info_; }
    const std::string& error() const override { return error_; }

    ReadStatus read(Frame& frame) override {
        std::string line;
        if (!readLine(line, 4096)) {
            if (std::feof(file_) && line.empty()) return ReadStatus::End;
            return fault("frame " + std::to_string(index_) + ": frame header is not terminated");
        }
        if (line.rfind("FRAME", 0) != 0)
            return fault("frame " + std::to_string(index_) + ": expected 'FRAME', found '" +
                         line.substr(0, 16) + "'");
        const size_t luma = static_cast<size_t>(info_.width) * info_.height;
        if (!readExact(frame.planes[0].data, luma)) return truncated();
        if (header_.mono) {
            std::memset(frame.planes[1].data, 128, frame.planes[1].size);
            std::memset(frame.planes[2].data, 128, frame.planes[2].size);
        } else if (!readExact(frame.planes[1].data, frame.planes[1].size) ||
                   !readExact(frame.planes[2].data, frame.planes[2].size)) {
            return truncated();
        }
        ++index_;
        return ReadStatus::Ok;
    }

    Status rewind() override {
        index_ = 0;
        if (std::fseek(file_, dataStart_, SEEK_SET) != 0)
            return fail(path_ + ": cannot seek: " + std::strerror(errno));
        return {};
    }

private:
    bool readLine(std::string& line, size_t limit) {
        line.clear();
        for (int c; (c = std::fgetc(file_)) != EOF;) {
            if (c == '\n') return true;
            if (line.size() >= limit) return false;
            line.push_back(static_cast<char>(c));
        }
        return false;
    }
    bool readExact(uint8_t* dst, size_t n) { return std::fread(dst, 1, n, file_) == n; }
    ReadStatus truncated() {
        return fault("frame " + std::to_string(index_) + " is truncated (the file ends inside it)");
    }
    ReadStatus fault(std::string what) {
        error_ = path_ + ": " + what;
        return ReadStatus::Error;
    }

    std::string path_;
    FILE* file_ = nullptr;
    Y4mHeader header_;
    ClipInfo info_;
    long dataStart_ = 0;
    size_t frameBytes_ = 0;
    long index_ = 0;
    std::string error_;
};

// ---------------------------------------------------------------------------------------
// Any container and codec FFmpeg's libraries read, converted to I420 with libswscale.

class FfmpegReader final : public ClipReader {
public:
    ~FfmpegReader() override { close(); }

    Status open(const std::string& path) {
        path_ = path;
        av_log_set_level(AV_LOG_FATAL);  // our own messages name the file and the reason
        int rc = avformat_open_input(&format_, path.c_str(), nullptr, nullptr);
        if (rc < 0) return fail(path + ": cannot open: " + ffError(rc));
        if ((rc = avformat_find_stream_info(format_, nullptr)) < 0)
            return fail(path + ": cannot read stream info: " + ffError(rc));
        const AVCodec* codec = nullptr;
        stream_ = av_find_best_stream(format_, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
        if (stream_ < 0) return fail(path + ": no video stream");
        AVStream* st = format_->streams[stream_];
        decoder_ = avcodec_alloc_context3(codec);
        if (!decoder_) return fail(path + ": out of memory");
        avcodec_parameters_to_context(decoder_, st->codecpar);
        decoder_->thread_count = 1;
        if ((rc = avcodec_open2(decoder_, codec, nullptr)) < 0)
            return fail(path + ": cannot open the " + codec->name + " decoder: " + ffError(rc));
        info_.width = st->codecpar->width;
        info_.height = st->codecpar->height;
        if (info_.width <= 0 || info_.height <= 0 || info_.width > kMaxSide ||
            info_.height > kMaxSide)
            return fail(path + ": unsupported frame size " + std::to_string(info_.width) + "x" +
                        std::to_string(info_.height));
        AVRational rate = st->avg_frame_rate.num ? st->avg_frame_rate : st->r_frame_rate;
        info_.fps = rate.num && rate.den ? av_q2d(rate) : 30.0;
        info_.frameCount = st->nb_frames > 0 ? static_cast<long>(st->nb_frames) : -1;
        packet_ = av_packet_alloc();
        decoded_ = av_frame_alloc();
        if (!packet_ || !decoded_) return fail(path + ": out of memory");
        return {};
    }

    const ClipInfo& info() const override { return info_; }
    const std::string& error() const override { return error_; }

    ReadStatus read(Frame& frame) override {
        for (;;) {
            int rc = avcodec_receive_frame(decoder_, decoded_);
            if (rc == 0) {
                ++decodedFrames_;
                return convert(frame);
            }
            if (rc == AVERROR_EOF) return end();
            if (rc != AVERROR(EAGAIN)) return fault("decode failed: " + ffError(rc));
            if (draining_) return end();
            rc = av_read_frame(format_, packet_);
            if (rc == AVERROR_EOF) {
                // A clip cut short ends inside a packet the demuxer marks corrupt (the
                // parser may still hand out the cut frame's rest after it): a damaged clip,
                // not its end, as is corrupt data further in.
                if (damagedPacket_ >= 0)
                    return fault("frame " + std::to_string(damagedPacket_) +
                                 (packets_ - damagedPacket_ <= 2
                                      ? " is truncated (the file ends inside it)"
                                      : " is damaged (corrupt data inside the file)"));
                draining_ = true;
                avcodec_send_packet(decoder_, nullptr);
                continue;
            }
            if (rc < 0 && avio_feof(format_->pb))
                return fault("frame " + std::to_string(packets_) +
                             " is truncated (the file ends inside it)");
            if (rc < 0) return fault("read failed: " + ffError(rc));
            if (packet_->stream_index == stream_) {
                rc = avcodec_send_packet(decoder_, packet_);
                // A damaged packet is skipped, as a player would, and the decoder resyncs;
                // the clip is reported damaged at its end.
                const bool damaged =
                    (packet_->flags & AV_PKT_FLAG_CORRUPT) != 0 || rc == AVERROR_INVALIDDATA;
                if (damaged && damagedPacket_ < 0) damagedPacket_ = packets_;
                ++packets_;
                if (rc < 0 && rc != AVERROR(EAGAIN) && rc != AVERROR_INVALIDDATA) {
                    av_packet_unref(packet_);
                    return fault("decode failed: " + ffError(rc));
                }
            }
            av_packet_unref(packet_);
        }
    }

    Status rewind() override {
        // MPEG program streams seek imprecisely; reopening is exact and cheap for a clip.
        const std::string path = path_;
        close();
        stream_ = -1;
        draining_ = false;
        damagedPacket_ = -1;
        packets_ = decodedFrames_ = 0;
        info_ = {};
        return open(path);
    }

private:
    // The decoder is drained: fewer frames than the container's index lists is a clip cut
    // short (an MP4 keeps its index at the front when written for streaming).
    ReadStatus end() {
        if (info_.frameCount > 0 && decodedFrames_ < info_.frameCount)
            return fault("ends after frame " + std::to_string(decodedFrames_) + " of the " +
                         std::to_string(info_.frameCount) +
                         " its index lists (the file is truncated)");
        return ReadStatus::End;
    }

    ReadStatus convert(Frame& frame) {
        if (decoded_->width != info_.width || decoded_->height != info_.height) {
            av_frame_unref(decoded_);
            return fault("frame size changed mid-stream");
        }
        sws_ = sws_getCachedContext(
            sws_, decoded_->width, decoded_->height, static_cast<AVPixelFormat>(decoded_->format),
            info_.width, info_.height, AV_PIX_FMT_YUV420P, SWS_BILINEAR, nullptr, nullptr, nullptr);
        if (!sws_) {
            av_frame_unref(decoded_);
            return fault(
                "no conversion from pixel format " +
                std::string(av_get_pix_fmt_name(static_cast<AVPixelFormat>(decoded_->format))));
        }
        uint8_t* dst[4] = {frame.planes[0].data, frame.planes[1].data, frame.planes[2].data,
                           nullptr};
        int dstStride[4] = {static_cast<int>(frame.planes[0].stride),
                            static_cast<int>(frame.planes[1].stride),
                            static_cast<int>(frame.planes[2].stride), 0};
        sws_scale(sws_, decoded_->data, decoded_->linesize, 0, decoded_->height, dst, dstStride);
        av_frame_unref(decoded_);
        return ReadStatus::Ok;
    }

    ReadStatus fault(std::string what) {
        error_ = path_ + ": " + what;
        return ReadStatus::Error;
    }

    void close() {
        sws_freeContext(sws_);
        sws_ = nullptr;
        av_frame_free(&decoded_);
        av_packet_free(&packet_);
        avcodec_free_context(&decoder_);
        avformat_close_input(&format_);
    }

    std::string path_;
    AVFormatContext* format_ = nullptr;
    AVCodecContext* decoder_ = nullptr;
    AVPacket* packet_ = nullptr;
    AVFrame* decoded_ = nullptr;
    SwsContext* sws_ = nullptr;
    int stream_ = -1;
    bool draining_ = false;
    long damagedPacket_ = -1;  // the first video packet marked corrupt or refused, -1: none
    long packets_ = 0;         // video packets read
    long decodedFrames_ = 0;
    ClipInfo info_;
    std::string error_;
};

// ---------------------------------------------------------------------------------------
// A folder of stills, in name order, all of one size.

class ImageFolderReader final : public ClipReader {
public:
    Status open(const std::string& dir, double fps) {
        namespace fs = std::filesystem;
        std::error_code ec;
        for (const auto& entry : fs::directory_iterator(dir, ec)) {
            std::string ext = entry.path().extension().string();
            std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
            if (entry.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg"))
                files_.push_back(entry.path().string());
        }
        if (ec) return fail(dir + ": cannot list folder: " + ec.message());
        if (files_.empty()) return fail(dir + ": no .png or .jpg images in the folder");
        std::sort(files_.begin(), files_.end());
        auto first = loadRgb(files_.front());
        if (!first) return Error{first.error()};
        info_.width = first->width;
        info_.height = first->height;
        info_.fps = fps;
        info_.frameCount = static_cast<long>(files_.size());
        return {};
    }

    const ClipInfo& info() const override { return info_; }
    const std::string& error() const override { return error_; }

    ReadStatus read(Frame& frame) override {
        if (next_ >= files_.size()) return ReadStatus::End;
        const std::string& file = files_[next_++];
        auto image = loadRgb(file);
        if (!image) {
            error_ = image.error();
            return ReadStatus::Error;
        }
        if (image->width != info_.width || image->height != info_.height) {
            error_ = file + ": size " + std::to_string(image->width) + "x" +
                     std::to_string(image->height) + " differs from the folder's first image (" +
                     std::to_string(info_.width) + "x" + std::to_string(info_.height) + ")";
            return ReadStatus::Error;
        }
        rgbToI420(*image, frame);
        return ReadStatus::Ok;
    }

    Status rewind() override {
        next_ = 0;
        return {};
    }

private:
    std::vector<std::string> files_;
    size_t next_ = 0;
    ClipInfo info_;
    std::string error_;
};

}  // namespace

Result<Y4mHeader> parseY4mHeader(std::string_view line) {
    constexpr std::string_view kMagic = "YUV4MPEG2";
    if (line.substr(0, kMagic.size()) != kMagic) return fail("not a y4m file (no YUV4MPEG2 magic)");
    Y4mHeader h;
    std::string_view rest = line.substr(kMagic.size());
    while (!rest.empty()) {
        while (!rest.empty() && rest.front() == ' ') rest.remove_prefix(1);
        const size_t end = std::min(rest.find(' '), rest.size());
        const std::string_view token = rest.substr(0, end);
        rest.remove_prefix(end);
        if (token.empty()) continue;
        const char tag = token.front();
        const std::string_view value = token.substr(1);
        if (tag == 'W' && !parseInt(value, h.width))
            return fail("bad width '" + std::string(token) + "'");
        if (tag == 'H' && !parseInt(value, h.height))
            return fail("bad height '" + std::string(token) + "'");
        if (tag == 'F') {
            const size_t colon = value.find(':');
            if (colon == std::string_view::npos || !parseInt(value.substr(0, colon), h.fpsNum) ||
                !parseInt(value.substr(colon + 1), h.fpsDen) || h.fpsNum <= 0 || h.fpsDen <= 0)
                return fail("bad frame rate '" + std::string(token) + "'");
        }
        if (tag == 'C') {
            // 8-bit samples only: C420p10 and the like are 4:2:0 with two bytes a sample.
            if (value == "mono")
                h.mono = true;
            else if (value != "420" && value != "420jpeg" && value != "420paldv" &&
                     value != "420mpeg2")
                return fail("colour space '" + std::string(value) +
                            "' is not supported (only 8-bit 4:2:0 and mono)");
        }
    }
    if (h.width <= 0 || h.height <= 0 || h.width > kMaxSide || h.height > kMaxSide)
        return fail("frame size " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                    " is missing or out of range [1, " + std::to_string(kMaxSide) + "]");
    if (h.fpsNum == 0) {  // F is optional in practice; 30 fps is what players assume
        h.fpsNum = 30;
        h.fpsDen = 1;
    }
    return h;
}

Result<std::unique_ptr<ClipReader>> openY4m(const std::string& path) {
    auto reader = std::make_unique<Y4mReader>();
    if (auto s = reader->open(path); !s) return Error{s.error()};
    return std::unique_ptr<ClipReader>(std::move(reader));
}

Result<std::unique_ptr<ClipReader>> openFfmpeg(const std::string& path) {
    auto reader = std::make_unique<FfmpegReader>();
    if (auto s = reader->open(path); !s) return Error{s.error()};
    return std::unique_ptr<ClipReader>(std::move(reader));
}

Result<std::unique_ptr<ClipReader>> openImageFolder(const std::string& path, double fps) {
    auto reader = std::make_unique<ImageFolderReader>();
    if (auto s = reader->open(path, fps); !s) return Error{s.error()};
    return std::unique_ptr<ClipReader>(std::move(reader));
}

Result<std::unique_ptr<ClipReader>> openClip(const std::string& path, double folderFps) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const auto status = fs::status(path, ec);
    if (ec || !fs::exists(status)) return fail(path + ": no such file or folder");
    if (fs::is_directory(status)) return openImageFolder(path, folderFps);
    // A device or a FIFO would be read without end (/dev/zero) or block the camera.
    if (auto s = checkRegularFile(path); !s) return Error{s.error() + " or a folder of images"};
    std::string ext = fs::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".y4m") return openY4m(path);
    return openFfmpeg(path);
}

}  // namespace am::hal
