// SPDX-License-Identifier: BSD-3-Clause
//
// A cell's frame from its 8 points (VTK_HEXAHEDRON order), local = rows *
// (x - origin): the GLSL twin of vtkHexahedralMesh::ComputeCellFrame, in the
// same operations (the identity for a flat cell). A compiler may fuse them,
// so the two agree to rounding (the walk test checks how closely). The
// includer defines hrc_real, hrc_vec3 and HRC_FLAT_FRAME (the precision files),
// and HRC_LOOP_TICK (the ray-cast shader's loop budget).
void hrcFrameOfPoints(hrc_vec3 p[8], out hrc_vec3 origin, out hrc_vec3 rows[3])
{
  hrc_vec3 sum = hrc_vec3(0.0);
  for (int i = 0; i < 8; ++i)
  {
    sum += p[i];
  }
  origin = sum * 0.125;
  hrc_vec3 u = ((p[1] - p[0]) + (p[2] - p[3]) + (p[5] - p[4]) + (p[6] - p[7])) * 0.125;
  hrc_vec3 v = ((p[3] - p[0]) + (p[2] - p[1]) + (p[7] - p[4]) + (p[6] - p[5])) * 0.125;
  hrc_vec3 w = ((p[4] - p[0]) + (p[5] - p[1]) + (p[6] - p[2]) + (p[7] - p[3])) * 0.125;
  hrc_vec3 vw = cross(v, w);
  hrc_vec3 wu = cross(w, u);
  hrc_vec3 uv = cross(u, v);
  hrc_real det = dot(u, vw);
  if (abs(det) > HRC_FLAT_FRAME * (length(u) * length(v) * length(w)))
  {
    rows = hrc_vec3[3](vw / det, wu / det, uv / det);
  }
  else
  {
    rows = hrc_vec3[3](hrc_vec3(1.0, 0.0, 0.0), hrc_vec3(0.0, 1.0, 0.0), hrc_vec3(0.0, 0.0, 1.0));
  }
}
