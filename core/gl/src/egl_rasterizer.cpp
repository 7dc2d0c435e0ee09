// The headless EGL rasteriser. One pass draws every triangle into float colour attachments with a
// GL_GREATER depth test (the layer with the largest z wins, ties keep the first drawn, as in the
// CPU reference); the stencil buffer counts fragments per texel in the same pass (incremented on
// depth pass and depth fail alike), which gives coverage and overlap without a second draw.
#include "stsculpt/gl/egl_rasterizer.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>
#include <dlfcn.h>
#include <link.h>

#include <algorithm>
#include <climits>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "stsculpt/error.h"

namespace stsculpt {

namespace {

static_assert(sizeof(Vec3f) == 3 * sizeof(float), "positions are uploaded as packed float triples");
static_assert(sizeof(Triangle) == 3 * sizeof(GLuint), "triangles are uploaded as packed index triples");

std::string hex(unsigned value)
{
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%04X", value);
    return buf;
}

std::string egl_error_name(EGLint code)
{
    switch (code) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    default: return hex(unsigned(code));
    }
}

bool has_extension(const char* list, const char* name)
{
    if (!list) return false;
    const std::size_t n = std::strlen(name);
    for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

#if defined(__SANITIZE_ADDRESS__)
#define STSCULPT_LEAK_CHECKED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define STSCULPT_LEAK_CHECKED 1
#endif
#endif

#ifdef STSCULPT_LEAK_CHECKED
/// Under LeakSanitizer only. Mesa's driver keeps two small allocations (112 bytes) referenced
/// from its globals past eglTerminate, and libglvnd unloads the driver when the process exits,
/// before LeakSanitizer looks: the allocations then look leaked, from an "<unknown module>" that
/// no suppression can name, and every test process that drew with EGL would fail. Marking the
/// libraries loaded so far (EGL's vendor and driver among them) never-unloaded keeps those
/// globals mapped, so the allocations stay reachable, as they are in a production process until
/// its last instruction. Production builds unload as usual.
void keep_loaded_libraries_mapped()
{
    std::vector<std::string> names;
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void* out) {
            if (info->dlpi_name && info->dlpi_name[0] != '\0')
                static_cast<std::vector<std::string>*>(out)->emplace_back(info->dlpi_name);
            return 0;
        },
        &names);
    for (const std::string& name : names) dlopen(name.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
}
#endif

/// eglTerminate ends a display for every user in the process, and EGL hands out one display per
/// device: count our users so one rasteriser's destruction does not break another's context.
std::mutex display_users_mutex;
std::map<EGLDisplay, int> display_users;

bool acquire_display(EGLDisplay display, std::string& why)
{
    std::lock_guard<std::mutex> lock(display_users_mutex);
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) {
        why = "eglInitialize failed (" + egl_error_name(eglGetError()) + ")";
        return false;
    }
    ++display_users[display];
#ifdef STSCULPT_LEAK_CHECKED
    keep_loaded_libraries_mapped();
#endif
    return true;
}

void release_display(EGLDisplay display)
{
    std::lock_guard<std::mutex> lock(display_users_mutex);
    auto it = display_users.find(display);
    if (it == display_users.end()) return;
    if (--it->second == 0) {
        display_users.erase(it);
        eglTerminate(display);
    }
}

/// Makes a context current on this thread for a scope and restores whatever EGL state the
/// thread had before (bound API and current GL context), so callers that use GL themselves are
/// not disturbed.
class CurrentScope {
public:
    CurrentScope(EGLDisplay display, EGLContext context) : display_(display)
    {
        previous_api_ = eglQueryAPI();
        eglBindAPI(EGL_OPENGL_API);
        previous_display_ = eglGetCurrentDisplay();
        previous_context_ = eglGetCurrentContext();
        previous_draw_ = eglGetCurrentSurface(EGL_DRAW);
        previous_read_ = eglGetCurrentSurface(EGL_READ);
        if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
            const EGLint code = eglGetError();
            restore_api();
            throw Error("egl rasterizer: eglMakeCurrent failed (" + egl_error_name(code) + ")");
        }
    }
    ~CurrentScope()
    {
        if (previous_context_ != EGL_NO_CONTEXT)
            eglMakeCurrent(previous_display_, previous_draw_, previous_read_, previous_context_);
        else
            eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        restore_api();
    }
    CurrentScope(const CurrentScope&) = delete;
    CurrentScope& operator=(const CurrentScope&) = delete;

private:
    void restore_api()
    {
        if (previous_api_ != EGL_NONE) eglBindAPI(previous_api_);
    }
    EGLDisplay display_;
    EGLenum previous_api_ = EGL_NONE;
    EGLDisplay previous_display_ = EGL_NO_DISPLAY;
    EGLContext previous_context_ = EGL_NO_CONTEXT;
    EGLSurface previous_draw_ = EGL_NO_SURFACE, previous_read_ = EGL_NO_SURFACE;
};

void check_gl(const char* stage)
{
    std::string errors;
    for (GLenum e; (e = glGetError()) != GL_NO_ERROR;) errors += (errors.empty() ? "" : ", ") + hex(e);
    if (!errors.empty()) throw Error(std::string("egl rasterizer: GL error ") + errors + " during " + stage);
}

GLuint compile(GLenum type, const char* source)
{
    const GLuint shader = glCreateShader(type);
    glShaderSource(shader, 1, &source, nullptr);
    glCompileShader(shader);
    GLint ok = 0;
    glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[1024] = {};
        glGetShaderInfoLog(shader, sizeof log, nullptr, log);
        glDeleteShader(shader);
        throw Error(std::string("egl rasterizer: shader does not compile: ") + log);
    }
    return shader;
}

// Texel units to NDC exactly as the viewport maps them back; w = 1, so noperspective only states
// the intent (linear interpolation in window space, like the CPU reference).
const char* const vertex_source = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec4 attribute0;
layout(location = 2) in vec4 attribute1;
uniform vec2 to_ndc;
uniform float z_min;
uniform float z_scale;
noperspective out vec4 value0;
noperspective out vec4 value1;
void main()
{
    value0 = attribute0;
    value1 = attribute1;
    float depth = 0.1 + (position.z - z_min) * z_scale;
    gl_Position = vec4(position.x * to_ndc.x - 1.0, position.y * to_ndc.y - 1.0, 2.0 * depth - 1.0, 1.0);
}
)";

const char* const fragment_source = R"(#version 330 core
noperspective in vec4 value0;
noperspective in vec4 value1;
layout(location = 0) out vec4 colour0;
layout(location = 1) out vec4 colour1;
void main()
{
    colour0 = value0;
    colour1 = value1;
}
)";

struct Context {
    EGLDisplay display = EGL_NO_DISPLAY;
    EGLContext context = EGL_NO_CONTEXT;
    std::string renderer;
};

/// Tries one display: initialise, choose a config, create a 3.3 core context; fills `why` on
/// failure and leaves nothing behind.
bool create_context(EGLDisplay display, Context& out, std::string& why)
{
    if (display == EGL_NO_DISPLAY) {
        why = "no display (" + egl_error_name(eglGetError()) + ")";
        return false;
    }
    if (!acquire_display(display, why)) return false;
    const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
    auto fail = [&](std::string reason) {
        why = std::move(reason);
        release_display(display);
        return false;
    };
    if (!has_extension(extensions, "EGL_KHR_surfaceless_context"))
        return fail("no EGL_KHR_surfaceless_context (a context without a surface)");
    if (!eglBindAPI(EGL_OPENGL_API)) return fail("no desktop OpenGL API (" + egl_error_name(eglGetError()) + ")");

    const EGLint config_attributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint configs = 0;
    if (!eglChooseConfig(display, config_attributes, &config, 1, &configs) || configs < 1) {
        // Rendering goes to a framebuffer object only: any context will do.
        if (!has_extension(extensions, "EGL_KHR_no_config_context")) return fail("no OpenGL config");
        config = EGL_NO_CONFIG_KHR;
    }
    const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                         EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                         EGL_NONE};
    const EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attributes);
    if (context == EGL_NO_CONTEXT)
        return fail("no OpenGL 3.3 core context (" + egl_error_name(eglGetError()) + ")");
    try {
        CurrentScope scope(display, context);
        const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
        out.renderer = renderer ? renderer : "unknown renderer";
    } catch (const Error& e) {
        eglDestroyContext(display, context);
        return fail(e.what());
    }
    out.display = display;
    out.context = context;
    return true;
}

Context open_context()
{
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!client) throw Error("egl rasterizer: EGL has no client extensions (no platform displays)");
    auto get_platform_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!get_platform_display || !has_extension(client, "EGL_EXT_platform_base"))
        throw Error("egl rasterizer: EGL offers no platform displays (no EGL_EXT_platform_base: is an EGL vendor library, e.g. Mesa's libegl-mesa0, installed?)");

    std::string tried;
    Context result;
    std::string why;

    // The device platform first: it reaches a real GPU without a display server.
    auto query_devices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto query_device_string =
        reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
    if (query_devices && has_extension(client, "EGL_EXT_platform_device")) {
        EGLDeviceEXT devices[16];
        EGLint count = 0;
        if (query_devices(16, devices, &count) && count > 0) {
            // Hardware before Mesa's software device, which the surfaceless platform also reaches.
            std::stable_partition(devices, devices + count, [&](EGLDeviceEXT d) {
                const char* ext = query_device_string ? query_device_string(d, EGL_EXTENSIONS) : nullptr;
                return !has_extension(ext, "EGL_MESA_device_software");
            });
            for (EGLint k = 0; k < count; ++k) {
                if (create_context(get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[k], nullptr), result, why))
                    return result;
                tried += "device " + std::to_string(k) + ": " + why + "; ";
            }
        } else {
            tried += "device platform: no devices; ";
        }
    } else {
        tried += "device platform: not supported; ";
    }
    if (has_extension(client, "EGL_MESA_platform_surfaceless")) {
        if (create_context(get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr), result,
                           why))
            return result;
        tried += "surfaceless platform: " + why;
    } else {
        tried += "surfaceless platform: not supported";
    }
    throw Error("egl rasterizer: no headless OpenGL 3.3 context (" + tried + ")");
}

class EglRasterizer final : public Rasterizer {
public:
    explicit EglRasterizer(Context context) : ctx_(std::move(context)) {}

    ~EglRasterizer() override
    {
        std::lock_guard<std::mutex> lock(mutex_);
        try {
            CurrentScope scope(ctx_.display, ctx_.context);
            if (program_) glDeleteProgram(program_);
            if (vao_) glDeleteVertexArrays(1, &vao_);
            glDeleteBuffers(3, buffers_);
            if (fbo_) glDeleteFramebuffers(1, &fbo_);
            glDeleteRenderbuffers(3, renderbuffers_);
        } catch (const Error&) {
            // The context is destroyed below, which frees its objects anyway.
        }
        eglDestroyContext(ctx_.display, ctx_.context);
        release_display(ctx_.display);
    }

    std::string name() const override { return "egl (" + ctx_.renderer + ")"; }

    RasterOutput rasterize(const RasterInput& input, std::uint32_t width, std::uint32_t height) override
    {
        check_raster_input(input, width, height);
        if (input.triangles.size() > std::size_t(INT_MAX / 3))
            throw UsageError("rasterize: more than " + std::to_string(INT_MAX / 3) + " triangles");
        std::lock_guard<std::mutex> lock(mutex_);
        CurrentScope scope(ctx_.display, ctx_.context);
        const std::uint32_t channels = input.channels;
        const int attachments = channels > 4 ? 2 : 1;
        prepare(width, height, attachments);
        draw(input, width, height, attachments);
        return read_back(width, height, channels, attachments);
    }

private:
    void prepare(std::uint32_t width, std::uint32_t height, int attachments)
    {
        if (!program_) {
            const GLuint vs = compile(GL_VERTEX_SHADER, vertex_source);
            const GLuint fs = compile(GL_FRAGMENT_SHADER, fragment_source);
            program_ = glCreateProgram();
            glAttachShader(program_, vs);
            glAttachShader(program_, fs);
            glLinkProgram(program_);
            glDeleteShader(vs);
            glDeleteShader(fs);
            GLint ok = 0;
            glGetProgramiv(program_, GL_LINK_STATUS, &ok);
            if (!ok) throw Error("egl rasterizer: shader program does not link");
            to_ndc_ = glGetUniformLocation(program_, "to_ndc");
            z_min_ = glGetUniformLocation(program_, "z_min");
            z_scale_ = glGetUniformLocation(program_, "z_scale");
            glGenVertexArrays(1, &vao_);
            glGenBuffers(3, buffers_);
            glGenFramebuffers(1, &fbo_);
            glGenRenderbuffers(3, renderbuffers_);
            check_gl("setup");
        }
        if (width != width_ || height != height_) {
            GLint max_renderbuffer = 0, max_viewport[2] = {};
            glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_renderbuffer);
            glGetIntegerv(GL_MAX_VIEWPORT_DIMS, max_viewport);
            const GLint limit = std::min({max_renderbuffer, max_viewport[0], max_viewport[1]});
            if (GLint(width) > limit || GLint(height) > limit)
                throw Error("egl rasterizer: " + std::to_string(width) + " x " + std::to_string(height) +
                            " exceeds this GL's limit of " + std::to_string(limit));
            // Colour 0 always; colour 1 only once more than 4 channels are asked for.
            allocated_colour1_ = false;
            glBindRenderbuffer(GL_RENDERBUFFER, renderbuffers_[0]);
            glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, GLsizei(width), GLsizei(height));
            glBindRenderbuffer(GL_RENDERBUFFER, renderbuffers_[2]);
            glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH32F_STENCIL8, GLsizei(width), GLsizei(height));
            glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, renderbuffers_[0]);
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, renderbuffers_[2]);
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, 0);
            width_ = width;
            height_ = height;
            check_gl("framebuffer allocation");
        }
        glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
        if (attachments > 1 && !allocated_colour1_) {
            glBindRenderbuffer(GL_RENDERBUFFER, renderbuffers_[1]);
            glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, GLsizei(width), GLsizei(height));
            glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, renderbuffers_[1]);
            allocated_colour1_ = true;
            check_gl("framebuffer allocation");
        }
        const GLenum draw_buffers[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
        glDrawBuffers(attachments, draw_buffers);
        const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
        if (status != GL_FRAMEBUFFER_COMPLETE)
            throw Error("egl rasterizer: framebuffer incomplete (" + hex(status) + ")");
    }

    void draw(const RasterInput& input, std::uint32_t width, std::uint32_t height, int attachments)
    {
        const std::uint32_t channels = input.channels;
        glViewport(0, 0, GLsizei(width), GLsizei(height));
        glDisable(GL_CULL_FACE);
        glDisable(GL_BLEND);
        glDisable(GL_SCISSOR_TEST);
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_GREATER);
        glDepthMask(GL_TRUE);
        glDepthRange(0.0, 1.0);
        // Counts every fragment, whether it wins the depth test or not.
        glEnable(GL_STENCIL_TEST);
        glStencilFunc(GL_ALWAYS, 0, 0xFF);
        glStencilOp(GL_KEEP, GL_INCR, GL_INCR);
        glStencilMask(0xFF);

        const GLfloat zero[4] = {0, 0, 0, 0};
        for (int a = 0; a < attachments; ++a) glClearBufferfv(GL_COLOR, a, zero);
        // Depths are mapped into [0.1, 0.9], so a cleared 0 loses to every fragment.
        glClearBufferfi(GL_DEPTH_STENCIL, 0, 0.0f, 0);

        float z_min = std::numeric_limits<float>::max(), z_max = std::numeric_limits<float>::lowest();
        for (const Vec3f& p : input.positions) {
            z_min = std::min(z_min, p.z);
            z_max = std::max(z_max, p.z);
        }
        // In double: z_max - z_min may overflow float. Equal z everywhere maps to one depth.
        const double range = input.positions.empty() ? 0.0 : double(z_max) - double(z_min);
        const float z_scale = range > 0 ? float(0.8 / range) : 0.0f;

        glUseProgram(program_);
        glUniform2f(to_ndc_, float(2.0 / width), float(2.0 / height));
        glUniform1f(z_min_, input.positions.empty() ? 0.0f : z_min);
        glUniform1f(z_scale_, z_scale);

        glBindVertexArray(vao_);
        glBindBuffer(GL_ARRAY_BUFFER, buffers_[0]);
        glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(input.positions.size() * sizeof(Vec3f)), input.positions.data(),
                     GL_STREAM_DRAW);
        glEnableVertexAttribArray(0);
        glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Vec3f), nullptr);
        glBindBuffer(GL_ARRAY_BUFFER, buffers_[1]);
        glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(input.attributes.size() * sizeof(float)), input.attributes.data(),
                     GL_STREAM_DRAW);
        const GLsizei stride = GLsizei(channels * sizeof(float));
        glEnableVertexAttribArray(1);
        glVertexAttribPointer(1, GLint(std::min(channels, 4u)), GL_FLOAT, GL_FALSE, stride, nullptr);
        if (channels > 4) {
            glEnableVertexAttribArray(2);
            glVertexAttribPointer(2, GLint(channels - 4), GL_FLOAT, GL_FALSE, stride,
                                  reinterpret_cast<const void*>(4 * sizeof(float)));
        } else {
            glDisableVertexAttribArray(2);
            glVertexAttrib4f(2, 0, 0, 0, 0);
        }
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, buffers_[2]);
        glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(input.triangles.size() * sizeof(Triangle)),
                     input.triangles.data(), GL_STREAM_DRAW);
        if (!input.triangles.empty())
            glDrawElements(GL_TRIANGLES, GLsizei(input.triangles.size() * 3), GL_UNSIGNED_INT, nullptr);
        check_gl("drawing");
    }

    RasterOutput read_back(std::uint32_t width, std::uint32_t height, std::uint32_t channels, int attachments)
    {
        const std::size_t texels = std::size_t(width) * height;
        RasterOutput out;
        out.image = {width, height, channels, std::vector<float>(texels * channels, 0.0f)};
        out.coverage = {width, height, 1, std::vector<float>(texels, 0.0f)};
        // GL reads bottom-up, which is StampImage's row order.
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
        for (int a = 0; a < attachments; ++a) {
            const std::uint32_t first = std::uint32_t(a) * 4;
            const std::uint32_t count = std::min(channels - first, 4u);
            glReadBuffer(GLenum(GL_COLOR_ATTACHMENT0 + a));
            if (count == 4 && channels == 4) {
                glReadPixels(0, 0, GLsizei(width), GLsizei(height), GL_RGBA, GL_FLOAT, out.image.texels.data());
                continue;
            }
            scratch_.resize(texels * 4);
            glReadPixels(0, 0, GLsizei(width), GLsizei(height), GL_RGBA, GL_FLOAT, scratch_.data());
            for (std::size_t t = 0; t < texels; ++t)
                std::memcpy(&out.image.texels[t * channels + first], &scratch_[t * 4], count * sizeof(float));
        }
        layers_.resize(texels);
        glReadPixels(0, 0, GLsizei(width), GLsizei(height), GL_STENCIL_INDEX, GL_UNSIGNED_BYTE, layers_.data());
        check_gl("read-back");
        for (std::size_t t = 0; t < texels; ++t) {
            if (layers_[t] == 0) continue;
            out.coverage.texels[t] = 1.0f;
            ++out.covered_texels;
            if (layers_[t] > 1) ++out.overlapping_texels;
        }
        return out;
    }

    Context ctx_;
    std::mutex mutex_;
    GLuint program_ = 0, vao_ = 0, fbo_ = 0;
    GLuint buffers_[3] = {};        ///< positions, attributes, indices
    GLuint renderbuffers_[3] = {};  ///< colour 0 (channels 0-3), colour 1 (4-7), depth + stencil
    GLint to_ndc_ = -1, z_min_ = -1, z_scale_ = -1;
    std::uint32_t width_ = 0, height_ = 0;
    bool allocated_colour1_ = false;
    std::vector<float> scratch_;
    std::vector<std::uint8_t> layers_;
};

} // namespace

std::unique_ptr<Rasterizer> egl_rasterizer() { return std::make_unique<EglRasterizer>(open_context()); }

std::unique_ptr<Rasterizer> default_rasterizer(std::string* chosen)
{
    try {
        auto egl = egl_rasterizer();
        if (chosen) *chosen = egl->name();
        return egl;
    } catch (const Error& e) {
        if (chosen) *chosen = std::string("cpu (EGL unavailable: ") + e.what() + ")";
        return cpu_rasterizer();
    }
}

} // namespace stsculpt
