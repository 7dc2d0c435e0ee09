#pragma once
/// \file egl_rasterizer.h
/// \brief The headless OpenGL implementation of Rasterizer (paper section 5.1: "the samplings are
///        performed on the GPU using the standard off-screen rasterization pipeline"), and the
///        choice between it and the CPU reference.
///
/// No window system is needed: EGL's device platform is tried first (it finds a real GPU where
/// one exists), then Mesa's surfaceless platform (llvmpipe on machines without a GPU). The output
/// follows every convention of representation/rasterizer.h and matches cpu_rasterizer() texel by
/// texel, up to two documented differences:
/// - GL snaps vertices to its sub-pixel grid (GL_SUBPIXEL_BITS, 8 on llvmpipe), so a texel whose
///   centre lies within about 1/256 texel of an edge may change owner; vertices already on that
///   grid rasterise identically;
/// - attributes and depth are interpolated in single precision (about 1e-6 of the attribute
///   range), so layers whose depths differ by less than about 1e-7 of the input's depth range
///   may resolve differently.
///
/// Threading: each rasteriser owns one GL context, which is not thread-safe; rasterize() takes a
/// lock, makes the context current on the calling thread, and restores the thread's previous
/// EGL context afterwards, so objects may be shared between threads and coexist with other GL
/// users in the process.

#include <memory>
#include <string>

#include "stsculpt/representation/rasterizer.h"

namespace stsculpt {

/// A rasteriser on its own headless OpenGL 3.3 core context. name() is "egl (<GL_RENDERER>)",
/// e.g. "egl (llvmpipe (LLVM 15.0.6, 256 bits))".
/// \post the context exists; framebuffer and shaders are created on the first rasterize().
/// \throw Error naming each platform tried and why it failed, when no EGL display and context
///        can be created.
std::unique_ptr<Rasterizer> egl_rasterizer();

/// egl_rasterizer() when EGL initialises, else cpu_rasterizer().
/// \param chosen when not null, receives which one and why: "egl (<GL_RENDERER>)" or
///        "cpu (EGL unavailable: <reason>)".
/// \post never null.
std::unique_ptr<Rasterizer> default_rasterizer(std::string* chosen = nullptr);

} // namespace stsculpt
