// Small GLES helpers: shader compilation with one-line errors, GL error names.
#pragma once

#include <GLES3/gl3.h>

#include <string>

#include "core/result.h"

namespace am::render {

const char* glErrorName(GLenum error);

// "" when no GL error is pending, else "<what>: GL_INVALID_ENUM" (all pending errors drained).
std::string glErrors(const char* what);

// Compiles and links a vertex + fragment program; the error names `name` and the first
// line of the driver's log.
Result<GLuint> buildProgram(const char* name, const char* vertexSource, const char* fragmentSource);

}  // namespace am::render
