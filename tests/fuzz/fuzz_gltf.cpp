// The glTF loader on arbitrary bytes (GLB container, JSON, accessors, nodes, images): a model
// or one line of error, never a crash, an abort or a read past the buffers.
#include <cstdlib>
#include <span>

#include "fuzz.h"
#include "render/gltf_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    using namespace am;
    auto model = render::loadGltfFromMemory(std::span(data, size), "fuzz.glb");
    if (model.ok()) {
        // Whatever loads must hold together: indices in range, one normal per vertex.
        for (const render::GltfPrimitive& p : model->primitives) {
            if (p.normals.size() != p.positions.size()) std::abort();
            if (!p.uvs.empty() && p.uvs.size() != p.positions.size()) std::abort();
            for (uint32_t i : p.indices)
                if (i >= p.positions.size()) std::abort();
            if (p.material < 0 || size_t(p.material) >= model->materials.size()) std::abort();
        }
    } else if (model.error().find('\n') != std::string::npos) {
        std::abort();  // errors are one line
    }
    return 0;
}
