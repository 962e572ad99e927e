// EGL surfaceless / device platform context creation (eglGetDisplay(EGL_DEFAULT_DISPLAY)
// needs EGL_PLATFORM=surfaceless, the platform display does not).
#include "terranav/render/egl_context.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <cstring>
#include <mutex>
#include <vector>

#include "terranav/core/error.h"
#include "terranav/core/log.h"

namespace terranav::render {

struct EglContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

namespace {

bool HasExtension(const char* list, const char* name) {
  if (list == nullptr) return false;
  const size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
  }
  return false;
}

// Tries the surfaceless platform, then each EGL device; returns an initialised display.
EGLDisplay OpenDisplay(std::string* why) {
  const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (get_platform_display == nullptr) {
    *why = "eglGetPlatformDisplayEXT is unavailable";
    return EGL_NO_DISPLAY;
  }
  if (HasExtension(client, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay d =
        get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor)) return d;
    *why = "surfaceless platform: eglInitialize failed";
  }
  auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  if (query_devices != nullptr && HasExtension(client, "EGL_EXT_platform_device")) {
    EGLint count = 0;
    if (query_devices(0, nullptr, &count) && count > 0) {
      std::vector<EGLDeviceEXT> devices(count);
      query_devices(count, devices.data(), &count);
      for (EGLDeviceEXT dev : devices) {
        EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, dev, nullptr);
        EGLint major = 0, minor = 0;
        if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor)) return d;
      }
    }
    *why += "; device platform: no device initialised";
  }
  if (why->empty()) *why = "neither EGL_MESA_platform_surfaceless nor EGL_EXT_platform_device";
  return EGL_NO_DISPLAY;
}

}  // namespace

std::shared_ptr<EglContext> EglContext::Create() {
  std::string why;
  EGLDisplay display = OpenDisplay(&why);
  if (display == EGL_NO_DISPLAY)
    TN_THROW(DeviceUnavailableError, "EGL: no display (" << why << ")");
  if (!eglBindAPI(EGL_OPENGL_API)) {
    eglTerminate(display);
    TN_THROW(DeviceUnavailableError,
             "EGL: eglBindAPI(EGL_OPENGL_API) failed, error 0x" << std::hex << eglGetError());
  }
  const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint num_configs = 0;
  const bool no_config =
      HasExtension(eglQueryString(display, EGL_EXTENSIONS), "EGL_KHR_no_config_context");
  if (!eglChooseConfig(display, config_attribs, &config, 1, &num_configs) || num_configs < 1) {
    if (!no_config) {
      eglTerminate(display);
      TN_THROW(DeviceUnavailableError, "EGL: no config with EGL_OPENGL_BIT");
    }
    config = nullptr;  // EGL_NO_CONFIG_KHR
  }
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                    4,
                                    EGL_CONTEXT_MINOR_VERSION,
                                    5,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                    EGL_NONE};
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
  if (context == EGL_NO_CONTEXT) {
    const EGLint err = eglGetError();
    eglTerminate(display);
    TN_THROW(DeviceUnavailableError,
             "EGL: eglCreateContext(OpenGL 4.5 core) failed, error 0x" << std::hex << err);
  }
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    const EGLint err = eglGetError();
    eglDestroyContext(display, context);
    eglTerminate(display);
    TN_THROW(DeviceUnavailableError,
             "EGL: eglMakeCurrent without a surface failed, error 0x" << std::hex << err);
  }
  std::shared_ptr<EglContext> out(new EglContext());
  out->impl_ = std::make_unique<Impl>();
  out->impl_->display = display;
  out->impl_->context = context;
  const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const char* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  out->renderer_ = renderer != nullptr ? renderer : "unknown";
  out->version_ = version != nullptr ? version : "unknown";
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &out->max_texture_size_);
  TN_LOG(kDebug, "EGL/OpenGL context: " << out->renderer_ << ", " << out->version_);
  return out;
}

std::shared_ptr<EglContext> EglContext::TryCreate() {
  try {
    return Create();
  } catch (const DeviceUnavailableError& e) {
    static std::once_flag once;
    std::call_once(once, [&] { TN_LOG(kWarning, e.what()); });
    return nullptr;
  }
}

EglContext::~EglContext() {
  if (impl_ && impl_->display != EGL_NO_DISPLAY) {
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (impl_->context != EGL_NO_CONTEXT) eglDestroyContext(impl_->display, impl_->context);
    // The display is shared process-wide by Mesa; eglTerminate would invalidate other contexts.
  }
}

void EglContext::MakeCurrent() {
  if (!eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context)) {
    TN_THROW(DeviceUnavailableError,
             "EGL: eglMakeCurrent failed, error 0x" << std::hex << eglGetError());
  }
}

}  // namespace terranav::render
