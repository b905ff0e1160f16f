#include "render/gl_util.h"

#include <algorithm>
#include <vector>

namespace am::render {

const char* glErrorName(GLenum error) {
    switch (error) {
        case GL_NO_ERROR:
            return "GL_NO_ERROR";
        case GL_INVALID_ENUM:
            return "GL_INVALID_ENUM";
        case GL_INVALID_VALUE:
            return "GL_INVALID_VALUE";
        case GL_INVALID_OPERATION:
            return "GL_INVALID_OPERATION";
        case GL_INVALID_FRAMEBUFFER_OPERATION:
            return "GL_INVALID_FRAMEBUFFER_OPERATION";
        case GL_OUT_OF_MEMORY:
            return "GL_OUT_OF_MEMORY";
        default:
            return "GL error";
    }
}

std::string glErrors(const char* what) {
    std::string out;
    for (int i = 0; i < 16; ++i) {
        const GLenum e = glGetError();
        if (e == GL_NO_ERROR) break;
        out += out.empty() ? std::string(what) + ": " : std::string(", ");
        out += glErrorName(e);
    }
    return out;
}

namespace {

std::string firstLine(std::string log) {
    const auto nl = log.find('\n');
    if (nl != std::string::npos) log.resize(nl);
    return log.empty() ? "no log" : log;
}

Result<GLuint> compile(const char* name, GLenum type, const char* source) {
    const GLuint s = glCreateShader(type);
    if (!s) return fail(std::string(name) + ": glCreateShader failed (no current GL context?)");
    glShaderSource(s, 1, &source, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        GLint len = 0;
        glGetShaderiv(s, GL_INFO_LOG_LENGTH, &len);
        std::vector<char> log(static_cast<size_t>(std::max(len, 1)));
        glGetShaderInfoLog(s, len, nullptr, log.data());
        glDeleteShader(s);
        return fail(std::string(name) + (type == GL_VERTEX_SHADER ? " vertex" : " fragment") +
                    " shader: " + firstLine(log.data()));
    }
    return s;
}

}  // namespace

Result<GLuint> buildProgram(const char* name, const char* vertexSource,
                            const char* fragmentSource) {
    auto vs = compile(name, GL_VERTEX_SHADER, vertexSource);
    if (!vs) return fail(vs.error());
    auto fs = compile(name, GL_FRAGMENT_SHADER, fragmentSource);
    if (!fs) {
        glDeleteShader(*vs);
        return fail(fs.error());
    }
    const GLuint p = glCreateProgram();
    glAttachShader(p, *vs);
    glAttachShader(p, *fs);
    glLinkProgram(p);
    glDeleteShader(*vs);
    glDeleteShader(*fs);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        GLint len = 0;
        glGetProgramiv(p, GL_INFO_LOG_LENGTH, &len);
        std::vector<char> log(static_cast<size_t>(std::max(len, 1)));
        glGetProgramInfoLog(p, len, nullptr, log.data());
        glDeleteProgram(p);
        return fail(std::string(name) + " program link: " + firstLine(log.data()));
    }
    return p;
}

}  // namespace am::render
