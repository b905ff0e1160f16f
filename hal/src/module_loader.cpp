#include "module_loader.h"

#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <map>
#include <mutex>

namespace am::hal {

std::string moduleDir() {
    char exe[PATH_MAX];
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) return AM_HAL_INSTALL_MODULE_DIR;
    std::string dir(exe, static_cast<size_t>(n));
    dir.erase(dir.find_last_of('/') + 1);
    return dir + "../lib/avatar-mirror";
}

namespace {

// One load per module and process; the handle is never closed because cameras (and the
// frames they hand out) run the module's code until the process ends.
Result<const CameraModule*> loadCameraModule(const char* name) {
    static std::mutex mutex;
    static std::map<std::string, Result<const CameraModule*>> loaded;
    const std::lock_guard lock(mutex);
    if (auto it = loaded.find(name); it != loaded.end()) return it->second;

    const std::string file = moduleDir() + "/" + name + ".so";
    Result<const CameraModule*> result = Error{""};
    if (void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL)) {
        const auto* module =
            static_cast<const CameraModule*>(dlsym(handle, AM_HAL_CAMERA_MODULE_SYMBOL));
        if (!module)
            result = Error{file + ": not an avatar-mirror camera module"};
        else if (module->abi != kModuleAbi)
            result = Error{file + ": built for module ABI " + std::to_string(module->abi) +
                           ", this program needs " + std::to_string(kModuleAbi)};
        else
            result = module;
    } else {
        result = Error{dlerror()};
    }
    return loaded.emplace(name, result).first->second;
}

}  // namespace

Result<std::unique_ptr<Camera>> openModuleCamera(const char* name, const Uri& uri,
                                                 const CameraConfig& config) {
    auto module = loadCameraModule(name);
    if (!module)
        return Error{"camera '" + uri.text + "': the " + uri.scheme +
                     " backend could not be loaded (" + module.error() + ")"};
    return (*module)->open(uri, config);
}

}  // namespace am::hal
