// SPDX-License-Identifier: BSD-3-Clause
//
// The packed mesh as the ray-cast shader reads it: the buffers that
// vtkHexahedralMeshBuffers documents, counts and uploads, and the only
// functions that read them. Real-valued buffers are read by hrcFetch (a vec4,
// or a dvec4 from two RGBA32UI texels). Defines hrcMeshPoint for the walk
// (vtkHexahedralWalk.glsl). HRC_GLOBAL_FRAME: the coefficients are fitted
// in the global frame (vtkHexahedralMesh::GLOBAL_FRAME) at globalOrigin.

uniform HRC_REAL_SAMPLER cellCoefficientsLow;  // per cell: c0..c3
uniform HRC_REAL_SAMPLER cellCoefficientsHigh; // per cell: c4..c7
uniform isamplerBuffer cellNeighbors;    // 2 RGB32I per cell: the cells across faces 0-2, 3-5
uniform isamplerBuffer cellPoints;       // 2 RGBA32I per cell: its 8 point indices
uniform usamplerBuffer cellFlags;        // 1 R8UI per cell: topology bits 0-6, invisible bit 7
uniform HRC_REAL_SAMPLER meshPoints;     // per point: its position (RGB32F, or a dvec4)
uniform isamplerBuffer boundaryTriangles; // 1 RGBA32I per boundary triangle: 3 point indices, its cell
#ifdef HRC_GLOBAL_FRAME
uniform hrc_vec3 globalOrigin;
#endif
#ifdef HRC_SMOOTH_NORMALS
uniform samplerBuffer pointGradients; // per point: the field's mean gradient there (RGB32F)
#endif
#ifdef HRC_ISOPARAMETRIC
uniform usamplerBuffer cellIsoparametric; // 1 R8UI per cell: 1 where it takes VTK's interpolation
#endif

// HRC_INVISIBLE_FLAG: vtkHexahedralMeshBuffers::InvisibleFlag (GetShaderDeclarations).

hrc_vec3 hrcMeshPoint(int i)
{
  return hrcFetch(meshPoints, i).xyz;
}

#ifdef HRC_SMOOTH_NORMALS
vec3 hrcPointGradient(int i)
{
  return texelFetch(pointGradients, i).xyz;
}
#endif

// A cell's 8 point indices and its topology bits (vtkHexahedralMesh::CellOf).
void hrcCellTopology(int cell, out int ids[8], out int topology)
{
  ivec4 low = texelFetch(cellPoints, 2 * cell), high = texelFetch(cellPoints, 2 * cell + 1);
  ids = int[8](low.x, low.y, low.z, low.w, high.x, high.y, high.z, high.w);
  topology = int(texelFetch(cellFlags, cell).r & (HRC_INVISIBLE_FLAG - 1u));
}

// The cell across local face `face` of `cell`, -1 at the boundary.
int hrcCellNeighbor(int cell, int face)
{
  ivec4 across = texelFetch(cellNeighbors, 2 * cell + face / 3);
  return face % 3 == 0 ? across.x : (face % 3 == 1 ? across.y : across.z);
}

#ifdef HRC_ISOPARAMETRIC
// Whether the field VTK interpolates in the cell differs from its fitted
// field (vtkHexahedralMesh::CellOf::Topology's IsoparametricBit).
bool hrcCellIsoparametric(int cell)
{
  return texelFetch(cellIsoparametric, cell).r != 0u;
}
#endif

// Whether the last classification found the cell's field range invisible.
bool hrcCellInvisible(int cell)
{
  return (texelFetch(cellFlags, cell).r & HRC_INVISIBLE_FLAG) != 0u;
}

// The cell's frame from its 8 points, local = rows * (x - origin)
// (hrcFrameOfPoints, vtkHexahedralCellFrame.glsl), or the global frame.
void hrcCellFrame(int ids[8], out hrc_vec3 origin, out hrc_vec3 rows[3])
{
#ifdef HRC_GLOBAL_FRAME
  origin = globalOrigin;
  rows = hrc_vec3[3](hrc_vec3(1.0, 0.0, 0.0), hrc_vec3(0.0, 1.0, 0.0), hrc_vec3(0.0, 0.0, 1.0));
#else
  hrc_vec3 p[8];
  for (int i = 0; i < 8; ++i)
  {
    p[i] = hrcMeshPoint(ids[i]);
  }
  hrcFrameOfPoints(p, origin, rows);
#endif
}

// The cell's 8 field coefficients, c0..c3 and c4..c7.
void hrcCellCoefficients(int cell, out hrc_vec4 k0, out hrc_vec4 k1)
{
  k0 = hrcFetch(cellCoefficientsLow, cell);
  k1 = hrcFetch(cellCoefficientsHigh, cell);
}

// Boundary triangle i: its 3 point indices (in its face's order, out of its
// cell) and its cell.
ivec4 hrcBoundaryTriangle(int i)
{
  return texelFetch(boundaryTriangles, i);
}
