// SPDX-License-Identifier: BSD-3-Clause
#include "vtkHexahedralWalk.h"

#include <sstream>

namespace vtkHexahedralWalk
{
//------------------------------------------------------------------------------
std::string TablesGLSL()
{
  std::ostringstream out;
  out << "#define HRC_NUMBER_OF_EDGES " << NumberOfEdges << "\n";
  out << "#define HRC_INVERTED_BIT " << vtkHexahedralMesh::InvertedBit << "\n";
  out << "#define HRC_STALL_LIMIT " << StallLimit << "\n";
  // hrcCellCrossing's edges and triangles, written out with constant indices.
  out << "#define HRC_CELL_SIDES \\\n";
  const auto edge = [&](int e, int a, int b) {
    out << "  side[" << e << "] = hrcEdgeSide(ids[" << a << "], ids[" << b << "], offsets[" << a
        << "], offsets[" << b << "], sign[" << e << "]);";
  };
  for (int e = 0; e < 12; ++e)
  {
    edge(e, HexEdges[e][0], HexEdges[e][1]);
    out << " \\\n";
  }
  for (int f = 0; f < 6; ++f)
  {
    out << "  if (((topology >> " << f << ") & 1) == 0) {";
    edge(12 + f, HexFaces[f][0], HexFaces[f][2]);
    out << " } else {";
    edge(12 + f, HexFaces[f][1], HexFaces[f][3]);
    out << " } \\\n";
  }
  for (int e = 0; e < NumberOfEdges; ++e)
  {
    out << "  positive |= uint(sign[" << e << "] > 0) << " << e << "; negative |= uint(sign[" << e
        << "] < 0) << " << e << ";" << (e + 1 < NumberOfEdges ? " \\" : "") << "\n";
  }
  // The packed point indices of triangle k of face f, for the GPU walk's
  // look for a re-entry through a folded boundary face.
  out << "ivec3 hrcFaceTriangle(int ids[8], int topology, int f, int k)\n{\n";
  for (int f = 0; f < 6; ++f)
  {
    for (int s = 0; s < 2; ++s)
    {
      for (int k = 0; k < 2; ++k)
      {
        const int* v = Triangles.Vertex[f][s][k];
        out << "  if (f == " << f << " && ((topology >> " << f << ") & 1) == " << s << " && k == " << k
            << ") return ivec3(ids[" << v[0] << "], ids[" << v[1] << "], ids[" << v[2] << "]);\n";
      }
    }
  }
  out << "  return ivec3(-1);\n}\n";
  out << "#define HRC_CELL_TRIANGLES \\\n";
  for (int f = 0; f < 6; ++f)
  {
    for (int s = 0; s < 2; ++s)
    {
      out << (s == 0 ? "  if (((topology >> " + std::to_string(f) + ") & 1) == 0) { \\\n"
                     : "  } else { \\\n");
      for (int k = 0; k < 2; ++k)
      {
        const int* e = Triangles.Edge[f][s][k];
        const int* sense = Triangles.Sense[f][s][k];
        const int* v = Triangles.Vertex[f][s][k];
        out << "    hrcConsiderTriangle(" << f << ", " << k << ", " << Masks.Forward[f][s][k] << "u, "
            << Masks.Backward[f][s][k] << "u";
        for (int j = 0; j < 3; ++j)
        {
          out << ", hrc_real(" << sense[j] << ") * side[" << e[j] << "]";
        }
        out << ", offsets[" << v[0] << "], offsets[" << v[1] << "], offsets[" << v[2]
            << "], withWanted, withOther, wanted, leaving, tFrom, ahead, line, nearMissPass, best, "
               "other, nearMissGap); \\\n";
      }
    }
    out << "  }" << (f < 5 ? " \\" : "") << "\n";
  }
  return out.str();
}
} // namespace vtkHexahedralWalk
