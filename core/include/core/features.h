// The facial feature points shared by vision (detection, tracking), render (the avatar's
// control vertices), the track CSV and the tools. Right and left are the SUBJECT's.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace am {

enum class Feature : int {
    REyeOuter,
    REyeInner,
    REyeTop,
    REyeBottom,
    LEyeOuter,
    LEyeInner,
    LEyeTop,
    LEyeBottom,
    RBrowOuter,
    RBrowInner,
    LBrowOuter,
    LBrowInner,
    MouthRight,
    MouthLeft,
    LipTop,
    LipBottom,
    NoseTip,
};

inline constexpr int kFeatureCount = 17;

inline constexpr std::array<std::string_view, kFeatureCount> kFeatureNames = {
    "r_eye_outer", "r_eye_inner",  "r_eye_top",    "r_eye_bottom", "l_eye_outer",  "l_eye_inner",
    "l_eye_top",   "l_eye_bottom", "r_brow_outer", "r_brow_inner", "l_brow_outer", "l_brow_inner",
    "mouth_right", "mouth_left",   "lip_top",      "lip_bottom",   "nose_tip",
};

// Each feature in the iBUG 68-point scheme (0-based): the mean of these one or two points.
struct Ibug68Source {
    int a;
    int b;  // equal to a when the feature is a single point
};
inline constexpr std::array<Ibug68Source, kFeatureCount> kFeatureFromIbug68 = {{
    {36, 36},
    {39, 39},
    {37, 38},
    {40, 41},
    {45, 45},
    {42, 42},
    {43, 44},
    {46, 47},
    {17, 17},
    {21, 21},
    {26, 26},
    {22, 22},
    {48, 48},
    {54, 54},
    {51, 51},
    {57, 57},
    {30, 30},
}};

inline std::string_view featureName(Feature f) {
    return kFeatureNames[static_cast<int>(f)];
}

inline std::optional<Feature> featureFromName(std::string_view name) {
    for (int i = 0; i < kFeatureCount; ++i)
        if (kFeatureNames[i] == name) return static_cast<Feature>(i);
    return std::nullopt;
}

// The header line of --track-csv and --truth-csv (ARCHITECTURE.md): the pose columns, then
// NAME_x,NAME_y for each feature in the order above.
inline std::string trackCsvHeader() {
    std::string h = "frame,t_us,state,yaw_deg,pitch_deg,roll_deg,tx_mm,ty_mm,tz_mm";
    for (std::string_view name : kFeatureNames) {
        h += ",";
        h += name;
        h += "_x,";
        h += name;
        h += "_y";
    }
    return h;
}

}  // namespace am
