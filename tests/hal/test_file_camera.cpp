// The file camera on the real BU clip, against ffprobe's own count, plus pacing, looping,
// fault injection and malformed clips.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

#include "core/clock.h"
#include "core/image_io.h"
#include "file/clip_reader.h"
#include "hal/camera.h"
#include "test_data.h"

namespace am::hal {
namespace {

const std::string kClip = test::dataPath("bu_ssm9/ssm9.mpg");

std::unique_ptr<Camera> open(const std::string& uri) {
    auto camera = openCamera(uri, CameraConfig{});
    EXPECT_TRUE(camera.ok()) << camera.error();
    if (!camera) return nullptr;
    auto s = (*camera)->start();
    EXPECT_TRUE(s.ok()) << s.error();
    return std::move(*camera);
}

// ffprobe's figures for a clip: "width,height,frames" (decoding every frame).
std::string ffprobe(const std::string& path) {
    const std::string cmd = std::string("ffprobe -v error -select_streams v:0 -count_frames ") +
                            "-show_entries stream=width,height,nb_read_frames -of csv=p=0 '" +
                            path + "'";
    FILE* pipe = popen(cmd.c_str(), "r");
    if (!pipe) return {};
    char buf[128] = {};
    const size_t n = fread(buf, 1, sizeof buf - 1, pipe);
    pclose(pipe);
    std::string out(buf, n);
    while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
    return out;
}

// This test's own scratch folder, made empty on its first use: ctest runs the tests in
// parallel processes, and one folder for all of them let one test's start delete the clip
// another was reading (seen once under ASan: "hold.y4m: no such file or folder").
std::string clipDir() {
    static std::string test, dir;
    const std::string current = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    if (current != test) {
        test = current;
        dir = test::scratchDir("file_camera-" + current);
    }
    return dir;
}

// Writes a small y4m clip of `frames` frames whose luma is the frame number everywhere.
std::string writeY4m(const std::string& name, int w, int h, int frames,
                     const std::string& header = "") {
    const std::string path = clipDir() + "/" + name;
    std::ofstream out(path, std::ios::binary);
    out << (header.empty() ? "YUV4MPEG2 W" + std::to_string(w) + " H" + std::to_string(h) +
                                 " F25:1 Ip A1:1 C420jpeg"
                           : header)
        << "\n";
    const std::string luma(static_cast<size_t>(w) * h, '\0');
    const std::string chroma(static_cast<size_t>((w + 1) / 2) * ((h + 1) / 2), '\x80');
    for (int i = 0; i < frames; ++i) {
        out << "FRAME\n" << std::string(luma.size(), static_cast<char>(i)) << chroma << chroma;
    }
    return path;
}

TEST(FileCamera, DecodesTheRealClipAsFfprobeCountsIt) {
    const std::string probe = ffprobe(kClip);
    ASSERT_FALSE(probe.empty()) << "ffprobe (Debian package ffmpeg) is needed for this test";
    auto camera = open("file:" + kClip + "?pace=consumer");
    ASSERT_TRUE(camera);
    long frames = 0;
    int width = 0, height = 0;
    uint64_t lastSeq = 0;
    double meanLuma = 0;
    for (;;) {
        FrameRef frame;
        const CaptureStatus st = camera->capture(frame, 2000);
        if (st == CaptureStatus::EndOfStream) break;
        ASSERT_EQ(st, CaptureStatus::Ok) << camera->error();
        width = frame->width;
        height = frame->height;
        EXPECT_EQ(frame->format, PixelFormat::I420);
        if (frames > 0) {
            EXPECT_EQ(frame->sequence, lastSeq + 1);
        }
        lastSeq = frame->sequence;
        const GrayView y = frame->luma();
        long sum = 0;
        for (int r = 0; r < y.height(); ++r)
            for (int c = 0; c < y.width(); ++c) sum += y(c, r);
        meanLuma += static_cast<double>(sum) / (y.width() * y.height());
        ++frames;
    }
    EXPECT_EQ(std::to_string(width) + "," + std::to_string(height) + "," + std::to_string(frames),
              probe);
    // A real picture, not a blank buffer: mean luma of an indoor face clip.
    meanLuma /= static_cast<double>(frames);
    EXPECT_GT(meanLuma, 40);
    EXPECT_LT(meanLuma, 220);
}

TEST(FileCamera, RealtimePaceFollowsTheClipRate) {
    const std::string clip = writeY4m("rate.y4m", 32, 24, 10);  // F25:1 -> 40 ms a frame
    auto camera = open("file:" + clip);
    ASSERT_TRUE(camera);
    FrameRef frame;
    ASSERT_EQ(camera->capture(frame, 1000), CaptureStatus::Ok);
    const int64_t first = frame->timestampUs;
    frame.reset();
    int64_t lastTs = first;
    for (int i = 1; i < 10; ++i) {
        ASSERT_EQ(camera->capture(frame, 1000), CaptureStatus::Ok);
        lastTs = frame->timestampUs;
        frame.reset();
    }
    ASSERT_EQ(camera->capture(frame, 1000), CaptureStatus::EndOfStream);
    // Nine intervals of 40 ms at least (a lower bound: a loaded machine only delays).
    ASSERT_EQ(camera->capture(frame, 1000), CaptureStatus::EndOfStream);
    EXPECT_GE(lastTs - first, 9 * 40000 - 2000);
}

TEST(FileCamera, Y4mFramesArriveInOrderAndLoop) {
    const std::string clip = writeY4m("loop.y4m", 17, 9, 3);  // odd sizes on purpose
    auto camera = open("file:" + clip + "?pace=consumer&loop=1");
    ASSERT_TRUE(camera);
    EXPECT_EQ(camera->info().frameCount, 3);
    for (int i = 0; i < 7; ++i) {
        FrameRef frame;
        ASSERT_EQ(camera->capture(frame, 1000), CaptureStatus::Ok) << camera->error();
        EXPECT_EQ(frame->width, 17);
        EXPECT_EQ(frame->height, 9);
        EXPECT_EQ(frame->luma()(16, 8), i % 3) << "frame " << i;
        EXPECT_EQ(frame->sequence, static_cast<uint64_t>(i));
    }
}

TEST(FileCamera, ConsumerPaceWaitsForTheReleaseOfEveryFrame) {
    const std::string clip = writeY4m("hold.y4m", 16, 16, 5);
    auto camera = open("file:" + clip + "?pace=consumer");
    ASSERT_TRUE(camera);
    FrameRef held;
    ASSERT_EQ(camera->capture(held, 1000), CaptureStatus::Ok);
    FrameRef next;
    // Nothing is dropped; waiting for the consumer is not a stall of the camera.
    EXPECT_EQ(camera->capture(next, 50), CaptureStatus::Starved);
    held.reset();
    ASSERT_EQ(camera->capture(next, 1000), CaptureStatus::Ok);
    EXPECT_EQ(next->luma()(0, 0), 1);
}

// Under pace=consumer the frames carry the clip's own times (F25:1: 40 ms apart), however
// fast or slow they are taken: here the second is taken at once, the third after 120 ms.
TEST(FileCamera, ConsumerPaceStampsTheClipsOwnTime) {
    const std::string clip = writeY4m("stamps.y4m", 16, 16, 3);
    auto camera = open("file:" + clip + "?pace=consumer");
    ASSERT_TRUE(camera);
    int64_t stamps[3];
    for (int i = 0; i < 3; ++i) {
        if (i == 2) std::this_thread::sleep_for(std::chrono::milliseconds(120));
        FrameRef f;
        ASSERT_EQ(camera->capture(f, 1000), CaptureStatus::Ok);
        stamps[i] = f->timestampUs;
    }
    EXPECT_EQ(stamps[1] - stamps[0], 40000);
    EXPECT_EQ(stamps[2] - stamps[0], 80000);
}

// skip=2 plays frames 0, 3, 6, ... of the clip at a third of its rate (F25:1: 120 ms apart),
// with sequence numbers of their own, and loops on the same stride.
TEST(FileCamera, SkipPlaysEveryNthFrameAtTheLowerRate) {
    const std::string clip = writeY4m("skip.y4m", 16, 16, 8);
    auto camera = open("file:" + clip + "?pace=consumer&skip=2");
    ASSERT_TRUE(camera);
    EXPECT_EQ(camera->info().frameCount, 3);
    EXPECT_DOUBLE_EQ(camera->info().fps, 25.0 / 3);
    int64_t first = 0;
    for (int i = 0; i < 3; ++i) {
        FrameRef f;
        ASSERT_EQ(camera->capture(f, 1000), CaptureStatus::Ok) << camera->error();
        EXPECT_EQ(f->luma()(0, 0), 3 * i);
        EXPECT_EQ(f->sequence, static_cast<uint64_t>(i));
        if (i == 0) first = f->timestampUs;
        EXPECT_EQ(f->timestampUs - first, 120000 * i);
    }
    FrameRef end;
    EXPECT_EQ(camera->capture(end, 1000), CaptureStatus::EndOfStream);

    auto looping = open("file:" + clip + "?pace=consumer&skip=2&loop=1");
    ASSERT_TRUE(looping);
    for (const int expected : {0, 3, 6, 1, 4, 7, 2}) {  // 8 frames, taken on a stride of 3
        FrameRef f;
        ASSERT_EQ(looping->capture(f, 1000), CaptureStatus::Ok) << looping->error();
        EXPECT_EQ(f->luma()(0, 0), expected);
    }
    EXPECT_FALSE(openCamera("file:" + clip + "?skip=-1", CameraConfig{}).ok());
    EXPECT_FALSE(openCamera("file:" + clip + "?skip=x", CameraConfig{}).ok());
}

TEST(FileCamera, InjectedFaultsHappenOnceAtTheirFrame) {
    const std::string clip = writeY4m("faults.y4m", 16, 16, 20);
    auto camera = open("file:" + clip +
                       "?pace=consumer&stall_at=2&stall_ms=150&corrupt_at=4&disconnect_at=6"
                       "&reconnect_ms=200");
    ASSERT_TRUE(camera);
    FrameRef f;
    for (int i = 0; i < 2; ++i) {
        ASSERT_EQ(camera->capture(f, 1000), CaptureStatus::Ok);
        EXPECT_FALSE(f->corrupt);
    }
    f.reset();
    // The stall: nothing for 150 ms, then frames again.
    const int64_t stallStart = monotonicUs();
    EXPECT_EQ(camera->capture(f, 50), CaptureStatus::Timeout);
    CaptureStatus st;
    while ((st = camera->capture(f, 50)) == CaptureStatus::Timeout) {
    }
    ASSERT_EQ(st, CaptureStatus::Ok);
    EXPECT_GE(monotonicUs() - stallStart, 140000);
    EXPECT_EQ(f->sequence, 2u);
    f.reset();
    ASSERT_EQ(camera->capture(f, 1000), CaptureStatus::Ok);  // frame 3
    f.reset();
    ASSERT_EQ(camera->capture(f, 1000), CaptureStatus::Ok);  // frame 4: damaged
    EXPECT_TRUE(f->corrupt);
    f.reset();
    ASSERT_EQ(camera->capture(f, 1000), CaptureStatus::Ok);  // frame 5
    EXPECT_FALSE(f->corrupt);
    f.reset();
    // The disconnect: reported, the device is absent for 200 ms, then comes back.
    EXPECT_EQ(camera->capture(f, 1000), CaptureStatus::Disconnected);
    EXPECT_NE(camera->error().find("disconnected"), std::string::npos);
    camera->stop();
    auto s = camera->start();
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.error().find("not present"), std::string::npos) << s.error();
    const int64_t until = monotonicUs() + 2000000;
    while (!(s = camera->start()) && monotonicUs() < until) usleep(20000);
    ASSERT_TRUE(s.ok()) << s.error();
    ASSERT_EQ(camera->capture(f, 1000), CaptureStatus::Ok);
    EXPECT_EQ(f->sequence, 6u);
    EXPECT_EQ(f->luma()(0, 0), 6);
}

// stall_drops=1: the stall loses the frames a live camera would not have delivered in it
// (200 ms at 25 fps: 5), so the frame after it is 5 frames on in the clip and, consumer-paced,
// in the clip's clock; the sequence numbers stay those of the delivered frames.
TEST(FileCamera, AStallThatDropsLosesItsFramesAndMovesTheClock) {
    const std::string clip = writeY4m("stall_drops.y4m", 16, 16, 20);
    auto camera = open("file:" + clip + "?pace=consumer&stall_at=2&stall_ms=200&stall_drops=1");
    ASSERT_TRUE(camera);
    FrameRef f;
    int64_t first = 0;
    for (int i = 0; i < 2; ++i) {
        ASSERT_EQ(camera->capture(f, 1000), CaptureStatus::Ok);
        if (i == 0) first = f->timestampUs;
        f.reset();
    }
    CaptureStatus st;
    while ((st = camera->capture(f, 50)) == CaptureStatus::Timeout) {
    }
    ASSERT_EQ(st, CaptureStatus::Ok) << camera->error();
    EXPECT_EQ(f->sequence, 2u);
    EXPECT_EQ(f->luma()(0, 0), 7);
    EXPECT_EQ(f->timestampUs - first, 7 * 40000);
    f.reset();
    int rest = 0;
    while ((st = camera->capture(f, 1000)) == CaptureStatus::Ok) {
        ++rest;
        f.reset();
    }
    EXPECT_EQ(st, CaptureStatus::EndOfStream);
    EXPECT_EQ(rest, 20 - 8);  // frames 8..19
    EXPECT_FALSE(openCamera("file:" + clip + "?stall_drops=2", CameraConfig{}).ok());
}

TEST(FileCamera, CorruptCountDamagesThatManyFramesInARow) {
    const std::string clip = writeY4m("damaged_run.y4m", 16, 16, 10);
    auto camera = open("file:" + clip + "?pace=consumer&corrupt_at=3&corrupt_count=4");
    ASSERT_TRUE(camera);
    for (int i = 0; i < 10; ++i) {
        FrameRef f;
        ASSERT_EQ(camera->capture(f, 1000), CaptureStatus::Ok) << i;
        EXPECT_EQ(f->sequence, static_cast<uint64_t>(i));
        EXPECT_EQ(f->corrupt, i >= 3 && i <= 6) << "frame " << i;
    }
}

// faults_every=N (for soak runs): every fault again once in every N delivered frames, at
// the same offsets; a fault at or past N could never happen and is refused.
TEST(FileCamera, FaultsEveryRepeatsEachFaultOncePerPeriod) {
    const std::string clip = writeY4m("faults_every.y4m", 16, 16, 12);
    auto camera = open("file:" + clip +
                       "?pace=consumer&faults_every=4&corrupt_at=1&disconnect_at=3&reconnect_ms=0"
                       "&stall_at=2&stall_ms=30");
    ASSERT_TRUE(camera);
    std::vector<uint64_t> damaged;
    int disconnects = 0, stalls = 0;
    uint64_t next = 0;
    for (int calls = 0; calls < 200; ++calls) {
        FrameRef f;
        const CaptureStatus st = camera->capture(f, 10);
        if (st == CaptureStatus::EndOfStream) break;
        if (st == CaptureStatus::Timeout) {
            ++stalls;
            continue;
        }
        if (st == CaptureStatus::Disconnected) {
            ++disconnects;
            camera->stop();
            ASSERT_TRUE(camera->start().ok());
            continue;
        }
        ASSERT_EQ(st, CaptureStatus::Ok) << camera->error();
        EXPECT_EQ(f->sequence, next++);
        if (f->corrupt) damaged.push_back(f->sequence);
    }
    EXPECT_EQ(next, 12u);
    EXPECT_EQ(damaged, (std::vector<uint64_t>{1, 5, 9}));
    EXPECT_EQ(disconnects, 3);  // before frames 3, 7 and 11
    EXPECT_GE(stalls, 3);       // 30 ms each, in 10 ms waits, before frames 2, 6 and 10
    EXPECT_FALSE(openCamera("file:" + clip + "?faults_every=4&corrupt_at=4", CameraConfig{}).ok());
    EXPECT_FALSE(
        openCamera("file:" + clip + "?faults_every=4&corrupt_at=2&corrupt_count=3", CameraConfig{})
            .ok());
    EXPECT_FALSE(openCamera("file:" + clip + "?faults_every=-1", CameraConfig{}).ok());
}

TEST(FileCamera, TruncatedY4mIsAnErrorNamingTheFrame) {
    std::string clip = writeY4m("cut.y4m", 16, 16, 3);
    std::filesystem::resize_file(clip, std::filesystem::file_size(clip) - 100);
    auto camera = open("file:" + clip + "?pace=consumer");
    ASSERT_TRUE(camera);
    FrameRef f;
    ASSERT_EQ(camera->capture(f, 1000), CaptureStatus::Ok);
    f.reset();
    ASSERT_EQ(camera->capture(f, 1000), CaptureStatus::Ok);
    f.reset();
    EXPECT_EQ(camera->capture(f, 1000), CaptureStatus::Error);
    EXPECT_NE(camera->error().find("frame 2 is truncated"), std::string::npos) << camera->error();
}

// Plays `uri` to its end: the status that ended it, and how many frames came before.
CaptureStatus playToTheEnd(Camera& camera, long& frames) {
    frames = 0;
    for (;;) {
        FrameRef f;
        const CaptureStatus st = camera.capture(f, 2000);
        if (st != CaptureStatus::Ok) return st;
        ++frames;
    }
}

// A copy of the first half of `source` (the probe cut clips at an arbitrary byte).
std::string firstHalfOf(const std::string& source, const std::string& name) {
    const std::string path = clipDir() + "/" + name;
    std::ifstream in(source, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    return path;
}

// A clip cut short is damaged, as the README says, not a shorter clip: the MPEG program
// stream ends inside a packet the demuxer marks corrupt, the MP4 (index at the front)
// lists frames the file no longer holds. Both play what they hold first.
TEST(FileCamera, ClipsCutShortAreAnErrorAfterTheirLastWholeFrame) {
    struct Case {
        std::string source, name, expect;
    } cases[] = {
        {kClip, "half.mpg", "is truncated (the file ends inside it)"},
        {test::dataPath("independent_clips/salley.mp4"), "half.mp4", "truncated"},
    };
    for (const Case& c : cases) {
        const std::string cut = firstHalfOf(c.source, c.name);
        auto camera = open("file:" + cut + "?pace=consumer");
        ASSERT_TRUE(camera);
        long frames = 0;
        EXPECT_EQ(playToTheEnd(*camera, frames), CaptureStatus::Error) << c.name;
        EXPECT_GT(frames, 20) << c.name << ": the frames before the cut are played";
        EXPECT_NE(camera->error().find(c.expect), std::string::npos) << camera->error();
        EXPECT_NE(camera->error().find(cut), std::string::npos) << camera->error();
    }
    // The whole clips still end as clips do.
    for (const std::string& whole : {kClip, test::dataPath("independent_clips/salley.mp4")}) {
        auto camera = open("file:" + whole + "?pace=consumer");
        ASSERT_TRUE(camera);
        long frames = 0;
        EXPECT_EQ(playToTheEnd(*camera, frames), CaptureStatus::EndOfStream) << camera->error();
    }
}

TEST(FileCamera, AClipWithoutFramesIsAnError) {
    const std::string headerOnly = writeY4m("header_only.y4m", 16, 16, 0);
    auto camera = open("file:" + headerOnly + "?pace=consumer");
    ASSERT_TRUE(camera);
    long frames = 0;
    EXPECT_EQ(playToTheEnd(*camera, frames), CaptureStatus::Error);
    EXPECT_EQ(frames, 0);
    EXPECT_NE(camera->error().find("header_only.y4m: no frames in the clip"), std::string::npos)
        << camera->error();
}

// What is not a regular file or a folder is refused when the camera starts, never read
// (/dev/zero would be read without end, a FIFO would block the capture thread).
TEST(FileCamera, DevicesAndFifosAreRefusedAsClips) {
    const std::string fifo = clipDir() + "/clip.y4m";
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    const std::pair<std::string, std::string> cases[] = {
        {"/dev/zero", "/dev/zero: not a regular file (a character device) or a folder of images"},
        {fifo, fifo + ": not a regular file (a FIFO) or a folder of images"},
    };
    for (const auto& [path, expect] : cases) {
        auto camera = openCamera("file:" + path, CameraConfig{});
        ASSERT_TRUE(camera.ok()) << camera.error();
        const auto s = (*camera)->start();
        ASSERT_FALSE(s.ok()) << path;
        EXPECT_NE(s.error().find(expect), std::string::npos) << s.error();
    }
}

// Images are limited to the clips' 8192 on a side, checked in the header before a pixel is
// decoded (a larger one would take gigabytes and seconds to decode).
TEST(FileCamera, AnImageLargerThanTheLimitIsRefusedBeforeDecoding) {
    const std::string dir = test::scratchDir("file_camera_large_image");
    RgbImage wide;
    wide.width = kMaxImageSide + 8;
    wide.height = 2;
    wide.pixels.assign(static_cast<size_t>(wide.width) * wide.height * 3, 100);
    ASSERT_TRUE(savePng(dir + "/wide.png", wide).ok());
    auto camera = openCamera("file:" + dir, CameraConfig{});
    ASSERT_TRUE(camera.ok()) << camera.error();
    const auto s = (*camera)->start();
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.error().find("wide.png: 8200x2 is larger than 8192 on a side"), std::string::npos)
        << s.error();
}

TEST(FileCamera, BadClipsAndUrisFailAtOpenWithOneLine) {
    struct Case {
        std::string uri;
        std::string expect;
    };
    const std::string dir = test::scratchDir("file_camera_bad");
    { std::ofstream(dir + "/junk.mp4") << "this is not a video"; }
    const std::string bad422 = writeY4m("c422.y4m", 16, 16, 1, "YUV4MPEG2 W16 H16 F25:1 C422");
    const Case cases[] = {
        {"file:/nonexistent/clip.mp4", "no such file"},
        {"file:" + dir + "/junk.mp4", "junk.mp4"},
        {"file:" + bad422, "not supported"},
        {"file:" + kClip + "?pace=warp", "pace='warp'"},
        {"file:" + kClip + "?stall_at=x", "stall_at='x' is not an integer"},
        {"file:" + kClip + "?corrupt_at=5&corrupt_count=0", "corrupt_count=0 is out of range"},
        {"file:" + kClip + "?colour=red", "unknown parameter 'colour'"},
        {"file:", "missing path"},
        {"file:" + dir, "no .png or .jpg images"},
    };
    for (const Case& c : cases) {
        auto camera = openCamera(c.uri, CameraConfig{});
        std::string error;
        if (camera.ok()) {
            auto s = (*camera)->start();
            ASSERT_FALSE(s.ok()) << c.uri;
            error = s.error();
        } else {
            error = camera.error();
        }
        EXPECT_NE(error.find(c.expect), std::string::npos) << c.uri << " -> " << error;
        EXPECT_EQ(error.find('\n'), std::string::npos) << "one line: " << error;
    }
}

TEST(Y4mHeader, ParsesTheFieldsAndRejectsNonsense) {
    auto h = parseY4mHeader("YUV4MPEG2 W320 H240 F30000:1001 Ip A1:1 C420jpeg XYSCSS=420JPEG");
    ASSERT_TRUE(h.ok()) << h.error();
    EXPECT_EQ(h->width, 320);
    EXPECT_EQ(h->height, 240);
    EXPECT_EQ(h->fpsNum, 30000);
    EXPECT_EQ(h->fpsDen, 1001);
    EXPECT_FALSE(h->mono);
    EXPECT_TRUE(parseY4mHeader("YUV4MPEG2 W8 H8 Cmono")->mono);
    for (const char* good : {"C420", "C420jpeg", "C420paldv", "C420mpeg2"})
        EXPECT_TRUE(parseY4mHeader(std::string("YUV4MPEG2 W8 H8 ") + good).ok()) << good;
    // 10- and 12-bit samples (two bytes each) are named as not supported, not read as 8-bit.
    const auto deep = parseY4mHeader("YUV4MPEG2 W8 H8 C420p10");
    ASSERT_FALSE(deep.ok());
    EXPECT_EQ(deep.error(), "colour space '420p10' is not supported (only 8-bit 4:2:0 and mono)");
    for (const char* bad :
         {"", "YUV4MPEG", "YUV4MPEG2 H240 F30:1", "YUV4MPEG2 W0 H240", "YUV4MPEG2 W320 H-1",
          "YUV4MPEG2 W99999 H2", "YUV4MPEG2 W2 H2 F30:0", "YUV4MPEG2 W2 H2 Fx", "YUV4MPEG2 W2x H2",
          "YUV4MPEG2 W2 H2 C444", "YUV4MPEG2 W2 H2 C420p10", "YUV4MPEG2 W2 H2 C420p12",
          "YUV4MPEG2 W2 H2 C420p16", "YUV4MPEG2 W2 H2 C420x"}) {
        auto r = parseY4mHeader(bad);
        EXPECT_FALSE(r.ok()) << "accepted: '" << bad << "'";
    }
}

}  // namespace
}  // namespace am::hal

namespace am::hal {
namespace {

TEST(FileCamera, AFolderOfImagesPlaysInNameOrder) {
    const std::string dir = test::scratchDir("file_camera_folder");
    for (int i = 0; i < 3; ++i) {
        RgbImage image;
        image.width = 24;
        image.height = 16;
        image.pixels.assign(24 * 16 * 3, static_cast<uint8_t>(60 + 60 * i));
        ASSERT_TRUE(savePng(dir + "/img_" + std::to_string(2 - i) + ".png", image).ok());
    }
    auto camera = open("file:" + dir + "?pace=consumer");
    ASSERT_TRUE(camera);
    EXPECT_EQ(camera->info().frameCount, 3);
    int previous = 1000;
    for (int i = 0; i < 3; ++i) {
        FrameRef frame;
        ASSERT_EQ(camera->capture(frame, 1000), CaptureStatus::Ok) << camera->error();
        EXPECT_EQ(frame->width, 24);
        const int luma = frame->luma()(5, 5);
        EXPECT_LT(luma, previous) << "img_0 (brightest) first, then img_1, img_2";
        previous = luma;
    }
    FrameRef frame;
    EXPECT_EQ(camera->capture(frame, 1000), CaptureStatus::EndOfStream);
}

}  // namespace
}  // namespace am::hal
