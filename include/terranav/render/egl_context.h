// Headless OpenGL 4.5 core context through EGL (surfaceless Mesa platform, else the EGL device
// platform), so that rendering works with no display server: llvmpipe here, a GPU elsewhere.
// The only public entry point to EGL in terranav; the header includes no EGL or GL.
#pragma once

#include <memory>
#include <string>

namespace terranav::render {

class EglContext {
 public:
  // Throws DeviceUnavailableError (naming the EGL step that failed) when no context can be made.
  static std::shared_ptr<EglContext> Create();
  // Like Create, but returns null (and logs why once) instead of throwing.
  static std::shared_ptr<EglContext> TryCreate();
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  // Makes the context current on the calling thread (renderers call it before every GL use).
  void MakeCurrent();
  // GL_RENDERER and GL_VERSION strings, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  const std::string& renderer() const { return renderer_; }
  const std::string& version() const { return version_; }
  int max_texture_size() const { return max_texture_size_; }

 private:
  EglContext() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string renderer_;
  std::string version_;
  int max_texture_size_ = 0;
};

}  // namespace terranav::render
