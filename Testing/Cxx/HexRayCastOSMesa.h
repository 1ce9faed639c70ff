// SPDX-License-Identifier: BSD-3-Clause
// Helpers of the tests that run GLSL twins as compute shaders in an OSMesa
// 4.5 core context, with no X server and no VTK window (libOSMesa provides
// the GL entry points): the program's main, the shader, storage buffers.
#ifndef HexRayCastOSMesa_h
#define HexRayCastOSMesa_h

#define GL_GLEXT_PROTOTYPES 1
#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include "vtkHexahedralPrecisionDouble.h"
#include "vtkHexahedralPrecisionSingle.h"

#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

namespace hexraycast_osmesa
{
/// An OSMesa 4.5 core context, made current (null if there is none).
inline OSMesaContext MakeContext(std::vector<unsigned char>& pixels)
{
  const int attributes[] = { OSMESA_FORMAT, OSMESA_RGBA, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
    OSMESA_CONTEXT_MAJOR_VERSION, 4, OSMESA_CONTEXT_MINOR_VERSION, 5, 0 };
  OSMesaContext context = OSMesaCreateContextAttribs(attributes, nullptr);
  pixels.assign(4 * 16 * 16, 0);
  if (!context || !OSMesaMakeCurrent(context, pixels.data(), GL_UNSIGNED_BYTE, 16, 16))
  {
    std::cerr << "no OSMesa 4.5 core context" << std::endl;
    return nullptr;
  }
  std::cout << "OpenGL " << glGetString(GL_VERSION) << ", " << glGetString(GL_RENDERER) << std::endl;
  return context;
}

/**
 * The body of a test program's main(): runs `checks` (which returns how many
 * of them failed) in an OSMesa context, then says whether the `what` checks
 * passed. EXIT_FAILURE where there is no context or a check failed.
 */
template <class Checks>
int RunMain(const char* what, Checks checks)
{
  std::vector<unsigned char> pixels;
  OSMesaContext context = MakeContext(pixels);
  if (!context)
  {
    return EXIT_FAILURE;
  }
  const int failed = checks();
  OSMesaDestroyContext(context);
  std::cout << what << (failed ? " checks failed" : " checks passed") << std::endl;
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}

/**
 * The start of a compute shader of 64 invocations a group in one precision:
 * the version, the fp64 extension where it is double, HRC_LOOP_TICK (no loop
 * budget) and the precision's declarations (vtkHexahedralPrecisionDouble.glsl
 * or vtkHexahedralPrecisionSingle.glsl). With `exactSides`, the walk's side
 * products in double in either precision, as the mapper has them where the
 * card has fp64 (HRC_EXACT_SIDES, vtkHexahedralWalk.h).
 */
inline std::string ComputeHeader(bool fp64, bool exactSides = false)
{
  std::string header = "#version 430\n";
  header += fp64 || exactSides ? "#extension GL_ARB_gpu_shader_fp64 : enable\n" : "";
  header += "#define HRC_LOOP_TICK\nlayout(local_size_x = 64) in;\n";
  header += fp64 ? vtkHexahedralPrecisionDouble : vtkHexahedralPrecisionSingle;
  header += exactSides ? "#define HRC_EXACT_SIDES\n" : "";
  return header;
}

/// Replaces the first `tag` in `text`.
inline void Replace(std::string& text, const std::string& tag, const std::string& with)
{
  const size_t at = text.find(tag);
  if (at != std::string::npos)
  {
    text.replace(at, tag.size(), with);
  }
}

/// A linked compute program, or 0 with the compiler's log on stderr.
inline GLuint Compile(const std::string& source)
{
  const GLuint shader = glCreateShader(GL_COMPUTE_SHADER);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok)
  {
    char log[4096];
    glGetShaderInfoLog(shader, sizeof(log), nullptr, log);
    std::cerr << "compute shader did not compile:\n" << log << std::endl;
    return 0;
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, shader);
  glLinkProgram(program);
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok)
  {
    std::cerr << "compute shader did not link" << std::endl;
    return 0;
  }
  return program;
}

/// A shader storage buffer at `binding` holding `values` (one zero if empty).
template <class T>
GLuint Buffer(int binding, const std::vector<T>& values)
{
  std::vector<T> data = values;
  if (data.empty())
  {
    data.push_back(T(0));
  }
  GLuint buffer;
  glGenBuffers(1, &buffer);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffer);
  glBufferData(GL_SHADER_STORAGE_BUFFER, data.size() * sizeof(T), data.data(), GL_DYNAMIC_COPY);
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, binding, buffer);
  return buffer;
}

/// The first n values of a storage buffer.
template <class T>
std::vector<T> ReadBuffer(GLuint buffer, size_t n)
{
  std::vector<T> data(n);
  glBindBuffer(GL_SHADER_STORAGE_BUFFER, buffer);
  glGetBufferSubData(GL_SHADER_STORAGE_BUFFER, 0, n * sizeof(T), data.data());
  return data;
}
} // namespace hexraycast_osmesa

#endif
