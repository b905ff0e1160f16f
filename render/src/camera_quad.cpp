#include "render/camera_quad.h"

#include <GLES3/gl3.h>

#include <string>

namespace am::render {
namespace {

constexpr const char* kVertex = R"(#version 300 es
uniform bool uMirror;
out vec2 vUv;
void main() {
    // A full-viewport quad from the vertex id: (0,0) (1,0) (0,1) (1,1).
    vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
    vUv = vec2(uMirror ? 1.0 - corner.x : corner.x, 1.0 - corner.y);
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
)";

// BT.601, limited range: what cameras and our clips deliver.
constexpr const char* kFragment = R"(#version 300 es
precision mediump float;
uniform sampler2D uY;
uniform sampler2D uU;
uniform sampler2D uV;
in vec2 vUv;
out vec4 color;
void main() {
    float y = 1.164383 * (texture(uY, vUv).r - 0.0627451);
    float u = texture(uU, vUv).r - 0.5019608;
    float v = texture(uV, vUv).r - 0.5019608;
    color = vec4(clamp(vec3(y + 1.596027 * v,
                            y - 0.391762 * u - 0.812968 * v,
                            y + 2.017232 * u), 0.0, 1.0), 1.0);
}
)";

GLuint compile(GLenum type, const char* source, std::string& log) {
    const GLuint shader = glCreateShader(type);
    glShaderSource(shader, 1, &source, nullptr);
    glCompileShader(shader);
    GLint ok = 0;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char buf[512] = {};
        glGetShaderInfoLog(shader, sizeof buf, nullptr, buf);
        log = buf;
        glDeleteShader(shader);
        return 0;
    }
    return shader;
}

}  // namespace

CameraQuad::~CameraQuad() {
    if (program_) glDeleteProgram(program_);
    if (vao_) glDeleteVertexArrays(1, &vao_);
    if (textures_[0]) glDeleteTextures(3, textures_);
}

Status CameraQuad::initGl() {
    std::string log;
    const GLuint vs = compile(GL_VERTEX_SHADER, kVertex, log);
    const GLuint fs = vs ? compile(GL_FRAGMENT_SHADER, kFragment, log) : 0;
    if (!vs || !fs) return fail("camera quad: shader does not compile: " + log);
    program_ = glCreateProgram();
    glAttachShader(program_, vs);
    glAttachShader(program_, fs);
    glLinkProgram(program_);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(program_, GL_LINK_STATUS, &ok);
    if (!ok) return fail("camera quad: shader program does not link");
    glUseProgram(program_);
    glUniform1i(glGetUniformLocation(program_, "uY"), 0);
    glUniform1i(glGetUniformLocation(program_, "uU"), 1);
    glUniform1i(glGetUniformLocation(program_, "uV"), 2);
    mirrorLocation_ = glGetUniformLocation(program_, "uMirror");
    glGenVertexArrays(1, &vao_);
    glGenTextures(3, textures_);
    for (GLuint t : textures_) {
        glBindTexture(GL_TEXTURE_2D, t);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    }
    if (const GLenum err = glGetError(); err != GL_NO_ERROR)
        return fail("camera quad: GL error 0x" + std::to_string(err) + " at init");
    return {};
}

void CameraQuad::upload(GrayView y, GrayView u, GrayView v) {
    const GrayView planes[3] = {y, u, v};
    const bool resize = y.width() != width_ || y.height() != height_;
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    for (int i = 0; i < 3; ++i) {
        glBindTexture(GL_TEXTURE_2D, textures_[i]);
        glPixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(planes[i].stride()));
        if (resize)
            glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, planes[i].width(), planes[i].height(), 0, GL_RED,
                         GL_UNSIGNED_BYTE, planes[i].data());
        else
            glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, planes[i].width(), planes[i].height(), GL_RED,
                            GL_UNSIGNED_BYTE, planes[i].data());
    }
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    width_ = y.width();
    height_ = y.height();
}

void CameraQuad::draw(int x, int y, int width, int height, bool mirror) const {
    if (!hasImage()) return;
    glViewport(x, y, width, height);
    glDisable(GL_DEPTH_TEST);
    glUseProgram(program_);
    glUniform1i(mirrorLocation_, mirror ? 1 : 0);
    for (int i = 0; i < 3; ++i) {
        glActiveTexture(GL_TEXTURE0 + i);
        glBindTexture(GL_TEXTURE_2D, textures_[i]);
    }
    glBindVertexArray(vao_);
    glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    glBindVertexArray(0);
    glActiveTexture(GL_TEXTURE0);
}

}  // namespace am::render
