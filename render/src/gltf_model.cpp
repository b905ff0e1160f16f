#include "render/gltf_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>  // tinygltf's writers need it: TINYGLTF_NO_FS drops its own include
#include <limits>
#include <map>
#include <memory>
#include <string_view>

#include "core/input_file.h"
#include "render/mesh.h"

// tinygltf's implementation is compiled here and nowhere else. Its file access is replaced
// by the callbacks below (its own expands paths with wordexp and reads any file), and its
// image decoding too: images are decoded after parsing, PNG and JPEG only, their size
// checked before decoding.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_FS
#include <stb_image.h>
#include <tiny_gltf.h>

namespace am::render {

int GltfModel::vertexCount() const {
    int n = 0;
    for (const GltfPrimitive& p : primitives) n += p.vertexCount();
    return n;
}

int GltfModel::triangleCount() const {
    int n = 0;
    for (const GltfPrimitive& p : primitives) n += p.triangleCount();
    return n;
}

namespace {

namespace fs = std::filesystem;

// tinygltf parses extras recursively, so deep nesting would overflow the stack; glTF itself
// never nests deeper than a handful of levels.
constexpr int kMaxJsonDepth = 64;
// GLB layout (glTF 2.0 section 4.4): a 12-byte header, then chunks of 8-byte header + data.
constexpr size_t kGlbHeaderBytes = 12;
constexpr size_t kGlbChunkHeaderBytes = 8;
constexpr uint32_t kGlbVersion = 2;
constexpr uint32_t kGlbChunkJson = 0x4E4F534A;  // "JSON"
// The largest byteStride glTF allows.
constexpr size_t kMaxByteStride = 252;

std::string str(size_t n) {
    return std::to_string(n);
}

uint32_t readLe32(const uint8_t* p) {
    return uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
}

// The deepest nesting of arrays and objects in JSON text (strings skipped).
int jsonDepth(std::string_view text) {
    int depth = 0, deepest = 0;
    bool inString = false;
    for (size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (inString) {
            if (c == '\\')
                ++i;
            else if (c == '"')
                inString = false;
        } else if (c == '"') {
            inString = true;
        } else if (c == '[' || c == '{') {
            deepest = std::max(deepest, ++depth);
        } else if (c == ']' || c == '}') {
            --depth;
        }
    }
    return deepest;
}

// Text from the file (URIs, tinygltf's messages, which quote names) as it may appear in a
// one-line message: control bytes become '?', and it is cut after `maxChars`.
std::string printable(std::string_view text, size_t maxChars) {
    std::string out(text.substr(0, maxChars));
    for (char& c : out)
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) c = '?';
    if (text.size() > maxChars) out += "...";
    return out;
}

std::string quote(std::string_view uri) {
    constexpr size_t kMaxQuoted = 80;
    return "'" + printable(uri, kMaxQuoted) + "'";
}

std::string firstLine(const std::string& text) {
    const size_t start = text.find_first_not_of("\n ");
    if (start == std::string::npos) return "";
    std::string line = text.substr(start, text.find('\n', start) - start);
    while (!line.empty() && (line.back() == ' ' || line.back() == '.')) line.pop_back();
    return line;
}

// What tinygltf's file callbacks see: the folder that URIs may name files in, and the first
// reason a URI was refused (tinygltf's own message for it would only say "not found").
struct FileAccess {
    std::string baseDir;  // canonical, no trailing '/'; empty: no file may be read
    std::string refused;
};

void refuse(FileAccess& access, std::string reason) {
    if (access.refused.empty()) access.refused = std::move(reason);
}

bool hasScheme(const std::string& uri) {
    const size_t colon = uri.find(':');
    if (colon == std::string::npos || colon == 0) return false;
    return std::all_of(uri.begin(), uri.begin() + static_cast<std::ptrdiff_t>(colon), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '+' || c == '-' || c == '.';
    });
}

// tinygltf asks for base_dir + "/" + uri, then "./" + uri; only the first is ever allowed,
// and only when it names a file inside the model's folder (symbolic links resolved).
std::string expandPath(const std::string& joined, void* user) {
    FileAccess& access = *static_cast<FileAccess*>(user);
    if (access.baseDir.empty()) {
        refuse(access,
               "URI " + quote(joined) + " names a file, and a model read from memory has none");
        return "";
    }
    const std::string prefix = access.baseDir + "/";
    if (joined.compare(0, prefix.size(), prefix) != 0) return "";
    const std::string uri = joined.substr(prefix.size());
    if (hasScheme(uri)) {
        refuse(access,
               "URI " + quote(uri) + " is refused (only data: URIs and files beside the model)");
        return "";
    }
    std::error_code ec;
    const fs::path resolved = fs::weakly_canonical(fs::path(prefix) / uri, ec);
    const std::string r = resolved.string();
    if (ec || uri.empty() || uri[0] == '/' || r.compare(0, prefix.size(), prefix) != 0) {
        refuse(access, "URI " + quote(uri) + " is outside the model's folder");
        return "";
    }
    return r;
}

bool fileExists(const std::string& path, void* user) {
    if (path.empty()) return false;
    std::error_code ec;
    if (fs::is_regular_file(path, ec)) return true;
    refuse(*static_cast<FileAccess*>(user), quote(path) + " is not a file");
    return false;
}

bool readWholeFile(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                   void* user) {
    if (path.empty()) return false;
    auto content = readRegularFile(path, kGltfMaxBufferBytes);
    if (!content) {
        refuse(*static_cast<FileAccess*>(user), content.error());
        if (err) *err = content.error();
        return false;
    }
    out->assign(content->begin(), content->end());
    return true;
}

bool writeWholeFile(std::string* err, const std::string&, const std::vector<unsigned char>&,
                    void*) {
    if (err) *err = "writing is not supported";
    return false;
}

// Images are kept encoded while parsing: those in a bufferView are read after parsing from
// the checked view; those from a data: URI or a file are held as tinygltf hands them over.
bool keepEncoded(tinygltf::Image* image, int, std::string*, std::string*, int, int,
                 const unsigned char* bytes, int size, void*) {
    if (image->bufferView < 0 && bytes && size > 0) image->image.assign(bytes, bytes + size);
    return true;
}

// --- checked reads of the parsed model ---

struct Stream {
    const uint8_t* data = nullptr;
    size_t count = 0;
    size_t stride = 0;
    int componentType = 0;
    int components = 0;
    bool normalized = false;
};

size_t componentBytes(int type) {
    switch (type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
            return 2;
        case TINYGLTF_COMPONENT_TYPE_INT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT:
            return 4;
        default:
            return 0;
    }
}

// The bytes of bufferView `index`, checked against its buffer.
Result<std::span<const uint8_t>> viewBytes(const tinygltf::Model& m, int index,
                                           const std::string& user) {
    if (index < 0 || static_cast<size_t>(index) >= m.bufferViews.size())
        return fail(user + " names bufferView " + std::to_string(index) + ", which does not exist");
    const tinygltf::BufferView& view = m.bufferViews[static_cast<size_t>(index)];
    const std::string what = "bufferView " + std::to_string(index);
    if (view.buffer < 0 || static_cast<size_t>(view.buffer) >= m.buffers.size())
        return fail(what + " names buffer " + std::to_string(view.buffer) +
                    ", which does not exist");
    const std::vector<unsigned char>& data = m.buffers[static_cast<size_t>(view.buffer)].data;
    if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset)
        return fail(what + " (bytes " + str(view.byteOffset) + " + " + str(view.byteLength) +
                    ") is outside buffer " + std::to_string(view.buffer) + " of " +
                    str(data.size()) + " bytes");
    return std::span<const uint8_t>(data.data() + view.byteOffset, view.byteLength);
}

// Accessor `index` as a strided stream, every element checked to lie inside its view.
Result<Stream> stream(const tinygltf::Model& m, int index, const std::string& user,
                      size_t maxCount) {
    if (index < 0 || static_cast<size_t>(index) >= m.accessors.size())
        return fail(user + " names accessor " + std::to_string(index) + ", which does not exist");
    const tinygltf::Accessor& a = m.accessors[static_cast<size_t>(index)];
    const std::string what = user + " accessor " + std::to_string(index);
    if (a.sparse.isSparse) return fail(what + " is sparse, which is not supported");
    if (a.bufferView < 0) return fail(what + " has no bufferView");
    if (a.count == 0) return fail(what + " is empty");
    if (a.count > maxCount)
        return fail(what + " has " + str(a.count) + " elements, more than the limit of " +
                    str(maxCount));
    Stream s;
    s.componentType = a.componentType;
    s.components = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
    s.normalized = a.normalized;
    s.count = a.count;
    const size_t elementBytes = componentBytes(a.componentType) * static_cast<size_t>(s.components);
    if (elementBytes == 0 || s.components <= 0)
        return fail(what + " has an unknown component type or element type");
    auto bytes = viewBytes(m, a.bufferView, what);
    if (!bytes) return Error{bytes.error()};
    const tinygltf::BufferView& view = m.bufferViews[static_cast<size_t>(a.bufferView)];
    s.stride = view.byteStride ? view.byteStride : elementBytes;
    if (s.stride < elementBytes || s.stride > kMaxByteStride)
        return fail(what + ": byteStride " + str(s.stride) + " does not fit elements of " +
                    str(elementBytes) + " bytes");
    // count <= 3M and stride <= 252: no overflow in 64 bits.
    const uint64_t end = uint64_t{a.byteOffset} + uint64_t{s.stride} * (s.count - 1) + elementBytes;
    if (a.byteOffset > bytes->size() || end > bytes->size())
        return fail(what + " (" + str(s.count) + " elements from byte " + str(a.byteOffset) +
                    ") runs past the end of bufferView " + std::to_string(a.bufferView) + " (" +
                    str(bytes->size()) + " bytes)");
    s.data = bytes->data() + a.byteOffset;
    return s;
}

float component(const Stream& s, size_t element, int c) {
    const uint8_t* p = s.data + element * s.stride + componentBytes(s.componentType) * size_t(c);
    switch (s.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float f;
            std::memcpy(&f, p, 4);
            return f;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return s.normalized ? *p / 255.f : *p;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t u;
            std::memcpy(&u, p, 2);
            return s.normalized ? u / 65535.f : u;
        }
        default:
            return 0.f;  // not reached: callers accept only the types above
    }
}

uint32_t indexAt(const Stream& s, size_t i) {
    const uint8_t* p = s.data + i * s.stride;
    switch (s.componentType) {
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return *p;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t u;
            std::memcpy(&u, p, 2);
            return u;
        }
        default: {
            uint32_t u;
            std::memcpy(&u, p, 4);
            return u;
        }
    }
}

bool finite(std::span<const float> values) {
    return std::all_of(values.begin(), values.end(), [](float v) { return std::isfinite(v); });
}

template <int N>
Result<std::vector<Eigen::Matrix<float, N, 1>>> readVectors(const Stream& s,
                                                            const std::string& what) {
    std::vector<Eigen::Matrix<float, N, 1>> out(s.count);
    for (size_t i = 0; i < s.count; ++i) {
        for (int c = 0; c < N; ++c) out[i][c] = component(s, i, c);
        if (!finite(std::span<const float>(out[i].data(), N)))
            return fail(what + " element " + str(i) + " is not a finite number");
    }
    return out;
}

// --- nodes ---

Result<Eigen::Matrix4f> localTransform(const tinygltf::Node& node, const std::string& what) {
    Eigen::Matrix4f local = Eigen::Matrix4f::Identity();
    if (!node.matrix.empty()) {
        if (node.matrix.size() != 16) return fail(what + " has a matrix that is not 4x4");
        for (int i = 0; i < 16; ++i)
            local(i % 4, i / 4) = static_cast<float>(node.matrix[size_t(i)]);
    } else {
        if ((!node.translation.empty() && node.translation.size() != 3) ||
            (!node.rotation.empty() && node.rotation.size() != 4) ||
            (!node.scale.empty() && node.scale.size() != 3))
            return fail(what + " has a translation, rotation or scale of the wrong length");
        Eigen::Affine3f t = Eigen::Affine3f::Identity();
        if (!node.translation.empty())
            t.translate(Eigen::Vector3f(float(node.translation[0]), float(node.translation[1]),
                                        float(node.translation[2])));
        if (!node.rotation.empty()) {
            Eigen::Quaternionf q(float(node.rotation[3]), float(node.rotation[0]),
                                 float(node.rotation[1]), float(node.rotation[2]));
            if (!(q.norm() > 1e-6f)) return fail(what + " has a zero rotation quaternion");
            t.rotate(q.normalized());
        }
        if (!node.scale.empty())
            t.scale(
                Eigen::Vector3f(float(node.scale[0]), float(node.scale[1]), float(node.scale[2])));
        local = t.matrix();
    }
    if (!finite(std::span<const float>(local.data(), 16)))
        return fail(what + " has a transform that is not finite");
    return local;
}

struct PlacedMesh {
    int node = 0;
    Eigen::Matrix4f world;
};

// The nodes of the default scene (or of every root when the file has no scene) that carry a
// mesh, with their world transforms, in depth-first order.
// Every visited node's name and world origin go to `nodes`.
Result<std::vector<PlacedMesh>> placeMeshes(const tinygltf::Model& m,
                                            std::vector<GltfNode>& nodes) {
    const size_t n = m.nodes.size();
    std::vector<int> roots;
    if (!m.scenes.empty()) {
        const size_t scene = m.defaultScene >= 0 && size_t(m.defaultScene) < m.scenes.size()
                                 ? size_t(m.defaultScene)
                                 : 0;
        roots = m.scenes[scene].nodes;
    } else {
        std::vector<bool> isChild(n, false);
        for (const tinygltf::Node& node : m.nodes)
            for (int c : node.children)
                if (c >= 0 && size_t(c) < n) isChild[size_t(c)] = true;
        for (size_t i = 0; i < n; ++i)
            if (!isChild[i]) roots.push_back(int(i));
    }
    std::vector<bool> seen(n, false);
    std::vector<PlacedMesh> placed;
    std::vector<PlacedMesh> stack;  // (node, parent's world)
    for (auto it = roots.rbegin(); it != roots.rend(); ++it)
        stack.push_back({*it, Eigen::Matrix4f::Identity()});
    while (!stack.empty()) {
        const PlacedMesh top = stack.back();
        stack.pop_back();
        const std::string what = "node " + std::to_string(top.node);
        if (top.node < 0 || size_t(top.node) >= n)
            return fail("a scene or node names " + what + ", which does not exist");
        // glTF nodes form disjoint trees: a second visit is a cycle or a shared child.
        if (seen[size_t(top.node)]) return fail(what + " is reached twice (a cycle in the nodes)");
        seen[size_t(top.node)] = true;
        const tinygltf::Node& node = m.nodes[size_t(top.node)];
        auto local = localTransform(node, what);
        if (!local) return Error{local.error()};
        const Eigen::Matrix4f world = top.world * *local;
        nodes.push_back({node.name, world.topRightCorner<3, 1>()});
        if (node.mesh >= 0) {
            if (size_t(node.mesh) >= m.meshes.size())
                return fail(what + " names mesh " + std::to_string(node.mesh) +
                            ", which does not exist");
            placed.push_back({top.node, world});
        }
        for (auto c = node.children.rbegin(); c != node.children.rend(); ++c)
            stack.push_back({*c, world});
    }
    return placed;
}

// --- images ---

bool isPng(std::span<const uint8_t> b) {
    static const uint8_t magic[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    return b.size() >= 8 && std::memcmp(b.data(), magic, 8) == 0;
}

bool isJpeg(std::span<const uint8_t> b) {
    return b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF;
}

struct StbFree {
    void operator()(unsigned char* p) const { stbi_image_free(p); }
};

// Decodes image `index` to RGBA; `budget` is how many decoded bytes may still be made, and
// is reduced by this image's.
Result<GltfTexture> decodeImage(const tinygltf::Model& m, int index, const FileAccess& access,
                                size_t& budget) {
    const tinygltf::Image& image = m.images[size_t(index)];
    const std::string what = "image " + std::to_string(index);
    std::span<const uint8_t> bytes(image.image.data(), image.image.size());
    if (image.bufferView >= 0) {
        auto view = viewBytes(m, image.bufferView, what);
        if (!view) return Error{view.error()};
        bytes = *view;
    } else if (bytes.empty()) {
        if (!access.refused.empty()) return fail(what + ": " + access.refused);
        return fail(what + " (" + quote(image.uri) + ") cannot be read");
    }
    if (!isPng(bytes) && !isJpeg(bytes)) return fail(what + " is neither PNG nor JPEG");
    if (bytes.size() > kGltfMaxBufferBytes)
        return fail(what + " is " + formatBytes(bytes.size()) + ", more than " +
                    formatBytes(kGltfMaxBufferBytes));
    const int size = static_cast<int>(bytes.size());
    int w = 0, h = 0, n = 0;
    if (!stbi_info_from_memory(bytes.data(), size, &w, &h, &n))
        return fail(what + " does not decode: " + stbi_failure_reason());
    if (w > kGltfMaxTextureSide || h > kGltfMaxTextureSide)
        return fail(what + " is " + std::to_string(w) + "x" + std::to_string(h) + ", larger than " +
                    std::to_string(kGltfMaxTextureSide) + " on a side");
    const size_t decodedBytes = size_t(w) * size_t(h) * 4;
    if (decodedBytes > budget)
        return fail(what + ": the textures decode to more than " +
                    formatBytes(kGltfMaxTextureBytes) + " in all");
    budget -= decodedBytes;
    std::unique_ptr<unsigned char, StbFree> pixels(
        stbi_load_from_memory(bytes.data(), size, &w, &h, &n, 4));
    if (!pixels) return fail(what + " does not decode: " + stbi_failure_reason());
    GltfTexture texture;
    texture.name = image.name;
    texture.width = w;
    texture.height = h;
    texture.rgba.assign(pixels.get(), pixels.get() + size_t(w) * size_t(h) * 4);
    return texture;
}

// --- the model ---

Status checkBufferSizes(const tinygltf::Model& m) {
    for (size_t b = 0; b < m.buffers.size(); ++b)
        if (m.buffers[b].data.size() > kGltfMaxBufferBytes)
            return fail("buffer " + str(b) + " is " + formatBytes(m.buffers[b].data.size()) +
                        ", more than " + formatBytes(kGltfMaxBufferBytes));
    return {};
}

// The file's materials into out.materials, and the images their base colours use into
// out.textures (each image decoded once).
Status readMaterials(const tinygltf::Model& m, const FileAccess& access, GltfModel& out) {
    std::map<int, int> textureOfImage;
    size_t textureBudget = kGltfMaxTextureBytes;
    for (size_t i = 0; i < m.materials.size(); ++i) {
        const tinygltf::Material& mat = m.materials[i];
        const std::string what = "material " + str(i);
        GltfMaterial material;
        material.name = mat.name;
        const std::vector<double>& factor = mat.pbrMetallicRoughness.baseColorFactor;
        if (factor.size() != 4) return fail(what + ": baseColorFactor does not have 4 values");
        for (int c = 0; c < 4; ++c) material.baseColorFactor[c] = float(factor[size_t(c)]);
        if (!finite(std::span<const float>(material.baseColorFactor.data(), 4)))
            return fail(what + ": baseColorFactor is not finite");
        if (mat.extras.Has("look")) {
            const tinygltf::Value& look = mat.extras.Get("look");
            if (!look.IsString()) return fail(what + ": extras.look is not a string");
            material.look = look.Get<std::string>();
        }
        const tinygltf::TextureInfo& info = mat.pbrMetallicRoughness.baseColorTexture;
        if (info.index >= 0) {
            if (size_t(info.index) >= m.textures.size())
                return fail(what + " names texture " + std::to_string(info.index) +
                            ", which does not exist");
            if (info.texCoord != 0)
                return fail(what + ": base colour uses TEXCOORD_" + std::to_string(info.texCoord) +
                            " (only TEXCOORD_0 is read)");
            const int source = m.textures[size_t(info.index)].source;
            if (source < 0 || size_t(source) >= m.images.size())
                return fail("texture " + std::to_string(info.index) + " names image " +
                            std::to_string(source) + ", which does not exist");
            auto found = textureOfImage.find(source);
            if (found == textureOfImage.end()) {
                auto texture = decodeImage(m, source, access, textureBudget);
                if (!texture) return Error{texture.error()};
                found = textureOfImage.emplace(source, int(out.textures.size())).first;
                out.textures.push_back(std::move(*texture));
            }
            material.baseColorTexture = found->second;
        }
        out.materials.push_back(std::move(material));
    }
    return {};
}

// Vertices and indices read so far, against kGltfMaxVertices and kGltfMaxIndices.
struct Totals {
    size_t vertices = 0;
    size_t indices = 0;
};

// A primitive as the file holds it (its node's space): positions, the file's normals
// (empty when it has none), UVs and triangle indices.
struct LocalPrimitive {
    std::vector<Eigen::Vector3f> positions;
    std::vector<Eigen::Vector3f> normals;
    std::vector<Eigen::Vector2f> uvs;
    std::vector<uint32_t> indices;
};

Result<LocalPrimitive> readPrimitive(const tinygltf::Model& m, const tinygltf::Primitive& prim,
                                     const std::string& what, Totals& totals) {
    if (prim.mode != -1 && prim.mode != TINYGLTF_MODE_TRIANGLES)
        return fail(what + " has mode " + std::to_string(prim.mode) + ", not triangles (4)");
    constexpr int kAbsent = -2;  // tinygltf's "no accessor" is -1, which a file can also say
    auto attribute = [&](const char* name) {
        auto it = prim.attributes.find(name);
        return it == prim.attributes.end() ? kAbsent : it->second;
    };
    LocalPrimitive out;

    const int positionAccessor = attribute("POSITION");
    if (positionAccessor == kAbsent) return fail(what + " has no POSITION");
    auto pos = stream(m, positionAccessor, what + " POSITION", size_t(kGltfMaxVertices));
    if (!pos) return Error{pos.error()};
    if (pos->componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || pos->components != 3)
        return fail(what + " POSITION is not float VEC3");
    const size_t count = pos->count;
    if (count > size_t(kGltfMaxVertices) - totals.vertices)
        return fail(what + " brings the vertices to more than " + std::to_string(kGltfMaxVertices) +
                    " in all");
    totals.vertices += count;
    auto positions = readVectors<3>(*pos, what + " POSITION");
    if (!positions) return Error{positions.error()};
    out.positions = std::move(*positions);

    if (const int a = attribute("NORMAL"); a != kAbsent) {
        auto s = stream(m, a, what + " NORMAL", count);
        if (!s) return Error{s.error()};
        if (s->componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || s->components != 3 ||
            s->count != count)
            return fail(what + " NORMAL is not float VEC3 with one per vertex");
        auto v = readVectors<3>(*s, what + " NORMAL");
        if (!v) return Error{v.error()};
        out.normals = std::move(*v);
    }
    if (const int a = attribute("TEXCOORD_0"); a != kAbsent) {
        auto s = stream(m, a, what + " TEXCOORD_0", count);
        if (!s) return Error{s.error()};
        const bool type =
            s->componentType == TINYGLTF_COMPONENT_TYPE_FLOAT ||
            (s->normalized && (s->componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                               s->componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT));
        if (!type || s->components != 2 || s->count != count)
            return fail(what + " TEXCOORD_0 is not VEC2 (float or normalized) with one per vertex");
        auto v = readVectors<2>(*s, what + " TEXCOORD_0");
        if (!v) return Error{v.error()};
        out.uvs = std::move(*v);
    }

    if (prim.indices >= 0) {
        auto s = stream(m, prim.indices, what + " indices", size_t(kGltfMaxIndices));
        if (!s) return Error{s.error()};
        if (s->components != 1 || (s->componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                                   s->componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                                   s->componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
            return fail(what + " indices are not unsigned integer scalars");
        if (s->count > size_t(kGltfMaxIndices) - totals.indices)
            return fail(what + " brings the indices to more than " +
                        std::to_string(kGltfMaxIndices) + " in all");
        out.indices.resize(s->count);
        for (size_t i = 0; i < s->count; ++i) {
            const uint32_t v = indexAt(*s, i);
            if (v >= count)
                return fail(what + " index " + str(i) + " is " + std::to_string(v) +
                            ", out of range of its " + str(count) + " vertices");
            out.indices[i] = v;
        }
    } else {  // non-indexed: the vertices in order
        if (count > size_t(kGltfMaxIndices) - totals.indices)
            return fail(what + " brings the indices to more than " +
                        std::to_string(kGltfMaxIndices) + " in all");
        out.indices.resize(count);
        for (size_t i = 0; i < count; ++i) out.indices[i] = uint32_t(i);
    }
    if (out.indices.size() % 3 != 0)
        return fail(what + " has " + str(out.indices.size()) + " indices, not a multiple of 3");
    totals.indices += out.indices.size();
    return out;
}

// `local` placed by `world` into `out`. A mirroring transform turns the winding, so it is
// turned back; normals go through the inverse transpose, or are computed from the placed
// triangles when the file has none (or the transform is singular).
void placePrimitive(LocalPrimitive&& local, const Eigen::Matrix4f& world, GltfPrimitive& out) {
    const Eigen::Matrix3f linear = world.topLeftCorner<3, 3>();
    const Eigen::Vector3f shift = world.topRightCorner<3, 1>();
    const size_t count = local.positions.size();
    out.world = world;
    out.uvs = std::move(local.uvs);
    out.indices = std::move(local.indices);
    out.positions.resize(count);
    for (size_t i = 0; i < count; ++i) out.positions[i] = linear * local.positions[i] + shift;
    const float det = linear.determinant();
    if (det < 0)
        for (size_t t = 0; t + 2 < out.indices.size(); t += 3)
            std::swap(out.indices[t + 1], out.indices[t + 2]);
    out.normals.resize(count);
    if (!local.normals.empty() && std::abs(det) > std::numeric_limits<float>::min()) {
        const Eigen::Matrix3f normalMatrix = linear.inverse().transpose();
        for (size_t i = 0; i < count; ++i) {
            const Eigen::Vector3f n = normalMatrix * local.normals[i];
            const float len = n.norm();
            out.normals[i] = len > 1e-12f ? Eigen::Vector3f(n / len) : local.normals[i];
        }
    } else {
        computeNormals(out.positions, out.indices, out.normals);
    }
}

// The primitive's material in out.materials; glTF's default one is appended on first use.
Result<int> materialOf(const tinygltf::Primitive& prim, const std::string& what,
                       size_t fileMaterials, GltfModel& out) {
    if (prim.material >= 0) {
        if (size_t(prim.material) >= fileMaterials)
            return fail(what + " names material " + std::to_string(prim.material) +
                        ", which does not exist");
        return prim.material;
    }
    if (out.materials.size() == fileMaterials) {
        GltfMaterial fallback;
        fallback.name = "default";
        out.materials.push_back(std::move(fallback));
    }
    return int(fileMaterials);
}

Result<GltfModel> convert(const tinygltf::Model& m, const FileAccess& access) {
    if (auto s = checkBufferSizes(m); !s) return Error{s.error()};
    GltfModel out;
    if (auto s = readMaterials(m, access, out); !s) return Error{s.error()};
    const size_t fileMaterials = out.materials.size();
    auto placed = placeMeshes(m, out.nodes);
    if (!placed) return Error{placed.error()};
    Totals totals;
    for (const PlacedMesh& at : *placed) {
        const tinygltf::Node& node = m.nodes[size_t(at.node)];
        const tinygltf::Mesh& mesh = m.meshes[size_t(node.mesh)];
        for (size_t p = 0; p < mesh.primitives.size(); ++p) {
            const tinygltf::Primitive& prim = mesh.primitives[p];
            const std::string what = "mesh " + std::to_string(node.mesh) + " primitive " + str(p);
            auto local = readPrimitive(m, prim, what, totals);
            if (!local) return Error{local.error()};
            auto material = materialOf(prim, what, fileMaterials, out);
            if (!material) return Error{material.error()};
            GltfPrimitive primitive;
            primitive.meshName = mesh.name;
            primitive.nodeName = node.name;
            primitive.material = *material;
            placePrimitive(std::move(*local), at.world, primitive);
            out.primitives.push_back(std::move(primitive));
        }
    }
    if (out.primitives.empty()) return fail("no mesh in the scene to draw");
    return out;
}

// A short GLB header check before tinygltf, so that the common ways a file is broken get
// their own words.
Status checkGlbHeader(std::span<const uint8_t> b) {
    if (b.size() < kGlbHeaderBytes + kGlbChunkHeaderBytes)
        return fail("truncated: " + str(b.size()) + " bytes, less than a GLB header and chunk");
    if (const uint32_t version = readLe32(b.data() + 4); version != kGlbVersion)
        return fail("GLB version " + std::to_string(version) + " (only 2 is supported)");
    const uint32_t length = readLe32(b.data() + 8);
    if (length > b.size())
        return fail("truncated: the header says " + std::to_string(length) + " bytes, there are " +
                    str(b.size()));
    const uint64_t jsonEnd =
        uint64_t{readLe32(b.data() + 12)} + kGlbHeaderBytes + kGlbChunkHeaderBytes;
    if (jsonEnd > length)
        return fail("truncated: the JSON chunk ends at byte " + std::to_string(jsonEnd) +
                    ", the file at " + std::to_string(length));
    if (readLe32(b.data() + 16) != kGlbChunkJson) return fail("the first GLB chunk is not JSON");
    return {};
}

Result<GltfModel> parse(std::span<const uint8_t> bytes, const std::string& baseDir) {
    if (bytes.size() > kGltfMaxFileBytes)
        return fail("larger than " + formatBytes(kGltfMaxFileBytes));
    const bool binary = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    std::string_view json;
    if (binary) {
        if (auto s = checkGlbHeader(bytes); !s) return Error{s.error()};
        json = std::string_view(reinterpret_cast<const char*>(bytes.data()) + 20,
                                readLe32(bytes.data() + 12));
    } else {
        json = std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size());
        const size_t first = json.find_first_not_of(" \t\r\n");
        if (first == std::string_view::npos || json[first] != '{')
            return fail("wrong magic: neither a binary glTF ('glTF') nor glTF JSON ('{')");
    }
    if (jsonDepth(json) > kMaxJsonDepth)
        return fail("JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");

    FileAccess access{baseDir, ""};
    tinygltf::TinyGLTF loader;
    loader.SetFsCallbacks({&fileExists, &expandPath, &readWholeFile, &writeWholeFile, &access});
    loader.SetImageLoader(&keepEncoded, nullptr);
    tinygltf::Model model;
    std::string err, warn;
    bool ok = false;
    // tinygltf catches JSON syntax errors but not everything below them (a std::vector::at
    // on an empty buffer, allocation failures), so nothing of it may escape from here.
    try {
        ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(),
                                                  unsigned(bytes.size()), baseDir)
                    : loader.LoadASCIIFromString(&model, &err, &warn, json.data(),
                                                 unsigned(json.size()), baseDir);
    } catch (const std::exception& e) {
        err = e.what();
    } catch (...) {
        err = "unknown error";
    }
    if (!ok) {
        if (!access.refused.empty()) return fail(access.refused);
        constexpr size_t kMaxReason = 200;
        const std::string line = printable(firstLine(err), kMaxReason);
        return fail("cannot parse glTF: " + (line.empty() ? std::string("unknown error") : line));
    }
    try {
        return convert(model, access);
    } catch (const std::bad_alloc&) {
        return fail("out of memory");
    }
}

}  // namespace

Result<GltfModel> loadGltfFromMemory(std::span<const uint8_t> bytes, const std::string& name,
                                     const std::string& baseDir) {
    std::string base = baseDir;
    while (base.size() > 1 && base.back() == '/') base.pop_back();
    auto model = parse(bytes, base);
    constexpr size_t kMaxMessage = 400;
    if (!model) return fail(name + ": " + printable(model.error(), kMaxMessage));
    return model;
}

Result<GltfModel> loadGltf(const std::string& path) {
    auto content = readRegularFile(path, kGltfMaxFileBytes);
    if (!content) return Error{content.error()};
    std::error_code ec;
    fs::path folder = fs::path(path).parent_path();
    if (folder.empty()) folder = ".";
    const fs::path base = fs::canonical(folder, ec);
    if (ec) return fail(path + ": cannot resolve its folder: " + ec.message());
    return loadGltfFromMemory(
        std::span(reinterpret_cast<const uint8_t*>(content->data()), content->size()), path,
        base.string());
}

}  // namespace am::render
