// The landmark cascade's sizes shared by its fit (landmarks.cpp) and its training
// (landmark_training.cpp).
#pragma once

namespace am::vision {

constexpr int kPoints = 68;
constexpr int kCoords = 2 * kPoints;
constexpr int kMaxBins = 16;
constexpr int kMaxCells = 4;

}  // namespace am::vision
