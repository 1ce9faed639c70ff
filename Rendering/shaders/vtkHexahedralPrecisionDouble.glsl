// SPDX-License-Identifier: BSD-3-Clause
// Double precision for the ray-cast kernels (GL_ARB_gpu_shader_fp64).
// Real-valued buffers hold doubles as pairs of 32-bit words, two doubles per
// RGBA32UI texel; GLSL has no double exp, so hrcExp is written out.
#define hrc_real double
#define hrc_vec2 dvec2
#define hrc_vec3 dvec3
#define hrc_vec4 dvec4
#define hrc_mat3 dmat3
#define hrc_mat4 dmat4
#define HRC_FLAT_FRAME 1.0e-12lf // vtkHexahedralMesh::ComputeCellFrame
#define HRC_EPSILON 2.220446049250313e-16lf
#define HRC_REAL_SAMPLER usamplerBuffer
#define HRC_DOUBLE_PRECISION

dvec4 hrcFetch(usamplerBuffer source, int i)
{
  uvec4 low = texelFetch(source, 2 * i);
  uvec4 high = texelFetch(source, 2 * i + 1);
  return dvec4(packDouble2x32(low.xy), packDouble2x32(low.zw), packDouble2x32(high.xy),
    packDouble2x32(high.zw));
}

// exp(x) = 2^k exp(r), |r| <= ln(2)/2, with ln 2 split in two for an exact
// k ln 2, and exp(r) by its Taylor series to degree 13 (remainder < 1e-17).
double hrcExp(double x)
{
  if (x < -708.0lf)
  {
    return 0.0lf;
  }
  x = min(x, 709.0lf);
  double k = floor(x * 1.4426950408889634lf + 0.5lf);
  double r = (x - k * 6.93147180369123816490e-01lf) - k * 1.90821492927058770002e-10lf;
  // Written out rather than looped: llvmpipe caps the loop iterations of a
  // shader invocation (65535), and a ray through many cells and nodes would
  // spend them here.
  double p = 1.0lf + r / 13.0lf;
  p = 1.0lf + p * r / 12.0lf;
  p = 1.0lf + p * r / 11.0lf;
  p = 1.0lf + p * r / 10.0lf;
  p = 1.0lf + p * r / 9.0lf;
  p = 1.0lf + p * r / 8.0lf;
  p = 1.0lf + p * r / 7.0lf;
  p = 1.0lf + p * r / 6.0lf;
  p = 1.0lf + p * r / 5.0lf;
  p = 1.0lf + p * r / 4.0lf;
  p = 1.0lf + p * r / 3.0lf;
  p = 1.0lf + p * r / 2.0lf;
  p = 1.0lf + p * r / 1.0lf;
  return p * packDouble2x32(uvec2(0u, uint(int(k) + 1023) << 20));
}
