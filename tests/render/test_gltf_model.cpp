// CPU tests of the glTF 2.0 loader on files the test writes (common/glb_fixtures.h): what a
// good file gives, and one line naming the file and the reason for each kind of bad file.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "glb_fixtures.h"
#include "render/gltf_model.h"
#include "test_data.h"

namespace am::render {
namespace {

using test::avatarGlb;
using test::GlbWriter;

std::string writeFile(const std::string& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}

Result<GltfModel> loadBytes(const std::string& bytes, const std::string& name = "mem.glb") {
    return loadGltfFromMemory(
        std::span(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()), name);
}

// The error of loading `bytes` from a file, which must fail with one line naming the file.
std::string errorOf(const std::string& bytes, const std::string& dir, const char* name) {
    const std::string path = writeFile(dir + "/" + name, bytes);
    auto model = loadGltf(path);
    EXPECT_FALSE(model.ok()) << name;
    if (model.ok()) return "";
    EXPECT_EQ(model.error().find('\n'), std::string::npos) << model.error();
    EXPECT_EQ(model.error().rfind(path + ": ", 0), 0u) << model.error();
    return model.error();
}

std::string base64(const std::string& bytes) {
    static const char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    for (size_t i = 0; i < bytes.size(); i += 3) {
        uint32_t v = 0;
        for (size_t k = 0; k < 3; ++k)
            v = v << 8 | (i + k < bytes.size() ? static_cast<uint8_t>(bytes[i + k]) : 0);
        for (size_t k = 0; k < 4; ++k)
            out += k <= bytes.size() - i ? digits[(v >> (18 - 6 * k)) & 63] : '=';
    }
    return out;
}

// avatarGlb() as glTF JSON with its buffer in a data: URI.
std::string dataUriGltf() {
    GlbWriter w = avatarGlb();
    w.json["buffers"] = {{{"byteLength", w.bin.size()},
                          {"uri", "data:application/octet-stream;base64," + base64(w.bin)}}};
    return w.json.dump();
}

// Loading `bytes` from a file fails with one line naming the file and holding `reason`.
void expectError(const std::string& bytes, const std::string& dir, const char* name,
                 const std::string& reason) {
    const std::string error = errorOf(bytes, dir, name);
    EXPECT_NE(error.find(reason), std::string::npos) << name << ": " << error;
}

TEST(GltfModel, LoadsPrimitivesMaterialsAndNames) {
    auto model = loadBytes(avatarGlb().glb());
    ASSERT_TRUE(model.ok()) << model.error();
    ASSERT_EQ(model->primitives.size(), 3u);
    EXPECT_EQ(model->vertexCount(), 10);
    EXPECT_EQ(model->triangleCount(), 4);
    const GltfPrimitive& skin = model->primitives[0];
    const GltfPrimitive& teeth = model->primitives[1];
    const GltfPrimitive& eye = model->primitives[2];
    EXPECT_EQ(skin.meshName, "head");
    EXPECT_EQ(skin.nodeName, "head");
    EXPECT_EQ(teeth.meshName, "head");
    EXPECT_EQ(eye.meshName, "eye");
    EXPECT_EQ(eye.nodeName, "eye_l");
    EXPECT_EQ(skin.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
    EXPECT_EQ(eye.indices, (std::vector<uint32_t>{0, 1, 2}));  // non-indexed: in order
    EXPECT_EQ(skin.uvs.size(), 4u);
    EXPECT_TRUE(teeth.uvs.empty());
    EXPECT_FLOAT_EQ(skin.uvs[2].x(), 1.f);
    EXPECT_FLOAT_EQ(skin.uvs[2].y(), 0.f);

    // Materials: the file's two, then the default one the teeth fall back to.
    ASSERT_EQ(model->materials.size(), 3u);
    EXPECT_EQ(model->materials[skin.material].name, "skin");
    EXPECT_EQ(model->materials[eye.material].name, "eyes");
    EXPECT_EQ(model->materials[teeth.material].name, "default");
    EXPECT_TRUE(model->materials[skin.material].baseColorFactor.isApprox(
        Eigen::Vector4f(1.f, 0.8f, 0.7f, 1.f)));
    EXPECT_TRUE(model->materials[eye.material].baseColorFactor.isApprox(
        Eigen::Vector4f(0.1f, 0.2f, 0.3f, 1.f)));
    EXPECT_EQ(model->materials[eye.material].baseColorTexture, -1);
    EXPECT_EQ(model->materials[teeth.material].baseColorTexture, -1);
}

TEST(GltfModel, FlattensNodeTransformsToWorldSpace) {
    auto model = loadBytes(avatarGlb().glb());
    ASSERT_TRUE(model.ok()) << model.error();
    const GltfPrimitive& skin = model->primitives[0];
    const GltfPrimitive& eye = model->primitives[2];
    // root: T(0, 1.5, 0) S(2); head: 90 degrees about +y, which takes +x to -z and +z to +x.
    EXPECT_TRUE(skin.positions[0].isApprox(Eigen::Vector3f(0, 1.5f, 0)));
    EXPECT_TRUE(skin.positions[1].isApprox(Eigen::Vector3f(0, 1.5f, -2)));
    EXPECT_TRUE(skin.positions[2].isApprox(Eigen::Vector3f(0, 3.5f, -2)));
    for (const Eigen::Vector3f& n : skin.normals)
        EXPECT_TRUE(n.isApprox(Eigen::Vector3f(1, 0, 0), 1e-5f)) << n.transpose();
    EXPECT_TRUE(skin.world.col(3).head<3>().isApprox(Eigen::Vector3f(0, 1.5f, 0)));
    // eye_l: the root, then its matrix's translation (0.03, 0, 0.1).
    EXPECT_TRUE(eye.positions[0].isApprox(Eigen::Vector3f(0.06f, 1.5f, 0.2f)));
    EXPECT_TRUE(eye.positions[1].isApprox(Eigen::Vector3f(0.08f, 1.5f, 0.2f)));
    // Normals computed for a primitive without them: the triangle faces +z.
    EXPECT_TRUE(eye.normals[0].isApprox(Eigen::Vector3f(0, 0, 1), 1e-5f))
        << eye.normals[0].transpose();
}

TEST(GltfModel, MirroringNodeKeepsTheWindingOutward) {
    GlbWriter w = avatarGlb();
    w.json["nodes"][1]["scale"] = {-1, 1, 1};
    auto model = loadBytes(w.glb());
    ASSERT_TRUE(model.ok()) << model.error();
    EXPECT_EQ(model->primitives[0].indices, (std::vector<uint32_t>{0, 2, 1, 0, 3, 2}));
}

TEST(GltfModel, DecodesTheBaseColourTextureToRgba) {
    auto model = loadBytes(avatarGlb().glb());
    ASSERT_TRUE(model.ok()) << model.error();
    ASSERT_EQ(model->textures.size(), 1u);
    const GltfTexture& t = model->textures[0];
    EXPECT_EQ(model->materials[0].baseColorTexture, 0);
    EXPECT_EQ(t.name, "skin_albedo");
    EXPECT_EQ(t.width, 2);
    EXPECT_EQ(t.height, 2);
    EXPECT_EQ(t.rgba, test::avatarTexturePixels());
}

TEST(GltfModel, LoadsGltfJsonWithFilesBesideItAndDataUris) {
    const std::string dir = test::scratchDir("gltf_json");
    GlbWriter w = avatarGlb();
    // The buffer and the image in files beside the .gltf, the image by its URI.
    const std::string png = test::encodePng(2, 2, test::avatarTexturePixels());
    writeFile(dir + "/avatar.bin", w.bin);
    writeFile(dir + "/skin albedo.png", png);
    w.json["buffers"] = {{{"byteLength", w.bin.size()}, {"uri", "avatar.bin"}}};
    w.json["images"] = {{{"name", "skin_albedo"}, {"uri", "skin%20albedo.png"}}};
    auto model = loadGltf(writeFile(dir + "/avatar.gltf", w.json.dump(1)));
    ASSERT_TRUE(model.ok()) << model.error();
    EXPECT_EQ(model->primitives.size(), 3u);
    ASSERT_EQ(model->textures.size(), 1u);
    EXPECT_EQ(model->textures[0].rgba, test::avatarTexturePixels());

    // The same buffer as a data: URI, from memory (where no file may be named).
    auto fromMemory = loadBytes(dataUriGltf(), "mem.gltf");
    ASSERT_TRUE(fromMemory.ok()) << fromMemory.error();
    EXPECT_EQ(fromMemory->textures[0].rgba, test::avatarTexturePixels());
}

TEST(GltfModel, BrokenContainerGivesOneLine) {
    const std::string dir = test::scratchDir("gltf_container");
    const std::string good = avatarGlb().glb();
    expectError(good.substr(0, good.size() / 2), dir, "truncated.glb", "truncated");
    expectError(good.substr(0, 10), dir, "stub.glb", "truncated");
    std::string magic = good;
    magic[3] = 'X';
    expectError(magic, dir, "magic.glb", "wrong magic");
    std::string version = good;
    version[4] = 1;
    expectError(version, dir, "version.glb", "GLB version 1");
    expectError("", dir, "empty.glb", "wrong magic");
    expectError("{\"asset\": [", dir, "json.gltf", "cannot parse glTF");
    const std::string deep =
        "{\"asset\":{\"version\":\"2.0\"},\"extras\":" + std::string(100, '[') +
        std::string(100, ']') + "}";
    expectError(deep, dir, "deep.gltf", "nested deeper than 64");
    // Not a file at all.
    auto missing = loadGltf(dir + "/missing.glb");
    ASSERT_FALSE(missing.ok());
    EXPECT_NE(missing.error().find(dir + "/missing.glb: cannot open"), std::string::npos)
        << missing.error();
}

TEST(GltfModel, BrokenBuffersAndAccessorsGiveOneLine) {
    const std::string dir = test::scratchDir("gltf_buffers");
    auto edited = [](auto edit) {
        GlbWriter w = avatarGlb();
        edit(w);
        return w.glb();
    };
    // No BIN chunk although the buffer lives there.
    expectError(edited([](GlbWriter& w) { w.bin.clear(); }), dir, "nobin.glb",
                "buffer \"0\" not found");
    // A buffer longer than the BIN chunk.
    {
        GlbWriter w = avatarGlb();
        std::string glb = w.glb();
        const std::string from = "\"byteLength\":" + std::to_string(w.bin.size()) + "}]";
        const std::string to = "\"byteLength\":" + std::to_string(w.bin.size() + 4) + "}]";
        ASSERT_EQ(from.size(), to.size());  // the same length: the GLB header still holds
        glb.replace(glb.find(from), from.size(), to);
        expectError(glb, dir, "shortbin.glb", "byteLength");
    }
    expectError(edited([](GlbWriter& w) { w.json["bufferViews"][0]["byteLength"] = 1 << 20; }), dir,
                "view.glb", "bufferView 0 (bytes 0 + 1048576) is outside buffer 0");
    expectError(edited([](GlbWriter& w) { w.json["accessors"][0]["byteOffset"] = 8; }), dir,
                "accessor.glb",
                "mesh 0 primitive 0 POSITION accessor 0 (4 elements from byte 8) runs past the "
                "end of bufferView 0");
    expectError(edited([](GlbWriter& w) {
                    w.json["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = 99;
                }),
                dir, "noaccessor.glb", "NORMAL names accessor 99, which does not exist");
    expectError(edited([](GlbWriter& w) { w.json["accessors"][0]["count"] = 2000000; }), dir,
                "huge.glb", "has 2000000 elements, more than the limit of 1048576");
    expectError(edited([](GlbWriter& w) { w.json["accessors"][3]["count"] = 5; }), dir, "five.glb",
                "has 5 indices, not a multiple of 3");
    expectError(edited([](GlbWriter& w) {
                    w.json["meshes"][0]["primitives"][0]["mode"] = 1;  // lines
                }),
                dir, "lines.glb", "mesh 0 primitive 0 has mode 1, not triangles (4)");
    expectError(edited([](GlbWriter& w) { w.json["nodes"][1]["children"] = {0}; }), dir,
                "cycle.glb", "node 0 is reached twice");
    // A buffer of byteLength 0 in the BIN chunk: tinygltf throws there, caught.
    {
        GlbWriter w = avatarGlb();
        std::string glb = w.glb();
        const std::string from = "\"byteLength\":" + std::to_string(w.bin.size()) + "}]";
        std::string to = "\"byteLength\":0";
        to += std::string(from.size() - to.size() - 2, ' ') + "}]";
        glb.replace(glb.find(from), from.size(), to);
        EXPECT_FALSE(errorOf(glb, dir, "zero.glb").empty());
    }
}

TEST(GltfModel, VerticesOverTheLimitInAllGiveOneLine) {
    // One mesh of 600,000 vertices placed by two nodes: each accessor is within the limit,
    // the two together are not.
    const std::string dir = test::scratchDir("gltf_total");
    GlbWriter w;
    const size_t count = 600000;
    const int pos = w.addAccessor(std::vector<float>(count * 3, 0.f), 5126, "VEC3", count);
    w.json["meshes"] = {{{"primitives", {{{"attributes", {{"POSITION", pos}}}}}}}};
    w.json["nodes"] = {{{"mesh", 0}}, {{"mesh", 0}}};
    expectError(w.glb(), dir, "total.glb",
                "mesh 0 primitive 0 brings the vertices to more than 1048576 in all");
}

TEST(GltfModel, IndicesOutOfRangeGiveOneLine) {
    const std::string dir = test::scratchDir("gltf_indices");
    GlbWriter w = avatarGlb();
    // Index 2 of the skin quad's (accessor 3, view 3) becomes 7; the quad has 4 vertices.
    const size_t at = w.json["bufferViews"][3]["byteOffset"].get<size_t>() + 2 * 2;
    w.bin[at] = 7;
    expectError(w.glb(), dir, "index.glb",
                "mesh 0 primitive 0 index 2 is 7, out of range of its 4 vertices");
    // A NaN position.
    GlbWriter n = avatarGlb();
    const float nan = std::nanf("");
    std::memcpy(&n.bin[4], &nan, 4);
    expectError(n.glb(), dir, "nan.glb", "POSITION element 0 is not a finite number");
}

TEST(GltfModel, TexturesThatDoNotDecodeGiveOneLine) {
    const std::string dir = test::scratchDir("gltf_textures");
    auto withImage = [](const std::string& bytes) {
        GlbWriter w = avatarGlb();
        const int view = w.addView(bytes.data(), bytes.size());
        w.json["images"][0]["bufferView"] = view;
        return w.glb();
    };
    const std::string png = test::encodePng(2, 2, test::avatarTexturePixels());
    std::string broken = png;
    for (size_t i = 16; i < broken.size(); ++i) broken[i] = static_cast<char>(i * 7);
    expectError(withImage(broken), dir, "broken.glb", "image 0 does not decode");
    expectError(withImage(png.substr(0, 30)), dir, "cut.glb", "image 0 does not decode");
    expectError(withImage("GIF89a............"), dir, "gif.glb", "image 0 is neither PNG nor JPEG");
    const std::string wide = test::encodePng(4097, 1, std::vector<uint8_t>(4097 * 4, 200));
    expectError(withImage(wide), dir, "wide.glb", "image 0 is 4097x1, larger than 4096 on a side");
    GlbWriter w = avatarGlb();
    w.json["textures"][0]["source"] = 5;
    expectError(w.glb(), dir, "source.glb", "texture 0 names image 5, which does not exist");
}

TEST(GltfModel, UrisOutsideTheFolderAreRefused) {
    const std::string dir = test::scratchDir("gltf_uris");
    const std::string modelDir = dir + "/model";
    std::filesystem::create_directories(modelDir);
    GlbWriter w = avatarGlb();
    writeFile(dir + "/outside.bin", w.bin);
    std::filesystem::create_symlink(dir + "/outside.bin", modelDir + "/link.bin");
    auto withBufferUri = [&](const std::string& uri) {
        nlohmann::json doc = w.json;
        doc["buffers"] = {{{"byteLength", w.bin.size()}, {"uri", uri}}};
        return doc.dump();
    };
    expectError(withBufferUri("../outside.bin"), modelDir, "parent.gltf",
                "URI '../outside.bin' is outside the model's folder");
    expectError(withBufferUri("link.bin"), modelDir, "link.gltf", "outside the model's folder");
    expectError(withBufferUri(dir + "/outside.bin"), modelDir, "absolute.gltf",
                "is outside the model's folder");
    expectError(withBufferUri("https://example.com/a.bin"), modelDir, "http.gltf",
                "URI 'https://example.com/a.bin' is refused");
    expectError(withBufferUri("absent.bin"), modelDir, "absent.gltf", "is not a file");
    // A buffer file beside the model but larger than the limit.
    {
        std::ofstream big(modelDir + "/big.bin", std::ios::binary);
        big.seekp(static_cast<std::streamoff>(kGltfMaxBufferBytes));
        big.put('\0');
    }
    expectError(withBufferUri("big.bin"), modelDir, "big.gltf", "larger than 16 MiB");
    // Control bytes of a URI do not reach the message (a fuzzer's find).
    auto control = loadBytes(withBufferUri("a\nb\rc.bin"), "mem.gltf");
    ASSERT_FALSE(control.ok());
    EXPECT_NE(control.error().find("URI 'a?b?c.bin'"), std::string::npos) << control.error();
    // From memory, no URI may name a file.
    auto memory = loadBytes(withBufferUri("avatar.bin"), "mem.gltf");
    ASSERT_FALSE(memory.ok());
    EXPECT_NE(memory.error().find("mem.gltf: URI 'avatar.bin' names a file"), std::string::npos)
        << memory.error();
}

// The fuzz seeds (tests/fuzz/corpus/gltf) are written by this test when
// AM_WRITE_GLTF_SEEDS=1 is set; every run checks that each loads, so the fuzzer starts from
// inside the parser, and that each regress_* input (what the fuzzer once found) fails with
// one line.
TEST(GltfModel, FuzzSeedsLoad) {
    const std::string corpus = std::string(AM_SOURCE_DIR) + "/tests/fuzz/corpus/gltf";
    if (std::getenv("AM_WRITE_GLTF_SEEDS")) {
        std::filesystem::create_directories(corpus);
        writeFile(corpus + "/avatar.glb", avatarGlb().glb());
        GlbWriter triangle = test::triangleGlb();
        writeFile(corpus + "/triangle.glb", triangle.glb());
        triangle.json["buffers"] = {
            {{"byteLength", triangle.bin.size()},
             {"uri", "data:application/octet-stream;base64," + base64(triangle.bin)}}};
        writeFile(corpus + "/triangle.gltf", triangle.json.dump());
        GlbWriter textured = test::triangleGlb();
        const int uv = textured.addAccessor(std::vector<float>{0, 0, 1, 0, 0, 1}, 5126, "VEC2", 3);
        textured.json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"] = uv;
        textured.json["meshes"][0]["primitives"][0]["material"] = 0;
        const std::string png = test::encodePng(1, 1, {10, 20, 30, 255});
        textured.json["images"] = {
            {{"bufferView", textured.addView(png.data(), png.size())}, {"mimeType", "image/png"}}};
        textured.json["textures"] = {{{"source", 0}}};
        textured.json["materials"] = {
            {{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}};
        writeFile(corpus + "/textured_triangle.glb", textured.glb());
    }
    int seeds = 0;
    for (const auto& entry : std::filesystem::directory_iterator(corpus)) {
        const std::string bytes = test::readFile(entry.path());
        auto model = loadBytes(bytes, entry.path().string());
        if (entry.path().filename().string().rfind("regress_", 0) == 0) {
            EXPECT_FALSE(model.ok()) << entry.path();
            EXPECT_EQ(model.error().find('\n'), std::string::npos) << model.error();
            continue;
        }
        EXPECT_TRUE(model.ok()) << model.error();
        EXPECT_LT(bytes.size(), 2048u) << entry.path();
        ++seeds;
    }
    EXPECT_GE(seeds, 2);
}

}  // namespace
}  // namespace am::render
