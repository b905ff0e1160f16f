// Eigenfaces: PCA on synthetic data with a known subspace, the patch sampling, the shipped
// basis (orthonormal, faces near face space, noise far from it).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/image_io.h"
#include "test_data.h"
#include "vision/eigenface.h"

namespace am::vision {
namespace {

const std::string kAssets = std::string(AM_SOURCE_DIR) + "/assets";

TEST(Eigenface, IntegralImageAndPatchSamplingAverageExactly) {
    GrayImage img(8, 6);
    for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 8; ++x) img(x, y) = static_cast<uint8_t>(10 * x + y);
    IntegralImage ii;
    ii.compute(img.view());
    EXPECT_EQ(ii.sum(0, 0, 8, 6), [&] {
        uint32_t s = 0;
        for (int y = 0; y < 6; ++y)
            for (int x = 0; x < 8; ++x) s += img(x, y);
        return s;
    }());
    EXPECT_EQ(ii.sum(2, 1, 4, 3),
              static_cast<uint32_t>(img(2, 1) + img(3, 1) + img(2, 2) + img(3, 2)));
    std::vector<float> patch(4);
    samplePatch(ii, BoxF{0, 0, 8, 6}, 2, patch);  // four 4x3 cells
    EXPECT_FLOAT_EQ(patch[0], 10 * 1.5f + 1.0f);
    EXPECT_FLOAT_EQ(patch[3], 10 * 5.5f + 4.0f);
}

// kPatchPlane removes a lighting ramp: a checkerboard on a ramp comes out as the same
// checkerboard normalised, and a pure ramp comes out flat (returned 0: no contrast left).
TEST(Eigenface, PlaneFlagRemovesALightingRamp) {
    const int n = 16;
    std::vector<float> onRamp(n * n), alone(n * n), ramp(n * n);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const float check = ((x + y) % 2) ? 20.0f : -20.0f;
            const float r = 4.0f * static_cast<float>(x) - 2.5f * static_cast<float>(y);
            onRamp[y * n + x] = 100 + r + check;
            alone[y * n + x] = 100 + check;
            ramp[y * n + x] = 100 + r;
        }
    ASSERT_GT(preparePatch(onRamp, n, kPatchPlane), 0.0f);
    ASSERT_GT(preparePatch(alone, n, 0), 0.0f);
    double maxErr = 0;
    for (int i = 0; i < n * n; ++i)
        maxErr = std::max(maxErr, std::fabs(static_cast<double>(onRamp[i] - alone[i])));
    // The checkerboard has a tiny plane component itself (n even), hence not exactly 0.
    EXPECT_LT(maxErr, 0.05);
    EXPECT_EQ(preparePatch(ramp, n, kPatchPlane), 0.0f);
}

// With more training faces than pixels, PCA goes through the n x n covariance instead of
// the m x m Gram matrix; both must find the same subspace.
TEST(Eigenface, CovarianceAndGramPcaAgree) {
    const int size = 8, n = size * size;
    std::mt19937 rng(7);
    std::normal_distribution<float> g(0.0f, 1.0f);
    std::vector<std::vector<float>> dirs(3, std::vector<float>(n));
    for (auto& d : dirs)
        for (float& v : d) v = g(rng);
    auto make = [&](int m) {
        std::vector<std::vector<float>> faces;
        std::mt19937 r2(11);
        std::normal_distribution<float> c(0.0f, 1.0f);
        for (int j = 0; j < m; ++j) {
            std::vector<float> f(n, 0.0f);
            const float a = 3 * c(r2), b = 2 * c(r2), e = c(r2);
            for (int i = 0; i < n; ++i)
                f[i] = a * dirs[0][i] + b * dirs[1][i] + e * dirs[2][i] + 0.01f * c(r2);
            faces.push_back(f);
        }
        return faces;
    };
    auto few = Eigenfaces::train(make(40), size, 3, 2, 0, BoxF{0, 0, 1, 1});  // 40 < 64: Gram
    auto many =
        Eigenfaces::train(make(400), size, 3, 2, 0, BoxF{0, 0, 1, 1});  // 400 > 64: covariance
    ASSERT_TRUE(few.ok()) << few.error();
    ASSERT_TRUE(many.ok()) << many.error();
    // Every basis vector of one lies in the span of the other.
    for (int a = 0; a < 3; ++a) {
        double inSpan = 0;
        for (int b = 0; b < 3; ++b) {
            double dot = 0;
            for (int i = 0; i < n; ++i) dot += few->basis(a)[i] * many->basis(b)[i];
            inSpan += dot * dot;
        }
        EXPECT_GT(inSpan, 0.99) << "eigenface " << a;
    }
}

TEST(Eigenface, PreparePatchGivesZeroMeanUnitEnergy) {
    std::vector<float> p(16 * 16);
    for (size_t i = 0; i < p.size(); ++i) p[i] = static_cast<float>(i % 16) * 3 + 40;
    const float sd = preparePatch(p, 16, 0);
    EXPECT_GT(sd, 10);
    double s = 0, s2 = 0;
    for (float v : p) {
        s += v;
        s2 += v * v;
    }
    EXPECT_NEAR(s / p.size(), 0, 1e-5);
    EXPECT_NEAR(s2 / p.size(), 1, 1e-4);
    std::vector<float> flat(16 * 16, 77.0f);
    EXPECT_EQ(preparePatch(flat, 16, 0), 0.0f);
}

// Training faces drawn from a known 3-dimensional subspace (plus a mean): K = 3 must
// reconstruct any new sample of that subspace, and leave noise unexplained.
TEST(Eigenface, PcaRecoversAKnownSubspace) {
    const int size = 16, n = size * size;
    std::mt19937 rng(3);
    std::normal_distribution<float> g(0, 1);
    std::vector<std::vector<float>> basis(3, std::vector<float>(n));
    for (auto& b : basis)
        for (float& v : b) v = g(rng);
    auto sample = [&] {
        std::vector<float> s(n, 0.0f);
        const float a = g(rng), b = g(rng), c = g(rng);
        for (int i = 0; i < n; ++i)
            s[i] = 0.5f * std::sin(0.1f * i) + a * basis[0][i] + b * basis[1][i] +
                   0.5f * c * basis[2][i];
        return s;
    };
    std::vector<std::vector<float>> faces;
    for (int i = 0; i < 40; ++i) faces.push_back(sample());
    auto eig = Eigenfaces::train(faces, size, 3, 4, 0, BoxF{0, 0, 1, 1});
    ASSERT_TRUE(eig.ok()) << eig.error();
    EXPECT_EQ(eig->count(), 3);
    EXPECT_EQ(eig->templateCount(), 4);
    // Eigenvalues descending; vectors orthonormal (to int16 quantisation).
    EXPECT_GE(eig->eigenvalues()[0], eig->eigenvalues()[1]);
    EXPECT_GE(eig->eigenvalues()[1], eig->eigenvalues()[2]);
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
            double d = 0;
            for (int i = 0; i < n; ++i) d += eig->basis(a)[i] * eig->basis(b)[i];
            EXPECT_NEAR(d, a == b ? 1.0 : 0.0, 1e-3);
        }
    std::vector<float> w(3);
    const std::vector<float> inSpan = sample();
    const EigenScore s = eig->score(inSpan, 3, w);
    EXPECT_LT(s.dffs * n, 1e-2 * n);  // residual ~ quantisation only
    std::vector<float> noise(n);
    for (float& v : noise) v = g(rng);
    const EigenScore sn = eig->score(noise, 3, w);
    EXPECT_GT(sn.dffs, 0.9f);
    // Fewer eigenfaces explain less.
    EXPECT_GT(eig->score(inSpan, 1, w).dffs, s.dffs);
}

TEST(Eigenface, ShippedBasisIsOrthonormalAndSeparatesFacesFromNoise) {
    auto eig = Eigenfaces::load(kAssets + "/eigenfaces.bin");
    ASSERT_TRUE(eig.ok()) << eig.error();
    const int n = eig->pixels();
    for (int a = 0; a < eig->count(); a += 9)
        for (int b = a; b < eig->count(); b += 13) {
            double d = 0;
            for (int i = 0; i < n; ++i) d += eig->basis(a)[i] * eig->basis(b)[i];
            EXPECT_NEAR(d, a == b ? 1.0 : 0.0, 2e-3) << a << "," << b;
        }
    std::vector<float> w(eig->count());
    // The mean face itself lies in face space; noise does not.
    std::vector<float> meanFace(eig->mean().begin(), eig->mean().end());
    EXPECT_LT(eig->score(meanFace, eig->count(), w).dffs, 0.05f);
    std::mt19937 rng(5);
    std::normal_distribution<float> g(0, 1);
    std::vector<float> noise(n);
    for (float& v : noise) v = g(rng);
    EXPECT_GT(eig->score(noise, eig->count(), w).dffs, 0.8f);
}

}  // namespace
}  // namespace am::vision
