// label-with-dlib: 68-point labels for face photos, made by dlib's frontal face detector and
// its shape_predictor_68_face_landmarks model, written as dlib imglab XML (what
// `avatar-tool train-landmarks` reads). The landmark cascade's first training set,
// tests/data/faces/training_with_face_landmarks.xml, was labelled by this same model; this
// program labels more photos the same way. It is an offline labelling step, like the XML
// itself: nothing it links reaches the firmware.
//
//   label-with-dlib [--upsample N] OUT.xml IMAGE...
//
// Every face dlib's detector finds (after N 2x upsamplings, default 1) is written with its
// box and 68 parts; an image where it finds none is named on stderr and left out. Image paths
// are written as given, so give them absolute or relative to OUT.xml's folder.
#include <dlib/array2d.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/image_processing/shape_predictor.h>
#include <dlib/image_transforms.h>
#include <dlib/serialize.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "core/image_io.h"

namespace {

int usage() {
    std::fprintf(stderr, "usage: label-with-dlib [--upsample N] OUT.xml IMAGE...\n");
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    int upsample = 1, first = 1;
    if (argc > 2 && std::string(argv[1]) == "--upsample") {
        upsample = std::atoi(argv[2]);
        if (upsample < 0 || upsample > 3) {
            std::fprintf(stderr, "label-with-dlib: --upsample %s outside 0..3\n", argv[2]);
            return 2;
        }
        first = 3;
    }
    if (argc - first < 2) return usage();
    const std::string outPath = argv[first];

    dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
    dlib::shape_predictor model;
    try {
        dlib::deserialize(AM_DLIB_SHAPE_MODEL) >> model;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "label-with-dlib: %s: %s\n", AM_DLIB_SHAPE_MODEL, e.what());
        return 1;
    }
    std::FILE* out = std::fopen(outPath.c_str(), "w");
    if (!out) {
        std::fprintf(stderr, "label-with-dlib: %s: cannot create\n", outPath.c_str());
        return 1;
    }
    std::fprintf(out,
                 "<?xml version='1.0' encoding='ISO-8859-1'?>\n<dataset>\n<name>labelled by "
                 "label-with-dlib (dlib frontal_face_detector, "
                 "shape_predictor_68_face_landmarks)</name>\n<images>\n");
    int faces = 0, images = 0, missed = 0;
    for (int a = first + 1; a < argc; ++a) {
        auto grey = am::loadGray(argv[a]);
        if (!grey) {
            std::fprintf(stderr, "label-with-dlib: %s\n", grey.error().c_str());
            std::fclose(out);
            return 1;
        }
        dlib::array2d<unsigned char> img(grey->height(), grey->width());
        for (int y = 0; y < grey->height(); ++y)
            for (int x = 0; x < grey->width(); ++x) img[y][x] = (*grey)(x, y);
        double scale = 1.0;
        for (int u = 0; u < upsample; ++u) {
            dlib::pyramid_up(img);
            scale *= 2.0;
        }
        const std::vector<dlib::rectangle> boxes = detector(img);
        if (boxes.empty()) {
            std::fprintf(stderr, "label-with-dlib: %s: no face found, left out\n", argv[a]);
            ++missed;
            continue;
        }
        std::fprintf(out, "  <image file='%s'>\n", argv[a]);
        for (const dlib::rectangle& r : boxes) {
            const dlib::full_object_detection shape = model(img, r);
            const auto px = [&](double v) { return static_cast<long>(v / scale + 0.5); };
            std::fprintf(out, "    <box top='%ld' left='%ld' width='%ld' height='%ld'>\n",
                         px(static_cast<double>(r.top())), px(static_cast<double>(r.left())),
                         px(static_cast<double>(r.width())), px(static_cast<double>(r.height())));
            for (unsigned long p = 0; p < shape.num_parts(); ++p)
                std::fprintf(out, "      <part name='%02lu' x='%ld' y='%ld'/>\n", p,
                             px(static_cast<double>(shape.part(p).x())),
                             px(static_cast<double>(shape.part(p).y())));
            std::fprintf(out, "    </box>\n");
            ++faces;
        }
        std::fprintf(out, "  </image>\n");
        ++images;
    }
    std::fprintf(out, "</images>\n</dataset>\n");
    if (std::fclose(out) != 0) {
        std::fprintf(stderr, "label-with-dlib: %s: write failed\n", outPath.c_str());
        return 1;
    }
    std::printf("label-with-dlib: %d faces in %d images written to %s; %d images without a face\n",
                faces, images, outPath.c_str(), missed);
    return 0;
}
