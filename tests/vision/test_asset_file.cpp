// The binary asset container and both asset loaders: round trips, and every truncation and
// random corruption must fail cleanly with a message naming the file.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "asset_file.h"
#include "core/crc32.h"
#include "test_data.h"
#include "vision/eigenface.h"
#include "vision/skin.h"

namespace am::vision {
namespace {

const std::string kAssets = std::string(AM_SOURCE_DIR) + "/assets";

TEST(AssetFile, Crc32MatchesTheStandardCheckValue) {  // core/crc32.h, which both assets use
    const std::string s = "123456789";
    EXPECT_EQ(crc32(std::span(reinterpret_cast<const uint8_t*>(s.data()), s.size())), 0xCBF43926u);
    EXPECT_EQ(crc32({}), 0u);
}

TEST(AssetFile, PackUnpackRoundTrip) {
    const std::vector<uint8_t> payload = {1, 2, 3, 250, 0, 7};
    const auto file = packAsset(fourcc('T', 'E', 'S', 'T'), 3, payload);
    EXPECT_EQ(file.size(), payload.size() + 20);
    auto back = unpackAsset(file, fourcc('T', 'E', 'S', 'T'), 3, "mem");
    ASSERT_TRUE(back.ok()) << back.error();
    EXPECT_EQ(back.value(), payload);
}

TEST(AssetFile, MismatchedKindVersionAndMagicNameTheProblem) {
    const std::vector<uint8_t> payload(10, 42);
    auto file = packAsset(fourcc('S', 'K', 'H', 'T'), 1, payload);
    auto wrongKind = unpackAsset(file, fourcc('E', 'I', 'G', 'F'), 1, "x.bin");
    ASSERT_FALSE(wrongKind.ok());
    EXPECT_NE(wrongKind.error().find("x.bin: wrong asset kind 'SKHT', expected 'EIGF'"),
              std::string::npos)
        << wrongKind.error();
    auto wrongVersion = unpackAsset(file, fourcc('S', 'K', 'H', 'T'), 2, "x.bin");
    ASSERT_FALSE(wrongVersion.ok());
    EXPECT_NE(wrongVersion.error().find("unsupported version 1"), std::string::npos);
    file[0] = 'P';
    auto wrongMagic = unpackAsset(file, fourcc('S', 'K', 'H', 'T'), 1, "x.bin");
    ASSERT_FALSE(wrongMagic.ok());
    EXPECT_NE(wrongMagic.error().find("not an avatar-mirror asset"), std::string::npos);
}

TEST(AssetFile, MissingFileFailsWithThePath) {
    auto r = readAssetFile("/nonexistent/skin.bin", SkinModel::kKind, SkinModel::kVersion);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().find("/nonexistent/skin.bin: cannot open"), std::string::npos);
}

std::vector<uint8_t> fileBytes(const std::string& path) {
    std::vector<uint8_t> out;
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) return out;
    int c;
    while ((c = std::fgetc(f)) != EOF) out.push_back(static_cast<uint8_t>(c));
    std::fclose(f);
    return out;
}

TEST(AssetFile, ShippedSkinTableRoundTripsAndRejectsEveryTruncationAndByteFlip) {
    const std::string path = kAssets + "/skin_ht.bin";
    auto model = SkinModel::load(path);
    ASSERT_TRUE(model.ok()) << model.error();
    const std::string copy = test::scratchDir("asset_skin") + "/skin.bin";
    ASSERT_TRUE(model->save(copy).ok());
    auto again = SkinModel::load(copy);
    ASSERT_TRUE(again.ok()) << again.error();
    EXPECT_TRUE(std::equal(model->table().begin(), model->table().end(), again->table().begin()));
    EXPECT_EQ(again->gate().minChroma, model->gate().minChroma);

    const std::vector<uint8_t> file = fileBytes(path);
    ASSERT_GT(file.size(), 4000u);
    for (size_t n = 0; n < file.size(); ++n) {
        auto r = unpackAsset(std::span(file).first(n), SkinModel::kKind, SkinModel::kVersion, "t");
        ASSERT_FALSE(r.ok()) << "truncated to " << n;
    }
    // Every byte flipped in turn (the CRC catches all single-byte errors).
    std::vector<uint8_t> bad = file;
    for (size_t i = 0; i < bad.size(); ++i) {
        bad[i] ^= 0x5A;
        auto r = unpackAsset(bad, SkinModel::kKind, SkinModel::kVersion, "t");
        ASSERT_FALSE(r.ok()) << "byte " << i;
        bad[i] = file[i];
    }
}

TEST(AssetFile, ShippedEigenfacesRoundTripAndRejectTruncationAndCorruption) {
    const std::string path = kAssets + "/eigenfaces.bin";
    auto eig = Eigenfaces::load(path);
    ASSERT_TRUE(eig.ok()) << eig.error();
    EXPECT_EQ(eig->size(), 32);
    EXPECT_EQ(eig->count(), 70);
    auto again = Eigenfaces::fromBytes(eig->toBytes(), "mem");
    ASSERT_TRUE(again.ok()) << again.error();
    for (int c = 0; c < eig->count(); c += 7)
        for (int i = 0; i < eig->pixels(); i += 31)
            EXPECT_NEAR(again->basis(c)[i], eig->basis(c)[i], 1e-6f);

    const std::vector<uint8_t> file = fileBytes(path);
    ASSERT_GT(file.size(), 100000u);
    for (size_t n = 0; n < file.size(); n += (n < 64 ? 1 : 997)) {
        auto r =
            unpackAsset(std::span(file).first(n), Eigenfaces::kKind, Eigenfaces::kVersion, "t");
        ASSERT_FALSE(r.ok()) << "truncated to " << n;
    }
    std::mt19937 rng(7);
    std::vector<uint8_t> bad = file;
    for (int trial = 0; trial < 300; ++trial) {
        const size_t i = rng() % bad.size();
        const uint8_t flip = static_cast<uint8_t>(1 + rng() % 255);
        bad[i] ^= flip;
        auto r = unpackAsset(bad, Eigenfaces::kKind, Eigenfaces::kVersion, "t");
        ASSERT_FALSE(r.ok()) << "byte " << i;
        bad[i] = file[i];
    }
}

// Payload parsers behind the checksum: random and truncated payloads must give errors (a
// checksum collision or a buggy writer must not crash the loader).
TEST(AssetFile, PayloadParsersSurviveGarbage) {
    auto skin = SkinModel::load(kAssets + "/skin_ht.bin");
    ASSERT_TRUE(skin.ok());
    const std::vector<uint8_t> skinPayload = skin->toBytes();
    for (size_t n = 0; n < skinPayload.size(); ++n)
        EXPECT_FALSE(SkinModel::fromBytes(std::span(skinPayload).first(n), "t").ok());
    auto eig = Eigenfaces::load(kAssets + "/eigenfaces.bin");
    ASSERT_TRUE(eig.ok());
    const std::vector<uint8_t> eigPayload = eig->toBytes();
    for (size_t n = 0; n < eigPayload.size(); n += 101)
        EXPECT_FALSE(Eigenfaces::fromBytes(std::span(eigPayload).first(n), "t").ok());
    std::mt19937 rng(11);
    for (int trial = 0; trial < 2000; ++trial) {
        std::vector<uint8_t> junk(rng() % 300);
        for (auto& b : junk) b = static_cast<uint8_t>(rng());
        (void)SkinModel::fromBytes(junk, "t");  // must not crash; may succeed only if well-formed
        EXPECT_FALSE(Eigenfaces::fromBytes(junk, "t").ok());
    }
    // Header fields corrupted in the eigen payload: size, count, templates, flags, and the
    // sign / exponent byte of each inner-box float.
    for (size_t i : {0, 1, 2, 3, 4, 5, 6, 7, 11, 15, 19, 23}) {
        std::vector<uint8_t> bad = eigPayload;
        bad[i] ^= 0xFF;
        EXPECT_FALSE(Eigenfaces::fromBytes(bad, "t").ok()) << "header byte " << i;
    }
}

}  // namespace
}  // namespace am::vision
