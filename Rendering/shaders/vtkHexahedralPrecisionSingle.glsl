// SPDX-License-Identifier: BSD-3-Clause
// Single precision for the ray-cast kernels.
#define hrc_real float
#define hrc_vec2 vec2
#define hrc_vec3 vec3
#define hrc_vec4 vec4
#define hrc_mat3 mat3
#define hrc_mat4 mat4
#define HRC_FLAT_FRAME 1.0e-12 // vtkHexahedralMesh::ComputeCellFrame
#define HRC_EPSILON 1.1920929e-07
#define HRC_REAL_SAMPLER samplerBuffer
#define hrcExp(x) exp(x)

vec4 hrcFetch(samplerBuffer source, int i)
{
  return texelFetch(source, i);
}
