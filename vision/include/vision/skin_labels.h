// Labelled faces for training and evaluation: 68-point iBUG landmarks from dlib imglab XML
// files (<box> with <part> children) or IBUG .pts files, and the skin mask they imply.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/result.h"
#include "vision/track_result.h"

namespace am::vision {

struct LabelledFace {
    Box labelledBox;  // the annotator's box (dlib XML), or the landmark box (.pts)
    std::vector<std::array<float, 2>> points;  // 68 points (x, y) in image pixels, or none
    // Bounding box of the 68 landmarks (the detector's box convention).
    Box landmarkBox() const;
};

struct LabelledImage {
    std::string path;  // the image file
    std::vector<LabelledFace> faces;
};

// dlib imglab XML: every <image file='...'> with its boxes; paths relative to the XML's folder.
Result<std::vector<LabelledImage>> loadDlibXml(const std::string& xmlPath);
// IBUG .pts (68 points); the image is the same name with .jpg or .png next to it.
Result<LabelledImage> loadPts(const std::string& ptsPath);
// Either of the two, by extension (.xml or .pts).
Result<std::vector<LabelledImage>> loadLabels(const std::string& path);

// Marks (255) the skin pixels of one face in a mask of size w x h whose pixels are
// `scale` image pixels wide (2 for a 4:2:0 chroma plane): the face hull (jaw and brows)
// shrunk towards its centre, without eyes, brows and mouth. Cheeks, nose, chin remain.
void rasteriseSkin(const LabelledFace& face, float scale, GrayImage& mask);

}  // namespace am::vision
